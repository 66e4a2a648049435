"""A mode is zero (rigid) only when its own error bound says so (issue 8, item 2).

The cases of the issue, each against an independent reference:

(a) a free hinge at any angle: a double zero (tests/test_rotations.py);
(b) the flexible arm with a slightly negative hub gain, kp = -0.001 N m/rad:
    the rigid rotation becomes a real pair, about +-sqrt(|kp| / J) (J = J_hub +
    rhoA L^3 / 3), against the real root of the Euler-Bernoulli frequency
    equation with that hub spring (tests/test_flexible_arm.py; the beam's mesh,
    shear and rotary inertia move it by 2e-5);
(c) lambda^2 + 1e4 lambda - 50 = 0: lambda = 100 / (1e4 + sqrt(1e8 + 200)) = +5e-3, unstable;
(d) a badly scaled chain (masses 1e-6 ... 1e3 kg, stiffnesses 1e12 ... 1 N/m):
    its soft mode (about 5 mHz) against the eigenvalues in 50-digit arithmetic (mpmath).
"""

import math

import mpmath
import numpy as np
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import flexible_arm
from helpers import add_chain, chain_matrices
from scipy.optimize import newton
from test_flexible_arm import characteristic


def test_slightly_negative_gain_on_a_free_rotation_is_unstable(mbs):
    arm = dict(length=1.0, EI=5.0, rhoA=0.25, hub_inertia=0.02)
    flexible_arm.build(mbs, **arm, kp=-0.001)
    lin = exumodal.linearize(mbs)
    result = exumodal.solve_modes(lin, n_modes=3)
    assert not result.is_stable
    growing = result.eigenvalues[[kind == "unstable" for kind in result.kinds]]
    inertia = arm["hub_inertia"] + arm["rhoA"] * arm["length"] ** 3 / 3
    assert_allclose(growing, [math.sqrt(0.001 / inertia)], rtol=1e-3)  # 0.0984 1/s
    root = newton(lambda s: characteristic(s, **arm, kp=-0.001), complex(growing[0]), tol=1e-14)
    # the mode's relative condition number is 1.9e13 (kp = -0.001 against the beam's stiffness), its error bound 12 % of
    # it; QZ's rounding left 2e-5 on one machine and 1.1e-4 on another (AMD EPYC, OpenBLAS 0.3.31), the mesh 2e-5
    assert abs(growing[0] - root.real) <= result.error_bounds[[kind == "unstable" for kind in result.kinds]][0]
    assert_allclose(growing, [root.real], rtol=3e-4)
    assert "rigid" not in result.kinds


def test_small_positive_root_of_a_heavily_damped_oscillator():
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=[[1.0]], D=[[1e4]], K=[[-50.0]]))
    assert result.kinds == ("unstable", "overdamped")
    assert not result.is_stable
    assert_allclose(result.eigenvalues[0], 100.0 / (1e4 + math.sqrt(1e8 + 200.0)), rtol=1e-12)
    assert result.error_bounds[0] < 1e-10 * abs(result.eigenvalues[0])


BADLY_SCALED = dict(masses=[1e-6, 1e-3, 1.0, 1e3], springs=[1e12, 1e6, 1e3, 1.0], dampers=[1e-3, 1e-2, 0.1, 1.0])


def exact_eigenvalues(M, D, K, digits=50):
    """All eigenvalues of the state matrix in 50-digit arithmetic (mpmath), as complex floats."""
    with mpmath.workdps(digits):
        n = len(M)
        Minv = mpmath.inverse(mpmath.matrix(M.tolist()))
        state = mpmath.zeros(2 * n)
        for i in range(n):
            state[i, n + i] = 1
        A, B = -Minv * mpmath.matrix(K.tolist()), -Minv * mpmath.matrix(D.tolist())
        for i in range(n):
            for j in range(n):
                state[n + i, j], state[n + i, n + j] = A[i, j], B[i, j]
        return np.array([complex(value) for value in mpmath.eig(state, left=False, right=False)])


def test_soft_mode_of_a_badly_scaled_chain(mbs):
    add_chain(mbs, **BADLY_SCALED)
    result = exumodal.modal_analysis(mbs)
    exact = exact_eigenvalues(*chain_matrices(**BADLY_SCALED))
    soft = exact[(np.abs(exact) < 1.0) & (exact.imag > 0)]
    assert_allclose(soft, [-4.9e-4 + 0.0314j], rtol=2e-2)  # the numbers: about 5 mHz
    assert "rigid" not in result.kinds
    assert_allclose(result.eigenvalues[0], soft[0], rtol=1e-9)
    assert result.kinds[0] == "oscillatory" and result.is_stable
    # every mode, stiff or soft, to 1e-8 of the exact one
    upper = exact[exact.imag >= 0]
    for value in result.eigenvalues:
        assert np.min(np.abs(upper - value)) <= 1e-8 * abs(value)

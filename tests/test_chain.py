"""The lumped chain model: eigenvalues against an independent dense solve of hand-assembled matrices.

The reference matrices come from tests/helpers.py (assembled by hand, not by
exumodal), the eigenvalues from numpy's eig of the state matrix
[[0, I], [-M^-1 K, -M^-1 D]].
"""

import numpy as np
import pytest
from helpers import chain_matrices, companion_eigenvalues, upper_half
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import chain

MASSES = [1.0, 2.0, 0.5, 1.5, 0.8]
SPRINGS = [100.0, 60.0, 80.0, 120.0, 40.0]
DAMPERS = [0.5, 0.2, 0.3, 0.0, 0.4]


@pytest.mark.parametrize(
    "controllers",
    [
        [],
        [dict(sensor=0, kp=30.0, kd=1.5), dict(sensor=4, kp=20.0, kd=0.5)],
        [dict(sensor=0, actuator=4, kp=30.0, kd=1.5), dict(sensor=3, actuator=1, kp=-25.0, kd=0.8)],
    ],
    ids=["passive", "collocated", "non-collocated"],
)
def test_chain_matches_dense_solve(mbs, controllers):
    chain.build(mbs, n=5, mass=MASSES, stiffness=SPRINGS, damping=DAMPERS, controllers=controllers)
    M, D, K = chain_matrices(MASSES, SPRINGS, DAMPERS)
    for control in controllers:
        row, column = control.get("actuator", control["sensor"]), control["sensor"]
        K[row, column] += control["kp"]
        D[row, column] += control.get("kd", 0.0)
    result = exumodal.modal_analysis(mbs, at="static")
    expected = upper_half(companion_eigenvalues(M, D, K))
    assert len(result) == 5 and all(kind in ("oscillatory", "unstable") for kind in result.kinds)
    assert_allclose(np.sort_complex(result.eigenvalues), expected, rtol=1e-8)


def test_scalar_parameters_apply_to_every_element(mbs):
    """n equal masses m, springs k, free end: omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1)))."""
    n, m, k = 6, 0.5, 200.0
    chain.build(mbs, n=n, mass=m, stiffness=k)
    j = np.arange(1, n + 1)
    expected = 2 * np.sqrt(k / m) * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1)))
    assert_allclose(exumodal.modal_analysis(mbs, at="static").natural_frequencies, expected, rtol=1e-10)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(n=0), exumodal.ParameterError, "chain.build: n must be >= 1, got 0"),
        (dict(n=2, mass=[1.0, -1.0]), exumodal.ParameterError, r"chain.build: mass\[1\] must be > 0, got -1.0"),
        (dict(n=2, mass=0.0), exumodal.ParameterError, r"chain.build: mass\[0\] must be > 0, got 0.0"),
        (dict(n=2, stiffness=[1.0, 2.0, 3.0]), exumodal.ParameterError, "stiffness must be one value or 2 values, got 3"),
        (dict(n=2, damping=-0.1), exumodal.ParameterError, r"damping\[0\] must be >= 0"),
        (dict(n=2, controllers=[dict(sensor=2, kp=1.0)]), exumodal.ParameterError, r"controllers\[0\]\['sensor'\] must be a mass index 0 ... 1, got 2"),
        (dict(n=2, controllers=[dict(sensor=0.5, kp=1.0)]), exumodal.InputTypeError, "must be a mass index, got 0.5"),
        (dict(n=2, controllers=[(0, 1.0)]), exumodal.InputTypeError, r"controllers\[0\] must be a dict with keys 'sensor' and 'kp'"),
        (dict(n=2, controllers=[dict(sensor=0, kp=float("nan"))]), exumodal.ParameterError, "PDController: kp must be finite, got nan"),
    ],
    ids=["no-masses", "negative-mass", "zero-mass", "too-many-springs", "negative-damping", "sensor-out-of-range", "sensor-float", "controller-tuple", "nan-gain"],
)
def test_bad_parameters(mbs, kwargs, error, message):
    with pytest.raises(error, match=message):
        chain.build(mbs, **kwargs)

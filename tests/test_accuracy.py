"""What exumodal reports about its own accuracy, each quantity against an independent computation.

References:

- F. Tisseur, "Backward error and condition of polynomial eigenvalue problems", Linear Algebra Appl. 309 (2000)
  339-361, for P(lambda) = lambda^2 M + lambda D + K with weights ||M||, ||D||, ||K|| (2-norms),
  w(lambda) = |lambda|^2 ||M|| + |lambda| ||D|| + ||K||:
  the backward error of an approximate eigenpair (Thm. 1) eta = ||P(lambda) x|| / (w(lambda) ||x||), attained
  by the perturbation Delta A_k = -(||A_k|| conj(lambda^k) / |lambda|^k) r x^H / (w(lambda) ||x||^2), r = P(lambda) x,
  of relative size eta in each coefficient for which (lambda, x) is exact; the condition number of a simple
  eigenvalue kappa = w(lambda) ||y|| ||x|| / |y^H P'(lambda) x|, P'(lambda) = 2 lambda M + D: a relative change eps of
  M, D, K moves lambda by at most kappa eps to first order, attained by Delta A_k = eps ||A_k|| theta_k y x^H / (||y|| ||x||)
  with the phases theta_k = conj(lambda^k) / |lambda|^k.
- exumodal's documented meaning of its numbers (``exumodal.ModalResult``, ``exumodal/eigen/pencil.py``): the
  relative condition number kappa / |lambda|; the error bound 10 kappa max(eta, eps, lin.uncertainty) (first
  order, widened tenfold), or for a near-defective eigenvalue the Hoelder bound sqrt(10 b g) (b that first-order
  bound, g the distance to the nearest other eigenvalue) where smaller, never below 10 eps |lambda|; an
  ``AccuracyWarning`` naming every mode whose backward error exceeds 1e-8.
- the critically damped oscillator m x'' + c x' + k x = 0, c = 2 sqrt(k m): lambda = -sqrt(k / m) twice (a
  Jordan block); relative changes u of m, c, k move it by up to 2 sqrt(k / m) sqrt(u) (the discriminant's change).
- mpmath (50 digits) for reference eigenvalues, exact residuals and the perturbed problems' eigenvalues.

Round-off makes a QZ backward error noise of about eps: two evaluations of ||P(lambda) x|| for the same pair
differ by that much. Where a test needs the backward error itself (not its order of magnitude), the modes are
made inexact on purpose: the eigenvalues the solver returns are moved by a known relative amount before exumodal
judges them (``inexact`` below), so that the residual is 1e7 above round-off and deterministic.
"""

import dataclasses
import math
import re
import sys
import warnings

import mpmath
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import chain
from helpers import chain_matrices

EPS = np.finfo(float).eps

# Three masses in a chain (models/chain.py's layout) with a P-D controller sensing mass 1 and pushing mass 3
# (non-collocated: K and D not symmetric; the dampers make the damping non-proportional). |lambda| = 18, 31 and
# 51 rad/s: absolute and relative condition numbers differ by those factors.
MASSES, SPRINGS, DAMPERS = [2.0, 1.0, 0.5], [1200.0, 800.0, 700.0], [3.0, 0.5, 1.0]
KP, KD = 300.0, 2.0
# the critically damped oscillator: lambda = -30 1/s twice
CRITICAL = dict(m=1.0, c=60.0, k=900.0)


def three_masses():
    """M, D, K of the three masses, hand-assembled: the controller force kp (0 - x1) + kd (0 - v1) on mass 3."""
    M, D, K = chain_matrices(MASSES, SPRINGS, DAMPERS)
    K[2, 0] += KP
    D[2, 0] += KD
    return M, D, K


def sixty_masses():
    """A chain of 60 unequal masses (1 +- 0.5 kg, springs 1.3e6 N/m, three dampers) and a P controller sensing mass 11
    and pushing mass 51 (non-symmetric K: the sparse solver's left vectors come from inverse iteration at each eigenvalue).
    Lowest |lambda| = 32 rad/s."""
    n = 60
    masses = 1.0 + 0.5 * np.sin(np.arange(n))
    dampers = np.zeros(n)
    dampers[[0, 20, 45]] = [40.0, 10.0, 25.0]
    M, D, K = chain_matrices(masses, np.full(n, 1.3e6), dampers)
    K[50, 10] += 2e4
    return M, D, K


def dense_system(uncertainty=0.0):
    """The three masses as a dense LinearizedSystem, and solve_modes' options (the dense solver)."""
    return exumodal.LinearizedSystem(*three_masses(), uncertainty=uncertainty), {}


def sparse_system(uncertainty=0.0):
    """The 60 masses as a sparse LinearizedSystem, and solve_modes' options: six modes by shift-invert Arnoldi."""
    M, D, K = (scipy.sparse.csr_array(A) for A in sixty_masses())
    return exumodal.LinearizedSystem(M=M, D=D, K=K, uncertainty=uncertainty), dict(n_modes=6, solver="arnoldi")


def exudyn_system(mbs):
    """The three masses built in Exudyn (models/chain.py with an exumodal.PDController) and linearized by exumodal."""
    chain.build(mbs, n=3, mass=MASSES, stiffness=SPRINGS, damping=DAMPERS, force=0.0, controllers=[dict(sensor=0, actuator=2, kp=KP, kd=KD)])
    mbs.Assemble()
    lin = exumodal.linearize(mbs)
    # the linearization is the hand-assembled system (exact: Exudyn's analytic connector and controller Jacobians)
    for matrix, expected in zip((lin.M, lin.D, lin.K), three_masses()):
        assert_allclose(matrix, expected, rtol=0, atol=1e-9)
    return lin, {}


SYSTEMS = {"dense": lambda mbs: dense_system(), "exudyn": exudyn_system, "sparse": lambda mbs: sparse_system()}
SYSTEM_CASES = pytest.mark.parametrize("system", list(SYSTEMS), ids=list(SYSTEMS))
# the relative move of the eigenvalues that makes the modes' backward errors 1e-11 to 1e-8 (eta ~ delta |lambda|
# ||P'(lambda) x|| / (w ||x||), so smaller for the 60 masses' low modes, where ||K|| dominates w): 1e5 above round-off,
# below the warning's threshold
INEXACT = {"dense": 1e-9, "exudyn": 1e-9, "sparse": 1e-7}

# Relative accuracy of a backward error, condition number or bound exumodal computes on a sparse system: its 2-norms
# of M, D, K are power iterations stopped at a relative change of 1e-3 (exumodal/eigen/pencil.py, norm_2), which on
# the 60 masses (clustered largest singular values: slow convergence) are 1.0 % (M) and 1.7 % (K) below the exact
# norms (numpy's SVD), not the 1e-3 norm_2's docstring says; the dense solver's norms are LAPACK's, exact to
# round-off. 3 %: still far from the factors 2, |lambda| >= 32 and 1000 of the errors these tests are to catch.
SPARSE_NORMS = 3e-2


def matrices(lin):
    """lin's M, D, K as dense numpy arrays."""
    return [A.toarray() if scipy.sparse.issparse(A) else np.asarray(A) for A in (lin.M, lin.D, lin.K)]


def two_norms(M, D, K):
    """||M||_2, ||D||_2, ||K||_2 by numpy's SVD."""
    return [np.linalg.norm(A, 2) for A in (M, D, K)]


def weight(norms, eigenvalue):
    """w(lambda) = |lambda|^2 ||M|| + |lambda| ||D|| + ||K||."""
    return abs(eigenvalue) ** 2 * norms[0] + abs(eigenvalue) * norms[1] + norms[2]


def backward_error(M, D, K, eigenvalue, x):
    """Tisseur's eta = ||P(lambda) x|| / (w(lambda) ||x||), in double precision."""
    residual = eigenvalue**2 * (M @ x) + eigenvalue * (D @ x) + K @ x
    return np.linalg.norm(residual) / (weight(two_norms(M, D, K), eigenvalue) * np.linalg.norm(x))


def exact_backward_error(M, D, K, eigenvalue, x):
    """eta of the pair as it is stored (binary floats), its residual evaluated in 50-digit arithmetic."""
    with mpmath.workdps(50):
        lam = mpmath.mpc(eigenvalue)
        X = mpmath.matrix([mpmath.mpc(v) for v in x])
        residual = lam**2 * (mpmath.matrix(M.tolist()) * X) + lam * (mpmath.matrix(D.tolist()) * X) + mpmath.matrix(K.tolist()) * X
        return float(mpmath.norm(residual) / (weight(two_norms(M, D, K), eigenvalue) * mpmath.norm(X)))


def evaluation_error(n):
    """How far two double-precision evaluations of eta for one pair (this test's and exumodal's, of a column scaled
    differently) may differ: each entry of P(lambda) x is a sum of 3 n products, rounded with a relative error of at most
    (3 n + 2) eps of its terms' magnitudes (Higham, "Accuracy and Stability of Numerical Algorithms", Sec. 3.1), whose
    2-norm is at most sqrt(n) w(lambda) ||x||; the scaling to a largest entry of 1 moves x by eps more."""
    return (3 * n + 3) * math.sqrt(n) * EPS


def companion_eigenpairs(M, D, K):
    """All 2n eigenvalues with right and left eigenvectors x, y of P, from scipy's QZ of the unscaled first companion
    pencil A - mu B, A = [[0, I], [-K, -D]], B = [[I, 0], [0, M]] (M invertible): z = [x; lambda x], and the left
    vector w = [w1; w2] satisfies w2^H P(lambda) = 0 (eliminate w1 from w^H A = lambda w^H B): y = w2."""
    n = len(M)
    identity, zero = np.eye(n), np.zeros((n, n))
    A = np.block([[zero, identity], [-K, -D]])
    B = np.block([[identity, zero], [zero, M]])
    values, left, right = scipy.linalg.eig(A, B, left=True, right=True)
    return values, right[:n], left[n:]


def absolute_condition(M, D, K, eigenvalue, x, y):
    """Tisseur's kappa = w(lambda) ||y|| ||x|| / |y^H P'(lambda) x|."""
    derivative = 2.0 * eigenvalue * (M @ x) + D @ x
    return weight(two_norms(M, D, K), eigenvalue) * np.linalg.norm(x) * np.linalg.norm(y) / abs(np.vdot(y, derivative))


def references(M, D, K, eigenvalues):
    """Per reported eigenvalue: the matching companion eigenvalue, its absolute condition number from the companion's
    vectors, and its distance to the nearest other eigenvalue of the 2n (conjugates included)."""
    values, right, left = companion_eigenpairs(M, D, K)
    distance = np.abs(values[:, None] - values[None, :])
    np.fill_diagonal(distance, np.inf)
    found = []
    for eigenvalue in eigenvalues:
        j = int(np.argmin(np.abs(values - eigenvalue)))
        # the match is unambiguous: far nearer this companion eigenvalue than any other eigenvalue is to it
        assert abs(values[j] - eigenvalue) < 1e-6 * distance[j].min()
        found.append((values[j], absolute_condition(M, D, K, values[j], right[:, j], left[:, j]), distance[j].min()))
    return found


def inexact(monkeypatch, relative):
    """Make the eigenvalues solve_modes' solvers (dense QZ, Arnoldi) return inexact by a relative ``relative(lambda)``
    (real: a conjugate pair stays one) before exumodal judges them; their vectors stay exact eigenvectors."""
    module = sys.modules["exumodal.eigen"]
    dense, arnoldi = module.dense_eigenpairs, module.arnoldi_eigenpairs

    def moved(values):
        return values * (1.0 + relative(values))

    def dense_eigenpairs(lin):
        pairs = dense(lin)
        return dataclasses.replace(pairs, eigenvalues=moved(pairs.eigenvalues))

    def arnoldi_eigenpairs(*args):
        pairs = arnoldi(*args)
        return dataclasses.replace(pairs, eigenvalues=moved(pairs.eigenvalues))

    monkeypatch.setattr(module, "dense_eigenpairs", dense_eigenpairs)
    monkeypatch.setattr(module, "arnoldi_eigenpairs", arnoldi_eigenpairs)


def everywhere(delta):
    """``relative`` for :func:`inexact`: every eigenvalue moved by the same relative ``delta``."""
    return lambda values: np.full(values.shape, delta)


# --- backward errors -------------------------------------------------------------------------------------------------


@SYSTEM_CASES
def test_backward_error_of_an_inexact_mode_is_tisseurs_formula(mbs, monkeypatch, system):
    """Every eigenvalue moved by a relative 1e-9 (1e-7 for the 60 masses): eta from the returned eigenvalue and shape
    (the shapes of an unconstrained system are its eigenvectors up to scale) equals the reported one. The residual is
    then 1e5 or more above its round-off: the two evaluations agree to 1e-6 (dense), or to the sparse norms' accuracy."""
    lin, kwargs = SYSTEMS[system](mbs)
    inexact(monkeypatch, everywhere(INEXACT[system]))
    result = exumodal.solve_modes(lin, **kwargs)
    M, D, K = matrices(lin)
    expected = np.array([backward_error(M, D, K, value, shape) for value, shape in zip(result.eigenvalues, result.shapes.T)])
    assert np.all((expected > 1e-11) & (expected < 1e-8)), expected  # the made error dominates round-off by 1e5
    assert_allclose(result.backward_errors, expected, rtol=SPARSE_NORMS if lin.is_sparse else 1e-6)


@SYSTEM_CASES
def test_round_off_backward_error_is_the_exact_residual_of_the_returned_pair(mbs, system):
    """Unperturbed QZ (or Arnoldi, refined) pairs: the reported eta equals the exact (50-digit) residual of the
    returned eigenvalue and shape to within the error of evaluating it in double precision, and is round-off
    (< 100 n eps: the solvers are backward stable)."""
    lin, kwargs = SYSTEMS[system](mbs)
    result = exumodal.solve_modes(lin, **kwargs)
    M, D, K = matrices(lin)
    n = len(M)
    exact = np.array([exact_backward_error(M, D, K, value, shape) for value, shape in zip(result.eigenvalues, result.shapes.T)])
    assert np.all(np.abs(result.backward_errors - exact) <= evaluation_error(n) + SPARSE_NORMS * exact), (result.backward_errors, exact)
    assert np.all(result.backward_errors < 100 * n * EPS)


def test_the_optimal_backward_perturbation_makes_the_computed_mode_exact(monkeypatch):
    """Tisseur's optimal perturbation (module docstring) of the three masses' inexact modes (eigenvalues moved by a
    relative 1e-9), built and checked in 50-digit arithmetic: each coefficient changes by exactly the reported backward
    error relative to its 2-norm (to 1e-6: the double-precision residual is 1e7 above its round-off), and the
    computed eigenvalue is an eigenvalue of the perturbed problem (to 1e-30 relative: mpmath's own eigen-solve)."""
    M, D, K = three_masses()
    inexact(monkeypatch, everywhere(1e-9))
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=M, D=D, K=K))
    norms = two_norms(M, D, K)
    with mpmath.workdps(50):
        coefficients = [mpmath.matrix(A.tolist()) for A in (M, D, K)]
        for value, shape, error in zip(result.eigenvalues, result.shapes.T, result.backward_errors):
            lam = mpmath.mpc(value)
            x = mpmath.matrix([mpmath.mpc(v) for v in shape])
            r = lam**2 * (coefficients[0] * x) + lam * (coefficients[1] * x) + coefficients[2] * x
            w = sum(norm * abs(lam) ** k for k, norm in zip((2, 1, 0), norms))
            xh = x.H
            size = (xh * x)[0]
            perturbed = []
            for A, norm, k in zip(coefficients, norms, (2, 1, 0)):
                phase = mpmath.conj(lam**k) / abs(lam) ** k
                delta = -(norm * phase / w) * (r * xh) / size
                relative = max(mpmath.svd_c(delta, compute_uv=False)) / norm
                assert_allclose(float(relative), error, rtol=1e-6)
                perturbed.append(A + delta)
            Mp, Dp, Kp = perturbed
            exact = lam**2 * (Mp * x) + lam * (Dp * x) + Kp * x
            assert mpmath.norm(exact) <= mpmath.mpf("1e-40") * w * mpmath.norm(x)
            n = len(M)
            state = mpmath.zeros(2 * n)
            inverse = mpmath.inverse(Mp)
            lower_left, lower_right = -inverse * Kp, -inverse * Dp
            for i in range(n):
                state[i, n + i] = 1
                for j in range(n):
                    state[n + i, j], state[n + i, n + j] = lower_left[i, j], lower_right[i, j]
            values = mpmath.eig(state, left=False, right=False)
            assert min(abs(v - lam) for v in values) <= mpmath.mpf("1e-30") * abs(lam)


# --- condition numbers -----------------------------------------------------------------------------------------------


@SYSTEM_CASES
def test_condition_number_is_tisseurs_relative_one(mbs, system):
    """condition_numbers = kappa / |lambda| with kappa from the left and right vectors of this test's own QZ of the
    unscaled companion pencil: to 1e-8 (both vectors accurate to kappa eps ~ 1e-13 here), or to the sparse norms'
    accuracy. |lambda| >= 18 rad/s, so the absolute kappa would be off by that factor."""
    lin, kwargs = SYSTEMS[system](mbs)
    result = exumodal.solve_modes(lin, **kwargs)
    assert np.all(np.abs(result.eigenvalues) > 10.0)
    expected = [kappa / abs(value) for value, kappa, _ in references(*matrices(lin), result.eigenvalues)]
    assert_allclose(result.condition_numbers, expected, rtol=SPARSE_NORMS if lin.is_sparse else 1e-8)


def _perturbed_eigenvalue(M, D, K, deltas, eigenvalue):
    """The eigenvalue nearest ``eigenvalue`` of (M, D, K) + deltas (complex allowed), by this test's companion QZ."""
    values, _, _ = companion_eigenpairs(*(A + dA for A, dA in zip((M, D, K), deltas)))
    return values[np.argmin(np.abs(values - eigenvalue))]


def test_worst_case_perturbation_moves_each_eigenvalue_by_kappa_eps():
    """The three masses: the worst-case perturbation of relative size eps = 1e-8 (module docstring) moves each
    eigenvalue by kappa eps, kappa = condition_numbers |lambda| (to 1e-5: the second-order term is about
    kappa eps / gap ~ 1e-7 of it, QZ's own error kappa 1e-16 about 1e-8); 20 random real perturbations of that size
    move it by no more (the same 1e-5 of second order), and not by orders of magnitude less (each pair's largest
    over the draws above kappa eps / 10: the bound is attainable, not just valid)."""
    M, D, K = three_masses()
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=M, D=D, K=K))
    values, right, left = companion_eigenpairs(M, D, K)
    norms = two_norms(M, D, K)
    epsilon = 1e-8
    rng = np.random.default_rng(20261220)
    for value, condition in zip(result.eigenvalues, result.condition_numbers):
        kappa = condition * abs(value)
        j = int(np.argmin(np.abs(values - value)))
        x, y = right[:, j], left[:, j]
        unit = np.outer(y, x.conj()) / (np.linalg.norm(y) * np.linalg.norm(x))
        worst = [epsilon * norm * np.conj(value**k) / abs(value) ** k * unit for norm, k in zip(norms, (2, 1, 0))]
        moved = abs(_perturbed_eigenvalue(M, D, K, worst, value) - value)
        assert_allclose(moved / epsilon, kappa, rtol=1e-5)
        random_moves = []
        for _ in range(20):
            deltas = []
            for norm in norms:
                R = rng.standard_normal(M.shape)
                deltas.append(epsilon * norm * R / np.linalg.norm(R, 2))
            random_moves.append(abs(_perturbed_eigenvalue(M, D, K, deltas, value) - value))
        assert max(random_moves) <= kappa * epsilon * (1 + 1e-5)
        assert max(random_moves) >= kappa * epsilon / 10


# --- error bounds ----------------------------------------------------------------------------------------------------


def expected_bounds(lin, result, errors):
    """The documented bound from this test's kappa and gap: b = 10 kappa max(eta, eps, uncertainty), the Hoelder
    sqrt(10 b gap) where smaller, at least 10 eps |lambda|; ``errors``: the backward errors eta to use."""
    found = references(*matrices(lin), result.eigenvalues)
    bounds = []
    for value, error, (_, kappa, gap) in zip(result.eigenvalues, errors, found):
        first_order = 10.0 * kappa * max(error, EPS, lin.uncertainty)
        bounds.append(max(min(first_order, math.sqrt(10.0 * first_order * gap)), 10.0 * EPS * abs(value)))
    return np.array(bounds)


BOUND_CASES = {
    # eta = round-off (below eps or not): the bound's floor 10 kappa eps
    "dense-round-off": (dense_system, 0.0, None),
    "exudyn-round-off": (None, 0.0, None),
    "sparse-round-off": (sparse_system, 0.0, None),
    # eta made 1e-9: 10 kappa eta
    "dense-inexact": (dense_system, 0.0, INEXACT["dense"]),
    "exudyn-inexact": (None, 0.0, INEXACT["exudyn"]),
    "sparse-inexact": (sparse_system, 0.0, INEXACT["sparse"]),
    # M, D, K uncertain to 1e-6 (numerical derivatives): 10 kappa 1e-6
    "dense-uncertain": (dense_system, 1e-6, None),
    "sparse-uncertain": (sparse_system, 1e-6, None),
}


@pytest.mark.parametrize("case", list(BOUND_CASES), ids=list(BOUND_CASES))
def test_error_bound_is_ten_kappa_times_the_largest_error(mbs, monkeypatch, case):
    """error_bounds against the documented formula with kappa from this test's own eigenvectors and eta from
    this test's own residuals: to 1e-6 where eta is made inexact or the uncertainty dominates (deterministic; the
    sparse norms' accuracy on a sparse system). Where eta is round-off, which of eta and eps is the larger depends on
    the evaluation: the bound lies between 10 kappa eps and 10 kappa (eta + its evaluation error)."""
    build, uncertainty, delta = BOUND_CASES[case]
    lin, kwargs = exudyn_system(mbs) if build is None else build(uncertainty)
    if delta is not None:
        inexact(monkeypatch, everywhere(delta))
    result = exumodal.solve_modes(lin, **kwargs)
    M, D, K = matrices(lin)
    rtol = SPARSE_NORMS if lin.is_sparse else 1e-6
    if delta is None and uncertainty == 0.0:
        exact = [exact_backward_error(M, D, K, value, shape) for value, shape in zip(result.eigenvalues, result.shapes.T)]
        lower = expected_bounds(lin, result, np.zeros(len(result)))
        upper = expected_bounds(lin, result, np.array(exact) + evaluation_error(len(M)))
        assert np.all(result.error_bounds >= lower * (1 - rtol)), (result.error_bounds, lower)
        assert np.all(result.error_bounds <= upper * (1 + rtol)), (result.error_bounds, upper)
    else:
        errors = [backward_error(M, D, K, value, shape) for value, shape in zip(result.eigenvalues, result.shapes.T)]
        assert_allclose(result.error_bounds, expected_bounds(lin, result, errors), rtol=rtol)


def worst_move_of_the_double_root(u):
    """How far relative changes of at most u of m, c, k move the critically damped double root: the largest over the
    eight corners (a, b, d) in {-u, +u}^3 of the box (the discriminant c^2 (1 + b)^2 - 4 m k (1 + a)(1 + d) is linear in
    them to first order), the quadratic's roots in 50 digits (its discriminant cancels 16 of them; a double root's
    roots in double precision are only sqrt(eps) exact)."""
    with mpmath.workdps(50):
        m, c, k = (mpmath.mpf(CRITICAL[name]) for name in ("m", "c", "k"))
        root = -mpmath.sqrt(k / m)
        u = mpmath.mpf(u)
        moves = []
        for a in (-u, u):
            for b in (-u, u):
                for d in (-u, u):
                    A, B, C = m * (1 + a), c * (1 + b), k * (1 + d)
                    discriminant = mpmath.sqrt(mpmath.mpc(B**2 - 4 * A * C))
                    moves += [abs((-B + sign * discriminant) / (2 * A) - root) for sign in (-1, 1)]
        return float(max(moves))


@pytest.mark.parametrize("system", ["three-masses", "critically-damped"])
def test_error_bound_covers_perturbations_of_the_stated_uncertainty(system):
    """A LinearizedSystem with uncertainty = 1e-6: 30 random perturbations of M, D, K, each of relative 2-norm 1e-6,
    move every eigenvalue by less than its error bound, and so does the worst case (three masses: the worst-case
    first-order perturbation; the critically damped double root: the worst corner of the box of relative changes of
    m, c, k, a Puiseux (square-root) move 2 sqrt(k / m) sqrt(u) = 0.06). The bound is not wildly pessimistic: at most
    100x that worst-case move (it is designed as 10x the first-order or Hoelder estimate; a bound 100x too large would
    call real modes rigid and damped ones real)."""
    u = 1e-6
    rng = np.random.default_rng(20261221)
    if system == "three-masses":
        M, D, K = three_masses()
    else:
        M, D, K = (np.array([[CRITICAL[name]]]) for name in ("m", "c", "k"))
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=M, D=D, K=K, uncertainty=u))
    norms = two_norms(M, D, K)
    values, right, left = companion_eigenpairs(M, D, K)
    for value, bound in zip(result.eigenvalues, result.error_bounds):
        for _ in range(30):
            deltas = []
            for A, norm in zip((M, D, K), norms):
                R = rng.standard_normal(A.shape)
                deltas.append(u * norm * R / np.linalg.norm(R, 2))
            assert abs(_perturbed_eigenvalue(M, D, K, deltas, value) - value) < bound
        if system == "three-masses":
            j = int(np.argmin(np.abs(values - value)))
            x, y = right[:, j], left[:, j]
            unit = np.outer(y, x.conj()) / (np.linalg.norm(y) * np.linalg.norm(x))
            worst = [u * norm * np.conj(value**k) / abs(value) ** k * unit for norm, k in zip(norms, (2, 1, 0))]
            worst_move = abs(_perturbed_eigenvalue(M, D, K, worst, value) - value)
        else:
            worst_move = worst_move_of_the_double_root(u)
            # the closed form 2 sqrt(k / m) sqrt(u), to first order (the next term is u / sqrt(u) smaller)
            assert_allclose(worst_move, 2 * math.sqrt(CRITICAL["k"] / CRITICAL["m"]) * math.sqrt(u), rtol=1e-2)
        assert worst_move < bound <= 100 * worst_move


@pytest.mark.parametrize("split", [1e-7, 1e-8], ids=["1e-7", "1e-8"])
def test_hoelder_bound_of_a_split_double_root(monkeypatch, split):
    """The critically damped oscillator's double root -30 as round-off splits it, made deterministic: the solver's
    two eigenvalues replaced by -30 +- split. Their backward errors split^2 / w are below eps, kappa = w / (2 split),
    the first-order bound 10 kappa eps exceeds the Hoelder bound sqrt(10 (10 kappa eps) (2 split)) = 10 sqrt(w eps)
    (w = 3600: 8.9e-6 1/s, whatever the split), which is reported (to 1e-6: kappa is exact to eps / split). It holds
    the exact root, and it is 10x the root's worst move under relative changes eps of m, c, k (2 sqrt(k / m) sqrt(eps)
    = 8.9e-7): the safety factor the documentation states, also for a Jordan block."""
    m, c, k = CRITICAL["m"], CRITICAL["c"], CRITICAL["k"]
    root = -math.sqrt(k / m)
    module = sys.modules["exumodal.eigen"]
    original = module.dense_eigenpairs

    def split_root(lin):
        vectors = np.ones((1, 2), dtype=complex)  # n = 1: x = y = 1
        return dataclasses.replace(original(lin), eigenvalues=np.array([root - split, root + split], dtype=complex), right=vectors, left=vectors)

    monkeypatch.setattr(module, "dense_eigenpairs", split_root)
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=[[m]], D=[[c]], K=[[k]]))
    assert result.kinds == ("overdamped", "overdamped")
    w = abs(root) ** 2 * m + abs(root) * c + k
    kappa = w / (2 * split)
    assert np.all(result.backward_errors < EPS)
    first_order = 10 * kappa * EPS
    hoelder = math.sqrt(10 * first_order * 2 * split)
    assert hoelder < first_order
    assert_allclose(hoelder, 10 * math.sqrt(w * EPS), rtol=1e-12)
    assert_allclose(result.error_bounds, [hoelder, hoelder], rtol=1e-6)
    assert np.all(np.abs(result.eigenvalues - root) < result.error_bounds)
    # the Hoelder bound is 10 x the root's worst move, 2 sqrt(k / m) sqrt(eps), to first order (next term ~ sqrt(eps))
    assert_allclose(result.error_bounds / worst_move_of_the_double_root(EPS), 10.0, rtol=1e-6)


def test_the_computed_double_root_lies_within_its_bound():
    """Unperturbed: QZ's two copies of the critically damped double root -30 lie within their (Hoelder) bounds of it,
    and the bounds are 10 sqrt(w max(eta, eps)) (above): 10 sqrt(w eps) within a factor 2, i.e. QZ's backward error
    below 4 eps (seen 0.2 eps)."""
    m, c, k = CRITICAL["m"], CRITICAL["c"], CRITICAL["k"]
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=[[m]], D=[[c]], K=[[k]]))
    assert result.kinds == ("overdamped", "overdamped")
    assert np.all(np.abs(result.eigenvalues + 30.0) <= result.error_bounds)
    w = 30.0**2 * m + 30.0 * c + k
    assert np.all((result.error_bounds > 10 * math.sqrt(w * EPS) / 2) & (result.error_bounds < 10 * math.sqrt(w * EPS) * 2))


def _state_matrix_eigenvalues(M, D, K, digits=50):
    """All 2n eigenvalues of [[0, I], [-M^-1 K, -M^-1 D]] in 50-digit arithmetic (mpmath), as mpmath numbers."""
    with mpmath.workdps(digits):
        n = len(M)
        inverse = mpmath.inverse(mpmath.matrix(M.tolist()))
        lower_left, lower_right = -inverse * mpmath.matrix(K.tolist()), -inverse * mpmath.matrix(D.tolist())
        state = mpmath.zeros(2 * n)
        for i in range(n):
            state[i, n + i] = 1
            for j in range(n):
                state[n + i, j], state[n + i, n + j] = lower_left[i, j], lower_right[i, j]
        return mpmath.eig(state, left=False, right=False)


# masses 1e-3 and 1e3 kg, springs 1e2 and 1e8 N/m (tests/test_spectra.py) with a non-collocated controller
BADLY_SCALED = dict(masses=[1e-3, 1e3, 1e-3, 1e3], springs=[1e8, 1e2, 1e8, 1e2], dampers=[1e-1, 1e2, 1e-2, 1e1])


def badly_scaled():
    M, D, K = chain_matrices(**BADLY_SCALED)
    K[3, 1] += 50.0
    D[3, 1] += 5.0
    return M, D, K


@pytest.mark.parametrize("build, informative", [(three_masses, 1e-13), (badly_scaled, 1e-7)], ids=["three-masses", "badly-scaled"])
def test_eigenvalues_lie_within_their_bounds_of_50_digit_references(build, informative):
    """Every computed eigenvalue of a non-symmetric, non-proportionally damped system against mpmath's 50-digit
    eigenvalues of the same (binary) matrices, the error taken in 50 digits too: within its reported bound; within the
    first-order estimate kappa max(eta, eps) itself (kappa from this test's own vectors, eta the exact residual of the
    returned pair; to 1 + 1e-6: the second-order term is about kappa eta / gap of it, 1e-14 here), a tenth of the
    bound; and the bound says something: below ``informative`` |lambda| (seen 1.5e-14 for the three masses, 4.5e-9
    for the lowest mode of the badly scaled chain, relative condition 2e6)."""
    M, D, K = build()
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=M, D=D, K=K))
    reference = _state_matrix_eigenvalues(M, D, K)
    found = references(M, D, K, result.eigenvalues)
    for value, shape, bound, (_, kappa, _) in zip(result.eigenvalues, result.shapes.T, result.error_bounds, found):
        with mpmath.workdps(50):
            error = float(min(abs(v - mpmath.mpc(value)) for v in reference))
        assert error <= bound
        eta = exact_backward_error(M, D, K, value, shape)
        assert error <= kappa * max(eta, EPS) * (1 + 1e-6)
        assert bound < informative * abs(value)


# --- the AccuracyWarning ---------------------------------------------------------------------------------------------


def _accuracy_warnings(caught):
    return [str(w.message) for w in caught if issubclass(w.category, exumodal.AccuracyWarning)]


@pytest.mark.parametrize("system", ["dense", "sparse"])
def test_accuracy_warning_names_the_modes_with_backward_errors_above_1e_8(mbs, monkeypatch, system):
    """The solver's eigenvalues made inexact by different amounts per mode, chosen so that one mode's eta (this test's
    own) is 3-10x above 1e-8, one 3-10x below and the rest round-off: exactly the first is named in the one
    AccuracyWarning, with the largest backward error."""
    lin, kwargs = SYSTEMS[system](mbs)
    reference = exumodal.solve_modes(lin, **kwargs)
    above, below = reference.natural_frequencies[-1], reference.natural_frequencies[0]
    # eta ~ delta |lambda| ||P'(lambda) x|| / (w ||x||): calibrated on these systems
    amounts = {"dense": (1e-7, 1.2e-8), "sparse": (1.2e-6, 5e-6)}[system]

    def relative(values):
        magnitude = np.abs(values)
        return np.where(np.isclose(magnitude, above, rtol=1e-9), amounts[0], np.where(np.isclose(magnitude, below, rtol=1e-9), amounts[1], 0.0))

    inexact(monkeypatch, relative)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = exumodal.solve_modes(lin, **kwargs)
    M, D, K = matrices(lin)
    errors = np.array([backward_error(M, D, K, value, shape) for value, shape in zip(result.eigenvalues, result.shapes.T)])
    assert 3e-8 < errors[-1] < 1e-7 and 1e-9 < errors[0] < 3.3e-9, errors
    assert np.all(errors[1:-1] < 1e-12)
    messages = _accuracy_warnings(caught)
    assert len(messages) == 1, messages
    match = re.fullmatch(r"solve_modes: modes \[([0-9, ]*)\] have backward errors up to (\S+) \(> 1e-8\)", messages[0])
    assert match, messages
    assert [int(mode) for mode in match[1].split(",")] == [len(result)]
    # the value is printed to 2 digits (5e-2), of an eta computed with the sparse solver's norms
    assert_allclose(float(match[2]), errors[-1], rtol=5e-2 + (SPARSE_NORMS if lin.is_sparse else 0.0))


@pytest.mark.parametrize("system", ["dense", "sparse"])
def test_backward_errors_within_the_linearizations_uncertainty_raise_no_accuracy_warning(mbs, system, monkeypatch):
    """The same inexact solve (backward errors up to 1e-7) of matrices known only to 1e-6 (lin.uncertainty): the
    solve lost nothing the linearization had, and the error bounds cover both; at 3e-8 the largest is named."""
    lin, kwargs = SYSTEMS[system](mbs)
    reference = exumodal.solve_modes(lin, **kwargs)
    above = reference.natural_frequencies[-1]
    amount = {"dense": 1e-7, "sparse": 1.2e-6}[system]
    inexact(monkeypatch, lambda values: np.where(np.isclose(np.abs(values), above, rtol=1e-9), amount, 0.0))
    for uncertainty, warned in ((1e-6, False), (3e-8, True)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = exumodal.solve_modes(dataclasses.replace(lin, uncertainty=uncertainty), **kwargs)
        messages = _accuracy_warnings(caught)
        assert bool(messages) == warned, messages
        if warned:
            assert messages[0].endswith("(> 1e-8 and the linearization's uncertainty 3.0e-08)"), messages
        assert np.all(result.error_bounds >= np.abs(result.eigenvalues - reference.eigenvalues)), result.error_bounds


@SYSTEM_CASES
def test_a_good_solve_raises_no_accuracy_warning(mbs, system):
    """Round-off backward errors (below 1e-13 on these systems): no AccuracyWarning, with every warning recorded."""
    lin, kwargs = SYSTEMS[system](mbs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exumodal.solve_modes(lin, **kwargs)
    assert _accuracy_warnings(caught) == []

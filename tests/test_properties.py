"""Property-based tests of the damped eigen-solve against an independent dense computation.

Random systems up to 30 DOF: symmetric positive definite M, symmetric D >= 0
and K > 0 (the mechanics) plus random PD controller gains kp, kd at random
sensor/actuator pairs (non-symmetric K, D), or fully random non-symmetric D, K.
The reference is numpy's eig of the state matrix [[0, I], [-M^-1 K, -M^-1 D]].

Tolerance: both solvers are backward stable (backward error ~ n eps ||A||),
so each eigenvalue agrees to first order within its condition number kappa
times that (Wilkinson): we allow 1e3 kappa eps ||A||_2, with
kappa = ||y|| ||x|| / |y^H x| from the reference's left and right eigenvectors.
"""

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

import exumodal

EPS = np.finfo(float).eps


def random_system(seed, n, symmetric):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.standard_normal((n, n))
    C = rng.standard_normal((n, n))
    if symmetric:
        D, K = 0.1 * B @ B.T, C @ C.T + n * np.eye(n)
        for _ in range(rng.integers(1, 4)):  # controllers: gains at (actuator, sensor)
            actuator, sensor = rng.integers(0, n, size=2)
            K[actuator, sensor] += rng.uniform(-2.0, 10.0) * n
            D[actuator, sensor] += rng.uniform(-0.5, 2.0)
    else:
        D, K = B, C * n
    return M, D, K


def reference_eigenvalues(M, D, K):
    """Eigenvalues of the state matrix with their condition numbers, and the tolerance of the module docstring."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    values, left, right = scipy.linalg.eig(state, left=True, right=True)
    kappa = np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0) / np.abs(np.sum(left.conj() * right, axis=0))
    return values, 1e3 * kappa * EPS * np.linalg.norm(state, 2)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 30), symmetric=st.booleans())
def test_eigenvalues_match_independent_dense_solve(seed, n, symmetric):
    M, D, K = random_system(seed, n, symmetric)
    lin = exumodal.LinearizedSystem(M=M, D=D, K=K)
    result = exumodal.solve_modes(lin)
    values, tolerance = reference_eigenvalues(M, D, K)
    # exumodal reports one eigenvalue per conjugate pair and every real eigenvalue: compare with the
    # reference's eigenvalues of Im >= 0 after mapping both sets into the upper half plane
    expected = np.where(values.imag < 0, values.conj(), values)
    ours = np.concatenate([result.eigenvalues, result.eigenvalues[result.eigenvalues.imag > 0]])
    assert len(ours) == 2 * n, "a mode is missing or duplicated"
    cost = np.abs(ours[:, None] - expected[None, :])
    rows, columns = linear_sum_assignment(cost)
    errors = cost[rows, columns]
    assert np.all(errors <= np.maximum(tolerance[columns], 1e-12 * np.abs(expected[columns]))), (errors.max(), tolerance[columns].min())
    assert np.all(result.backward_errors <= 1e-12)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 30))
def test_results_are_identical_across_runs(seed, n):
    M, D, K = random_system(seed, n, symmetric=True)
    lin = exumodal.LinearizedSystem(M=M, D=D, K=K)
    first, second = exumodal.solve_modes(lin), exumodal.solve_modes(lin)
    assert np.array_equal(first.eigenvalues, second.eigenvalues)
    assert np.array_equal(first.shapes, second.shapes)
    assert first.kinds == second.kinds


@settings(max_examples=20, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 12), n_modes=st.integers(1, 12))
def test_n_modes_returns_the_lowest(seed, n, n_modes):
    M, D, K = random_system(seed, n, symmetric=True)
    lin = exumodal.LinearizedSystem(M=M, D=D, K=K)
    everything = exumodal.solve_modes(lin)
    n_modes = min(n_modes, len(everything))
    some = exumodal.solve_modes(lin, n_modes=n_modes)
    assert np.array_equal(some.eigenvalues, everything.eigenvalues[:n_modes])
    assert np.all(np.diff(everything.natural_frequencies) >= 0)


def known_spectrum(seed, n):
    """M, D, K congruent to n uncoupled unit-mass oscillators with chosen roots, and each root's kind, exactly.

    A block with roots r1, r2 is x'' - (r1 + r2) x' + r1 r2 x = 0; a congruence
    T^T (.) T with a random invertible T keeps the eigenvalues (and couples
    everything). The roots are chosen so that each kind holds with a margin:
    damped and undamped pairs (Re exactly 0), overdamped pairs, growing pairs,
    a growing real root, a free mass with a damper (0 and -c), a free mass (a
    defective double zero), on frequency scales from 1e-2 to 1e3.
    """
    rng = np.random.default_rng(seed)
    roots, kinds = [], []
    for _ in range(n):
        scale = 10.0 ** rng.uniform(-2.0, 3.0)
        case = rng.integers(0, 7)
        if case in (0, 1, 2):  # damped, undamped, growing pair
            a = {0: -rng.uniform(0.05, 3.0), 1: 0.0, 2: rng.uniform(0.05, 2.0)}[case] * scale
            b = rng.uniform(1.0, 10.0) * scale
            roots.append((complex(a, b), complex(a, -b)))
            kinds.append(["unstable" if a > 0 else "oscillatory"])
        elif case == 3:  # overdamped
            first = -rng.uniform(0.1, 1.0) * scale
            roots.append((first, first * rng.uniform(2.0, 10.0)))
            kinds.append(["overdamped", "overdamped"])
        elif case == 4:  # positive feedback beyond the spring: one real root grows
            roots.append((rng.uniform(0.1, 1.0) * scale, -rng.uniform(0.1, 1.0) * scale))
            kinds.append(["unstable", "overdamped"])
        elif case == 5:  # free mass with a damper
            roots.append((0.0, -rng.uniform(0.1, 1.0) * scale))
            kinds.append(["rigid", "overdamped"])
        else:  # free mass
            roots.append((0.0, 0.0))
            kinds.append(["rigid", "rigid"])
    M, D, K = np.eye(n), np.diag([-(r1 + r2).real for r1, r2 in roots]), np.diag([(r1 * r2).real for r1, r2 in roots])
    T = scipy.linalg.qr(rng.standard_normal((n, n)))[0] @ np.diag(10.0 ** rng.uniform(-1.0, 1.0, n))
    values = [r for (r1, r2), kind in zip(roots, kinds) for r in ((r1,) if len(kind) == 1 else (r1, r2))]
    return T.T @ M @ T, T.T @ D @ T, T.T @ K @ T, np.array(values, dtype=complex), [k for kind in kinds for k in kind]


@settings(max_examples=100, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12))
def test_kinds_and_stability_agree_with_the_exact_spectrum(seed, n):
    """Every reported kind and is_stable against a spectrum known exactly (not by another eigen-solver)."""
    M, D, K, exact, kinds = known_spectrum(seed, n)
    result = exumodal.solve_modes(exumodal.LinearizedSystem(M=M, D=D, K=K))
    assert len(result) == len(exact), "a mode is missing or duplicated"
    cost = np.abs(result.eigenvalues[:, None] - exact[None, :]) / np.maximum(np.abs(exact[None, :]), 1e-300)
    rows, columns = linear_sum_assignment(np.where(np.isfinite(cost), cost, 1e300))
    assert [result.kinds[i] for i in rows] == [kinds[j] for j in columns]
    assert all(result.eigenvalues[i] == 0 for i, j in zip(rows, columns) if kinds[j] == "rigid")
    # each error bound holds: the computed eigenvalue is within it of the exact one
    errors = [(abs(result.eigenvalues[i] - exact[j]), result.error_bounds[i]) for i, j in zip(rows, columns) if kinds[j] != "rigid"]
    assert all(error <= bound for error, bound in errors), errors
    assert result.is_stable == ("unstable" not in kinds)

"""Eigenpairs improved after a sparse solve: left eigenvectors by inverse iteration, residual inverse iteration with
the LU of P(sigma) the solve already has, and polishing with LUs of their own for the modes that need them.

The Arnoldi solver (:mod:`.sparse`) and SLEPc's (:mod:`.slepc`) hand their Ritz pairs here; each step keeps what
lowers a mode's backward error and does not move it onto another mode's eigenvalue (:func:`_reach`, :func:`_copies`).
"""

import numpy as np

from ..errors import ModelError
from . import factorization as lu
from .pencil import first_order_bounds, order_key

# steps of inverse iteration at each eigenvalue for its left eigenvector (from the conjugate of the right one)
_LEFT_STEPS = 2
# steps of residual inverse iteration (Neumaier 1985) refining each right and left eigenvector with the LU of P(sigma)
_REFINEMENTS = 2
# a mode whose backward error stays above this after refinement gets inverse iteration with its own LU of P(lambda)
_POLISHED = 1e-14
# at most this many steps of inverse iteration with each of at most this many LUs of a mode's own (a poor Arnoldi
# estimate of a 12 003-coordinate arm's fourth mode, 90 1/s from its eigenvalue, needed four: after two it stood
# 30 1/s off with a backward error of 3e-11, after four at 7e-18)
_POLISH_STEPS, _POLISH_FACTORIZATIONS = 4, 4
# a mode found beyond those asked for by more than this (relative), with an error bound below this of |lambda| and of
# |Im lambda|, is not polished: it only marks the band's edge, and what is judged of it cannot change
_DECIDED = 1e-6
# a polished eigenvalue this close (relative) to another mode's is its copy
_COPY = 1e-8
# ... and one this close (relative) with an eigenvector this parallel (1 - |cos|): a poor Arnoldi estimate polished
# onto the 12 003-coordinate arm's 104 1/s mode stopped 2e-6 from it (backward error 4e-14), the same shape
_NEAR, _PARALLEL = 1e-4, 1e-6


def left_vectors(bordered, method, lam, X):
    """Left eigenvectors y (y^H P(lambda) = 0): :data:`_LEFT_STEPS` steps of inverse iteration at each eigenvalue,
    P(lambda)^H y_new = P'(lambda)^H y from y = conj(x) (exact for a symmetric pencil), with its own LU of P(lambda).

    One LU per eigenvalue (one per mode: the lower of each conjugate pair is left out before). On a 50 000-mass
    chain with 3 non-collocated PD controllers these 15 LUs took 0.4 s, where an Arnoldi run on the transposed
    problem took 3.1 s; a 3-D mesh's LU is dearer, but its controllers are seldom non-collocated. A real
    eigenvalue keeps ``method``, a complex one SuperLU's.
    """
    pencil = bordered.pencil
    Y = np.zeros(X.shape, dtype=complex)
    for j, value in enumerate(lam):
        factor = _factor_near(bordered, value, method)
        adjoint_derivative = (2.0 * value * pencil.M + pencil.D).T.conj()
        y = X[:, j].conj()
        for _ in range(_LEFT_STEPS):
            # P(lambda)^H y = b  <=>  P(lambda)^T conj(y) = conj(b)
            y = np.conj(factor.solve(np.conj(adjoint_derivative @ y), transpose=True))
            y = y / np.linalg.norm(y)
        Y[:, j] = y
    return Y


def _factor_near(bordered, lam, method):
    """The LU of P(lambda), or of P at lambda moved by a relative 1e-13 where P(lambda) is exactly singular (lambda is
    an eigenvalue to the last bit: inverse iteration needs a regular matrix next to it)."""
    method = "superlu" if np.iscomplexobj(lam) and lam.imag != 0 else method
    value = complex(lam) if method == "superlu" and np.iscomplexobj(lam) else float(np.real(lam))
    try:
        return lu.factorize(bordered.at(value), method, bordered.bordered)
    except ModelError:
        return lu.factorize(bordered.at(value * (1.0 + 1e-13) + 1e-300), method, bordered.bordered)


def _rayleigh(pencil, lam, X, Y):
    """The root nearest lam of the two-sided Rayleigh functional y^H P(mu) x = 0 per column: O(|dx| |dy|) accurate."""
    a = np.sum(Y.conj() * (pencil.M @ X), axis=0)
    b = np.sum(Y.conj() * (pencil.D @ X), axis=0)
    c = np.sum(Y.conj() * (pencil.K @ X), axis=0)
    refined = lam.copy()
    for j in range(len(lam)):
        roots = np.roots([a[j], b[j], c[j]]) if a[j] != 0 else (np.array([-c[j] / b[j]]) if b[j] != 0 else np.zeros(0))
        if len(roots):
            refined[j] = roots[np.argmin(np.abs(roots - lam[j]))]
    return refined


def _reach(lam):
    """Half of each eigenvalue's distance to the nearest other: how far an improvement may move it (not onto another)."""
    others = np.abs(lam[:, None] - lam[None, :])
    np.fill_diagonal(others, np.inf)
    return 0.5 * others.min(axis=1, initial=np.inf)


def refined(bordered, factor, lam, X, Y, symmetric=False):
    """Eigenvalues and right and left eigenvectors improved by residual inverse iteration with P(sigma)'s LU.

    x <- x - P(sigma)^-1 P(lambda) x and y <- y - P(sigma)^-H P(lambda)^H y (no new factorization; y = conj(x)
    where the pencil is ``symmetric``), lambda the two-sided Rayleigh functional's root, for the modes whose
    backward error is above :data:`_POLISHED`. A step that does not lower a mode's backward error is not taken,
    nor one that leaves its eigenvalue: far from sigma the iteration is drawn to the eigenpairs nearest sigma
    (on a 6003-coordinate flexible arm four modes became copies of the lowest one, each with a smaller
    backward error), so a step must stay nearer its own eigenvalue than half the distance to any other.
    Returns the eigenpairs and their backward errors.
    """
    pencil = bordered.pencil
    residual = lambda values, V: values**2 * (pencil.M @ V) + values * (pencil.D @ V) + pencil.K @ V  # noqa: E731
    adjoint = lambda values, V: values.conj() ** 2 * (pencil.M.T @ V) + values.conj() * (pencil.D.T @ V) + pencil.K.T @ V  # noqa: E731
    # P(sigma)^H y = b  <=>  P(sigma)^T conj(y) = conj(b)
    solve_adjoint = lambda B: np.conj(factor.solve(np.conj(B), transpose=True))  # noqa: E731
    X, Y = X.astype(complex), Y.astype(complex)
    start, reach = lam.copy(), _reach(lam)
    errors = pencil.backward_errors(lam, X)

    def take(todo, lam_new, X_new, Y_new):
        errors_new = pencil.backward_errors(lam_new, X_new)
        better = (errors_new < errors[todo]) & (np.abs(lam_new - start[todo]) < reach[todo])
        taken = todo[better]
        X[:, taken], Y[:, taken], lam[taken], errors[taken] = X_new[:, better], Y_new[:, better], lam_new[better], errors_new[better]

    for _ in range(_REFINEMENTS):
        todo = np.flatnonzero(errors > _POLISHED)
        if not todo.size:
            break
        X_new = X[:, todo] - factor.solve(residual(lam[todo], X[:, todo]))
        X_new = X_new / np.linalg.norm(X_new, axis=0)
        if symmetric:
            Y_new = X_new.conj()
        else:
            Y_new = Y[:, todo] - solve_adjoint(adjoint(lam[todo], Y[:, todo]))
            Y_new = Y_new / np.linalg.norm(Y_new, axis=0)
        take(todo, _rayleigh(pencil, lam[todo], X_new, Y_new), X_new, Y_new)
    return lam, X, Y, errors


def settled_edge(pencil, lam, X, Y, errors, n_modes, sigma, which):
    """A mask of the modes found beyond the ``n_modes`` asked for (in the order of ``which``, by more than
    :data:`_DECIDED` of the last one's distance) whose first-order error bound is below :data:`_DECIDED` of |lambda|
    and of |Im lambda|: they are not reported, and polishing them changes neither their kinds (zero, real) nor their
    places behind the modes asked for. A band ends where ARPACK's last Ritz values fall: a 97 336-mass cube's ended
    inside a repeated eigenvalue, whose copies took two complex LUs to polish, each as long as the whole limit."""
    if n_modes >= len(lam):
        return np.zeros(len(lam), dtype=bool)
    key = order_key(lam, sigma, which)
    beyond = key > (1.0 + _DECIDED) * np.sort(key)[n_modes - 1]
    bounds = first_order_bounds(pencil.absolute_conditions(lam, X, Y), errors)
    scale = np.where(lam.imag != 0, np.minimum(np.abs(lam), np.abs(lam.imag)), np.abs(lam))
    return beyond & (bounds < _DECIDED * scale)


def polished(bordered, method, lam, X, Y, errors, symmetric=False, settled=None):
    """Modes whose backward error is above :data:`_POLISHED` after refinement (but those ``settled``, a mask):
    inverse iteration with their own LU of
    P(lambda) (shift-invert's accuracy falls with the distance of lambda from sigma and with P(sigma)'s condition),
    up to :data:`_POLISH_STEPS` steps per LU (the left vector y = conj(x) where the pencil is ``symmetric``, otherwise
    its own step with the transposed LU), each kept where it lowers the backward error; a mode still above gets
    a new LU at its improved eigenvalue, up to :data:`_POLISH_FACTORIZATIONS` in all. A mode that moved beyond
    :func:`_reach` of its estimate onto another mode's eigenvalue (a poor estimate drawn to a neighbour) is a copy,
    not an eigenvalue found: it keeps its estimate, and its backward error says so."""
    pencil = bordered.pencil
    start, reach, before = lam.copy(), _reach(lam), {}
    todo = errors > _POLISHED
    if settled is not None:
        todo &= ~settled
    for j in np.flatnonzero(todo):
        before[j] = (lam[j], X[:, j].copy(), Y[:, j].copy(), errors[j])
        for _ in range(_POLISH_FACTORIZATIONS):
            try:
                factor = lu.factorize(bordered.at(lam[j]), "superlu" if np.iscomplexobj(lam) else method, bordered.bordered)
            except ModelError:  # lambda_j is exactly an eigenvalue: nothing to improve
                break
            derivative = 2.0 * lam[j] * pencil.M + pencil.D
            adjoint_derivative = None if symmetric else derivative.T.conj()
            x, y = X[:, j], Y[:, j]
            for _ in range(_POLISH_STEPS):
                x = factor.solve(derivative @ x)
                x = x / np.linalg.norm(x)
                if symmetric:
                    y = x.conj()
                else:  # P(lambda)^H y = P'(lambda)^H y_old  <=>  P(lambda)^T conj(y) = conj(...)
                    y = np.conj(factor.solve(np.conj(adjoint_derivative @ y), transpose=True))
                    y = y / np.linalg.norm(y)
                value = _rayleigh(pencil, lam[j : j + 1], x[:, None], y[:, None])
                error = pencil.backward_errors(value, x[:, None])[0]
                if error < errors[j]:
                    lam[j], X[:, j], Y[:, j], errors[j] = value[0], x, y, error
                if errors[j] <= _POLISHED:
                    break
            if errors[j] <= _POLISHED:
                break
    for j in sorted(before, key=lambda j: -abs(lam[j] - start[j])):  # of two copies the one that moved less stays
        if abs(lam[j] - start[j]) >= reach[j] and _copies(lam, X, j).any():
            lam[j], X[:, j], Y[:, j], errors[j] = before[j]
    return lam, X, Y


def _copies(lam, X, j):
    """Which other modes mode j is a copy of: the same eigenvalue (to :data:`_COPY`), or one near it
    (:data:`_NEAR`) with the same eigenvector (to :data:`_PARALLEL`), as a copy that has not converged all the way has."""
    others = np.delete(np.arange(len(lam)), j)
    distance = np.abs(lam[others] - lam[j])
    cosine = np.abs(X[:, others].conj().T @ X[:, j]) / (np.linalg.norm(X[:, others], axis=0) * np.linalg.norm(X[:, j]))
    return (distance <= _COPY * abs(lam[j])) | ((distance <= _NEAR * abs(lam[j])) & (cosine >= 1.0 - _PARALLEL))

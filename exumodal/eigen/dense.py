"""The dense solver: all eigenvalues by scaled companion QZ.

The damped (quadratic) eigenproblem (lambda^2 M + lambda D + K) phi = 0 is
solved through the first companion linearization, a generalized eigenproblem
A z = mu B z of twice the size, by scipy's QZ algorithm: M may be singular
(its infinite eigenvalues are dropped) and M, D, K need not be symmetric.
Before that the problem is scaled as proposed by Fan, Lin and Van Dooren
(SIAM J. Matrix Anal. Appl. 26(1), 2004), lambda = gamma mu, which keeps the
backward error of badly scaled systems near round-off. With constraints the
problem is solved in the null space of the constraint Jacobian (no multiplier
modes).
"""

import numpy as np
import scipy.linalg

from ..errors import ModelError
from .pencil import Eigenpairs, Pencil

# |mu| above this (in the scaled problem, where finite eigenvalues are O(1)) is infinite
_INFINITE = 1e10


def constraint_basis(jacobian):
    """Return an orthonormal basis N of the null space of a constraint Jacobian.

    Parameters
    ----------
    jacobian : numpy.ndarray
        Constraint Jacobian (m x n).

    Returns
    -------
    numpy.ndarray
        N (n x r): every q = N y satisfies ``jacobian @ q = 0``.
    """
    n = jacobian.shape[1]
    if jacobian.shape[0] == 0:
        return np.eye(n)
    return scipy.linalg.null_space(jacobian)


def _check_pencil(pencil, labels):
    """Reject a coordinate that appears in no equation (a singular, ill-posed problem).

    ``labels`` name the coordinates; None for the null-space coordinates of a constrained system.
    """
    empty = np.flatnonzero(np.all((pencil.M == 0) & (pencil.D == 0) & (pencil.K == 0), axis=0))
    if empty.size:
        names = ", ".join(str(labels[i]) for i in empty) if labels else f"{empty.tolist()} of the constrained system"
        raise ModelError(f"solve_modes: coordinate(s) {names} have no mass, damping or stiffness: the problem is singular")


def quadratic_eigenpairs(pencil):
    """All finite eigenvalues of the quadratic eigenproblem with their right and left eigenvectors."""
    M, D, K = pencil.M, pencil.D, pencil.K
    n = M.shape[0]
    norm_M, norm_D, norm_K = (np.linalg.norm(A, "fro") for A in (M, D, K))
    gamma = np.sqrt(norm_K / norm_M) if norm_M > 0 and norm_K > 0 else 1.0
    delta = 2.0 / (norm_K + gamma * norm_D) if norm_K + norm_D > 0 else 1.0
    identity, zero = np.eye(n), np.zeros((n, n))
    A = np.block([[zero, identity], [-delta * K, -gamma * delta * D]])
    B = np.block([[identity, zero], [zero, gamma**2 * delta * M]])
    (alpha, beta), left, right = scipy.linalg.eig(A, B, left=True, right=True, homogeneous_eigvals=True)
    finite = np.abs(alpha) <= _INFINITE * np.abs(beta)
    mu = alpha[finite] / beta[finite]
    right, left = right[:, finite], left[:, finite]
    eigenvalues = gamma * mu
    # z = [x; mu x]: of the two blocks, take the one that gives the smaller backward error
    top = right[:n]
    bottom = np.where(mu != 0, right[n:] / np.where(mu != 0, mu, 1.0), top)
    use_bottom = pencil.backward_errors(eigenvalues, bottom) < pencil.backward_errors(eigenvalues, top)
    # the left eigenvector w of the companion pencil has y = w[n:] with y^H P(lambda) = 0
    return eigenvalues, np.where(use_bottom, bottom, top), left[n:]


def dense_eigenpairs(lin):
    """All finite eigenvalues of a (dense) linearized system with right and left eigenvectors (:class:`Eigenpairs`
    of the pencil in the constraints' null-space coordinates, mapped to the linearization's by the null space's basis).
    """
    if lin.M.shape[0] == 0:
        raise ModelError("solve_modes: the system has no coordinates (no nodes with ODE2 coordinates): it has no modes")
    basis = constraint_basis(lin.constraint_jacobian)
    if basis.shape[1] == 0:
        raise ModelError(f"solve_modes: the constraints leave none of the {lin.M.shape[0]} coordinates free: no degree of freedom")
    pencil = Pencil(*(basis.T @ A @ basis for A in (lin.M, lin.D, lin.K)))
    _check_pencil(pencil, lin.labels if lin.constraint_jacobian.shape[0] == 0 else None)
    return Eigenpairs(pencil, basis, *quadratic_eigenpairs(pencil))

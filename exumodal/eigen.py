"""The damped (quadratic) eigenproblem (lambda^2 M + lambda D + K) phi = 0.

It is solved through the first companion linearization, a generalized
eigenproblem A z = mu B z of twice the size, by scipy's QZ algorithm: M may be
singular (its infinite eigenvalues are dropped) and M, D, K need not be
symmetric. Before that the problem is scaled as proposed by Fan, Lin and
Van Dooren (SIAM J. Matrix Anal. Appl. 26(1), 2004), lambda = gamma mu, which
keeps the backward error of badly scaled systems near round-off.

Every eigenvalue is judged by its own accuracy, not by a global threshold
(Tisseur, "Backward error and condition of polynomial eigenvalue problems",
Linear Algebra Appl. 309, 2000): its backward error eta and its condition
number kappa from the left and right eigenvectors y, x give the first-order
error bound |d lambda| <= kappa eta. A mode is zero (rigid) when
lambda = 0 lies within that bound; it grows only when Re lambda exceeds its
bound, and it is real when Im lambda is within it. A defective zero (a free
body's double root) has an unbounded condition number and is zero.
"""

import warnings

import numpy as np
import scipy.linalg
from threadpoolctl import threadpool_limits

from .checks import positive_integer
from .errors import AccuracyWarning, InputTypeError, ModelError, ParameterError
from .linearize import LinearizedSystem, linearize
from .participation import controller_participation
from .results import ModalResult

# |mu| above this (in the scaled problem, where finite eigenvalues are O(1)) is infinite
_INFINITE = 1e10
# eigenvalues closer than this (relative) are repeated: their shapes are made M-orthogonal
_REPEATED = 1e-8
# a mode with a larger backward error is reported with an AccuracyWarning
_RELIABLE = 1e-8
_EPS = np.finfo(float).eps
# the first-order error bound kappa * eta, widened by this factor: a split defective double root
# (critical damping, a free body) lies at about its own bound, and must fall inside it
_BOUND_SAFETY = 10.0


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


class _Pencil:
    """M, D, K of one quadratic eigenproblem with their 2-norms, for backward errors and condition numbers."""

    def __init__(self, M, D, K):
        self.M, self.D, self.K = M, D, K
        self.norms = [scipy.linalg.norm(A, 2) for A in (M, D, K)]

    def _weight(self, eigenvalues):
        magnitude = np.abs(eigenvalues)
        return magnitude**2 * self.norms[0] + magnitude * self.norms[1] + self.norms[2]

    def backward_errors(self, eigenvalues, vectors):
        """||P(lambda) x|| / ((|lambda|^2 ||M|| + |lambda| ||D|| + ||K||) ||x||) per column."""
        residual = eigenvalues**2 * (self.M @ vectors) + eigenvalues * (self.D @ vectors) + self.K @ vectors
        scale = self._weight(eigenvalues) * np.linalg.norm(vectors, axis=0)
        residual = np.linalg.norm(residual, axis=0)
        # lambda = 0 with K = 0 (a free body): P(0) x = 0 exactly
        return np.divide(residual, scale, out=np.zeros_like(residual), where=scale > 0)

    def absolute_conditions(self, eigenvalues, right, left):
        """(|lambda|^2 ||M|| + |lambda| ||D|| + ||K||) ||y|| ||x|| / |y^H P'(lambda) x|: |d lambda| per unit backward error.

        Infinite where y^H P'(lambda) x vanishes: a defective eigenvalue (a Jordan block).
        """
        derivative = 2.0 * eigenvalues * (self.M @ right) + self.D @ right
        denominator = np.abs(np.sum(left.conj() * derivative, axis=0))
        numerator = self._weight(eigenvalues) * np.linalg.norm(right, axis=0) * np.linalg.norm(left, axis=0)
        return np.divide(numerator, denominator, out=np.full_like(numerator, np.inf), where=denominator > 0)


def _quadratic_eigenpairs(pencil):
    """All finite eigenvalues of the quadratic eigenproblem with their right and left eigenvectors."""
    M, D, K = pencil.M, pencil.D, pencil.K
    n = M.shape[0]
    norm_M, norm_D, norm_K = (np.linalg.norm(A, "fro") for A in (M, D, K))
    gamma = np.sqrt(norm_K / norm_M) if norm_M > 0 and norm_K > 0 else 1.0
    delta = 2.0 / (norm_K + gamma * norm_D) if norm_K + norm_D > 0 else 1.0
    identity, zero = np.eye(n), np.zeros((n, n))
    A = np.block([[zero, identity], [-delta * K, -gamma * delta * D]])
    B = np.block([[identity, zero], [zero, gamma**2 * delta * M]])
    # QZ gains little from a second BLAS thread, and loses up to 10x when the other core is busy
    with threadpool_limits(limits=1, user_api="blas"):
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


def _normalized(shapes):
    """Scale every column so that its entry of largest magnitude is 1."""
    largest = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    return shapes / largest


def _orthogonalize_repeated(eigenvalues, kinds, shapes, pencil):
    """Make the shapes of each repeated oscillatory eigenvalue orthogonal in M (modified Gram-Schmidt).

    Only where that keeps them eigenvectors: the copies of a defective (Jordan)
    eigenvalue have nearly parallel shapes, whose differences are not shapes.
    """
    M = pencil.M
    shapes = shapes.copy()
    start = 0
    while start < len(eigenvalues):
        stop = start + 1
        while (
            stop < len(eigenvalues)
            and kinds[stop] == kinds[start] == "oscillatory"
            and abs(eigenvalues[stop] - eigenvalues[start]) <= _REPEATED * abs(eigenvalues[start])
        ):
            stop += 1
        if stop - start > 1:
            block = shapes[:, start:stop]
            basis = []
            for column in block.T:
                for other in basis:
                    column = column - (other.conj() @ M @ column) / (other.conj() @ M @ other) * other
                basis.append(column)
            orthogonal = np.array(basis).T
            values = eigenvalues[start:stop]
            before, after = pencil.backward_errors(values, block), pencil.backward_errors(values, orthogonal)
            if np.all(np.isfinite(after)) and after.max() <= max(1e3 * before.max(), 1e-12):
                shapes[:, start:stop] = orthogonal
        start = stop
    return shapes


def _error_bounds(eigenvalues, first_order):
    """Per eigenvalue, its error bound: the first-order bound, or for a near-defective one its Hoelder bound.

    A defective eigenvalue (a Jordan block: a free body's double zero,
    critical damping) has an unbounded first-order bound kappa eta, but a
    perturbation of size eta splits a double one only by r ~ sqrt(eta),
    into copies whose first-order bounds are about kappa eta ~ r (eta / eta_split).
    With r half the distance g to the nearest other eigenvalue that gives
    |d lambda| <~ sqrt(2 kappa eta r) = sqrt(kappa eta g): the bound is the
    smaller of the two (widened by :data:`_BOUND_SAFETY`), and never below
    round-off of |lambda|.
    """
    if len(eigenvalues) < 2:
        return first_order.copy()
    distance = np.abs(eigenvalues[:, None] - eigenvalues[None, :])
    np.fill_diagonal(distance, np.inf)
    gap = distance.min(axis=1)
    with np.errstate(invalid="ignore", over="ignore"):  # inf * 0: a defective eigenvalue computed exactly, twice
        hoelder = np.nan_to_num(np.sqrt(_BOUND_SAFETY * first_order * gap), nan=0.0)
    return np.maximum(np.minimum(first_order, hoelder), _BOUND_SAFETY * _EPS * np.abs(eigenvalues))


def _classified(pencil, eigenvalues, right, left, uncertainty):
    """Eigenvalues with proven zeros set to 0 and proven real ones made real, their kinds, bounds and conditions.

    Each computed eigenvalue's first-order error bound is its condition number
    times its backward error, or the matrices' own uncertainty where that is
    larger (widened by :data:`_BOUND_SAFETY`); see :func:`_error_bounds` for
    defective ones. A mode is zero (rigid) when 0 is within the bound of its
    value, real when its imaginary part is, and growing only when its real
    part exceeds it. Returns one entry per reported mode (one per conjugate
    pair, every real eigenvalue).
    """
    conditions = pencil.absolute_conditions(eigenvalues, right, left)
    errors = pencil.backward_errors(eigenvalues, right)
    with np.errstate(invalid="ignore"):  # inf * 0 where a defective eigenvalue is computed exactly
        first_order = np.nan_to_num(_BOUND_SAFETY * conditions * np.maximum(errors, max(_EPS, uncertainty)), nan=np.inf)
    bounds = _error_bounds(eigenvalues, first_order)
    zero = (np.abs(eigenvalues.real) <= bounds) & (np.abs(eigenvalues.imag) <= bounds)
    real = zero | (np.abs(eigenvalues.imag) <= bounds)
    keep = real | (eigenvalues.imag > 0)
    values = np.where(zero, 0.0, np.where(real, eigenvalues.real + 0j, eigenvalues))
    kinds = np.where(
        zero, "rigid", np.where(values.real > bounds, "unstable", np.where(real, "overdamped", "oscillatory"))
    )
    return values[keep], right[:, keep], kinds[keep], bounds[keep], conditions[keep]


def solve_modes(lin, n_modes=None):
    """Solve the damped eigenproblem (lambda^2 M + lambda D + K) phi = 0 of a linearized system.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearized system; with constraints, the problem is solved in the
        null space of the constraint Jacobian (no multiplier modes) and the
        shapes are returned in the model's coordinates.
    n_modes : int, optional
        Return only the ``n_modes`` modes of lowest natural frequency;
        default all.

    Returns
    -------
    ModalResult
        The modes, sorted by natural frequency, with per-mode backward
        errors, condition numbers and error bounds.

    Raises
    ------
    ParameterError
        If ``n_modes`` is < 1 or larger than the number of modes.
    ModelError
        If a coordinate appears in no equation (singular problem).

    Warns
    -----
    AccuracyWarning
        If a mode's backward error exceeds 1e-8.
    """
    if not isinstance(lin, LinearizedSystem):
        raise InputTypeError(f"solve_modes: lin must be a LinearizedSystem, got {type(lin).__name__}")
    if n_modes is not None:
        n_modes = positive_integer("solve_modes", "n_modes", n_modes)
    basis = constraint_basis(lin.constraint_jacobian)
    if basis.shape[1] == 0:
        raise ModelError("solve_modes: the constraints leave no degree of freedom")
    pencil = _Pencil(*(basis.T @ A @ basis for A in (lin.M, lin.D, lin.K)))
    _check_pencil(pencil, lin.labels if lin.constraint_jacobian.shape[0] == 0 else None)
    eigenvalues, shapes, kinds, bounds, conditions = _classified(pencil, *_quadratic_eigenpairs(pencil), lin.uncertainty)

    order = np.lexsort((eigenvalues.real, np.abs(eigenvalues)))
    if n_modes is not None:
        if n_modes > len(eigenvalues):
            raise ParameterError(f"solve_modes: n_modes={n_modes} exceeds the {len(eigenvalues)} modes of this system")
        order = order[:n_modes]
    eigenvalues, shapes, kinds, bounds, conditions = eigenvalues[order], shapes[:, order], tuple(str(kind) for kind in kinds[order]), bounds[order], conditions[order]
    shapes = _orthogonalize_repeated(eigenvalues, kinds, shapes, pencil)
    errors = pencil.backward_errors(eigenvalues, shapes)
    shapes = _normalized(lin.to_model @ (basis @ shapes))
    unreliable = np.flatnonzero(errors > _RELIABLE)
    if unreliable.size:
        warnings.warn(
            f"solve_modes: modes {(unreliable + 1).tolist()} have backward errors up to {errors.max():.1e} (> 1e-8)",
            AccuracyWarning,
            stacklevel=2,
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        relative_conditions = np.where(eigenvalues != 0, conditions / np.abs(eigenvalues), np.inf)
    return ModalResult(
        eigenvalues=eigenvalues,
        shapes=shapes,
        backward_errors=errors,
        kinds=kinds,
        labels=lin.model_labels,
        condition_numbers=relative_conditions,
        error_bounds=bounds,
        is_equilibrium=lin.is_equilibrium,
        controller_participation=controller_participation(lin, eigenvalues, shapes),
    )


def modal_analysis(mbs, n_modes=None, **linearize_kwargs):
    """Linearize an Exudyn system and solve its damped modes.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.
    n_modes : int, optional
        Number of modes of lowest natural frequency to return; default all.
    **linearize_kwargs
        Passed to :func:`exumodal.linearize` (e.g. ``include_controllers``).

    Returns
    -------
    ModalResult
    """
    return solve_modes(linearize(mbs, **linearize_kwargs), n_modes=n_modes)

"""Judging computed eigenpairs of (lambda^2 M + lambda D + K) phi = 0, whichever solver computed them.

Every eigenvalue is judged by its own accuracy, not by a global threshold
(Tisseur, "Backward error and condition of polynomial eigenvalue problems",
Linear Algebra Appl. 309, 2000): its backward error eta and its condition
number kappa from the left and right eigenvectors y, x give the first-order
error bound |d lambda| <= kappa eta. A mode is zero (rigid) when
lambda = 0 lies within that bound; it grows only when Re lambda exceeds its
bound, and it is real when Im lambda is within it. A defective zero (a free
body's double root) has an unbounded condition number and is zero.
"""

from dataclasses import dataclass, fields

import numpy as np
import scipy.linalg
import scipy.sparse

from ..numerics import random_generator

# eigenvalues closer than this (relative) are repeated: their shapes are made M-orthogonal
_REPEATED = 1e-8
_EPS = np.finfo(float).eps
# the first-order error bound kappa * eta, widened by this factor: a split defective double root
# (critical damping, a free body) lies at about its own bound, and must fall inside it
_BOUND_SAFETY = 10.0
# power iterations of a sparse matrix's 2-norm: relative change at which it has converged
_NORM_TOLERANCE = 1e-3


def norm_2(A):
    """The 2-norm of a dense matrix; of a sparse one, by power iteration on A^T A, stopped where an iteration changes
    it by less than 1e-3: an estimate from below (1.7 % low on a 60-mass chain, whose largest singular values
    cluster), which the error bounds' tenfold widening covers."""
    if not scipy.sparse.issparse(A):
        return float(scipy.linalg.norm(A, 2)) if A.size else 0.0
    if not A.nnz:
        return 0.0
    vector = random_generator().standard_normal(A.shape[1])
    estimate = 0.0
    for _ in range(200):
        vector = A.T @ (A @ vector)
        size = np.linalg.norm(vector)
        if size == 0.0:
            return 0.0
        vector /= size
        previous, estimate = estimate, np.sqrt(size)
        if abs(estimate - previous) <= _NORM_TOLERANCE * estimate:
            break
    return float(estimate)


def order_key(eigenvalues, sigma, which):
    """The order of the modes ``which`` asks for: |lambda| ("smallest"), or the distance of the mode's pair to sigma
    ("nearest")."""
    if which == "smallest":
        return np.abs(eigenvalues)
    return np.minimum(np.abs(eigenvalues - sigma), np.abs(eigenvalues.conj() - sigma))


def first_order_bounds(conditions, errors, floor=_EPS):
    """The first-order error bound of each eigenvalue [1/s]: its absolute condition number times its backward error
    (or ``floor`` where that is larger), widened by :data:`_BOUND_SAFETY`; infinite where the product is undefined
    (a defective eigenvalue computed exactly: inf * 0)."""
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(_BOUND_SAFETY * conditions * np.maximum(errors, floor), nan=np.inf)


class Pencil:
    """M, D, K of one quadratic eigenproblem (dense or sparse) with their 2-norms, for backward errors and condition numbers."""

    def __init__(self, M, D, K):
        self.M, self.D, self.K = M, D, K
        self.norms = [norm_2(A) for A in (M, D, K)]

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


@dataclass(frozen=True)
class Eigenpairs:
    """What a solver returns: eigenvalues of a pencil with their right and left eigenvectors.

    ``to_coordinates`` maps the pencil's eigenvectors to the linearization's
    coordinates (a constraint null-space basis, or a selection from a
    bordered pencil); ``far`` is per eigenvalue a lower bound of its distance
    to those not computed, and ``band`` (a :class:`exumodal.results.Band`)
    where every eigenvalue was found: both None where all were computed.
    """

    pencil: Pencil
    to_coordinates: object
    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    far: np.ndarray = None
    band: object = None


@dataclass(frozen=True)
class JudgedModes:
    """One entry per mode to report (one per conjugate pair, every real eigenvalue), judged by its own accuracy.

    ``eigenvalues`` with proven zeros set to 0 and proven real ones made real;
    ``right``, ``left`` their eigenvectors (columns); ``kinds``, ``bounds``
    (error bounds [1/s]) and absolute ``conditions``; ``far`` as in
    :class:`Eigenpairs` (inf where all were computed); ``estimates`` the
    eigenvalues as computed.
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    kinds: np.ndarray
    bounds: np.ndarray
    conditions: np.ndarray
    far: np.ndarray
    estimates: np.ndarray

    def __len__(self):
        return len(self.eigenvalues)

    def take(self, index):
        """The modes ``index`` selects (a mask or indices), in its order."""
        picked = {f.name: getattr(self, f.name) for f in fields(self)}
        return JudgedModes(**{name: value[:, index] if value.ndim == 2 else value[index] for name, value in picked.items()})


def normalized(shapes):
    """Scale every column so that its entry of largest magnitude is 1."""
    largest = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    return shapes / largest


def orthogonalize_repeated(eigenvalues, kinds, shapes, pencil):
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


def _error_bounds(eigenvalues, first_order, far=None):
    """Per eigenvalue, its error bound: the first-order bound, or for a near-defective one its Hoelder bound.

    A defective eigenvalue (a Jordan block: a free body's double zero,
    critical damping) has an unbounded first-order bound kappa eta, but a
    perturbation of size eta splits a double one only by r ~ sqrt(eta),
    into copies whose first-order bounds are about kappa eta ~ r (eta / eta_split).
    With r half the distance g to the nearest other eigenvalue that gives
    |d lambda| <~ sqrt(2 kappa eta r) = sqrt(kappa eta g): the bound is the
    smaller of the two (widened by :data:`_BOUND_SAFETY`), and never below
    round-off of |lambda|. ``far``: where only some eigenvalues were computed,
    per eigenvalue a lower bound of its distance to those that were not.
    """
    distance = np.abs(eigenvalues[:, None] - eigenvalues[None, :])
    np.fill_diagonal(distance, np.inf)
    gap = distance.min(axis=1, initial=np.inf)
    if far is not None:
        gap = np.minimum(gap, far)
    if not np.any(np.isfinite(gap)):
        return first_order.copy()
    with np.errstate(invalid="ignore", over="ignore"):  # inf * 0: a defective eigenvalue computed exactly, twice
        hoelder = np.nan_to_num(np.sqrt(_BOUND_SAFETY * first_order * gap), nan=0.0)
    return np.maximum(np.minimum(first_order, hoelder), _BOUND_SAFETY * _EPS * np.abs(eigenvalues))


def classified(pairs, uncertainty):
    """The :class:`JudgedModes` of solved :class:`Eigenpairs`: kinds, error bounds and conditions of each.

    Each computed eigenvalue's first-order error bound is its condition number
    times its backward error, or the matrices' own uncertainty where that is
    larger (widened by :data:`_BOUND_SAFETY`); see :func:`_error_bounds` for
    defective ones. A mode is zero (rigid) when 0 is within the bound of its
    value, real when its imaginary part is, and growing only when its real
    part exceeds it.
    """
    pencil, eigenvalues, right, left = pairs.pencil, pairs.eigenvalues, pairs.right, pairs.left
    conditions = pencil.absolute_conditions(eigenvalues, right, left)
    errors = pencil.backward_errors(eigenvalues, right)
    bounds = _error_bounds(eigenvalues, first_order_bounds(conditions, errors, max(_EPS, uncertainty)), pairs.far)
    zero = (np.abs(eigenvalues.real) <= bounds) & (np.abs(eigenvalues.imag) <= bounds)
    real = zero | (np.abs(eigenvalues.imag) <= bounds)
    keep = real | (eigenvalues.imag > 0)
    values = np.where(zero, 0.0, np.where(real, eigenvalues.real + 0j, eigenvalues))
    kinds = np.where(
        zero, "rigid", np.where(values.real > bounds, "unstable", np.where(real, "overdamped", "oscillatory"))
    )
    far = np.full(len(values), np.inf) if pairs.far is None else pairs.far
    return JudgedModes(values, right, left, kinds, bounds, conditions, far, eigenvalues).take(keep)

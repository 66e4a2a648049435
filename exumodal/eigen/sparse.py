"""The sparse solver: the modes nearest a shift, by shift-invert Arnoldi on the first companion form.

With A = [[0, I], [-K, -D]], B = [[I, 0], [0, M]] the quadratic eigenproblem
is A z = lambda B z, z = [x; lambda x], and the shift-invert operator
T = (A - sigma B)^-1 B needs one sparse LU of the n x n matrix
P(sigma) = sigma^2 M + sigma D + K only:

    T [u; w] = [x; u + sigma x],   x = -P(sigma)^-1 (M w + (D + sigma M) u),

whose eigenvalues nu = 1 / (lambda - sigma) are largest for the eigenvalues
nearest sigma (ARPACK's implicitly restarted Arnoldi, ``scipy.sparse.linalg.eigs``).
M may be singular (its infinite eigenvalues are nu = 0, never found) and
M, D, K need not be symmetric. The second block is scaled by gamma, an
estimate of |lambda| of the wanted modes (:func:`_block_scale`), so that
both blocks of their eigenvectors [x; lambda x / gamma] are of one size: scaled
by sqrt(||K|| / ||M||) instead (the dense solver's scale, set by the highest
modes), a 50 000-mass chain's 12 lowest modes took ARPACK 116 to 255 operator
applications depending on the start vector, against 88 for any gamma within
two decades of |lambda|.

Constraints G q = 0 enter in the bordered form: the pencil
[[M, 0], [0, 0]], [[D, 0], [0, 0]], [[K, s G^T], [s G, 0]] on [x; mu] has the
constrained problem's finite eigenvalues and infinite ones for the rest; G is
scaled by s = ||K||_1 / ||G||_1 (without it an Exudyn flexible arm with
||K|| = 3.4e9, ||G|| = 1 was off by 1e-3). Each mode's G x is checked.

A missed mode cannot pass silently: ARPACK finds the eigenvalues of largest
|nu|, i.e. inside a disk |lambda - sigma| < R; a second Arnoldi run on T with
the found invariant subspace deflated, (I - Q Q^H) T, must find
its dominant eigenvalue outside that disk. One that lies inside (an
eigenvalue ARPACK missed, a second copy of a repeated one) is added to the
found ones and the check is repeated; the result's ``band`` says what was
verified. Left eigenvectors, for the condition numbers and error bounds of
the dense solver, are the conjugates of the right ones where M, D, K are
symmetric (a passive structure, collocated control), and otherwise come
from inverse iteration at each eigenvalue with its own LU of P(lambda)
(:func:`.refinement.left_vectors`). Every mode is then refined with the
LU of P(sigma) and, where that is not enough, polished with its own
(:mod:`.refinement`).
"""

from typing import NamedTuple

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import ModelError
from ..numerics import random_generator
from ..results import Band
from . import factorization as lu
from .pencil import Eigenpairs, Pencil, norm_2
from .refinement import left_vectors, polished, refined, settled_edge

# |nu| below this fraction of the largest is an infinite eigenvalue (nu = 0 in exact arithmetic)
_INFINITE = 1e3 * np.finfo(float).eps
#: what a sparse solve says of rigid-body modes (a singular K, a defective double eigenvalue at 0, whose Arnoldi
#: approximations split by sqrt(eps) and whose left and right vectors are not paired reliably here)
RIGID_ADVICE = (
    "the sparse solver does not find rigid-body modes (a singular stiffness: a free body, a mechanism): "
    "solve dense (solver='dense') or hold the model (a support, a controller)"
)
#: below this many coordinates solve_modes solves a sparse system dense (ARPACK needs k < 2n - 1)
SMALL = 40
# a deflated eigenvalue this close (relative) to the band's edge, or inside it, is missing from the band
_EDGE = 1e-8
# ARPACK's relative residual of the Ritz pairs: they only start the refinement with P(sigma)'s LU, which takes
# a well-conditioned mode's backward error to 1e-15 (1e-13 took 162 operator applications on a 50 000-mass random
# chain, this 147, the same eigenvalues to 2e-14; 0, machine precision, took 45 000 on a beam with Kelvin-Voigt
# damping, whose overdamped eigenvalues cluster at -EI/d)
_TOLERANCE = 1e-10
_RESTARTS = 1000
# the deflated check run converges its eigenvalues to this (relative): enough to tell inside the band from outside
_CHECK_TOLERANCE = 1e-8
# and with this many Arnoldi vectors (22 took 303 operator applications on a cube of 8000 masses, whose repeated
# eigenvalues cluster beyond the band; 40 took 193)
_CHECK_SUBSPACE = 40
# |Im lambda| below this (relative) counts as a real eigenvalue while counting the modes found
_REAL = 1e-8
# M, D, K symmetric to this (relative, 1-norm): the left eigenvectors are the conjugates of the right ones
_SYMMETRIC = 1e-12


class BorderedPencil:
    """M, D, K of a linearized system with its constraints bordered: n + m unknowns [x; mu]."""

    def __init__(self, lin):
        M, D, K = (scipy.sparse.csr_array(A) for A in (lin.M, lin.D, lin.K))
        G = scipy.sparse.csr_array(lin.constraint_jacobian)
        self.n, self.m = lin.size, G.shape[0]
        self.bordered = self.m > 0
        if self.bordered:
            norm_G = scipy.sparse.linalg.norm(G, 1)
            self.scale = scipy.sparse.linalg.norm(K, 1) / norm_G if norm_G > 0 else 1.0
            zero = scipy.sparse.csr_array((self.m, self.m))
            M = scipy.sparse.block_array([[M, None], [None, zero]], format="csr")
            D = scipy.sparse.block_array([[D, None], [None, zero]], format="csr")
            K = scipy.sparse.block_array([[K, self.scale * G.T], [self.scale * G, zero]], format="csr")
        self.G = G
        self.pencil = Pencil(M, D, K)
        self.size = self.n + self.m

    def at(self, sigma):
        """P(sigma) = sigma^2 M + sigma D + K."""
        pencil = self.pencil
        return sigma**2 * pencil.M + sigma * pencil.D + pencil.K


class ShiftInvert:
    """T = (A - sigma B)^-1 B of the companion form, on z = [u; w / gamma]."""

    def __init__(self, bordered, sigma, gamma, factor):
        pencil = bordered.pencil
        self.M, self.D_shifted = pencil.M, pencil.D + sigma * pencil.M
        self.sigma, self.gamma, self.factor = sigma, gamma, factor
        self.N = bordered.size
        self.dtype = np.result_type(factor.dtype, np.asarray(sigma).dtype)

    def __call__(self, z):
        z = np.asarray(z).reshape(-1)
        u, w = z[: self.N], self.gamma * z[self.N :]
        x = -self.factor.solve(self.M @ w + self.D_shifted @ u)
        return np.concatenate([x, (u + self.sigma * x) / self.gamma])

    def operator(self, dtype=None):
        size = 2 * self.N
        return scipy.sparse.linalg.LinearOperator((size, size), matvec=self, dtype=dtype or self.dtype)


def _eigs(operator, k, rng, tol=None, subspace=0):
    """The k eigenvalues of largest magnitude of an operator with their eigenvectors (ARPACK, to ``tol``, with at
    least ``subspace`` Arnoldi vectors).

    Where ARPACK stops before all k converged, the converged ones.
    """
    size = operator.shape[0]
    k = min(k, size - 2)
    v0 = rng.standard_normal(size)
    if np.issubdtype(operator.dtype, np.complexfloating):
        v0 = v0 + 1j * rng.standard_normal(size)
    ncv = min(size, max(2 * k + 1, k + 20, subspace))
    try:
        return scipy.sparse.linalg.eigs(operator, k=k, which="LM", ncv=ncv, tol=_TOLERANCE if tol is None else tol, v0=v0, maxiter=_RESTARTS)
    except scipy.sparse.linalg.ArpackNoConvergence as stopped:
        return stopped.eigenvalues, stopped.eigenvectors


def _conjugate_closed(values, vectors):
    """The eigenpairs of a real operator with every complex one's conjugate (ARPACK may return one of a pair)."""
    complex_ = np.abs(values.imag) > _REAL * np.abs(values)
    distance = np.abs(values[complex_, None] - values.conj()[None, complex_])
    lonely = np.flatnonzero(complex_)[distance.min(axis=1, initial=np.inf) > _REAL * np.abs(values[complex_])]
    return np.concatenate([values, values[lonely].conj()]), np.column_stack([vectors, vectors[:, lonely].conj()])


def _basis(values, vectors, real):
    """An orthonormal basis of the eigenvectors' span: real (Re and Im of one of each conjugate pair) where ``real``."""
    if not real:
        return np.linalg.qr(vectors)[0]
    upper = values.imag >= 0  # conjugate-closed: the other of each pair adds nothing to the real span
    return np.linalg.qr(np.column_stack([vectors[:, upper].real, vectors[:, upper & (values.imag > 0)].imag]))[0]


def _complete(T, values, vectors, rng):
    """The eigenpairs of T of largest |nu| with those a deflated Arnoldi run finds at or above the smallest |nu| found.

    Each round deflates the found invariant subspace, (I - Q Q^H) T, and adds the
    eigenvectors of T behind what the deflated run finds inside the band (their accuracy is the
    check run's, which their backward errors show). For a real T the found set is closed under
    conjugation and Q is real, so that the check runs in real arithmetic. Also returns the largest
    |nu| the last deflated run found (outside the band), or None if that run converged to nothing.
    """
    size = 2 * T.N
    real = not np.issubdtype(T.dtype, np.complexfloating)
    while True:
        if real:
            values, vectors = _conjugate_closed(values, vectors)
        Q = _basis(values, vectors, real)
        Q_H = np.ascontiguousarray(Q.conj().T)
        room = size - 2 - Q.shape[1]
        if room <= 0:
            outside = 0.0
            break

        def deflated(v, Q=Q, Q_H=Q_H):
            # (I - Q Q^H) T has the spectrum of (I - Q Q^H) T (I - Q Q^H): T Q = Q H is projected out
            t = T(v)
            return t - Q @ (Q_H @ t)

        operator = scipy.sparse.linalg.LinearOperator((size, size), matvec=deflated, dtype=T.dtype)
        extra_values, extra_vectors = _eigs(operator, min(2, room), rng, tol=_CHECK_TOLERANCE, subspace=_CHECK_SUBSPACE)
        outside = float(np.abs(extra_values).max()) if len(extra_values) else None
        inside = np.abs(extra_values) >= (1.0 - _EDGE) * np.abs(values).min()
        if not inside.any():
            break
        H = Q_H @ np.column_stack([T(q) for q in Q.T])
        added = []
        for nu, z in zip(extra_values[inside], extra_vectors[:, inside].T):
            # z is an eigenvector of the deflated operator: T's is z + Q c with (nu I - H) c = Q^H T z
            c = np.linalg.lstsq(nu * np.eye(len(H)) - H, Q_H @ T(z), rcond=None)[0]
            added.append(z + Q @ c)
        values = np.concatenate([values, extra_values[inside]])
        vectors = np.column_stack([vectors] + added)
    return values, vectors, outside


class _Found(NamedTuple):
    """Eigenpairs of a shift-invert operator: its eigenvalues nu and vectors, the largest |nu| outside them (None where
    not checked or the check converged to nothing), and whether none was infinite."""

    values: np.ndarray
    vectors: np.ndarray
    outside: float
    finite: bool


def _found(T, k, rng):
    """The k eigenpairs of T of largest |nu| (the finite ones), completed by :func:`_complete` (:class:`_Found`)."""
    values, vectors = _eigs(T.operator(), k, rng)
    finite = np.abs(values) > _INFINITE * np.abs(values).max()
    values, vectors, outside = _complete(T, values[finite], vectors[:, finite], rng)
    return _Found(values, vectors, outside, bool(finite.all()))


def _without_lower_conjugates(eigenvalues):
    """A mask of the eigenvalues but those below the real axis whose conjugate is among them (to :data:`_REAL`)."""
    lower = np.flatnonzero(eigenvalues.imag < 0)
    distance = np.abs(eigenvalues[lower, None] - eigenvalues.conj()[None, :])
    distance[np.arange(len(lower)), lower] = np.inf
    keep = np.ones(len(eigenvalues), dtype=bool)
    keep[lower[distance.min(axis=1, initial=np.inf) <= _REAL * np.abs(eigenvalues[lower])]] = False
    return keep


def _modes_inside(eigenvalues, sigma, radius, which):
    """How many modes (one per conjugate pair, every real eigenvalue) lie where the band is complete for ``which``."""
    upper = eigenvalues.imag > _REAL * np.abs(eigenvalues)
    real = np.abs(eigenvalues.imag) <= _REAL * np.abs(eigenvalues)
    if which == "smallest":
        inside = np.abs(eigenvalues) < radius - abs(sigma)
    else:
        inside = np.abs(eigenvalues - sigma) < radius
    return int(np.count_nonzero(inside & (upper | real)))


def _symmetric(pencil):
    """Whether M, D and K are symmetric (to :data:`_SYMMETRIC`): a passive structure, collocated control."""
    norm = scipy.sparse.linalg.norm
    return all(norm(A - A.T, 1) <= _SYMMETRIC * norm(A, 1) for A in (pencil.M, pencil.D, pencil.K))


def _factor_at_zero(bordered, factorization):
    """The factor of P(0) = K (bordered with the constraints), refused where it is exactly singular."""
    try:
        return lu.factorize(bordered.at(0.0), factorization, bordered.bordered)
    except ModelError as error:
        raise ModelError(f"{error}; {RIGID_ADVICE}") from error


def _shapes(bordered, T, values, vectors):
    """The eigenvalues lambda = sigma + 1/nu and the top block x (or the bottom one over lambda, whichever is the better eigenvector)."""
    N = bordered.size
    lam = T.sigma + 1.0 / values
    top = vectors[:N]
    bottom = np.where(lam != 0, vectors[N:] * T.gamma / np.where(lam != 0, lam, 1.0), top)
    pencil = bordered.pencil
    use_bottom = pencil.backward_errors(lam, bottom) < pencil.backward_errors(lam, top)
    return lam, np.where(use_bottom, bottom, top)


def _block_scale(bordered, sigma, factor, rng):
    """gamma for the companion form's second block: about |lambda| of the modes nearest sigma.

    |sigma|, or where that is smaller sqrt(|x^H P(sigma) x| / |x^H M x|) of x = (P(sigma)^-1 M)^2 r from a
    random r (two solves: x is dominated by the modes nearest sigma); sqrt(||K|| / ||M||) where that quotient
    is not finite and positive.
    """
    pencil = bordered.pencil
    x = rng.standard_normal(bordered.size)
    for _ in range(2):
        x = factor.solve(pencil.M @ x)
        x = x / np.linalg.norm(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        estimate = np.sqrt(abs(np.vdot(x, bordered.at(sigma) @ x)) / abs(np.vdot(x, pencil.M @ x)))
    if not (np.isfinite(estimate) and estimate > 0):
        norm_M, norm_K = (scipy.sparse.linalg.norm(A) for A in (pencil.M, pencil.K))
        estimate = np.sqrt(norm_K / norm_M) if norm_M > 0 and norm_K > 0 else 1.0
    return float(max(abs(sigma), estimate))


def arnoldi_eigenpairs(lin, n_modes, sigma, which, factorization):
    """Eigenvalues with right and left eigenvectors enough for the ``n_modes`` modes asked for, and the band they fill.

    Returns
    -------
    Eigenpairs
        Of the (bordered) pencil, its eigenvectors [x; mu] mapped to the
        linearization's coordinates x by a selection, with ``far`` and ``band``.
    """
    bordered = BorderedPencil(lin)
    _check_columns(bordered, lin.labels)
    if sigma is None:
        sigma, factor = 0.0, _factor_at_zero(bordered, factorization)
    else:
        factor = lu.factorize(bordered.at(sigma), factorization, bordered.bordered)
    rng = random_generator()
    gamma = _block_scale(bordered, sigma, factor, rng)
    right_T = ShiftInvert(bordered, sigma, gamma, factor)
    limit = 2 * bordered.size - 2
    # two per mode and four more (ARPACK's speed depends on the gap behind the k-th: on a 100 000-mass random chain
    # six more took 281 applications, four 116; a 27 000-mass cube's band then ends inside a repeated eigenvalue,
    # whose second copy is polished with a complex LU: 15 s, not 10)
    k = min(2 * n_modes + 4, limit)
    while True:
        values, vectors, outside, finite = _found(right_T, k, rng)
        radius = 1.0 / np.abs(values).min()
        if _modes_inside(sigma + 1.0 / values, sigma, radius, which) >= n_modes or k >= limit or not finite:
            break
        k = min(2 * k, limit)
    eigenvalues, right = _shapes(bordered, right_T, values, vectors)
    count = len(eigenvalues)
    # a mode is one of each conjugate pair: the lower one's refinement would be the upper one's conjugate
    upper = _without_lower_conjugates(eigenvalues)
    eigenvalues, right = eigenvalues[upper].astype(complex), right[:, upper]
    symmetric = _symmetric(bordered.pencil)
    # y^H P(lambda) = 0 <=> P(conj lambda) y = 0 <=> y = conj(x) where the pencil is symmetric
    left = right.conj() if symmetric else left_vectors(bordered, factorization, eigenvalues, right)
    eigenvalues, right, left, errors = refined(bordered, factor, eigenvalues, right, left, symmetric)
    del factor, right_T  # the polishing makes LUs of its own: not two at once (a 27 000-mass cube: 1.08 -> 0.85 GB)
    settled = settled_edge(bordered.pencil, eigenvalues, right, left, errors, n_modes, sigma, which)
    eigenvalues, right, left = polished(bordered, factorization, eigenvalues, right, left, errors, symmetric, settled)
    far = radius - np.abs(eigenvalues - sigma)

    band = Band(
        center=complex(sigma),
        radius=float(radius),
        count=count,
        check=(
            "not checked: the deflated Arnoldi run converged to nothing"
            if outside is None
            else f"a deflated Arnoldi run's dominant eigenvalue lies outside, |lambda - sigma| = {1.0 / outside if outside else np.inf:.6g}"
        ),
    )
    selection = scipy.sparse.eye_array(lin.size, bordered.size, format="csr")
    return Eigenpairs(bordered.pencil, selection, eigenvalues, right, left, far, band)


def constraint_residuals(G, x):
    """||G x|| / (||G|| ||x||) per column of x: how far each mode is from satisfying the constraints G x = 0."""
    if not G.shape[0]:
        return np.zeros(x.shape[1])
    scale = norm_2(G) * np.linalg.norm(x, axis=0)
    residual = np.linalg.norm(G @ x, axis=0)
    return np.divide(residual, scale, out=np.zeros_like(residual), where=scale > 0)


def _check_columns(bordered, labels):
    """Reject a coordinate that appears in no equation (a singular, ill-posed problem)."""
    pencil = bordered.pencil
    total = abs(pencil.M) + abs(pencil.D) + abs(pencil.K)
    empty = np.flatnonzero(np.diff(scipy.sparse.csc_array(total).indptr) == 0)
    empty = empty[empty < bordered.n]
    if empty.size:
        names = ", ".join(str(labels[i]) for i in empty[:10]) + (" ..." if empty.size > 10 else "")
        raise ModelError(f"solve_modes: coordinate(s) {names} have no mass, damping or stiffness: the problem is singular")



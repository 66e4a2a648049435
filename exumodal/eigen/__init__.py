"""The damped (quadratic) eigenproblem (lambda^2 M + lambda D + K) phi = 0 of a linearized system.

Two solvers behind one :func:`solve_modes`, their eigenpairs judged alike
(:mod:`.pencil`: backward errors, condition numbers, error bounds, kinds):

- :mod:`.dense`: every eigenvalue by scaled companion QZ (numpy matrices);
- :mod:`.sparse`: the modes nearest a shift by shift-invert Arnoldi with one
  sparse LU (:mod:`.factorization`: SuperLU, or PARDISO from ``exumodal[fast]``),
  for ``scipy.sparse`` matrices; :mod:`.slepc` hands the same problem to
  SLEPc where slepc4py is installed.
"""

import warnings

import numpy as np

from ..checks import positive_integer, real_number
from ..errors import AccuracyWarning, InputTypeError, ModelError, ParameterError
from ..linearize import LinearizedSystem, linearize
from ..participation import controller_participation
from ..results import ModalResult
from .dense import constraint_basis, dense_eigenpairs
from .pencil import classified, normalized, orthogonalize_repeated
from .sparse import RIGID_ADVICE, SMALL, arnoldi_eigenpairs, constraint_residuals

# a mode with a larger backward error is reported with an AccuracyWarning
_RELIABLE = 1e-8
#: what ``solver=`` may be; "auto": dense for numpy matrices, arnoldi for sparse ones
SOLVERS = ("auto", "dense", "arnoldi", "slepc")
#: what ``which=`` may be
WHICH = ("smallest", "nearest")

__all__ = ["SOLVERS", "WHICH", "constraint_basis", "modal_analysis", "solve_modes"]


def _checked_choice(name, value, choices):
    if not isinstance(value, str):
        raise InputTypeError(f"solve_modes: {name} must be one of {choices}, got {value!r} ({type(value).__name__})")
    if value not in choices:
        raise ParameterError(f"solve_modes: {name} must be one of {choices}, got {value!r}")
    return value


def _checked_sigma(sigma, which):
    if sigma is None:
        if which == "nearest":
            raise ParameterError("solve_modes: which='nearest' needs a shift sigma (a complex number, e.g. 2j * pi * f for modes near f Hz)")
        return None
    if isinstance(sigma, bool) or not isinstance(sigma, (int, float, complex, np.number)):
        raise InputTypeError(f"solve_modes: sigma must be a number, got {sigma!r} ({type(sigma).__name__})")
    sigma = complex(sigma)
    real_number("solve_modes", "sigma.real", sigma.real)
    real_number("solve_modes", "sigma.imag", sigma.imag)
    # the modes of real matrices come in conjugate pairs: a shift below the real axis finds the same ones
    sigma = sigma.conjugate() if sigma.imag < 0 else sigma
    return sigma.real if sigma.imag == 0 else sigma


def _distance(eigenvalues, sigma, which):
    """The order key of ``which``: |lambda| (smallest), or the distance of the mode's pair to sigma (nearest)."""
    if which == "smallest":
        return np.abs(eigenvalues)
    return np.minimum(np.abs(eigenvalues - sigma), np.abs(eigenvalues.conj() - sigma))


def _verified(center, radius, eigenvalues, sigma, which):
    """Which modes lie where a band about ``center`` of ``radius`` verified every eigenvalue, in the order of ``which``:
    |lambda| < radius - |center| for "smallest", within the disk for "nearest"."""
    return _distance(eigenvalues, sigma, which) < radius - (abs(center) if which == "smallest" else 0.0)


def solve_modes(lin, n_modes=None, *, sigma=None, which="smallest", solver="auto", factorization="superlu", threads=1):
    """Solve the damped eigenproblem (lambda^2 M + lambda D + K) phi = 0 of a linearized system.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearized system, dense or sparse; with constraints, the dense
        solver works in the null space of the constraint Jacobian, the sparse
        one in the bordered form (no multiplier modes either way), and the
        shapes are returned in the model's coordinates.
    n_modes : int, optional
        Return the ``n_modes`` modes of lowest natural frequency (or nearest
        ``sigma``); default all, which only the dense solver gives.
    sigma : complex, optional
        The shift: ``which="nearest"`` returns the modes nearest it (for
        modes near f Hz, ``2j * pi * f``); for ``"smallest"`` it is where the
        sparse solver factorizes (default 0: the stiffness must be regular,
        see Raises). A shift below the real axis is mirrored.
    which : str
        ``"smallest"`` (default): lowest |lambda|; ``"nearest"``: nearest ``sigma``.
    solver : str
        ``"auto"`` (default): ``"dense"`` for numpy matrices, ``"arnoldi"`` for
        sparse ones; ``"dense"`` (scaled companion QZ, every eigenvalue),
        ``"arnoldi"`` (shift-invert Arnoldi, :mod:`exumodal.eigen.sparse`),
        ``"slepc"`` (SLEPc's polynomial solver, where slepc4py is installed;
        see :mod:`exumodal.eigen.slepc`).
    factorization : str
        The sparse LU of the Arnoldi solver: ``"superlu"`` (default) or
        ``"pardiso"`` (``pip install exumodal[fast]``; real shifts only).
    threads : int or None
        BLAS (OpenBLAS, MKL) threads during the solve, by threadpoolctl;
        default 1 (two threads on a loaded 2-core machine ran small kernels
        up to 10x slower); None leaves them as they are.

    Returns
    -------
    ModalResult
        The modes, sorted by natural frequency, with per-mode backward
        errors, condition numbers and error bounds; from a sparse solve also
        ``band``, where every eigenvalue was found.

    Raises
    ------
    ParameterError
        If ``n_modes`` is < 1 or larger than the number of modes, if a sparse
        system is to be solved without ``n_modes``, or if ``which="nearest"``
        has no ``sigma``.
    ModelError
        If a coordinate appears in no equation (singular problem), or P(sigma)
        is singular: the sparse solver with ``which="smallest"`` refuses a
        singular stiffness (rigid-body modes, a mechanism), which the dense
        solver handles.

    Warns
    -----
    AccuracyWarning
        If a mode's backward error exceeds 1e-8, or a mode of a constrained
        sparse solve violates its constraints by more than that.
    """
    if not isinstance(lin, LinearizedSystem):
        raise InputTypeError(f"solve_modes: lin must be a LinearizedSystem, got {type(lin).__name__}")
    if n_modes is not None:
        n_modes = positive_integer("solve_modes", "n_modes", n_modes)
    which = _checked_choice("which", which, WHICH)
    solver = _checked_choice("solver", solver, SOLVERS)
    sigma = _checked_sigma(sigma, which)
    if threads is not None:
        threads = positive_integer("solve_modes", "threads", threads)
    if solver == "auto":
        solver = "arnoldi" if lin.is_sparse else "dense"
    if solver != "dense" and n_modes is None:
        raise ParameterError(
            f"solve_modes: the {solver} solver finds some modes: pass n_modes= (all modes of {lin.size} coordinates "
            "are a dense problem: solver='dense', lin.to_dense())"
        )
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=threads):
        return _solve(lin, n_modes, sigma, which, solver, factorization)


def _solve(lin, n_modes, sigma, which, solver, factorization):
    band, far = None, None
    if solver == "dense" or lin.size < SMALL:
        pencil, to_coordinates, (eigenvalues, right, left) = dense_eigenpairs(lin.to_dense())
    elif solver == "arnoldi":
        pencil, to_coordinates, eigenvalues, right, left, far, band = arnoldi_eigenpairs(lin.to_sparse(), n_modes, sigma, which, factorization)
    else:
        from .slepc import slepc_eigenpairs

        pencil, to_coordinates, eigenvalues, right, left, far, band = slepc_eigenpairs(lin.to_sparse(), n_modes, sigma, which)
    eigenvalues, shapes, left, kinds, bounds, conditions, far, estimates = classified(pencil, eigenvalues, right, left, lin.uncertainty, far)
    unresolved = np.asarray(kinds) == "rigid"
    if band is not None and unresolved.any():
        # zero within its bound: a rigid-body mode or an estimate too ill-conditioned to place; the band ends below it
        radius = min(band.radius, float(np.abs(estimates[unresolved] - band.center).min()))
        inside = ~unresolved & (np.abs(estimates - band.center) < radius)
        if np.count_nonzero(inside & _verified(band.center, radius, eigenvalues, sigma, which)) < (n_modes or 0):
            raise ModelError(
                f"solve_modes: {np.count_nonzero(unresolved)} eigenvalue(s) found are zero within their error bounds (up to "
                f"{bounds[unresolved].max():.1e} 1/s; condition numbers up to {conditions[unresolved].max():.0e}), the nearest "
                f"|lambda - sigma| = {radius:.6g} 1/s, fewer than {n_modes} modes below them: rigid-body modes, or estimates "
                "too ill-conditioned to tell from zero (a stiff element on a fine mesh: ask for fewer modes or a shift sigma "
                f"near the modes you need); {RIGID_ADVICE}"
            )
        eigenvalues, shapes, left, kinds = eigenvalues[inside], shapes[:, inside], left[:, inside], kinds[inside]
        bounds, conditions = bounds[inside], conditions[inside]
        # the eigenvalues in the disk, each of a pair whose other lies there too (about a complex shift it need not)
        in_disk = lambda values: np.abs(values - band.center) < radius  # noqa: E731
        band = band._replace(
            radius=radius,
            count=int(np.count_nonzero(in_disk(eigenvalues)) + np.count_nonzero((eigenvalues.imag != 0) & in_disk(eigenvalues.conj()))),
            check=f"{band.check}; it ends below {np.count_nonzero(unresolved)} estimate(s) zero within their error bounds",
        )
    key = _distance(eigenvalues, sigma, which)
    order = np.lexsort((eigenvalues.real, key))
    if n_modes is not None:
        if n_modes > len(eigenvalues):
            raise ParameterError(f"solve_modes: n_modes={n_modes} exceeds the {len(eigenvalues)} modes of this system")
        order = order[:n_modes]
        if band is not None:
            beyond = np.flatnonzero(~_verified(band.center, band.radius, eigenvalues[order], sigma, which))
            if beyond.size:
                raise ParameterError(
                    f"solve_modes: only {n_modes - beyond.size} modes lie where every eigenvalue was found ({band}); "
                    f"n_modes={n_modes} needs more: the system has no more finite ones"
                )
    # sorted by natural frequency, whichever were chosen
    order = order[np.lexsort((eigenvalues[order].real, np.abs(eigenvalues[order])))]
    eigenvalues, shapes, left, kinds = eigenvalues[order], shapes[:, order], left[:, order], tuple(str(kind) for kind in kinds[order])
    bounds, conditions = bounds[order], conditions[order]
    shapes = orthogonalize_repeated(eigenvalues, kinds, shapes, pencil)
    errors = pencil.backward_errors(eigenvalues, shapes)
    right, left = to_coordinates @ shapes, to_coordinates @ left  # in the linearization's coordinates
    shapes = normalized(lin.to_model @ right)
    # the sparse solvers' constraints are bordered, not eliminated: each mode's G x is checked
    _warn_unreliable(errors, None if band is None else constraint_residuals(lin.constraint_jacobian, right))
    with np.errstate(divide="ignore", invalid="ignore"):
        relative_conditions = np.where(eigenvalues != 0, conditions / np.abs(eigenvalues), np.inf)
    return ModalResult(
        eigenvalues=eigenvalues,
        shapes=np.asarray(shapes),
        backward_errors=errors,
        kinds=kinds,
        labels=lin.model_labels,
        condition_numbers=relative_conditions,
        error_bounds=bounds,
        is_equilibrium=lin.is_equilibrium,
        band=band,
        controller_participation=controller_participation(lin, eigenvalues, right, left),
    )


def _warn_unreliable(errors, constraint_residuals):
    unreliable = np.flatnonzero(errors > _RELIABLE)
    if unreliable.size:
        warnings.warn(
            f"solve_modes: modes {(unreliable + 1).tolist()} have backward errors up to {errors.max():.1e} (> 1e-8)",
            AccuracyWarning,
            stacklevel=4,
        )
    if constraint_residuals is not None:
        violating = np.flatnonzero(constraint_residuals > _RELIABLE)
        if violating.size:
            warnings.warn(
                f"solve_modes: modes {(violating + 1).tolist()} violate the constraints by up to "
                f"{constraint_residuals.max():.1e} (||G x|| / (||G|| ||x||) > 1e-8)",
                AccuracyWarning,
                stacklevel=4,
            )


def modal_analysis(mbs, n_modes=None, **linearize_kwargs):
    """Linearize an Exudyn system and solve its damped modes.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.
    n_modes : int, optional
        Number of modes of lowest natural frequency to return; default all,
        a dense problem (the linearization then defaults to ``sparse=False``).
    **linearize_kwargs
        Passed to :func:`exumodal.linearize` (e.g. ``include_controllers``, ``sparse``).

    Returns
    -------
    ModalResult
    """
    linearize_kwargs.setdefault("sparse", None if n_modes else False)
    return solve_modes(linearize(mbs, **linearize_kwargs), n_modes=n_modes)

"""The damped (quadratic) eigenproblem (lambda^2 M + lambda D + K) phi = 0 of a linearized system.

Two solvers behind one :func:`solve_modes`, their eigenpairs judged alike
(:mod:`.pencil`: backward errors, condition numbers, error bounds, kinds):

- :mod:`.dense`: every eigenvalue by scaled companion QZ (numpy matrices);
- :mod:`.sparse`: the modes nearest a shift by shift-invert Arnoldi with one
  sparse LU (:mod:`.factorization`: SuperLU, or PARDISO from ``exumodal[fast]``),
  for ``scipy.sparse`` matrices; :mod:`.slepc` hands the same problem to
  SLEPc where slepc4py is installed. Both refine their eigenpairs with
  :mod:`.refinement` (left vectors, the LU of P(sigma), polishing).
"""

import contextlib
import functools
import sys
import warnings

import numpy as np
import threadpoolctl

from ..checks import positive_integer, real_number
from ..errors import AccuracyWarning, InputTypeError, ModelError, ParameterError
from ..linearize import LinearizedSystem, linearize
from ..participation import controller_participation
from ..results import ModalResult
from ..whirl import circular_basis, whirl
from .dense import constraint_basis, dense_eigenpairs
from .factorization import METHODS
from .pencil import classified, normalized, order_key, orthogonalize_repeated
from .sparse import RIGID_ADVICE, SMALL, arnoldi_eigenpairs, constraint_residuals

# a mode with a larger backward error is reported with an AccuracyWarning
_RELIABLE = 1e-8
#: what ``solver=`` may be; "auto": dense for numpy matrices, arnoldi for sparse ones
SOLVERS = ("auto", "dense", "arnoldi", "slepc")
#: what ``which=`` may be
WHICH = ("smallest", "nearest")
#: the keyword arguments of :func:`solve_modes` but ``n_modes``: what ``modal_analysis(solve_options=)`` and
#: ``sweep(solve_options=)`` pass on
SOLVE_OPTIONS = ("sigma", "which", "solver", "factorization", "threads")

__all__ = ["SOLVERS", "SOLVE_OPTIONS", "WHICH", "check_solve_options", "constraint_basis", "modal_analysis", "solve_modes"]


def _checked_choice(owner, name, value, choices):
    if not isinstance(value, str):
        raise InputTypeError(f"{owner}: {name} must be one of {choices}, got {value!r} ({type(value).__name__})")
    if value not in choices:
        raise ParameterError(f"{owner}: {name} must be one of {choices}, got {value!r}")
    return value


def _checked_sigma(owner, sigma, which):
    if sigma is None:
        if which == "nearest":
            raise ParameterError(f"{owner}: which='nearest' needs a shift sigma (a complex number, e.g. 2j * pi * f for modes near f Hz)")
        return None
    if isinstance(sigma, bool) or not isinstance(sigma, (int, float, complex, np.number)):
        raise InputTypeError(f"{owner}: sigma must be a number, got {sigma!r} ({type(sigma).__name__})")
    sigma = complex(sigma)
    real_number(owner, "sigma.real", sigma.real)
    real_number(owner, "sigma.imag", sigma.imag)
    # the modes of real matrices come in conjugate pairs: a shift below the real axis finds the same ones
    sigma = sigma.conjugate() if sigma.imag < 0 else sigma
    return sigma.real if sigma.imag == 0 else sigma


def _checked_options(owner, sigma=None, which="smallest", solver="auto", factorization="superlu", threads=1):
    """The :data:`SOLVE_OPTIONS` checked (a shift below the real axis mirrored), as a dict."""
    which = _checked_choice(owner, "which", which, WHICH)
    return dict(
        sigma=_checked_sigma(owner, sigma, which),
        which=which,
        solver=_checked_choice(owner, "solver", solver, SOLVERS),
        factorization=_checked_choice(owner, "factorization", factorization, METHODS),
        threads=None if threads is None else positive_integer(owner, "threads", threads),
    )


def check_solve_options(owner, options):
    """Check keyword arguments for :func:`solve_modes` (but ``n_modes``) before any solve, as it checks them.

    Parameters
    ----------
    owner : str
        Who passes them on (the start of error messages), e.g. ``"sweep: solve_options"``.
    options : dict or None
        Names of :data:`SOLVE_OPTIONS` and their values.

    Returns
    -------
    dict
        ``options`` (empty for None).

    Raises
    ------
    InputTypeError, ParameterError
        For a name solve_modes does not take or a value it refuses.
    """
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise InputTypeError(f"{owner} must be a dict of solve_modes' keyword arguments, got {type(options).__name__}")
    unknown = [name for name in options if name not in SOLVE_OPTIONS]
    if unknown:
        raise ParameterError(f"{owner}: solve_modes takes no {', '.join(map(repr, unknown))} here; it takes {', '.join(SOLVE_OPTIONS)}")
    _checked_options(owner, **options)
    return dict(options)


def _verified(center, radius, eigenvalues, sigma, which):
    """Which modes lie where a band about ``center`` of ``radius`` verified every eigenvalue, in the order of ``which``:
    |lambda| < radius - |center| for "smallest", within the disk for "nearest"."""
    return order_key(eigenvalues, sigma, which) < radius - (abs(center) if which == "smallest" else 0.0)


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

    Examples
    --------
    The paper's scenario VI closed: m = 1, c + kd = 12, k + kp = 144.

    >>> import exumodal
    >>> result = exumodal.solve_modes(exumodal.LinearizedSystem(M=[[1.0]], D=[[12.0]], K=[[144.0]]))
    >>> result.eigenvalues  # -6 +- 6 sqrt(3) i: one mode per conjugate pair
    array([-6.+10.39230485j])
    >>> result.kinds, result.damping_ratios, result.natural_frequencies_hz  # 12 / (2 sqrt(144)), 12 / 2 pi
    (('oscillatory',), array([0.5]), array([1.90985932]))
    """
    if not isinstance(lin, LinearizedSystem):
        raise InputTypeError(f"solve_modes: lin must be a LinearizedSystem, got {type(lin).__name__}")
    if n_modes is not None:
        n_modes = positive_integer("solve_modes", "n_modes", n_modes)
    options = _checked_options("solve_modes", sigma, which, solver, factorization, threads)
    sigma, which, solver, threads = options["sigma"], options["which"], options["solver"], options["threads"]
    if solver == "auto":
        solver = "arnoldi" if lin.is_sparse else "dense"
    if solver != "dense" and n_modes is None:
        raise ParameterError(
            f"solve_modes: the {solver} solver finds some modes: pass n_modes= (all modes of {lin.size} coordinates "
            "are a dense problem: solver='dense', lin.to_dense())"
        )
    with _blas_threads(threads):
        # ARPACK needs k < 2n - 1: a small system is solved dense whatever was asked
        return _solve(lin, n_modes, sigma, which, "dense" if lin.size < SMALL else solver, factorization)


@functools.lru_cache(maxsize=1)
def _blas_controller(modules_imported):
    """threadpoolctl's controller of the BLAS libraries loaded when ``modules_imported`` modules were: finding them
    takes 1.5 ms (a third of a one-mass solve's time), so they are found again only after an import, which may
    bring one (pypardiso's MKL)."""
    return threadpoolctl.ThreadpoolController()


def _blas_threads(threads):
    """A context that holds the BLAS libraries to ``threads`` threads (None: leaves them as they are)."""
    if threads is None:
        return contextlib.nullcontext()
    return _blas_controller(len(sys.modules)).limit(limits=threads)


def _eigenpairs(lin, n_modes, sigma, which, solver, factorization):
    """The :class:`.pencil.Eigenpairs` of ``solver``."""
    if solver == "dense":
        return dense_eigenpairs(lin.to_dense())
    if solver == "arnoldi":
        return arnoldi_eigenpairs(lin.to_sparse(), n_modes, sigma, which, factorization)
    from .slepc import slepc_eigenpairs

    return slepc_eigenpairs(lin.to_sparse(), n_modes, sigma, which)


def _below_unresolved(modes, band, n_modes, sigma, which):
    """The modes and band of a sparse solve, the band ended below estimates zero within their error bounds.

    Such an estimate is a rigid-body mode or one too ill-conditioned to place: what lies beyond it is not
    confirmed. Raises :class:`ModelError` where fewer than ``n_modes`` modes remain below.
    """
    unresolved = modes.kinds == "rigid"
    if not unresolved.any():
        return modes, band
    radius = min(band.radius, float(np.abs(modes.estimates[unresolved] - band.center).min()))
    inside = ~unresolved & (np.abs(modes.estimates - band.center) < radius)
    if np.count_nonzero(inside & _verified(band.center, radius, modes.eigenvalues, sigma, which)) < (n_modes or 0):
        raise ModelError(
            f"solve_modes: {np.count_nonzero(unresolved)} eigenvalue(s) found are zero within their error bounds (up to "
            f"{modes.bounds[unresolved].max():.1e} 1/s; condition numbers up to {modes.conditions[unresolved].max():.0e}), the nearest "
            f"|lambda - sigma| = {radius:.6g} 1/s, fewer than {n_modes} modes below them: rigid-body modes, or estimates "
            "too ill-conditioned to tell from zero (a stiff element on a fine mesh: ask for fewer modes or a shift sigma "
            f"near the modes you need); {RIGID_ADVICE}"
        )
    modes = modes.take(inside)
    # the eigenvalues in the disk, each of a pair whose other lies there too (about a complex shift it need not)
    in_disk = lambda values: np.abs(values - band.center) < radius  # noqa: E731
    values = modes.eigenvalues
    band = band._replace(
        radius=radius,
        count=int(np.count_nonzero(in_disk(values)) + np.count_nonzero((values.imag != 0) & in_disk(values.conj()))),
        check=f"{band.check}; it ends below {np.count_nonzero(unresolved)} estimate(s) zero within their error bounds",
    )
    return modes, band


def _chosen(modes, band, n_modes, sigma, which):
    """The indices of the modes to report (the ``n_modes`` first of ``which``), sorted by natural frequency."""
    values = modes.eigenvalues
    order = np.lexsort((values.real, order_key(values, sigma, which)))
    if n_modes is not None:
        if n_modes > len(values):
            raise ParameterError(f"solve_modes: n_modes={n_modes} exceeds the {len(values)} modes of this system")
        order = order[:n_modes]
        if band is not None:
            beyond = np.flatnonzero(~_verified(band.center, band.radius, values[order], sigma, which))
            if beyond.size:
                raise ParameterError(
                    f"solve_modes: only {n_modes - beyond.size} modes lie where every eigenvalue was found ({band}); "
                    f"n_modes={n_modes} needs more: the system has no more finite ones"
                )
    return order[np.lexsort((values[order].real, np.abs(values[order])))]


def _solve(lin, n_modes, sigma, which, solver, factorization):
    pairs = _eigenpairs(lin, n_modes, sigma, which, solver, factorization)
    modes, band = classified(pairs, lin.uncertainty), pairs.band
    if band is not None:
        modes, band = _below_unresolved(modes, band, n_modes, sigma, which)
    modes = modes.take(_chosen(modes, band, n_modes, sigma, which))
    eigenvalues, kinds = modes.eigenvalues, tuple(str(kind) for kind in modes.kinds)
    shapes = orthogonalize_repeated(eigenvalues, kinds, modes.right, pairs.pencil)
    shapes = shapes @ circular_basis(lin, eigenvalues, kinds, pairs.to_coordinates @ shapes)  # a rotor's: forward, backward
    errors = pairs.pencil.backward_errors(eigenvalues, shapes)
    right, left = pairs.to_coordinates @ shapes, pairs.to_coordinates @ modes.left  # in the linearization's coordinates
    # the sparse solvers' constraints are bordered, not eliminated: each mode's G x is checked
    _warn_unreliable(errors, None if band is None else constraint_residuals(lin.constraint_jacobian, right), lin.uncertainty)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative_conditions = np.where(eigenvalues != 0, modes.conditions / np.abs(eigenvalues), np.inf)
    return ModalResult(
        eigenvalues=eigenvalues,
        shapes=np.asarray(normalized(lin.to_model @ right)),
        backward_errors=errors,
        kinds=kinds,
        labels=lin.model_labels,
        condition_numbers=relative_conditions,
        error_bounds=modes.bounds,
        is_equilibrium=lin.is_equilibrium,
        band=band,
        controller_participation=controller_participation(lin, eigenvalues, right, left),
        operating_point=lin.operating_point,
        solver=solver,
        whirl=whirl(lin, eigenvalues, right),
    )


def _warn_unreliable(errors, constraint_residuals, uncertainty):
    # the solve's own loss: backward errors beyond 1e-8 and beyond what the linearization's uncertainty puts in M, D, K
    # (the error bounds cover both; a rigid mode's lambda, set to 0 within its bound, has the latter's residual)
    reliable = max(_RELIABLE, uncertainty)
    unreliable = np.flatnonzero(errors > reliable)
    if unreliable.size:
        warnings.warn(
            f"solve_modes: modes {(unreliable + 1).tolist()} have backward errors up to {errors.max():.1e} (> 1e-8"
            + ("" if uncertainty <= _RELIABLE else f" and the linearization's uncertainty {uncertainty:.1e}") + ")",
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


def modal_analysis(mbs, n_modes=None, *, solve_options=None, **linearize_kwargs):
    """Linearize an Exudyn system and solve its damped modes.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.
    n_modes : int, optional
        Number of modes of lowest natural frequency to return; default all,
        a dense problem (the linearization then defaults to ``sparse=False``).
    solve_options : dict, optional
        Passed to :func:`solve_modes` (:data:`SOLVE_OPTIONS`: ``sigma``,
        ``which``, ``solver``, ``factorization``, ``threads``).
    **linearize_kwargs
        Passed to :func:`exumodal.linearize` (e.g. ``include_controllers``, ``sparse``).

    Returns
    -------
    ModalResult
    """
    solve_options = check_solve_options("modal_analysis: solve_options", solve_options)
    linearize_kwargs.setdefault("sparse", None if n_modes else False)
    return solve_modes(linearize(mbs, **linearize_kwargs), n_modes=n_modes, **solve_options)

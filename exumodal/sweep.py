"""Parameter sweeps: closed-loop modes over a grid of builder parameters, tracked, with stability boundaries, in parallel.

Each point builds a fresh Exudyn system from the model's builder, linearizes
it and solves its modes, in a worker of any ``concurrent.futures.Executor``
(by default a process pool on the machine's cores; a Dask cluster through
``dask.distributed.Client(...).get_executor()``). An Exudyn system with
exumodal's controllers cannot be pickled (their items carry Python user
functions), so what travels to the workers is the builder and the point's
parameters, never a system:

- a model script (a path): loaded by every worker, works with every start
  method and on a cluster (where the path must be readable by the workers);
- an importable module with ``build`` (``exumodal.models.flexible_arm``) or an
  importable function: sent by name, works with every start method;
- a function defined in the ``__main__`` script: fine where the workers import
  that script again (``forkserver`` and ``spawn`` pools do), or with a
  ``fork`` pool; a lambda or a closure only with ``fork``, Dask (cloudpickle)
  or :class:`SerialExecutor`. The default pool forks where the script sweeps
  outside ``if __name__ == "__main__":`` and in an interactive session or a
  notebook (:func:`default_executor`), so a plain script needs no guard.

The modes of neighbouring points are tracked (:mod:`exumodal.tracking`):
along a grid's last axis from point to point, and from the first point of a
row to the first point of the row before. Where the points run:
:mod:`exumodal.executors`; the stability boundaries: :mod:`exumodal.boundaries`.
"""

import concurrent.futures
import itertools
import os
import sys
import types
import warnings
from dataclasses import dataclass

import numpy as np

from .boundaries import BOUNDARY_TOLERANCE, brackets_of, boundary_of, refine
from .checks import positive_number
from .eigen import check_solve_options
from .errors import FailedPointsWarning, InputTypeError, ParameterError, SweepError
from .progress import progress_bar
from .executors import Builder, Runner, SerialExecutor, SweepFailure, check_picklable, default_executor, describe
from .results import Frequencies
from .scripts import builder_parameters, load_model
from .tracking import follow

__all__ = ["SerialExecutor", "SweepFailure", "SweepResult", "default_executor", "sweep"]

@dataclass(frozen=True)
class SweepResult(Frequencies):
    """The modes of every point of a sweep, tracked from point to point.

    Attributes
    ----------
    points : tuple of dict
        The builder's parameters at each point, in order (a grid's last axis
        fastest).
    axes : dict
        A grid's axes: parameter name -> its values, in order; empty for a
        list of points.
    shape : tuple of int
        The grid's shape (one entry per axis), ``(len(points),)`` for a list.
    results : tuple of ModalResult or None
        Each point's modes as :func:`exumodal.solve_modes` returns them
        (sorted by natural frequency); None where the point failed.
    order : numpy.ndarray of int
        (points x tracked modes): the index of tracked mode j in
        ``results[i]``, -1 where it has none there.
    eigenvalues : numpy.ndarray of complex
        (points x tracked modes): lambda [1/s] of tracked mode j at point i,
        NaN where it has none (a failed point, an oscillatory mode that split
        into two overdamped ones, a mode outside ``n_modes``).
    is_stable : tuple of bool or None
        Per point; None where it failed.
    boundaries : tuple of Boundary
        Per axis and grid line (or along a list's path), the first change of
        stability, refined by bisection.
    failures : tuple of SweepFailure
        The points whose analysis failed, with their parameters and errors.
    boundary_tolerance : float or None
        The relative tolerance of the boundaries' bisection.
    """

    points: tuple
    axes: dict
    shape: tuple
    results: tuple
    order: np.ndarray
    eigenvalues: np.ndarray
    is_stable: tuple
    boundaries: tuple
    failures: tuple
    boundary_tolerance: float | None

    def _tracked(self, attribute):
        """(points x tracked modes) of a per-mode attribute of the points' results, None where missing."""
        values = np.full(self.order.shape, None, dtype=object)
        for i, (result, row) in enumerate(zip(self.results, self.order)):
            if result is not None:
                values[i, row >= 0] = [getattr(result, attribute)[k] for k in row[row >= 0]]
        return values

    @property
    def kinds(self):
        """(points x tracked modes) of each mode's kind (``'oscillatory'``, ...), None where missing."""
        return self._tracked("kinds")

    @property
    def whirl(self):
        """(points x tracked modes) of each mode's whirl (``'forward'``, ``'backward'``, ``''``), None where missing."""
        return self._tracked("whirl")

    @property
    def max_real_parts(self):
        """Per point, the largest Re lambda of its modes [1/s] (> 0: a mode grows); NaN where the point failed."""
        return np.array([np.nan if r is None else float(np.max(r.eigenvalues.real, initial=-np.inf)) for r in self.results])

    @property
    def varying(self):
        """The names of the parameters that vary: a grid's axes, or those that differ between a list's points."""
        return _varying(self.points, self.axes)

    def __len__(self):
        return len(self.points)


def _varying(points, axes):
    return list(axes) or [name for name in points[0] if any(point.get(name) != points[0][name] for point in points)]


def _resolve_model(owner, model):
    """(the Builder, its parameter names, whether it takes any name) of a script path, a module or a function."""
    if isinstance(model, (str, os.PathLike)):
        module = load_model(model)
        builder = Builder(script=os.path.abspath(model))
    elif isinstance(model, types.ModuleType):
        module = model
        if not callable(getattr(model, "build", None)):
            raise InputTypeError(f"{owner}: model {model.__name__} has no builder build(mbs, **parameters)")
        importable = sys.modules.get(model.__name__) is model
        if not importable and getattr(model, "__file__", None) is None:
            raise InputTypeError(f"{owner}: model {model.__name__} is neither importable nor a file: pass its builder function")
        builder = Builder(module=model.__name__) if importable else Builder(script=model.__file__)
    elif callable(model):
        module = types.SimpleNamespace(build=model)
        builder = Builder(function=model)
    else:
        raise InputTypeError(
            f"{owner}: model must be a model script (a path), a module with build(mbs, **parameters) or a builder function, "
            f"got {model!r} ({type(model).__name__})"
        )
    known, any_name = builder_parameters(module)
    return builder, known, any_name


def _plain(value):
    """numpy scalars as Python numbers (what a builder and JSON expect)."""
    return value.item() if isinstance(value, np.generic) else value


def _is_axis(value):
    return isinstance(value, (list, tuple, range, np.ndarray))


def _points(owner, parameters, known, any_name):
    """(points, axes, shape) of a dict of name -> values (a grid; single values are fixed) or a list of dicts."""
    if isinstance(parameters, dict):
        names = list(parameters)
        axes = {
            name: tuple(_plain(v) for v in (np.asarray(values).ravel() if isinstance(values, np.ndarray) else values))
            for name, values in parameters.items()
            if _is_axis(values)
        }
        for name, values in axes.items():
            if not values:
                raise ParameterError(f"{owner}: parameters[{name!r}] has no values")
        fixed = {name: _plain(value) for name, value in parameters.items() if name not in axes}
        points = tuple({**fixed, **dict(zip(axes, values))} for values in itertools.product(*axes.values()))
        shape = tuple(len(values) for values in axes.values())
        points = tuple({name: point[name] for name in names} for point in points)  # the caller's order of names
    elif isinstance(parameters, (list, tuple)):
        if not parameters:
            raise ParameterError(f"{owner}: parameters is an empty list of points")
        for i, point in enumerate(parameters):
            if not isinstance(point, dict):
                raise InputTypeError(f"{owner}: parameters[{i}] must be a dict of builder parameters, got {point!r} ({type(point).__name__})")
        points, axes, shape = tuple({name: _plain(v) for name, v in point.items()} for point in parameters), {}, (len(parameters),)
    else:
        raise InputTypeError(
            f"{owner}: parameters must be a dict of name -> values (a grid) or a list of dicts (points), got {type(parameters).__name__}"
        )
    for point in points:
        for name in point:
            if not isinstance(name, str) or (name not in known and not any_name):
                raise ParameterError(f"{owner}: the builder has no parameter {name!r}; it takes {', '.join(known) or 'none'}")
    return points, axes, shape


#: the keyword arguments of :func:`exumodal.linearize` that ``sweep(linearize_options=)`` passes on
LINEARIZE_OPTIONS = ("independent", "static_settings", "sparse", "rotation_frame")


def _linearize_options(owner, options):
    """``linearize_options`` checked by name (and what can be checked without a model: sparse's type)."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise InputTypeError(f"{owner}: linearize_options must be a dict of linearize's keyword arguments, got {type(options).__name__}")
    for name in options:
        if name in ("at", "include_controllers"):
            raise ParameterError(f"{owner}: linearize_options[{name!r}]: pass {name}= to sweep itself")
        if name not in LINEARIZE_OPTIONS:
            raise ParameterError(f"{owner}: linearize_options: linearize takes no {name!r} here; it takes {', '.join(LINEARIZE_OPTIONS)}")
    if options.get("sparse") not in (None, True, False):
        raise InputTypeError(f"{owner}: linearize_options['sparse'] must be True, False or None, got {options['sparse']!r}")
    return options


def _parents(shape, is_grid):
    """Per point, the point its modes are tracked from: the one before along the grid's last axis that moves, or the previous one."""
    count = int(np.prod(shape))
    if not is_grid:
        return [None] + list(range(count - 1))
    parents = []
    for index in itertools.product(*(range(n) for n in shape)):
        moving = [axis for axis, i in enumerate(index) if i > 0]
        if not moving:
            parents.append(None)
            continue
        previous = list(index)
        previous[moving[-1]] -= 1
        parents.append(int(np.ravel_multi_index(previous, shape)))
    return parents


def _warn_once_per_kind(owner, said, count, varying):
    """One warning per kind of warning the points raised, naming how many points and the first few (by the parameters that vary)."""
    by_kind = {}
    for category, message, point in said:
        by_kind.setdefault(category, []).append((message, point))
    for category, items in by_kind.items():
        points = list({describe({name: point[name] for name in varying if name in point}): None for _, point in items})
        shown = "; ".join(points[:3]) + (f"; and {len(points) - 3} more" if len(points) > 3 else "")
        warnings.warn(f"{owner}: at {len(points)} of {count} points ({shown}): {items[0][0]}", category, stacklevel=3)


def _say_failures(owner, failures, count):
    """Raise where every point failed; warn, with their count and the first, where some did."""
    failed = [failure for failure in failures if failure.index is not None]
    if len(failed) == count:
        raise SweepError(f"{owner}: every one of the {count} points failed; the first, {failed[0]}")
    if failures:
        bisection = len(failures) - len(failed)
        counted = [f"{len(failed)} of {count} points"] * bool(failed) + [f"{bisection} bisection point(s)"] * bool(bisection)
        warnings.warn(
            f"{owner}: {' and '.join(counted)} failed (SweepResult.failures has each; the others are kept); the first, {failures[0]}",
            FailedPointsWarning,
            stacklevel=3,
        )


def sweep(
    model,
    parameters,
    *,
    n_modes=None,
    at="initial",
    include_controllers=True,
    linearize_options=None,
    solve_options=None,
    executor=None,
    boundary_tolerance=BOUNDARY_TOLERANCE,
    progress=None,
):
    """Solve the closed-loop modes of a model over a grid of builder parameters, track them and find the stability boundaries.

    Parameters
    ----------
    model : str, os.PathLike, module or callable
        The model: a model script's path, a module with ``build(mbs,
        **parameters)`` or the builder function itself (see the module's notes
        on what the workers can load).
    parameters : dict or list of dict
        A dict of name -> values: the grid of every combination (the last
        name's values fastest); a single value (a number, a string, None)
        is the same at every point, a list, tuple, range or array is an
        axis (wrap a list-valued parameter in a list of one). Or a list of
        dicts: the points in order (a path, e.g. the pointings of a pass).
    n_modes : int, optional
        Per point only the ``n_modes`` modes of lowest natural frequency
        (see :func:`exumodal.solve_modes`); default all.
    at : str or tuple, optional
        The operating point of each linearization (see :func:`exumodal.linearize`).
    include_controllers : bool, optional
        False: the classical mechanics-only analysis.
    linearize_options : dict, optional
        More keyword arguments of :func:`exumodal.linearize` for every point:
        ``independent``, ``static_settings``, ``sparse`` (``at`` and
        ``include_controllers`` are the sweep's own).
    solve_options : dict, optional
        Keyword arguments of :func:`exumodal.solve_modes` for every point
        (``sigma``, ``which``, ``solver``, ``factorization``, ``threads``;
        ``n_modes`` is the sweep's own).
    executor : concurrent.futures.Executor, optional
        Where the points run: default a ``ProcessPoolExecutor`` of one worker
        per core (:func:`default_executor`: forkserver, exumodal preloaded,
        one BLAS thread per worker; a :class:`SerialExecutor` for one point
        or core), shut down afterwards; a given executor is
        left running, e.g. ``dask.distributed.Client(...).get_executor()``.
        The results do not depend on it.
    boundary_tolerance : float or None, optional
        Bisect each change of stability until its ends differ by at most this
        much (relative, in each varying parameter; integers: until adjacent);
        default 1e-6. None: the grid's brackets, no bisection.
    progress : bool or None, optional
        A progress bar on stderr: None (default) on a terminal for sweeps of
        more than 2 s, True always, False never.

    Returns
    -------
    SweepResult

    Raises
    ------
    InputTypeError, ParameterError
        For a model or parameters that cannot be swept (the builder has no
        parameter of that name, an empty axis), or options that linearize or
        solve_modes do not take, before any point is analysed.
    ModelError
        If the model script cannot be loaded.
    SweepError
        If every point failed, naming the first failure.

    Warns
    -----
    Each kind of warning the points raised (``NonEquilibriumWarning``,
    ``AccuracyWarning``, ...) once, with the number of points and the first
    few of them. FailedPointsWarning where some points failed, with their
    count and the first. ExecutorWarning where the default executor forks
    its workers or runs the points here (see :func:`default_executor`).

    Notes
    -----
    A point whose analysis fails (the builder raises, Exudyn cannot solve it)
    is reported in ``SweepResult.failures`` with its parameters and error,
    and the others are kept.

    Examples
    --------
    The paper's 1-DOF model (k = 100 N/m) over three proportional gains: the
    loop is unstable where k + kp < 0, and the boundary is bisected there.

    >>> import exumodal
    >>> from exumodal.models import one_dof
    >>> result = exumodal.sweep(one_dof, {"kp": [0.0, 44.0, -150.0], "c": 7.2, "kd": 4.8, "force": 0.0},
    ...                         executor=exumodal.SerialExecutor())
    >>> result.is_stable, result.natural_frequencies_hz[:2, 0]  # sqrt((k + kp) / m) / 2 pi
    ((True, True, False), array([1.59154943, 1.90985932]))
    >>> boundary = result.boundaries[0]
    >>> boundary.axis, round(boundary.stable["kp"], 3), round(boundary.unstable["kp"], 3)
    ('kp', -100.0, -100.0)
    """
    owner = "sweep"
    builder, known, any_name = _resolve_model(owner, model)
    points, axes, shape = _points(owner, parameters, known, any_name)
    if boundary_tolerance is not None:
        boundary_tolerance = positive_number(owner, "boundary_tolerance", boundary_tolerance)
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise InputTypeError(f"{owner}: executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    options = dict(
        n_modes=n_modes,
        linearize=dict(_linearize_options(owner, linearize_options), at=at, include_controllers=include_controllers),
        solve=check_solve_options(f"{owner}: solve_options", solve_options),
    )
    own = executor is None
    executor = default_executor(len(points)) if own else executor
    check_picklable(owner, builder, executor)
    bar = progress_bar("sweep", progress, len(points), "point")
    try:
        runner = Runner(executor, builder, options, bar)
        outcomes = runner.run(points)
        failures = [SweepFailure(index=i, point=point, error=o.error) for i, (point, o) in enumerate(zip(points, outcomes)) if o.result is None]
        results = tuple(outcome.result for outcome in outcomes)
        stable = tuple(None if result is None else result.is_stable for result in results)
        tracks, count = _tracks(results, _parents(shape, bool(axes)))
        brackets = brackets_of(points, axes, shape, outcomes, stable)
        if boundary_tolerance is not None:
            refine(brackets, runner, boundary_tolerance, failures)
        boundaries = tuple(boundary_of(bracket, tracks, count) for bracket in brackets)
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(cancel_futures=True)
    _warn_once_per_kind(owner, runner.warnings, len(points), _varying(points, axes))
    _say_failures(owner, failures, len(points))
    order = np.full((len(points), count), -1)
    eigenvalues = np.full((len(points), count), np.nan, dtype=complex)
    for i, (result, point_tracks) in enumerate(zip(results, tracks)):
        if result is not None:
            order[i, point_tracks.columns] = np.arange(len(result))
            eigenvalues[i, point_tracks.columns] = result.eigenvalues
    return SweepResult(
        points=points,
        axes=axes,
        shape=shape,
        results=results,
        order=order,
        eigenvalues=eigenvalues,
        is_stable=stable,
        boundaries=boundaries,
        failures=tuple(failures),
        boundary_tolerance=boundary_tolerance,
    )


def _tracks(results, parents):
    """The tracks of each point's modes, each followed from its parent (or the nearest analysed ancestor)."""
    tracks, count = [None] * len(results), 0
    for i, result in enumerate(results):
        if result is None:
            continue
        parent = parents[i]
        while parent is not None and tracks[parent] is None:
            parent = parents[parent]
        tracks[i], count = follow(None if parent is None else tracks[parent], result, count)
    return tracks, count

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
  that script again (the default ``forkserver`` pool and ``spawn`` do, under
  ``if __name__ == "__main__":``), or with a ``fork`` pool; a function typed
  into an interactive session, a lambda or a closure only with ``fork``, Dask
  (cloudpickle) or :class:`SerialExecutor`.

The modes of neighbouring points are tracked (:mod:`exumodal.tracking`):
along a grid's last axis from point to point, and from the first point of a
row to the first point of the row before.
"""

import concurrent.futures
import importlib
import itertools
import multiprocessing
import numbers
import os
import pickle
import sys
import types
import warnings
from dataclasses import dataclass

import exudyn as exu
import numpy as np
import threadpoolctl
from tqdm import tqdm

from .checks import positive_number
from .eigen import solve_modes
from .errors import InputTypeError, ParameterError, one_line
from .linearize import linearize
from .results import Frequencies, ModalResult
from .scripts import build_model, builder_parameters, load_model
from .tracking import follow

#: the default relative tolerance of a refined stability boundary
BOUNDARY_TOLERANCE = 1e-6
# the BLAS thread limit of a worker process of the default pool (kept for the process's life)
_blas_limit = None


class SerialExecutor(concurrent.futures.Executor):
    """An executor that runs each call at once in this process: a plain loop, for debugging and for builders that cannot be pickled."""

    def submit(self, fn, /, *args, **kwargs):
        future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:  # the caller sees it from future.result(), as from any executor
            future.set_exception(error)
        return future


@dataclass(frozen=True)
class SweepFailure:
    """A point whose analysis failed.

    Attributes
    ----------
    index : int or None
        The point's index in ``SweepResult.points``; None for a point of a
        boundary's bisection.
    point : dict
        Its parameters.
    error : str
        What failed, one line: the exception's kind and message.
    """

    index: int | None
    point: dict
    error: str

    def __str__(self):
        where = "a bisection point" if self.index is None else f"point {self.index}"
        return f"{where} ({_describe(self.point)}): {self.error}"


@dataclass(frozen=True)
class Boundary:
    """Where the loop turns unstable (or stable) along an axis of the grid or along a path of points.

    Attributes
    ----------
    axis : str or None
        The parameter that varies along the grid line; None along a path of
        points (all numeric parameters that differ are interpolated).
    stable, unstable : dict
        The parameters of the bracket's ends: stable and unstable. Refined
        by bisection, they differ by at most the tolerance (relative) in
        each varying parameter.
    modes : tuple of int
        The tracked modes (columns of ``SweepResult.eigenvalues``) that are
        unstable at the bracket's unstable end; -1 for a mode no track leads to.
    eigenvalues : tuple of complex
        Their eigenvalues there [1/s].
    refined : bool
        True if bisected to the tolerance; False if not asked for, not
        possible (a parameter that is not a number) or stopped by a failing
        point (in ``SweepResult.failures``).
    """

    axis: str | None
    stable: dict
    unstable: dict
    modes: tuple
    eigenvalues: tuple
    refined: bool

    @property
    def value(self):
        """The boundary's value of ``axis``: the middle of the bracket (None along a path)."""
        if self.axis is None:
            return None
        return (self.stable[self.axis] + self.unstable[self.axis]) / 2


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

    @property
    def damping_ratios(self):
        """-Re lambda / |lambda| per point and tracked mode; 0 for rigid modes, NaN where missing."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.eigenvalues == 0, 0.0, -self.eigenvalues.real / np.abs(self.eigenvalues))

    @property
    def kinds(self):
        """(points x tracked modes) of each mode's kind (``'oscillatory'``, ...), None where missing."""
        kinds = np.full(self.order.shape, None, dtype=object)
        for i, (result, row) in enumerate(zip(self.results, self.order)):
            if result is not None:
                kinds[i, row >= 0] = [result.kinds[k] for k in row[row >= 0]]
        return kinds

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


@dataclass(frozen=True)
class _Builder:
    """What the workers build a point from: a script path, an importable module's name, or a function."""

    script: str | None = None
    module: str | None = None
    function: object = None

    def build(self, mbs, point):
        if self.function is not None:
            return self.function(mbs, **point)
        module = load_model(self.script) if self.script is not None else importlib.import_module(self.module)
        return build_model(module, mbs, **point)


@dataclass(frozen=True)
class _Outcome:
    """A worker's answer: the modes or the error, and the warnings the analysis raised as (category, message)."""

    result: ModalResult | None
    error: str | None
    warnings: tuple


def _analyse(builder, point, options):
    """Build, linearize and solve one point (in a worker); every error and warning is returned, not raised."""
    result = error = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            container = exu.SystemContainer()
            mbs = container.AddSystem()
            builder.build(mbs, point)
            lin = linearize(mbs, at=options["at"], include_controllers=options["include_controllers"])
            result = solve_modes(lin, n_modes=options["n_modes"])
        except Exception as failure:  # any error of the builder, Exudyn or the solve belongs to this point only
            error = f"{type(failure).__name__}: {one_line(failure)}"
    said = tuple((_picklable_category(w.category), str(w.message)) for w in caught)
    return _Outcome(result=result, error=error, warnings=said)


def _picklable_category(category):
    try:
        pickle.dumps(category)
        return category
    except Exception:  # a warning class defined where the caller cannot import it
        return UserWarning


def _resolve_model(owner, model):
    """(the _Builder, its parameter names, whether it takes any name) of a script path, a module or a function."""
    if isinstance(model, (str, os.PathLike)):
        module = load_model(model)
        builder = _Builder(script=os.path.abspath(model))
    elif isinstance(model, types.ModuleType):
        module = model
        if not callable(getattr(model, "build", None)):
            raise InputTypeError(f"{owner}: model {model.__name__} has no builder build(mbs, **parameters)")
        importable = sys.modules.get(model.__name__) is model
        if not importable and getattr(model, "__file__", None) is None:
            raise InputTypeError(f"{owner}: model {model.__name__} is neither importable nor a file: pass its builder function")
        builder = _Builder(module=model.__name__) if importable else _Builder(script=model.__file__)
    elif callable(model):
        module = types.SimpleNamespace(build=model)
        builder = _Builder(function=model)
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


def _describe(point):
    return ", ".join(f"{name}={value:g}" if isinstance(value, float) else f"{name}={value!r}" for name, value in point.items())


def _check_picklable(owner, builder, executor):
    """A process pool pickles the builder by reference: say before any work if its workers cannot load it."""
    if not isinstance(executor, concurrent.futures.ProcessPoolExecutor) or builder.function is None:
        return
    advice = "use a model script (a path), an importable module or function, or executor=exumodal.SerialExecutor()"
    try:
        pickle.dumps(builder.function)
    except Exception as error:
        raise InputTypeError(f"{owner}: the builder cannot be sent to the worker processes ({one_line(error)}): {advice}") from error
    context = getattr(executor, "_mp_context", None)  # no public accessor
    interactive = getattr(builder.function, "__module__", None) == "__main__" and not hasattr(sys.modules["__main__"], "__file__")
    if interactive and context is not None and context.get_start_method() != "fork":
        raise InputTypeError(f"{owner}: a builder defined in an interactive session cannot be loaded by {context.get_start_method()} workers: {advice}")


def _start_worker(initializer):
    """Start a worker of the default pool: one BLAS thread (the workers are the parallelism: two OpenBLAS threads per
    process on a busy 2-core machine made the small dense kernels of a sweep several times slower), then ``initializer``."""
    global _blas_limit
    _blas_limit = threadpoolctl.threadpool_limits(limits=1, user_api="blas")
    if initializer is not None:
        initializer()


def default_executor(count, initializer=None):
    """The executor ``sweep`` uses by default for ``count`` points.

    Parameters
    ----------
    count : int
        The number of points.
    initializer : callable, optional
        Called in each worker process as it starts (an importable function).

    Returns
    -------
    concurrent.futures.Executor
        A ``ProcessPoolExecutor`` of up to one worker per core (started by
        forkserver, with exumodal preloaded, where the platform has it; one
        BLAS thread per worker), or a :class:`SerialExecutor` for a single
        point or core.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    workers = min(cores, count)
    if workers < 2:
        return SerialExecutor()
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("forkserver" if "forkserver" in methods else methods[0])
    if context.get_start_method() == "forkserver":
        context.set_forkserver_preload(["exumodal"])
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_start_worker, initargs=(initializer,))


class _Runner:
    """Submits points to the executor, collects their outcomes and warnings, counts them in the progress bar."""

    def __init__(self, executor, builder, options, bar):
        self.executor, self.builder, self.options, self.bar = executor, builder, options, bar
        self.warnings = []  # (category, message, point), in the order of the points

    def run(self, points):
        """The outcome of each point, in order."""
        futures = {self.executor.submit(_analyse, self.builder, point, self.options): i for i, point in enumerate(points)}
        if self.bar is not None and len(futures) > self.bar.total - self.bar.n:
            self.bar.total = self.bar.n + len(futures)
            self.bar.refresh()
        outcomes = [None] * len(points)
        for future in concurrent.futures.as_completed(futures):
            i = futures[future]
            try:
                outcomes[i] = future.result()
            except Exception as error:  # the executor failed (a worker died, the builder did not unpickle)
                outcomes[i] = _Outcome(result=None, error=f"{type(error).__name__}: {one_line(error) or 'the worker failed'}", warnings=())
            if self.bar is not None:
                self.bar.update(1)
        self.warnings += [(category, message, point) for point, outcome in zip(points, outcomes) for category, message in outcome.warnings]
        return outcomes


def _warn_once_per_kind(owner, said, count, varying):
    """One warning per kind of warning the points raised, naming how many points and the first few (by the parameters that vary)."""
    by_kind = {}
    for category, message, point in said:
        by_kind.setdefault(category, []).append((message, point))
    for category, items in by_kind.items():
        points = list({_describe({name: point[name] for name in varying if name in point}): None for _, point in items})
        shown = "; ".join(points[:3]) + (f"; and {len(points) - 3} more" if len(points) > 3 else "")
        warnings.warn(f"{owner}: at {len(points)} of {count} points ({shown}): {items[0][0]}", category, stacklevel=3)


def _midpoint(lower, upper):
    """The point halfway between two points (numbers interpolated, integers halved down); None if they differ otherwise."""
    if lower.keys() != upper.keys():
        return None
    middle = {}
    for name, a in lower.items():
        b = upper[name]
        if a == b:
            middle[name] = a
        elif all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (a, b)):
            middle[name] = (a + b) // 2
        elif all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in (a, b)):
            middle[name] = (a + b) / 2
        else:
            return None
    return middle


def _narrow(lower, upper, tolerance):
    """True if every parameter in which two points differ is within the tolerance (relative; integers: adjacent)."""
    if lower.keys() != upper.keys():
        return False
    for name, a in lower.items():
        b = upper[name]
        if a == b:
            continue
        if not all(isinstance(v, numbers.Real) for v in (a, b)):
            return False
        if all(isinstance(v, numbers.Integral) for v in (a, b)):
            if abs(a - b) > 1:
                return False
        elif abs(a - b) > tolerance * max(abs(a), abs(b)):
            return False
    return True


@dataclass
class _Bracket:
    """A change of stability between two analysed points, narrowed by bisection."""

    axis: str | None
    stable: dict
    unstable: dict
    reference: int  # the grid point on the stable side, whose tracks name the mode
    unstable_result: ModalResult
    refined: bool = False
    open: bool = True


def _brackets(points, axes, shape, outcomes, stable):
    """The first change of stability along each axis and grid line (or along a list's path)."""
    found = []
    if axes:
        index = np.arange(len(points)).reshape(shape)
        for axis, name in enumerate(axes):
            lines = np.moveaxis(index, axis, -1).reshape(-1, shape[axis])
            found += [(name, line) for line in lines]
    else:
        found = [(None, np.arange(len(points)))]
    brackets = []
    for name, line in found:
        analysed = [int(i) for i in line if stable[i] is not None]
        for a, b in zip(analysed, analysed[1:]):
            if stable[a] != stable[b]:
                s, u = (a, b) if stable[a] else (b, a)
                brackets.append(_Bracket(name, points[s], points[u], s, outcomes[u].result))
                break
    return brackets


def _refine(brackets, runner, tolerance, failures):
    """Bisect the brackets to the tolerance, all open brackets' midpoints at a time."""
    while True:
        for bracket in brackets:
            if bracket.open and _narrow(bracket.stable, bracket.unstable, tolerance):
                bracket.open, bracket.refined = False, True
        middles = [(bracket, _midpoint(bracket.stable, bracket.unstable)) for bracket in brackets if bracket.open]
        for bracket, middle in middles:
            if middle is None or middle in (bracket.stable, bracket.unstable):
                bracket.open = False
        middles = [(bracket, middle) for bracket, middle in middles if bracket.open]
        if not middles:
            return
        for (bracket, middle), outcome in zip(middles, runner.run([middle for _, middle in middles])):
            if outcome.result is None:
                failures.append(SweepFailure(index=None, point=middle, error=outcome.error))
                bracket.open = False
            elif outcome.result.is_stable:
                bracket.stable = middle
            else:
                bracket.unstable, bracket.unstable_result = middle, outcome.result


def _boundary(bracket, tracks, count):
    """A Boundary of a narrowed bracket, its unstable modes named by the tracks of the grid point on its stable side."""
    result = bracket.unstable_result
    matched, _ = follow(tracks[bracket.reference], result, count)  # modes without a track get numbers from count on
    growing = [k for k, kind in enumerate(result.kinds) if kind == "unstable"]
    modes = tuple(int(matched.columns[k]) if matched.columns[k] < count else -1 for k in growing)
    return Boundary(
        axis=bracket.axis,
        stable=bracket.stable,
        unstable=bracket.unstable,
        modes=modes,
        eigenvalues=tuple(complex(result.eigenvalues[k]) for k in growing),
        refined=bracket.refined,
    )


def _progress(progress, total):
    if progress is not None and not isinstance(progress, bool):
        raise InputTypeError(f"sweep: progress must be True, False or None (on a terminal, for sweeps of more than 2 s), got {progress!r}")
    if progress is False:
        return None
    automatic = progress is None
    return tqdm(total=total, desc="sweep", unit="point", file=sys.stderr, disable=None if automatic else False, delay=2.0 if automatic else 0.0, dynamic_ncols=True)


def sweep(
    model,
    parameters,
    *,
    n_modes=None,
    at="initial",
    include_controllers=True,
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
        parameter of that name, an empty axis), before any point is analysed.
    ModelError
        If the model script cannot be loaded.

    Warns
    -----
    Each kind of warning the points raised (``NonEquilibriumWarning``,
    ``AccuracyWarning``, ...) once, with the number of points and the first
    few of them.

    Notes
    -----
    A point whose analysis fails (the builder raises, Exudyn cannot solve it)
    is reported in ``SweepResult.failures`` with its parameters and error,
    and the others are kept.
    """
    owner = "sweep"
    builder, known, any_name = _resolve_model(owner, model)
    points, axes, shape = _points(owner, parameters, known, any_name)
    if boundary_tolerance is not None:
        boundary_tolerance = positive_number(owner, "boundary_tolerance", boundary_tolerance)
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise InputTypeError(f"{owner}: executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    options = dict(n_modes=n_modes, at=at, include_controllers=include_controllers)
    own = executor is None
    executor = default_executor(len(points)) if own else executor
    _check_picklable(owner, builder, executor)
    bar = _progress(progress, len(points))
    try:
        runner = _Runner(executor, builder, options, bar)
        outcomes = runner.run(points)
        failures = [SweepFailure(index=i, point=point, error=o.error) for i, (point, o) in enumerate(zip(points, outcomes)) if o.result is None]
        results = tuple(outcome.result for outcome in outcomes)
        stable = tuple(None if result is None else result.is_stable for result in results)
        tracks, count = _tracks(results, _parents(shape, bool(axes)))
        brackets = _brackets(points, axes, shape, outcomes, stable)
        if boundary_tolerance is not None:
            _refine(brackets, runner, boundary_tolerance, failures)
        boundaries = tuple(_boundary(bracket, tracks, count) for bracket in brackets)
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(cancel_futures=True)
    _warn_once_per_kind(owner, runner.warnings, len(points), _varying(points, axes))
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

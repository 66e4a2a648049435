"""Where the points of a sweep run: the builder shipped to the workers, one analysis per point, failures kept.

An Exudyn system with exumodal's controllers cannot be pickled (their items
carry Python user functions): a worker gets the builder (a script path, an
importable module's name, or a function) and the point's parameters, builds
the system, linearizes it and solves its modes, and returns the modes or the
error and the warnings it raised, never raising itself.
"""

import ast
import concurrent.futures
import importlib
import multiprocessing
import os
import pickle
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import exudyn as exu
import threadpoolctl

from .eigen import modal_analysis
from .errors import ExecutorWarning, InputTypeError, one_line
from .results import ModalResult
from .scripts import build_model, load_model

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


def describe(point):
    return ", ".join(f"{name}={value:g}" if isinstance(value, float) else f"{name}={value!r}" for name, value in point.items())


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
        return f"{where} ({describe(self.point)}): {self.error}"


@dataclass(frozen=True)
class Builder:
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
    deprecations = exu.special.deprecations
    once, deprecations.warnOnce = deprecations.warnOnce, False  # Exudyn says a deprecation once per process: per point
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            container = exu.SystemContainer()
            mbs = container.AddSystem()
            builder.build(mbs, point)
            result = modal_analysis(mbs, n_modes=options["n_modes"], solve_options=options["solve"], **options["linearize"])
        except Exception as failure:  # any error of the builder, Exudyn or the solve belongs to this point only
            error = f"{type(failure).__name__}: {one_line(failure)}"
        finally:
            deprecations.warnOnce = once
    said = tuple((_picklable_category(w.category), str(w.message)) for w in caught)
    return _Outcome(result=result, error=error, warnings=said)


def _picklable_category(category):
    try:
        pickle.dumps(category)
        return category
    except Exception:  # a warning class defined where the caller cannot import it
        return UserWarning


def check_picklable(owner, builder, executor):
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
        A ``ProcessPoolExecutor`` of up to one worker per core, one BLAS
        thread per worker, or a :class:`SerialExecutor` for a single point
        or core. The workers are started by forkserver (exumodal preloaded),
        which imports the main script again in each worker: where that would
        run the script's work again (a plain script that sweeps outside
        ``if __name__ == "__main__":``) or find no script (an interactive
        session, a notebook), they are forked instead (or, without fork, the
        points run here), with an :class:`~exumodal.ExecutorWarning` saying so.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    workers = min(cores, count)
    if workers < 2:
        return SerialExecutor()
    methods = multiprocessing.get_all_start_methods()
    method = "forkserver" if "forkserver" in methods else methods[0]
    if method != "fork" and (unsafe := _main_not_reimportable()) is not None:
        if "fork" not in methods:
            warnings.warn(f"sweep: {unsafe}: its points run one after the other in this process (this platform cannot fork)", ExecutorWarning, stacklevel=3)
            return SerialExecutor()
        warnings.warn(f"sweep: {unsafe}: its points run in forked worker processes (one BLAS thread each)", ExecutorWarning, stacklevel=3)
        method = "fork"
    context = multiprocessing.get_context(method)
    if method == "forkserver":
        context.set_forkserver_preload(["exumodal"])
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_start_worker, initargs=(initializer,))


def _main_not_reimportable():
    """Why worker processes that import the main script again would not work, or None where they would.

    They would run its work again where this call comes from the script's
    top-level code outside an ``if __name__ == "__main__":`` block, and
    find no functions of it where it has no file.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if path is None:
        return "the main module has no script file (an interactive session or a notebook), which worker processes started by forkserver would import"
    frame = sys._getframe(1)
    while frame is not None and not (frame.f_globals is vars(main) and frame.f_code.co_name == "<module>"):
        frame = frame.f_back
    if frame is None:  # not called while the script's top-level code runs
        return None
    name = os.path.basename(path)
    try:
        statements = ast.parse(Path(path).read_text(), path).body
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
        return f"{name} cannot be read to see whether its sweep is under `if __name__ == \"__main__\":`"
    line = frame.f_lineno
    if any(statement.lineno <= line <= statement.end_lineno and _is_main_guard(statement) for statement in statements):
        return None
    return (
        f"{name} sweeps at line {line} outside `if __name__ == \"__main__\":`; worker processes started by forkserver import "
        "the script again and would run its sweep again"
    )


def _is_main_guard(statement):
    """Whether a top-level statement is ``if __name__ == "__main__":`` (either side of the ==)."""
    if not (isinstance(statement, ast.If) and isinstance(test := statement.test, ast.Compare)):
        return False
    if len(test.ops) != 1 or not isinstance(test.ops[0], ast.Eq):
        return False
    sides = [test.left, test.comparators[0]]
    names = [side.id for side in sides if isinstance(side, ast.Name)]
    constants = [side.value for side in sides if isinstance(side, ast.Constant)]
    return names == ["__name__"] and constants == ["__main__"]


class Runner:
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

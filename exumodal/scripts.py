"""Loading model scripts by path and calling their builders: plain Python files that define ``build(mbs, **parameters)``.

An exception raised by a model script (a syntax error, an error of its own,
an Exudyn item it adds that Exudyn rejects) becomes a :class:`ModelError`
whose one-line message names the script's file and line; the original
exception is its ``__cause__``.
"""

import importlib.util
import inspect
import itertools
import re
import traceback
from pathlib import Path

from .errors import ModelError, one_line

_counter = itertools.count()
# a frame of the Python trace Exudyn writes into the message of an error in a user function: "  path(line): name"
_EXUDYN_FRAME = re.compile(r"^\s*(.+)\((\d+)\): \S+$", re.MULTILINE)


def script_line(path, error):
    """Return the line of the script at ``path`` where ``error`` (or an exception that caused it) was raised.

    Parameters
    ----------
    path : str or os.PathLike
        The model script.
    error : BaseException
        The exception.

    Returns
    -------
    int or None
        The deepest line of the script in the exception's traceback, or
        the innermost one in the trace Exudyn writes into the message of an
        error in a Python user function (a load or controller of the model
        that raised while Exudyn called it); None if the script is in neither.
    """
    script = Path(path).resolve()
    while error is not None:
        called = [int(line) for name, line in _EXUDYN_FRAME.findall(str(error)) if Path(name).resolve() == script]
        if called:
            return called[0]  # Exudyn lists the innermost frame first
        lines = [frame.lineno for frame in traceback.extract_tb(error.__traceback__) if Path(frame.filename).resolve() == script]
        if lines:
            return lines[-1]
        error = error.__cause__ or error.__context__
    return None


def _failure(owner, path, error):
    """A ModelError saying where in the model script ``path`` the exception ``error`` was raised."""
    if isinstance(error, SyntaxError) and error.filename:
        where, message = f"{error.filename}, line {error.lineno}", error.msg
    else:
        line = script_line(path, error)
        where, message = str(path) if line is None else f"{path}, line {line}", one_line(error)
    return ModelError(f"{owner}: {where}: {type(error).__name__}: {message}")


def load_model(path):
    """Load a model script and return it as a module.

    A model script is a plain Python file that defines a builder function
    ``build(mbs, **parameters)`` adding its items to an Exudyn system and
    returning handles to them, as the scripts in exumodal's ``models/`` do.

    Parameters
    ----------
    path : str or os.PathLike
        The script's file path (a ``.py`` file).

    Returns
    -------
    module
        The executed script; call ``module.build(mbs, ...)``, or
        :func:`build_model` for errors that name the script's line.

    Raises
    ------
    ModelError
        If the file does not exist, is not a ``.py`` file, raises while it
        is executed (the message names the file and line) or does not define
        a callable ``build``.
    """
    path = Path(path)
    owner = "load_model"
    if not path.exists():
        raise ModelError(f"{owner}: model script {str(path)!r} does not exist")
    if not path.is_file():
        raise ModelError(f"{owner}: model script {str(path)!r} is a directory, not a Python file")
    if path.suffix != ".py":
        raise ModelError(f"{owner}: model script {str(path)!r} is not a Python file (.py)")
    spec = importlib.util.spec_from_file_location(f"exumodal_model_{next(_counter)}_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as error:  # anything a user's script raises, SyntaxError included
        raise _failure(owner, Path(spec.origin), error) from error
    builder = getattr(module, "build", None)
    if not callable(builder):
        raise ModelError(f"{owner}: model script {str(path)!r} does not define its builder build(mbs, **parameters)")
    return module


def builder_parameters(module):
    """Return the parameters a model script's builder takes by name, besides the system.

    Parameters
    ----------
    module : module
        A module returned by :func:`load_model` (or an installed model module).

    Returns
    -------
    parameters : dict
        Parameter name -> default value (``inspect.Parameter.empty`` if none),
        for the builder's positional-or-keyword parameters after the first
        (the system) and its keyword-only ones.
    any_name : bool
        True if the builder also takes any other name (``**kwargs``).
    """
    signature = inspect.signature(module.build)
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    parameters = {name: p.default for name, p in list(signature.parameters.items())[1:] if p.kind in named}
    any_name = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in signature.parameters.values())
    return parameters, any_name


def build_model(module, mbs, **parameters):
    """Call a model script's builder, ``module.build(mbs, **parameters)``.

    Parameters
    ----------
    module : module
        A module returned by :func:`load_model`.
    mbs : exudyn.MainSystem
        The system to build into.
    **parameters
        The builder's parameters.

    Returns
    -------
    object
        What the builder returns (its handles).

    Raises
    ------
    ModelError
        If the builder raises (also when Exudyn rejects an item it adds); the
        one-line message names the script's file and the line that failed,
        the original exception is its ``__cause__``.
    """
    try:
        return module.build(mbs, **parameters)
    except Exception as error:  # anything a user's builder raises
        raise _failure("build", Path(module.__file__), error) from error

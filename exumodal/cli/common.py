"""What the commands share: the parser's errors, warnings and errors as one line, builder parameters, the model script, --rrd files, JSON."""

import argparse
import ast
import json
import math
import re
import sys
from pathlib import Path

import exudyn as exu

from .. import identify
from ..rerun import streams as rerun_logging
from ..errors import ExumodalError, InputTypeError, OutputPathError, one_line
from ..linearize import STATIC_ADVICE
from ..scripts import build_model, builder_parameters, load_model, script_line


#: the exit codes, also in ``exumodal --help``
EXIT_CODES = {
    0: "done",
    1: "a check failed: table1 disagrees with the paper, modes --require-stable found\n"
    "     a growing mode, verify found modal and transient modes that disagree, or\n"
    "     points of a sweep failed (the others are reported)",
    2: "bad input: the arguments, the model script, or a model that Exudyn rejects or\n"
    "     cannot solve (one line on stderr: exumodal: error: ...)",
}
#: a --param range of exumodal sweep: START:STOP:COUNT, COUNT values from START to STOP
RANGE = re.compile(r"([^:]+):([^:]+):([^:]+)")
#: advice in library warnings that names library arguments -> the command line's options for it
CLI_ADVICE = {
    STATIC_ADVICE: "--at static linearizes about the static equilibrium under the loads",
    identify.ORDER_ADVICE: "identify from fewer coordinates (--channel), from a later start (--t-start), "
    "or damp the modes the step does not resolve (--spectral-radius below 1, or a smaller --step)",
}


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit code 2."""

    def error(self, message):
        self.exit(2, f"exumodal: error: {message} (see {self.prog} --help)\n")


def show_warning(message, category, filename, lineno, file=None, line=None):
    """``warnings.showwarning`` of the command line: one line, the kind and the message, no source line."""
    text = one_line(message)
    for library, option in CLI_ADVICE.items():
        text = text.replace(library, option)
    print(f"exumodal: {category.__name__}: {text}", file=sys.stderr)


def error_message(error, script):
    """One line for any error: exumodal's own as they are, others with their kind; with the model script's line."""
    message = one_line(error)
    if not isinstance(error, ExumodalError):
        kind = type(error)
        module = kind.__module__.split(".")[0]
        message = f"{kind.__qualname__ if module == 'builtins' else f'{module}.{kind.__qualname__}'}: {message}"
    line = None if script is None else script_line(script, error)
    if line is not None and str(Path(script).absolute()) not in message:  # load_model and build_model say it already
        message += f" [{script}, line {line}]"
    elif not isinstance(error, ExumodalError):
        message += " (--traceback shows where)"
    return message


def parameter_value(text, pair=None):
    """A ``--param`` value: a Python literal (``2``, ``0.5``, ``'tip'``, ``[0, 2]``, ``True``),
    a number Python names (``nan``, ``inf``, ``-inf``), else the text (a bare word such as ``tip``).
    Text that starts as a list, tuple, dict or quoted string does and must be a literal (``pair`` names it)."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        pass
    try:
        return float(text)
    except ValueError:
        pass
    if text.strip()[:1] in ("[", "(", "{", "'", '"'):
        raise InputTypeError(
            f"--param {pair or text}: {text!r} is not a Python literal: give numbers, True/False/None and quoted "
            "strings, e.g. kp=[1,2,5] or sensor='tip'"
        )
    return text


def parse_parameters(module, pairs, value=parameter_value, form="NAME=VALUE"):
    """``["k=100", "sensor=tip"]`` -> keyword arguments of the script's builder, checked by name, each given once.

    ``value(text, pair)`` reads a value; ``form`` is what the error for a malformed pair asks for.
    """
    known, any_name = builder_parameters(module)
    parameters = {}
    for pair in pairs:
        name, separator, text = pair.partition("=")
        if not separator or not name.isidentifier():
            raise InputTypeError(f"--param must be {form}, got {pair!r}")
        if name not in known and not any_name:
            raise InputTypeError(f"--param {name}: the builder has no parameter {name!r}; it takes {', '.join(known) or 'none'}")
        if name in parameters:
            raise InputTypeError(f"--param {name}: given twice ({name}={parameters[name]!r} and {pair}); give each parameter once")
        parameters[name] = value(text, pair)
    return parameters


def build_script(arguments):
    """(container, mbs) of the model script built with the ``--param`` values; keep the container referenced."""
    module = load_model(arguments.script)
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    build_model(module, mbs, **parse_parameters(module, arguments.param))
    return container, mbs


def check_rrd_target(path, force):
    """Refuse to replace a file that is not a Rerun file (unless ``force``); say so when one is replaced."""
    path = Path(path)
    if rerun_logging.disabled() or not path.is_file() or path.stat().st_size == 0:
        return
    if rerun_logging.is_replaceable(path):
        print(f"exumodal: replacing the Rerun file {str(path)!r}", file=sys.stderr)
    elif force:
        print(f"exumodal: replacing {str(path)!r}, which is not a Rerun file (--force)", file=sys.stderr)
    else:
        raise OutputPathError(f"--rrd: {str(path)!r} exists and is not a Rerun file: not replaced (--force replaces it)")


def print_json(out, data):
    print(json.dumps(data, indent=2, allow_nan=False), file=out)


def is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def json_number(value):
    return None if value is None or not math.isfinite(value) else value


def report(arguments, out, result, log, document, text):
    """Write ``result`` to the --rrd file by ``log``, then print ``document(result, rrd)`` (--json) or ``text(result)``."""
    rrd = None
    if arguments.rrd is not None:
        log(result, arguments.rrd, overwrite=arguments.force)
        rrd = None if rerun_logging.disabled() else str(arguments.rrd)
    if arguments.json:
        print_json(out, document(result, rrd))
    else:
        print(text(result), file=out)
        if rrd is not None:
            print(f"written to {rrd} (replay: rerun {rrd})", file=out)

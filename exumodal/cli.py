"""The ``exumodal`` command line.

``exumodal table1`` reproduces the reference's Table 1 (and writes its
transients to a Rerun file); ``exumodal modes SCRIPT`` prints the closed-loop
modal table of a model script; ``exumodal verify SCRIPT`` compares it with a
transient of the same model.

Its output is an interface for scripts and CI pipelines: results on stdout
(with ``--json``, JSON only: whatever the model script prints goes to stderr),
errors as one line ``exumodal: error: ...`` on stderr, warnings as one line
``exumodal: Kind: message`` each, and the exit codes of :data:`EXIT_CODES`.
"""

import argparse
import ast
import contextlib
import json
import math
import sys
import traceback
import warnings
from pathlib import Path

import exudyn as exu

from . import identify
from .rerun import log_modes
from .rerun import streams as rerun_logging
from .checks import nonnegative_number, positive_integer, positive_number
from .eigen import solve_modes
from .errors import ExumodalError, InputTypeError, OutputPathError, ParameterError, one_line
from .linearize import STATIC_ADVICE, linearize
from .scripts import build_model, builder_parameters, load_model, script_line

#: the exit codes, also in ``exumodal --help``
EXIT_CODES = {
    0: "done",
    1: "a check failed: table1 disagrees with the paper, modes --require-stable found\n"
    "     a growing mode, or verify found modal and transient modes that disagree",
    2: "bad input: the arguments, the model script, or a model that Exudyn rejects or\n"
    "     cannot solve (one line on stderr: exumodal: error: ...)",
}
#: the first bytes of a Rerun file (rerun-sdk 0.41 writes RRF2; RRF0 and RRF1 are older versions)
_RRD_MAGIC = (b"RRF2", b"RRF1", b"RRF0")
#: advice in library warnings that names library arguments -> the command line's options for it
_CLI_ADVICE = {
    STATIC_ADVICE: "--at static linearizes about the static equilibrium under the loads",
    identify.ORDER_ADVICE: "identify from fewer coordinates (--channel), from a later start (--t-start), "
    "or damp the modes the step does not resolve (--spectral-radius below 1, or a smaller --step)",
}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit code 2."""

    def error(self, message):
        self.exit(2, f"exumodal: error: {message} (see {self.prog} --help)\n")


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """``warnings.showwarning`` of the command line: one line, the kind and the message, no source line."""
    text = one_line(message)
    for library, option in _CLI_ADVICE.items():
        text = text.replace(library, option)
    print(f"exumodal: {category.__name__}: {text}", file=sys.stderr)


def _error_message(error, script):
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


def _value(text):
    """A ``--param`` value: a Python literal (``2``, ``0.5``, ``'tip'``, ``[0, 2]``, ``True``),
    a number Python names (``nan``, ``inf``, ``-inf``), else the text (a bare word such as ``tip``)."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _parse_parameters(module, pairs):
    """``["k=100", "sensor=tip"]`` -> keyword arguments of the script's builder, checked by name."""
    known, any_name = builder_parameters(module)
    parameters = {}
    for pair in pairs:
        name, separator, text = pair.partition("=")
        if not separator or not name.isidentifier():
            raise InputTypeError(f"--param must be NAME=VALUE, got {pair!r}")
        if name not in known and not any_name:
            raise InputTypeError(f"--param {name}: the builder has no parameter {name!r}; it takes {', '.join(known) or 'none'}")
        parameters[name] = _value(text)
    return parameters


def _build_script(arguments):
    """(container, mbs) of the model script built with the ``--param`` values; keep the container referenced."""
    module = load_model(arguments.script)
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    build_model(module, mbs, **_parse_parameters(module, arguments.param))
    return container, mbs


def _check_rrd_target(path, force):
    """Refuse to replace a file that is not a Rerun file (unless ``force``); say so when one is replaced."""
    path = Path(path)
    if rerun_logging.disabled() or not path.is_file() or path.stat().st_size == 0:
        return
    try:
        with path.open("rb") as file:
            is_rerun = file.read(4) in _RRD_MAGIC
    except OSError:
        is_rerun = False
    if is_rerun:
        print(f"exumodal: replacing the Rerun file {str(path)!r}", file=sys.stderr)
    elif force:
        print(f"exumodal: replacing {str(path)!r}, which is not a Rerun file (--force)", file=sys.stderr)
    else:
        raise OutputPathError(f"--rrd: {str(path)!r} exists and is not a Rerun file: not replaced (--force replaces it)")


def _print_json(out, data):
    print(json.dumps(data, indent=2, allow_nan=False), file=out)


def _table1(arguments, out):
    from . import table1  # the reference's data: only needed here

    _check_rrd_target(arguments.rrd, arguments.force)
    rows = table1.reproduce(rrd=arguments.rrd)
    agree = all(row["agree"] for row in rows)
    if arguments.json:
        rrd = None if rerun_logging.disabled() else str(arguments.rrd)
        _print_json(out, {"scenarios": rows, "agree": agree, "rrd": rrd})
    else:
        lines = [
            "Table 1 of Bratland & Rolvag, 'Modal analysis of lumped flexible active systems (Part 1)'",
            "m = 1 kg, F = 10 N, x_ref = 0; frequencies are damped eigenfrequencies f_d = |Im lambda| / 2 pi",
            table1.format_rows(rows),
            "(a) Eq. 26-28  (b) exumodal, controller included  (c) mechanics only  (d) as printed in the paper",
            f"(e) transient (Exudyn, step {table1.one_dof.PAPER_STEP} s): period of the velocity's zero crossings,",
            "    zeta identified from the response; FEDEM period: the paper's transient",
        ]
        if rerun_logging.disabled():
            lines.append(f"transients NOT written to {arguments.rrd}: RERUN=off in the environment")
        else:
            lines.append(f"transients written to {arguments.rrd} (replay: rerun {arguments.rrd})")
        if agree:
            lines.append(
                f"all agree: (b) = (a) to {table1.TOLERANCE:g}, (e) = (b) to {table1.TRANSIENT_TOLERANCE:g} "
                f"(zeta {table1.ZETA_TRANSIENT_TOLERANCE:g})"
            )
        else:
            lines.append("DISAGREEMENT: see the rows")
        print("\n".join(lines), file=out)
    return 0 if agree else 1


def modes_json(lin, result, at):
    """The JSON document of ``exumodal modes --json``: modes, shapes, coordinate labels, operating point.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearization the modes were solved from.
    result : ModalResult
        Its modes.
    at : str
        How the operating point was chosen (``"initial"`` or ``"static"``).

    Returns
    -------
    dict
        ``labels`` (one per coordinate, e.g. ``"node1/q0"``), ``operating_point``
        (``at``, ``time`` [s], ``coordinates``, ``velocities`` in the order of
        ``labels``, ``is_equilibrium``), ``modes`` (per mode: ``kind``,
        ``eigenvalue`` [re, im] [1/s], ``f_n_hz``, ``f_d_hz``, ``zeta``,
        ``backward_error``, ``condition_number``, ``error_bound`` [1/s]
        (null where infinite), ``shape``: [re, im] per coordinate) and ``is_stable``.
    """
    modes = [
        dict(
            kind=kind,
            eigenvalue=[value.real, value.imag],
            f_n_hz=f_n,
            f_d_hz=f_d,
            zeta=zeta,
            backward_error=error,
            condition_number=condition if math.isfinite(condition) else None,
            error_bound=bound if math.isfinite(bound) else None,
            shape=[[entry.real, entry.imag] for entry in shape],
        )
        for kind, value, f_n, f_d, zeta, error, condition, bound, shape in zip(
            result.kinds,
            result.eigenvalues.tolist(),
            result.natural_frequencies_hz.tolist(),
            result.damped_frequencies_hz.tolist(),
            result.damping_ratios.tolist(),
            result.backward_errors.tolist(),
            result.condition_numbers.tolist(),
            result.error_bounds.tolist(),
            result.shapes.T.tolist(),
        )
    ]
    operating_point = dict(
        at=at,
        time=lin.time,
        coordinates=lin.coordinates.tolist(),
        velocities=lin.velocities.tolist(),
        is_equilibrium=lin.is_equilibrium,
    )
    return dict(labels=[str(label) for label in result.labels], operating_point=operating_point, modes=modes, is_stable=result.is_stable)


def _modes(arguments, out):
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    if arguments.rrd is not None:
        _check_rrd_target(arguments.rrd, arguments.force)
    _, mbs = _build_script(arguments)
    lin = linearize(mbs, include_controllers=not arguments.classical, at=arguments.at)
    result = solve_modes(lin, n_modes=n_modes)
    if arguments.rrd is not None:
        log_modes(result, mbs, arguments.rrd, at=lin.coordinates)
    if arguments.json:
        _print_json(out, modes_json(lin, result, arguments.at))
    else:
        print(result.table(), file=out)
    if arguments.require_stable and not result.is_stable:
        growing = [number for number, kind in enumerate(result.kinds, start=1) if kind == "unstable"]
        print(f"exumodal: --require-stable: unstable, mode(s) {growing} grow (Re lambda > 0)", file=sys.stderr)
        return 1
    return 0


def _verify(arguments, out):
    from .verify import DAMPING_TOLERANCE, FREQUENCY_TOLERANCE, verify  # (exumodal.verify is the function)

    t_end = positive_number("--t-end", "T", arguments.t_end)
    step = positive_number("--step", "H", arguments.step)
    spectral_radius = nonnegative_number("--spectral-radius", "R", arguments.spectral_radius)
    if spectral_radius > 1.0:
        raise ParameterError(f"--spectral-radius: R must be in [0, 1], got {spectral_radius}")
    t_start = arguments.t_start
    if t_start is not None and not 0.0 <= nonnegative_number("--t-start", "T", t_start) < t_end:
        raise ParameterError(f"--t-start: T must be in [0, --t-end={t_end}), got {t_start}")
    _, mbs = _build_script(arguments)
    if arguments.rrd is not None:
        _check_rrd_target(arguments.rrd, arguments.force)
    run = verify(
        mbs,
        t_end,
        step,
        rrd=arguments.rrd,
        entity=arguments.entity,
        at=arguments.at,
        t_start=t_start,
        channels=arguments.channel or None,
        spectral_radius=spectral_radius,
    )
    tolerances = f"f_d within {FREQUENCY_TOLERANCE:g} (relative), zeta within {DAMPING_TOLERANCE:g}"
    if arguments.json:
        modes = [
            dict(
                mode=c.mode,
                modal=None if c.modal is None else [c.modal.real, c.modal.imag],
                transient=None if c.identified is None else [c.identified.real, c.identified.imag],
                frequency_error=c.frequency_error,
                damping_error=c.damping_error,
                verdict=c.verdict,
            )
            for c in run.comparisons
        ]
        rrd = None if arguments.rrd is None or rerun_logging.disabled() else str(arguments.rrd)
        _print_json(
            out,
            dict(
                modes=modes,
                agrees=run.agrees,
                frequency_tolerance=FREQUENCY_TOLERANCE,
                damping_tolerance=DAMPING_TOLERANCE,
                period_s=run.period,
                rrd=rrd,
            ),
        )
    else:
        print(f"{run.modal.table()}\n\n{run.table()}", file=out)
        print(f"agree: {tolerances}" if run.agrees else f"DISAGREEMENT: see the rows (agreement is {tolerances}, every mode predicted and seen)", file=out)
    if not run.agrees:
        print(f"exumodal: verify: modal and transient modes disagree (agreement is {tolerances}, every mode predicted and seen)", file=sys.stderr)
        return 1
    return 0


def _parser():
    codes = "\n".join(f"  {code}  {meaning}" for code, meaning in EXIT_CODES.items())
    parser = _Parser(
        prog="exumodal",
        description="Closed-loop modal analysis of Exudyn models with feedback controllers.",
        epilog=f"exit codes:\n{codes}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    common = _Parser(add_help=False)
    common.add_argument("--json", action="store_true", help="print machine-readable JSON (only JSON on stdout)")
    common.add_argument("--traceback", action="store_true", help="on an error, print the whole Python traceback")
    rrd_safety = _Parser(add_help=False)
    rrd_safety.add_argument("--force", action="store_true", help="replace the --rrd file even if it is not a Rerun file")

    table1 = commands.add_parser("table1", parents=[common, rrd_safety], help="reproduce Table 1 of the reference paper")
    table1.add_argument("--rrd", default="table1.rrd", metavar="PATH", help="Rerun file of the six transients (default: table1.rrd)")
    table1.set_defaults(run=_table1)

    def script_command(name, help, parents, at):
        command = commands.add_parser(name, help=help, parents=[common, *parents])
        command.add_argument("script", help="a Python file defining build(mbs, **parameters)")
        command.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="a builder parameter (repeatable), e.g. kp=40, sensor=tip, gain=nan")
        command.add_argument(
            "--at",
            choices=["initial", "static"],
            default=at,
            help=f"operating point of the linearization: the initial state or the static equilibrium (default {at})",
        )
        return command

    modes = script_command("modes", "print the modal table of a model script", [rrd_safety], at="initial")
    modes.add_argument("--n-modes", type=int, metavar="N", help="only the N modes of lowest natural frequency")
    modes.add_argument("--classical", action="store_true", help="mechanics only: leave the controllers out")
    modes.add_argument("--require-stable", action="store_true", help="exit with code 1 if a mode grows (Re lambda > 0)")
    modes.add_argument("--rrd", metavar="PATH", help="write the modes as animations of the 3-D scene to this Rerun file")
    modes.set_defaults(run=_modes)

    # the transient oscillates about the static equilibrium under the model's loads
    check = script_command("verify", "compare the modal table of a model script with its transient", [rrd_safety], at="static")
    check.add_argument("--t-end", type=float, default=10.0, metavar="T", help="duration of the transient [s] (default 10)")
    check.add_argument("--step", type=float, default=5e-4, metavar="H", help="time step [s] (default 5e-4)")
    check.add_argument("--t-start", type=float, metavar="T", help="identify from this time on [s], after the loads have stopped changing (default: from the first motion)")
    check.add_argument("--channel", action="append", metavar="COORDINATE", help="a coordinate whose velocity is identified, e.g. node1/q0 (repeatable; default all)")
    check.add_argument("--spectral-radius", type=float, default=1.0, metavar="R", help="generalized-alpha spectral radius in [0, 1] (default 1: no numerical damping)")
    check.add_argument("--rrd", metavar="PATH", help="write the transient to this Rerun file")
    check.add_argument("--entity", default="model", help="Rerun entity path of the run (default: model)")
    check.set_defaults(run=_verify)
    return parser


def main(argv=None):
    """Run the ``exumodal`` command line; returns the exit code (see :data:`EXIT_CODES`)."""
    arguments = _parser().parse_args(argv)
    out = sys.stdout
    # the output is this program's: keep Exudyn's solver banners out of it ...
    exu.config.printToConsole = False
    try:
        # ... and whatever the model script prints (it goes to stderr)
        with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return arguments.run(arguments, out)
    except Exception as error:  # every error is one line: exumodal's own, and any other with its kind
        if arguments.traceback:
            traceback.print_exception(error, file=sys.stderr)
        print(f"exumodal: error: {_error_message(error, getattr(arguments, 'script', None))}", file=sys.stderr)
        return 2
    finally:
        exu.config.printToConsole = True


if __name__ == "__main__":
    sys.exit(main())

"""The ``exumodal`` command line.

``exumodal table1`` reproduces the reference's Table 1 (and writes its
transients to a Rerun file); ``exumodal modes SCRIPT`` prints the closed-loop
modal table of a model script; ``exumodal verify SCRIPT`` compares it with a
transient of the same model.
"""

import argparse
import ast
import json
import sys

import exudyn as exu

from .rerun import log_modes
from .rerun import streams as rerun_logging
from .checks import positive_integer, positive_number
from .eigen import modal_analysis
from .errors import ExumodalError, InputTypeError
from .scripts import builder_parameters, load_model


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parse_parameters(module, pairs):
    """``["k=100", "sensor='tip'"]`` -> keyword arguments of the script's builder, checked by name."""
    known = builder_parameters(module)
    parameters = {}
    for pair in pairs:
        name, separator, text = pair.partition("=")
        if not separator:
            raise InputTypeError(f"--param must be NAME=VALUE, got {pair!r}")
        if name not in known:
            raise InputTypeError(f"--param {name}: the builder has no parameter {name!r}; it takes {', '.join(known) or 'none'}")
        try:
            parameters[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            parameters[name] = text  # a bare word: a string such as sensor=tip
    return parameters


def _table1(arguments):
    from . import table1  # the reference's data: only needed here

    rows = table1.reproduce(rrd=arguments.rrd)
    agree = all(row["agree"] for row in rows)
    if arguments.json:
        rrd = None if rerun_logging.disabled() else str(arguments.rrd)
        print(json.dumps({"scenarios": rows, "agree": agree, "rrd": rrd}, indent=2))
    else:
        print("Table 1 of Bratland & Rolvag, 'Modal analysis of lumped flexible active systems (Part 1)'")
        print("m = 1 kg, F = 10 N, x_ref = 0; frequencies are damped eigenfrequencies f_d = |Im lambda| / 2 pi")
        print(table1.format_rows(rows))
        print("(a) Eq. 26-28  (b) exumodal, controller included  (c) mechanics only  (d) as printed in the paper")
        print(f"(e) transient (Exudyn, step {table1.one_dof.PAPER_STEP} s): period of the velocity's zero crossings,")
        print("    zeta identified from the response; FEDEM period: the paper's transient")
        if rerun_logging.disabled():
            print(f"transients NOT written to {arguments.rrd}: RERUN=off in the environment")
        else:
            print(f"transients written to {arguments.rrd} (replay: rerun {arguments.rrd})")
        if agree:
            print(f"all agree: (b) = (a) to {table1.TOLERANCE:g}, (e) = (b) to {table1.TRANSIENT_TOLERANCE:g} (zeta {table1.ZETA_TRANSIENT_TOLERANCE:g})")
        else:
            print("DISAGREEMENT: see the rows")
    return 0 if agree else 1


def _modes(arguments):
    _, mbs = _build_script(arguments)
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    result = modal_analysis(mbs, n_modes=n_modes, include_controllers=not arguments.classical)
    if arguments.rrd is not None:
        log_modes(result, mbs, arguments.rrd)
    if arguments.json:
        modes = [
            dict(kind=kind, eigenvalue=[value.real, value.imag], f_n_hz=f_n, f_d_hz=f_d, zeta=zeta, backward_error=error)
            for kind, value, f_n, f_d, zeta, error in zip(
                result.kinds,
                result.eigenvalues,
                result.natural_frequencies_hz,
                result.damped_frequencies_hz,
                result.damping_ratios,
                result.backward_errors,
            )
        ]
        print(json.dumps({"modes": modes, "is_stable": result.is_stable}, indent=2))
    else:
        print(result.table())
    return 0


def _build_script(arguments):
    module = load_model(arguments.script)
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    module.build(mbs, **_parse_parameters(module, arguments.param))
    return container, mbs


def _verify(arguments):
    from .verify import verify

    _, mbs = _build_script(arguments)
    t_end = positive_number("--t-end", "T", arguments.t_end)
    step = positive_number("--step", "H", arguments.step)
    run = verify(mbs, t_end, step, rrd=arguments.rrd, entity=arguments.entity, at=arguments.at)
    if arguments.json:
        modes = [
            dict(
                mode=c.mode,
                modal=[c.modal.real, c.modal.imag],
                transient=None if c.identified is None else [c.identified.real, c.identified.imag],
                frequency_error=c.frequency_error,
                damping_error=c.damping_error,
            )
            for c in run.comparisons
        ]
        print(json.dumps({"modes": modes, "period_s": run.period, "rrd": None if arguments.rrd is None else str(arguments.rrd)}, indent=2))
    else:
        print(run.modal.table())
        print()
        print(run.table())
    return 0


def _parser():
    parser = _Parser(prog="exumodal", description="Closed-loop modal analysis of Exudyn models with feedback controllers.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    table1 = commands.add_parser("table1", help="reproduce Table 1 of the reference paper")
    table1.add_argument("--json", action="store_true", help="print machine-readable JSON")
    table1.add_argument("--rrd", default="table1.rrd", metavar="PATH", help="Rerun file of the six transients (default: table1.rrd)")
    table1.set_defaults(run=_table1)

    def script_command(name, help):
        command = commands.add_parser(name, help=help)
        command.add_argument("script", help="a Python file defining build(mbs, **parameters)")
        command.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="a builder parameter (repeatable)")
        command.add_argument("--json", action="store_true", help="print machine-readable JSON")
        return command

    modes = script_command("modes", "print the modal table of a model script")
    modes.add_argument("--n-modes", type=int, metavar="N", help="only the N modes of lowest natural frequency")
    modes.add_argument("--classical", action="store_true", help="mechanics only: leave the controllers out")
    modes.add_argument("--rrd", metavar="PATH", help="write the modes as animations of the 3-D scene to this Rerun file")
    modes.set_defaults(run=_modes)
    check = script_command("verify", "compare the modal table of a model script with its transient")
    check.add_argument("--t-end", type=float, default=10.0, metavar="T", help="duration of the transient [s] (default 10)")
    check.add_argument("--step", type=float, default=5e-4, metavar="H", help="time step [s] (default 5e-4)")
    check.add_argument("--at", choices=["initial", "static"], default="initial", help="operating point of the linearization")
    check.add_argument("--rrd", metavar="PATH", help="write the transient to this Rerun file")
    check.add_argument("--entity", default="model", help="Rerun entity path of the run (default: model)")
    check.set_defaults(run=_verify)
    return parser


def main(argv=None):
    """Run the ``exumodal`` command line; returns the exit code."""
    parser = _parser()
    arguments = parser.parse_args(argv)
    # the output is this program's: keep Exudyn's solver banners out of it
    exu.config.printToConsole = False
    try:
        return arguments.run(arguments)
    except ExumodalError as error:
        print(f"exumodal: error: {error}", file=sys.stderr)
        return 2
    finally:
        exu.config.printToConsole = True


if __name__ == "__main__":
    sys.exit(main())

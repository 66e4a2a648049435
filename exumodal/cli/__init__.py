"""The ``exumodal`` command line.

``exumodal table1`` reproduces the reference's Table 1 (and writes its
transients to a Rerun file); ``exumodal modes SCRIPT`` prints the closed-loop
modal table of a model script; ``exumodal verify SCRIPT`` compares it with a
transient of the same model; ``exumodal sweep SCRIPT`` tracks its modes and
stability over a grid of parameters; ``exumodal frf SCRIPT`` prints its
closed-loop frequency response and its resonance peaks, ``exumodal
sensitivity SCRIPT`` a controller's loop sensitivity, peak, ISO 14839-3 zone
and margins.

Its output is an interface for scripts and CI pipelines: results on stdout
(with ``--json``, JSON only: whatever the model script prints goes to stderr),
errors as one line ``exumodal: error: ...`` on stderr, warnings as one line
``exumodal: Kind: message`` each, and the exit codes of :data:`EXIT_CODES`.
"""

import argparse
import contextlib
import sys
import traceback
import warnings

import exudyn as exu

from .common import EXIT_CODES, Parser, error_message, show_warning
from .frequency import frf_command, sensitivity_command
from .modal import modes_command, table1_command, verify_command
from .sweeping import sweep_command


def _parser():
    codes = "\n".join(f"  {code}  {meaning}" for code, meaning in EXIT_CODES.items())
    parser = Parser(
        prog="exumodal",
        description="Closed-loop modal analysis of Exudyn models with feedback controllers.",
        epilog=f"exit codes:\n{codes}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    common = Parser(add_help=False)
    common.add_argument("--json", action="store_true", help="print machine-readable JSON (only JSON on stdout)")
    common.add_argument("--traceback", action="store_true", help="on an error, print the whole Python traceback")
    rrd_safety = Parser(add_help=False)
    rrd_safety.add_argument("--force", action="store_true", help="replace the --rrd file even if it is not a Rerun file")

    table1 = commands.add_parser("table1", parents=[common, rrd_safety], help="reproduce Table 1 of the reference paper")
    table1.add_argument("--rrd", default="table1.rrd", metavar="PATH", help="Rerun file of the six transients (default: table1.rrd)")
    table1.set_defaults(run=table1_command)

    def script_command(name, help, parents, at, param_help="a builder parameter (repeatable), e.g. kp=40, sensor=tip, gain=nan", rotation_frame=True):
        command = commands.add_parser(name, help=help, parents=[common, *parents])
        command.add_argument("script", help="a Python file defining build(mbs, **parameters)")
        command.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help=param_help)
        command.add_argument(
            "--at",
            choices=["initial", "static", "steady"],
            default=at,
            help="operating point of the linearization: the initial state, the static equilibrium, or the steady state "
            "with the spinning bodies' spin held (default " + ("steady where a body spins, else static" if at is None else at) + ")",
        )
        if rotation_frame:
            command.add_argument(
                "--rotation-frame",
                choices=["spatial", "body"],
                help="the frame of a 3-D rigid body's increments (default: spatial for a body spinning about an axis of symmetry, else body)",
            )
        return command

    modes = script_command("modes", "print the modal table of a model script", [rrd_safety], at="initial")
    modes.add_argument("--n-modes", type=int, metavar="N", help="only the N modes of lowest natural frequency")
    modes.add_argument("--classical", action="store_true", help="mechanics only: leave the controllers out")
    modes.add_argument("--require-stable", action="store_true", help="exit with code 1 if a mode grows (Re lambda > 0)")
    modes.add_argument("--rrd", metavar="PATH", help="write the modes as animations of the 3-D scene to this Rerun file")
    modes.set_defaults(run=modes_command)

    # the transient oscillates about the static equilibrium under the model's loads
    check = script_command("verify", "compare the modal table of a model script with its transient", [rrd_safety], at=None)
    check.add_argument("--t-end", type=float, default=10.0, metavar="T", help="duration of the transient [s] (default 10)")
    check.add_argument("--step", type=float, default=5e-4, metavar="H", help="time step [s] (default 5e-4)")
    check.add_argument("--t-start", type=float, metavar="T", help="identify from this time on [s], after the loads have stopped changing (default: from the first motion)")
    check.add_argument("--channel", action="append", metavar="COORDINATE", help="a coordinate whose velocity is identified, e.g. node1/q0 (repeatable; default all)")
    check.add_argument("--spectral-radius", type=float, default=1.0, metavar="R", help="generalized-alpha spectral radius in [0, 1] (default 1: no numerical damping)")
    check.add_argument(
        "--newton-residual-mode", type=int, choices=[0, 1], default=0, metavar="MODE",
        help="Exudyn's Newton convergence test: 0 on the residual (default), 1 on the increments, with full Newton (very stiff elements: beams)",
    )
    check.add_argument("--newton-tolerance", type=float, metavar="RTOL", help="Exudyn's Newton relative tolerance of the transient (default Exudyn's, 1e-8)")
    check.add_argument("--rrd", metavar="PATH", help="write the transient to this Rerun file")
    check.add_argument("--entity", default="model", help="Rerun entity path of the run (default: model)")
    check.set_defaults(run=verify_command)

    sweeping = script_command(
        "sweep",
        "track the modes and stability of a model script over a grid of parameters",
        [rrd_safety],
        at="initial",
        param_help="a builder parameter (repeatable): NAME=START:STOP:COUNT or a list NAME=[1,2,5] is an axis of the grid, NAME=VALUE the same at every point",
    )
    sweeping.add_argument("--n-modes", type=int, metavar="N", help="per point only the N modes of lowest natural frequency")
    sweeping.add_argument(
        "--boundary-tolerance", type=float, default=1e-6, metavar="RTOL",
        help="bisect each change of stability to this relative tolerance (default 1e-6; 0: no bisection)",
    )
    sweeping.add_argument("--rrd", metavar="PATH", help="write the root locus, Campbell diagram or stability map to this Rerun file")
    sweeping.add_argument("--quiet", action="store_true", help="no progress bar")
    sweeping.set_defaults(run=sweep_command)

    grid = Parser(add_help=False)
    grid.add_argument("--freq", required=True, metavar="START:STOP:COUNT", help="the frequencies [Hz]: COUNT from START to STOP, e.g. 0.1:100:500")
    grid.add_argument("--log", action="store_true", help="space the frequencies in equal ratios (START > 0), not evenly")
    grid.add_argument("--quiet", action="store_true", help="no progress bar")
    response = script_command("frf", "print the closed-loop frequency response of a model script and its resonance peaks", [grid, rrd_safety], at="initial")
    response.add_argument(
        "--input", action="append", required=True, metavar="NAME",
        help="where a unit harmonic force enters: a coordinate label, e.g. node1/q0, or a controller's name (its reference) (repeatable)",
    )
    response.add_argument("--output", action="append", required=True, metavar="COORDINATE", help="a coordinate read, e.g. node1/q0 (repeatable)")
    response.add_argument("--quantity", choices=["displacement", "velocity", "acceleration"], default="displacement", help="what the outputs read (default displacement)")
    response.add_argument("--classical", action="store_true", help="mechanics only: leave the controllers out")
    response.add_argument("--no-peak-modes", action="store_true", help="the peaks without their nearest modes (on a sparse model each peak frequency costs an Arnoldi run)")
    response.add_argument("--rrd", metavar="PATH", help="write the Bode views and the peaks to this Rerun file")
    response.set_defaults(run=frf_command)

    loop = script_command(
        "sensitivity", "print a controller's loop sensitivity: its peak, ISO 14839-3 zone and margins", [grid, rrd_safety], at="initial", rotation_frame=False,
    )
    loop.add_argument("--controller", required=True, metavar="NAME", help="the controller whose loop is broken at its output (its name)")
    loop.add_argument("--rrd", metavar="PATH", help="write |S|, |T|, the Nyquist plot and the margins to this Rerun file")
    loop.set_defaults(run=sensitivity_command)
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
            warnings.showwarning = show_warning
            return arguments.run(arguments, out)
    except Exception as error:  # every error is one line: exumodal's own, and any other with its kind
        if arguments.traceback:
            traceback.print_exception(error, file=sys.stderr)
        print(f"exumodal: error: {error_message(error, getattr(arguments, 'script', None))}", file=sys.stderr)
        return 2
    finally:
        exu.config.printToConsole = True


if __name__ == "__main__":
    sys.exit(main())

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
import ast
import contextlib
import json
import math
import os
import re
import sys
import traceback
import warnings
from pathlib import Path

import exudyn as exu
import numpy as np

from . import identify
from .rerun import log_frequency_response, log_modes, log_sensitivity, log_sweep
from .rerun import streams as rerun_logging
from .checks import nonnegative_number, positive_integer, positive_number
from .controllers import controllers_of
from .eigen import modal_analysis
from .errors import ExumodalError, FailedPointsWarning, InputTypeError, OutputPathError, ParameterError, one_line
from .frequency import frequency_response
from .linearize import STATIC_ADVICE, linearize
from .scripts import build_model, builder_parameters, load_model, script_line
from .sensitivity import sensitivity
from .sweep import default_executor, sweep

#: the exit codes, also in ``exumodal --help``
EXIT_CODES = {
    0: "done",
    1: "a check failed: table1 disagrees with the paper, modes --require-stable found\n"
    "     a growing mode, verify found modal and transient modes that disagree, or\n"
    "     points of a sweep failed (the others are reported)",
    2: "bad input: the arguments, the model script, or a model that Exudyn rejects or\n"
    "     cannot solve (one line on stderr: exumodal: error: ...)",
}
#: the first bytes of a Rerun file (rerun-sdk 0.41 writes RRF2; RRF0 and RRF1 are older versions)
#: a --param range of exumodal sweep: START:STOP:COUNT, COUNT values from START to STOP
_RANGE = re.compile(r"([^:]+):([^:]+):([^:]+)")
#: what verify's agreement asks beside the tolerances
_AGREEMENT = "every mode the transient can show predicted and seen"
#: the tracked modes a sweep's text output shows per point (--json has all)
_SHOWN_MODES = 8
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


def _value(text, pair=None):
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


def _parse_parameters(module, pairs, value=_value, form="NAME=VALUE"):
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
    if rerun_logging.is_replaceable(path):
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
    rows = table1.reproduce(rrd=arguments.rrd, overwrite=arguments.force)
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


def modes_json(result):
    """The JSON document of ``exumodal modes --json``: modes, shapes, coordinate labels, operating point.

    Parameters
    ----------
    result : ModalResult
        The modes, with the operating point they are about.

    Returns
    -------
    dict
        ``labels`` (one per row of the shapes, e.g. ``"node1/q0"``),
        ``operating_point`` (``at``: how it was found, ``"initial"``,
        ``"static"`` or ``"steady"``; ``time`` [s]; ``coordinates``, ``velocities``: the Exudyn
        state in its global ODE2 order, ``first_order``: its ODE1 coordinates;
        ``is_equilibrium``), ``modes`` (per mode: ``kind``,
        ``eigenvalue`` [re, im] [1/s], ``f_n_hz``, ``f_d_hz``, ``zeta``,
        ``backward_error``, ``condition_number``, ``error_bound`` [1/s]
        (null where infinite), ``log_decrement`` (null where infinite: a
        real eigenvalue), ``whirl`` (``"forward"``, ``"backward"`` or ``""``),
        ``controller_participation`` (the controller states' share of the
        mode, as the table's column; null without controller states),
        ``shape``: [re, im] per coordinate), ``band``
        (a sparse solve's disk where every eigenvalue was found: ``center``
        [re, im] and ``radius`` [1/s], ``count``, ``check``; null for the dense
        solver, which finds them all) and ``is_stable``.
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
            log_decrement=decrement if math.isfinite(decrement) else None,
            whirl=whirl,
            controller_participation=share,
            shape=[[entry.real, entry.imag] for entry in shape],
        )
        for kind, value, f_n, f_d, zeta, error, condition, bound, decrement, whirl, share, shape in zip(
            result.kinds,
            result.eigenvalues.tolist(),
            result.natural_frequencies_hz.tolist(),
            result.damped_frequencies_hz.tolist(),
            result.damping_ratios.tolist(),
            result.backward_errors.tolist(),
            result.condition_numbers.tolist(),
            result.error_bounds.tolist(),
            result.log_decrements.tolist(),
            result.whirl,
            [None] * len(result) if result.controller_participation is None else result.controller_participation.tolist(),
            result.shapes.T.tolist(),
        )
    ]
    point = result.operating_point
    operating_point = dict(
        at=point.origin,
        time=point.time,
        coordinates=point.coordinates.tolist(),
        velocities=point.velocities.tolist(),
        first_order=point.first_order.tolist(),
        is_equilibrium=result.is_equilibrium,
    )
    band = result.band
    if band is not None:
        band = dict(center=[band.center.real, band.center.imag], radius=band.radius, count=band.count, check=band.check)
    return dict(labels=[str(label) for label in result.labels], operating_point=operating_point, modes=modes, band=band, is_stable=result.is_stable)


def _modes(arguments, out):
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    if arguments.rrd is not None:
        _check_rrd_target(arguments.rrd, arguments.force)
    _, mbs = _build_script(arguments)
    result = modal_analysis(mbs, n_modes, include_controllers=not arguments.classical, at=arguments.at, rotation_frame=arguments.rotation_frame)
    if arguments.rrd is not None:
        log_modes(result, mbs, arguments.rrd, overwrite=arguments.force)
    if arguments.json:
        _print_json(out, modes_json(result))
    else:
        print(result.table(), file=out)
    if arguments.require_stable and not result.is_stable:
        growing = [number for number, kind in enumerate(result.kinds, start=1) if kind == "unstable"]
        print(f"exumodal: --require-stable: unstable, mode(s) {growing} grow (Re lambda > 0)", file=sys.stderr)
        return 1
    return 0


def _newton_settings(arguments):
    """Exudyn settings of the transient's Newton iteration from --newton-residual-mode and --newton-tolerance (None:
    simulate's defaults)."""
    if arguments.newton_residual_mode == 0 and arguments.newton_tolerance is None:
        return None
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    newton = settings.timeIntegration.newton
    newton.residualMode = arguments.newton_residual_mode
    # simulate's own default is modified Newton; its small increments are no small error (simulate's AccuracyWarning)
    newton.useModifiedNewton = newton.residualMode == 0
    if arguments.newton_tolerance is not None:
        newton.relativeTolerance = positive_number("--newton-tolerance", "RTOL", arguments.newton_tolerance)
    return settings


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
        overwrite=arguments.force,
        entity=arguments.entity,
        at=arguments.at,
        t_start=t_start,
        channels=arguments.channel or None,
        rotation_frame=arguments.rotation_frame,
        spectral_radius=spectral_radius,
        settings=_newton_settings(arguments),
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
        unchecked = len(run.unchecked)
        note = f"; {unchecked} mode{'s' * (unchecked != 1)} not checked (see {'their rows' if unchecked != 1 else 'its row'})" if unchecked else ""
        print(f"agree: {tolerances}{note}" if run.agrees else f"DISAGREEMENT: see the rows (agreement is {tolerances}, {_AGREEMENT})", file=out)
    if not run.agrees:
        print(f"exumodal: verify: modal and transient modes disagree (agreement is {tolerances}, {_AGREEMENT})", file=sys.stderr)
        return 1
    return 0


def _sweep_values(text, pair):
    """A sweep's ``--param`` value: ``START:STOP:COUNT`` is an axis of COUNT evenly spaced values, a list an axis, else fixed."""
    match = _RANGE.fullmatch(text)
    if match is None:
        if ":" in text and all(_is_number(part) for part in text.split(":")):
            raise InputTypeError(f"--param {pair}: a range is START:STOP:COUNT, e.g. kp=0:100:51")
        return _value(text, pair)
    start, stop, count = (_value(part) for part in match.groups())
    if not (_is_number(match[1]) and _is_number(match[2])) or isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InputTypeError(f"--param {pair}: a range is START:STOP:COUNT with numbers START, STOP and a whole COUNT >= 1, e.g. kp=0:100:51")
    return np.linspace(float(start), float(stop), count).tolist()


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def _quiet_worker():
    """A sweep worker of the command line: Exudyn's banners and the builder's prints to stderr, never into the results."""
    exu.config.printToConsole = False
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())


def _json_number(value):
    return None if value is None or not math.isfinite(value) else value


def sweep_json(result, rrd):
    """The JSON document of ``exumodal sweep --json``.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    rrd : str or None
        The Rerun file written.

    Returns
    -------
    dict
        ``axes`` (name -> values), ``points`` (one object per point: ``parameters``,
        ``is_stable`` (null if it failed), ``max_real_part``, ``modes``: per
        tracked mode 1, 2, ... its ``eigenvalue`` [re, im] and ``kind``, null
        where it has none), ``boundaries`` (``along``, ``stable``, ``unstable``
        (parameters), ``value``, ``modes`` (tracked mode numbers going
        unstable, null for a mode without a track), ``eigenvalues`` [re, im],
        ``refined``), ``boundary_tolerance``, ``failures`` (``point`` index
        or null, ``parameters``, ``error``) and ``rrd``.
    """
    kinds = result.kinds
    points = []
    for i, (point, stable, peak) in enumerate(zip(result.points, result.is_stable, result.max_real_parts.tolist())):
        modes = [
            None if kind is None else dict(eigenvalue=[value.real, value.imag], kind=kind)
            for value, kind in zip(result.eigenvalues[i].tolist(), kinds[i])
        ]
        points.append(dict(parameters=point, is_stable=stable, max_real_part=_json_number(peak), modes=modes))
    boundaries = [
        dict(
            along=boundary.axis,
            stable=boundary.stable,
            unstable=boundary.unstable,
            value=boundary.value,
            modes=[None if mode < 0 else mode + 1 for mode in boundary.modes],
            eigenvalues=[[value.real, value.imag] for value in boundary.eigenvalues],
            refined=boundary.refined,
        )
        for boundary in result.boundaries
    ]
    failures = [dict(point=failure.index, parameters=failure.point, error=failure.error) for failure in result.failures]
    axes = {name: list(values) for name, values in result.axes.items()}
    return dict(axes=axes, points=points, boundaries=boundaries, boundary_tolerance=result.boundary_tolerance, failures=failures, rrd=rrd)


def _sweep_table(result):
    """The text output: per point its varying parameters, stability, max Re lambda and the tracked modes' f_n."""
    varying = result.varying
    shown = min(_SHOWN_MODES, result.eigenvalues.shape[1])
    header = f"{'point':>5}  " + "  ".join(f"{name:>12}" for name in varying) + f"  {'stable':>8}  {'max Re lambda':>13}"
    header += "".join(f"  {f'f_n{mode + 1} [Hz]':>11}" for mode in range(shown))
    rows = [header, "-" * len(header)]
    frequencies = result.natural_frequencies_hz
    for i, (point, stable, peak) in enumerate(zip(result.points, result.is_stable, result.max_real_parts)):
        values = "  ".join(f"{point.get(name):>12.6g}" if isinstance(point.get(name), float) else f"{point.get(name)!r:>12}" for name in varying)
        verdict = {True: "yes", False: "NO", None: "failed"}[stable]
        modes = "".join(f"  {value:>11.5g}" if math.isfinite(value) else f"  {'-':>11}" for value in frequencies[i, :shown])
        rows.append(f"{i:>5}  {values}  {verdict:>8}  {peak:>13.5g}{modes}")
    if shown < result.eigenvalues.shape[1]:
        rows.append(f"(f_n of the first {shown} of {result.eigenvalues.shape[1]} tracked modes; --json has all, --n-modes fewer)")
    for boundary in result.boundaries:
        along = f"along {boundary.axis}" if boundary.axis else "along the path"
        where = f"{boundary.axis} = {boundary.value:.8g}" if boundary.axis else ", ".join(f"{name} = {boundary.unstable[name]:.8g}" for name in varying if name in boundary.unstable)
        modes = ", ".join(
            (f"tracked mode {mode + 1}" if mode >= 0 else "a mode without a track")
            + (f" (f_d {value.imag / (2 * math.pi):.5g} Hz)" if value.imag else f" (real lambda {value.real:.3g})")
            for mode, value in zip(boundary.modes, boundary.eigenvalues)
        )
        fixed = ", ".join(f"{name} = {boundary.stable[name]:.6g}" for name in varying if name != boundary.axis and boundary.axis)
        refined = f"to {result.boundary_tolerance:g} (relative)" if boundary.refined else "between grid points (not bisected)"
        rows.append(f"boundary {along}{f' at {fixed}' if fixed else ''}: {where} {refined}; unstable: {modes}")
    if not result.boundaries:
        rows.append("no change of stability")
    return "\n".join(rows)


def _sweep(arguments, out):
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    tolerance = None if arguments.boundary_tolerance == 0 else positive_number("--boundary-tolerance", "RTOL", arguments.boundary_tolerance)
    module = load_model(arguments.script)
    parameters = _parse_parameters(module, arguments.param, value=_sweep_values, form="NAME=VALUE or NAME=START:STOP:COUNT")
    if arguments.rrd is not None:
        _check_rrd_target(arguments.rrd, arguments.force)
    count = math.prod(len(values) for values in parameters.values() if isinstance(values, (list, tuple)))
    executor = default_executor(count, initializer=_quiet_worker)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FailedPointsWarning)  # each failure is listed below
            result = sweep(
                arguments.script,
                parameters,
                n_modes=n_modes,
                at=arguments.at,
                linearize_options=None if arguments.rotation_frame is None else dict(rotation_frame=arguments.rotation_frame),
                executor=executor,
                boundary_tolerance=tolerance,
                progress=False if arguments.quiet else None,
            )
    finally:
        executor.shutdown(cancel_futures=True)
    _report(arguments, out, result, log_sweep, sweep_json, _sweep_table)
    for failure in result.failures:
        print(f"exumodal: sweep: {failure}", file=sys.stderr)
    if result.failures:
        print(f"exumodal: sweep: {len(result.failures)} point(s) failed; the others are reported", file=sys.stderr)
        return 1
    return 0


def _frequencies(arguments):
    """``--freq START:STOP:COUNT`` [Hz]: COUNT frequencies evenly spaced, or in equal ratios with ``--log``."""
    match = _RANGE.fullmatch(arguments.freq)
    if match is None or not (_is_number(match[1]) and _is_number(match[2])) or not match[3].isdigit() or int(match[3]) < 1:
        raise InputTypeError(f"--freq must be START:STOP:COUNT [Hz] with numbers START, STOP and a whole COUNT >= 1, e.g. 0.1:100:500, got {arguments.freq!r}")
    start, stop, count = float(match[1]), float(match[2]), int(match[3])
    if not arguments.log:
        return np.linspace(start, stop, count)
    if not (start > 0 and stop > 0):
        raise ParameterError(f"--freq {arguments.freq} with --log: a logarithmic grid needs START > 0 and STOP > 0 [Hz]")
    return np.geomspace(start, stop, count)


def _complex_json(values):
    """A complex array as nested lists with [re, im] innermost (null where not finite)."""
    pairs = np.stack([values.real, values.imag], axis=-1)
    return np.where(np.isfinite(pairs), pairs, None).tolist()


def frf_json(response, rrd):
    """The JSON document of ``exumodal frf --json``.

    Parameters
    ----------
    response : FrequencyResponse
        The frequency response.
    rrd : str or None
        The Rerun file written.

    Returns
    -------
    dict
        ``frequencies_hz``, ``outputs``, ``inputs``, ``quantity``, ``values``
        (per frequency, per output, per input: [re, im]), ``magnitude``,
        ``phase_deg`` (in (-180, 180]), ``peaks`` (``frequency_hz``,
        ``magnitude``, ``output``, ``input``, ``mode`` (null for a sparse
        system), the nearest mode's ``eigenvalue`` [re, im] [1/s],
        ``natural_frequency_hz`` and ``damping_ratio``) and ``rrd``.
    """
    peaks = [
        dict(frequency_hz=peak.frequency_hz, magnitude=peak.magnitude, output=peak.output, input=peak.input, mode=peak.mode,
             eigenvalue=[peak.eigenvalue.real, peak.eigenvalue.imag], natural_frequency_hz=peak.natural_frequency_hz, damping_ratio=peak.damping_ratio)
        for peak in response.peaks
    ]
    return dict(
        frequencies_hz=response.frequencies_hz.tolist(),
        outputs=list(response.outputs),
        inputs=list(response.inputs),
        quantity=response.quantity,
        values=_complex_json(response.values),
        magnitude=response.magnitude.tolist(),
        phase_deg=response.phase_deg.tolist(),
        peaks=peaks,
        rrd=rrd,
    )


def sensitivity_json(loop, rrd):
    """The JSON document of ``exumodal sensitivity --json``.

    Parameters
    ----------
    loop : LoopSensitivity
        The loop's sensitivity.
    rrd : str or None
        The Rerun file written.

    Returns
    -------
    dict
        ``controller``, ``frequencies_hz``, ``S``, ``T``, ``L`` (per
        frequency a forces x forces matrix of [re, im]; null where not
        finite: L where the plant is infinite), ``max_abs``,
        ``max_frequency_hz``, ``peak_at_grid_edge``, ``stability_margin``,
        ``gain_margin``, ``phase_margin_deg`` (null where infinite: no
        crossing on the frequencies, or several forces),
        ``phase_crossover_hz``, ``gain_crossover_hz`` (null where none),
        ``zone`` (ISO 14839-3), ``closed_loop_stable`` (null for a sparse
        system) and ``rrd``.
    """
    numbers = ("max_abs", "max_frequency_hz", "stability_margin", "gain_margin", "phase_margin_deg", "phase_crossover_hz", "gain_crossover_hz")
    return dict(
        controller=loop.controller,
        frequencies_hz=loop.frequencies_hz.tolist(),
        S=_complex_json(loop.S),
        T=_complex_json(loop.T),
        L=_complex_json(loop.L),
        **{name: _json_number(getattr(loop, name)) for name in numbers},
        peak_at_grid_edge=loop.peak_at_grid_edge,
        zone=loop.zone,
        closed_loop_stable=loop.closed_loop_stable,
        rrd=rrd,
    )


def _frequency_command(arguments, out, analyse, log, document, text):
    """frf and sensitivity: the grid, the model, ``analyse(mbs, hz)``, its Rerun file, then JSON or text."""
    hz = _frequencies(arguments)
    if arguments.rrd is not None:
        _check_rrd_target(arguments.rrd, arguments.force)
    _, mbs = _build_script(arguments)
    _report(arguments, out, analyse(mbs, hz), log, document, text)
    return 0


def _report(arguments, out, result, log, document, text):
    """Write ``result`` to the --rrd file by ``log``, then print ``document(result, rrd)`` (--json) or ``text(result)``."""
    rrd = None
    if arguments.rrd is not None:
        log(result, arguments.rrd, overwrite=arguments.force)
        rrd = None if rerun_logging.disabled() else str(arguments.rrd)
    if arguments.json:
        _print_json(out, document(result, rrd))
    else:
        print(text(result), file=out)
        if rrd is not None:
            print(f"written to {rrd} (replay: rerun {rrd})", file=out)


def _frf(arguments, out):
    def analyse(mbs, hz):
        controllers = {controller.name: controller for controller in controllers_of(mbs)}
        lin = linearize(mbs, at=arguments.at, include_controllers=not arguments.classical, rotation_frame=arguments.rotation_frame)
        inputs = [controllers.get(name, name) for name in arguments.input]  # a controller's name: its reference
        return frequency_response(lin, inputs, arguments.output, hz, quantity=arguments.quantity, peak_modes=not arguments.no_peak_modes,
                                  progress=False if arguments.quiet else None)

    return _frequency_command(arguments, out, analyse, log_frequency_response, frf_json, lambda response: response.table())


def _sensitivity(arguments, out):
    def analyse(mbs, hz):
        return sensitivity(mbs, arguments.controller, hz, at=arguments.at, progress=False if arguments.quiet else None)

    return _frequency_command(arguments, out, analyse, log_sensitivity, sensitivity_json, lambda loop: loop.summary())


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
    modes.set_defaults(run=_modes)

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
    check.set_defaults(run=_verify)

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
    sweeping.set_defaults(run=_sweep)

    grid = _Parser(add_help=False)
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
    response.set_defaults(run=_frf)

    loop = script_command(
        "sensitivity", "print a controller's loop sensitivity: its peak, ISO 14839-3 zone and margins", [grid, rrd_safety], at="initial", rotation_frame=False,
    )
    loop.add_argument("--controller", required=True, metavar="NAME", help="the controller whose loop is broken at its output (its name)")
    loop.add_argument("--rrd", metavar="PATH", help="write |S|, |T|, the Nyquist plot and the margins to this Rerun file")
    loop.set_defaults(run=_sensitivity)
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

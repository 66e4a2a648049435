"""``exumodal sweep``."""

import math
import os
import sys
import warnings

import exudyn as exu
import numpy as np

from ..rerun import log_sweep
from ..checks import positive_integer, positive_number
from ..errors import FailedPointsWarning, InputTypeError
from ..scripts import load_model
from ..sweep import default_executor, sweep
from .common import RANGE, check_rrd_target, is_number, json_number, parameter_value, parse_parameters, report


#: the tracked modes a sweep's text output shows per point (--json has all)
_SHOWN_MODES = 8


def _sweep_values(text, pair):
    """A sweep's ``--param`` value: ``START:STOP:COUNT`` is an axis of COUNT evenly spaced values, a list an axis, else fixed."""
    match = RANGE.fullmatch(text)
    if match is None:
        if ":" in text and all(is_number(part) for part in text.split(":")):
            raise InputTypeError(f"--param {pair}: a range is START:STOP:COUNT, e.g. kp=0:100:51")
        return parameter_value(text, pair)
    start, stop, count = (parameter_value(part) for part in match.groups())
    if not (is_number(match[1]) and is_number(match[2])) or isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InputTypeError(f"--param {pair}: a range is START:STOP:COUNT with numbers START, STOP and a whole COUNT >= 1, e.g. kp=0:100:51")
    return np.linspace(float(start), float(stop), count).tolist()


def _quiet_worker():
    """A sweep worker of the command line: Exudyn's banners and the builder's prints to stderr, never into the results."""
    exu.config.printToConsole = False
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())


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
        points.append(dict(parameters=point, is_stable=stable, max_real_part=json_number(peak), modes=modes))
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


def sweep_command(arguments, out):
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    tolerance = None if arguments.boundary_tolerance == 0 else positive_number("--boundary-tolerance", "RTOL", arguments.boundary_tolerance)
    module = load_model(arguments.script)
    parameters = parse_parameters(module, arguments.param, value=_sweep_values, form="NAME=VALUE or NAME=START:STOP:COUNT")
    if arguments.rrd is not None:
        check_rrd_target(arguments.rrd, arguments.force)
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
    report(arguments, out, result, log_sweep, sweep_json, _sweep_table)
    for failure in result.failures:
        print(f"exumodal: sweep: {failure}", file=sys.stderr)
    if result.failures:
        print(f"exumodal: sweep: {len(result.failures)} point(s) failed; the others are reported", file=sys.stderr)
        return 1
    return 0

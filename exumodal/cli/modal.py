"""``exumodal table1``, ``exumodal modes`` and ``exumodal verify``."""

import math
import sys

import exudyn as exu

from ..rerun import log_modes
from ..rerun import streams as rerun_logging
from ..checks import nonnegative_number, positive_integer, positive_number
from ..eigen import modal_analysis
from ..errors import ParameterError
from .common import build_script, check_rrd_target, print_json


#: what verify's agreement asks beside the tolerances
_AGREEMENT = "every mode the transient can show predicted and seen"


def table1_command(arguments, out):
    from .. import table1  # the reference's data: only needed here

    check_rrd_target(arguments.rrd, arguments.force)
    rows = table1.reproduce(rrd=arguments.rrd, overwrite=arguments.force)
    agree = all(row["agree"] for row in rows)
    if arguments.json:
        rrd = None if rerun_logging.disabled() else str(arguments.rrd)
        print_json(out, {"scenarios": rows, "agree": agree, "rrd": rrd})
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


def modes_command(arguments, out):
    n_modes = None if arguments.n_modes is None else positive_integer("--n-modes", "N", arguments.n_modes)
    if arguments.rrd is not None:
        check_rrd_target(arguments.rrd, arguments.force)
    _, mbs = build_script(arguments)
    result = modal_analysis(mbs, n_modes, include_controllers=not arguments.classical, at=arguments.at, rotation_frame=arguments.rotation_frame)
    if arguments.rrd is not None:
        log_modes(result, mbs, arguments.rrd, overwrite=arguments.force)
    if arguments.json:
        print_json(out, modes_json(result))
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


def verify_command(arguments, out):
    from ..verify import DAMPING_TOLERANCE, FREQUENCY_TOLERANCE, verify  # (exumodal.verify is the function)

    t_end = positive_number("--t-end", "T", arguments.t_end)
    step = positive_number("--step", "H", arguments.step)
    spectral_radius = nonnegative_number("--spectral-radius", "R", arguments.spectral_radius)
    if spectral_radius > 1.0:
        raise ParameterError(f"--spectral-radius: R must be in [0, 1], got {spectral_radius}")
    t_start = arguments.t_start
    if t_start is not None and not 0.0 <= nonnegative_number("--t-start", "T", t_start) < t_end:
        raise ParameterError(f"--t-start: T must be in [0, --t-end={t_end}), got {t_start}")
    _, mbs = build_script(arguments)
    if arguments.rrd is not None:
        check_rrd_target(arguments.rrd, arguments.force)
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
        print_json(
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

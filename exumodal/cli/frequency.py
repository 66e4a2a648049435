"""``exumodal frf`` and ``exumodal sensitivity``."""

import numpy as np

from ..rerun import log_frequency_response, log_sensitivity
from ..controllers import controllers_of
from ..errors import InputTypeError, ParameterError
from ..frequency import frequency_response
from ..linearize import linearize
from ..sensitivity import sensitivity
from .common import RANGE, build_script, check_rrd_target, is_number, json_number, report


def _frequencies(arguments):
    """``--freq START:STOP:COUNT`` [Hz]: COUNT frequencies evenly spaced, or in equal ratios with ``--log``."""
    match = RANGE.fullmatch(arguments.freq)
    if match is None or not (is_number(match[1]) and is_number(match[2])) or not match[3].isdigit() or int(match[3]) < 1:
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
        **{name: json_number(getattr(loop, name)) for name in numbers},
        peak_at_grid_edge=loop.peak_at_grid_edge,
        zone=loop.zone,
        closed_loop_stable=loop.closed_loop_stable,
        rrd=rrd,
    )


def _frequency_command(arguments, out, analyse, log, document, text):
    """frf and sensitivity: the grid, the model, ``analyse(mbs, hz)``, its Rerun file, then JSON or text."""
    hz = _frequencies(arguments)
    if arguments.rrd is not None:
        check_rrd_target(arguments.rrd, arguments.force)
    _, mbs = build_script(arguments)
    report(arguments, out, analyse(mbs, hz), log, document, text)
    return 0


def frf_command(arguments, out):
    def analyse(mbs, hz):
        controllers = {controller.name: controller for controller in controllers_of(mbs)}
        lin = linearize(mbs, at=arguments.at, include_controllers=not arguments.classical, rotation_frame=arguments.rotation_frame)
        inputs = [controllers.get(name, name) for name in arguments.input]  # a controller's name: its reference
        return frequency_response(lin, inputs, arguments.output, hz, quantity=arguments.quantity, peak_modes=not arguments.no_peak_modes,
                                  progress=False if arguments.quiet else None)

    return _frequency_command(arguments, out, analyse, log_frequency_response, frf_json, lambda response: response.table())


def sensitivity_command(arguments, out):
    def analyse(mbs, hz):
        return sensitivity(mbs, arguments.controller, hz, at=arguments.at, progress=False if arguments.quiet else None)

    return _frequency_command(arguments, out, analyse, log_sensitivity, sensitivity_json, lambda loop: loop.summary())

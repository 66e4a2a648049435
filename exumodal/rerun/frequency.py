"""A frequency response and a loop's sensitivity in Rerun: Bode views against frequency, peaks with their modes, Nyquist.

The frequencies are a sequence timeline (:func:`.streams.scaled_timeline`:
``frequency [Hz] x 100`` reads 250 at 2.5 Hz), so that the views' x axes
read in frequency; Rerun's axes are linear, a logarithmic grid is drawn on
a linear one.

=====================================  ==========================================================
``<entity>/magnitude_db``              20 log10 |value| per output-input pair ("output <- input")
``<entity>/magnitude_db/peaks/<k>``    the resonance peaks of pair k, markers named with their modes
``<entity>/phase_deg``                 the phase [deg] per pair, unwrapped along the frequencies
``<entity>/peaks``                     the peaks with their modes (markdown)
``<loop>/gain_db``                     |S| and |T| in dB (their largest singular values for several
                                       forces), the ISO 14839-3 zone limits, the peak of |S|
``<loop>/phase_deg``                   arg L [deg], unwrapped (one force)
``<loop>/nyquist``                     L(i w) and its mirror, -1, the unit circle and the circle of
                                       radius 1 / max|S| about -1 (one force), in Rerun's y-down
                                       2-D space at (Re, -Im): +Im up
``<loop>/margins``                     the peak, its zone, the margins and their crossovers (markdown)
=====================================  ==========================================================
"""

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..errors import InputTypeError
from .names import path_part
from .streams import entity_path, scaled_timeline, write_views
from .sweeps import PALETTE, complex_plane

#: the timeline of the frequencies, before its scale factor
FREQUENCY = "frequency [Hz]"
#: the colour of the zone limits, the unit circle and a curve's mirror
GREY = (150, 150, 150)


def _decibels(magnitude):
    """20 log10 |x|; nan where |x| = 0 (a gap in the plot) or is infinite."""
    magnitude = np.asarray(magnitude, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where((magnitude > 0) & np.isfinite(magnitude), 20 * np.log10(np.where(magnitude > 0, magnitude, 1.0)), np.nan)


def _unwrapped_degrees(values):
    """The phase of complex values [deg], unwrapped along the first axis (nan where a value is not finite)."""
    finite = np.isfinite(values)
    phase = np.unwrap(np.angle(np.where(finite, values, 1.0)), axis=0)
    return np.where(finite, np.degrees(phase), np.nan)


def _whole_axis(positions):
    """A time series' x axis over all the frequencies (the viewer's default is a window about its time cursor)."""
    first, last = int(np.min(positions)), int(np.max(positions))
    return rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seq=first), end=rrb.TimeRangeBoundary.absolute(seq=last)))


def _series(stream, path, names, index, values, colors, points=False):
    """Named, coloured series (one column each) of ``values`` (rows: the index's positions), as lines or markers."""
    names, colors = list(names), [tuple(color) for color in colors]
    kind = rr.SeriesPoints(names=names, colors=colors, marker_sizes=[6.0] * len(names)) if points else rr.SeriesLines(names=names, colors=colors)
    stream.log(path, kind, static=True)
    stream.send_columns(path, indexes=[index], columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float).reshape(len(values), -1)))


def _pairs(response):
    return [(j, k, f"{output} <- {input_}") for j, output in enumerate(response.outputs) for k, input_ in enumerate(response.inputs)]


def _peak_text(response):
    lines = [f"### {response.quantity} per unit input: the resonance peaks", "", "| output <- input | f [Hz] | magnitude | mode | f_n [Hz] | zeta |", "|---|---|---|---|---|---|"]
    for peak in response.peaks:
        lines.append(f"| {peak.output} <- {peak.input} | {peak.frequency_hz:.5g} | {peak.magnitude:.4g} | {peak.mode_label} | {peak.natural_frequency_hz:.5g} | {peak.damping_ratio:.3g} |")
    if not response.peaks:
        lines.append("| (no peak inside the frequencies) | | | | | |")
    return "\n".join(lines)


def log_frequency_response_views(stream, response, entity):
    """Log a frequency response into ``stream`` under ``entity``; return its layout and timeline (see :func:`log_frequency_response`)."""
    timeline, positions, scale = scaled_timeline(FREQUENCY, response.frequencies_hz)
    index = rr.TimeColumn(timeline, sequence=positions)
    pairs = _pairs(response)
    names = [name for _, _, name in pairs]
    colors = [PALETTE[i % len(PALETTE)] for i in range(len(pairs))]
    _series(stream, f"{entity}/magnitude_db", names, index, np.column_stack([_decibels(response.magnitude[:, j, k]) for j, k, _ in pairs]), colors)
    _series(stream, f"{entity}/phase_deg", names, index, np.column_stack([_unwrapped_degrees(response.values[:, j, k]) for j, k, _ in pairs]), colors)
    for number, (j, k, name) in enumerate(pairs):  # a pair's peaks in its colour, named with their modes
        peaks = [peak for peak in response.peaks if (peak.output, peak.input) == (response.outputs[j], response.inputs[k])]
        if peaks:
            modes = ", ".join(f"{peak.frequency_hz:.4g} Hz" + {"-": "", "nearest": ": nearest mode"}.get(peak.mode_label, f": mode {peak.mode}") for peak in peaks)
            at = rr.TimeColumn(timeline, sequence=[int(round(peak.frequency_hz * scale)) for peak in peaks])
            _series(stream, f"{entity}/magnitude_db/peaks/{number}", [f"peaks of {name} ({modes})"], at, _decibels([peak.magnitude for peak in peaks]),
                    [colors[number]], points=True)
    stream.log(f"{entity}/peaks", rr.TextDocument(_peak_text(response), media_type=rr.MediaType.MARKDOWN), static=True)
    unit = {"displacement": "", "velocity": " (velocity)", "acceleration": " (acceleration)"}[response.quantity]
    axis = _whole_axis(positions)
    layout = rrb.Horizontal(
        rrb.Vertical(
            rrb.TimeSeriesView(origin=f"/{entity}/magnitude_db", name=f"{entity}: magnitude{unit} per unit input [dB] along {timeline}", axis_x=axis),
            rrb.TimeSeriesView(origin=f"/{entity}/phase_deg", name=f"{entity}: phase [deg] (unwrapped) along {timeline}", axis_x=axis),
        ),
        rrb.TextDocumentView(origin=f"/{entity}/peaks", name=f"{entity}: peaks and their modes"),
        column_shares=[5, 3],
        name=entity,
    )
    return layout, timeline


def _margin_text(loop):
    title, *lines = loop.summary().splitlines()
    return "\n".join([f"### {title}", "", *(f"- {line}" for line in lines)])


def _nyquist(stream, path, loop):
    """L's curve and its mirror, -1, the unit circle and the margin circle; returns the visual bounds."""
    L = loop.L[:, 0, 0]
    finite = np.isfinite(L)
    runs = [run for run in np.split(np.flatnonzero(finite), np.flatnonzero(np.diff(np.flatnonzero(finite)) > 1) + 1) if len(run) > 1]
    stream.log(f"{path}/L", rr.LineStrips2D([complex_plane(L[run]) for run in runs], colors=[PALETTE[0]], labels=["L(i w)"], show_labels=False), static=True)
    stream.log(f"{path}/mirror", rr.LineStrips2D([complex_plane(np.conj(L[run])) for run in runs], colors=[GREY]), static=True)
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 121))
    stream.log(f"{path}/unit_circle", rr.LineStrips2D([complex_plane(circle)], colors=[GREY]), static=True)
    stream.log(f"{path}/margin_circle", rr.LineStrips2D([complex_plane(-1 + loop.stability_margin * circle)], colors=[PALETTE[3]]), static=True)
    stream.log(f"{path}/minus_one", rr.Points2D([[-1.0, 0.0]], radii=[0.03], colors=[PALETTE[3]], labels=["-1"]), static=True)
    return rrb.VisualBounds2D(x_range=(-2.5, 1.5), y_range=(-2.0, 2.0))


def log_sensitivity_views(stream, loop, entity):
    """Log a loop's sensitivity into ``stream`` under ``entity``; return its layout and timeline (see :func:`log_sensitivity`)."""
    timeline, positions, scale = scaled_timeline(FREQUENCY, loop.frequencies_hz)
    index = rr.TimeColumn(timeline, sequence=positions)
    largest = lambda values: np.linalg.norm(values, 2, axis=(1, 2))  # noqa: E731 (the largest singular values)
    several = loop.S.shape[1] > 1
    _series(stream, f"{entity}/gain_db", ["sigma_max S" if several else "|S|", "sigma_max T" if several else "|T|"], index,
            np.column_stack([_decibels(largest(loop.S)), _decibels(largest(loop.T))]), [PALETTE[3], PALETTE[0]])
    limits = [f"ISO 14839-3 zone {zone} up to {_decibels(limit):.1f} dB" for limit, zone in ((3.0, "A"), (4.0, "B"), (5.0, "C"))]
    _series(stream, f"{entity}/gain_db/zones", limits, index, np.tile(_decibels([3.0, 4.0, 5.0]), (len(positions), 1)), [GREY] * 3)
    _series(stream, f"{entity}/gain_db/peak", [f"max|S| {_decibels(loop.max_abs):.2f} dB at {loop.max_frequency_hz:.4g} Hz, zone {loop.zone}"],
            rr.TimeColumn(timeline, sequence=[int(round(loop.max_frequency_hz * scale))]), [_decibels(loop.max_abs)], [PALETTE[3]], points=True)
    stream.log(f"{entity}/margins", rr.TextDocument(_margin_text(loop), media_type=rr.MediaType.MARKDOWN), static=True)
    axis = _whole_axis(positions)
    plots = [rrb.TimeSeriesView(origin=f"/{entity}/gain_db", name=f"{entity}: |S| and |T| [dB] along {timeline}", axis_x=axis)]
    if not several:
        _series(stream, f"{entity}/phase_deg", ["arg L"], index, _unwrapped_degrees(loop.L[:, 0, 0]), [PALETTE[0]])
        plots.append(rrb.TimeSeriesView(origin=f"/{entity}/phase_deg", name=f"{entity}: phase of L [deg] (unwrapped)", axis_x=axis))
        bounds = _nyquist(stream, f"{entity}/nyquist", loop)
        side = [rrb.Spatial2DView(origin=f"/{entity}/nyquist", name=f"{entity}: Nyquist, L(i w) (Re, Im), -1 and the circle 1 / max|S| about it",
                                  visual_bounds=bounds)]
    else:
        side = []
    side.append(rrb.TextDocumentView(origin=f"/{entity}/margins", name=f"{entity}: peak, zone and margins"))
    return rrb.Horizontal(rrb.Vertical(*plots), rrb.Vertical(*side, row_shares=[3, 2][: len(side)]), column_shares=[3, 2], name=entity), timeline


def log_frequency_response(response, rrd_or_stream, *, entity="frequency_response", overwrite=False):
    """Write a frequency response to a Rerun file or stream: Bode views (magnitude in dB, phase) and the peaks with their modes.

    Parameters
    ----------
    response : FrequencyResponse
        From :func:`exumodal.frequency_response`.
    rrd_or_stream : str, os.PathLike or rerun.RecordingStream
        A file to write (complete when the function returns) or a stream to
        log into (the caller closes it); each call adds a tab to the
        stream's default blueprint.
    entity : str, optional
        Entity path, default ``"frequency_response"``.
    overwrite : bool, optional
        Replace a file path that is a file other than a Rerun file; default
        False: refused with an :class:`~exumodal.OutputPathError`.
    """
    from ..frequency import FrequencyResponse

    owner = "log_frequency_response"
    if not isinstance(response, FrequencyResponse):
        raise InputTypeError(f"{owner}: response must be an exumodal.FrequencyResponse, got {type(response).__name__}")
    entity = entity_path(owner, "entity", entity)
    write_views(owner, rrd_or_stream, overwrite, lambda stream: log_frequency_response_views(stream, response, entity))


def log_sensitivity(loop, rrd_or_stream, *, entity=None, overwrite=False):
    """Write a loop's sensitivity to a Rerun file or stream: |S| and |T| with the ISO zones, arg L, Nyquist, margins.

    Parameters
    ----------
    loop : LoopSensitivity
        From :func:`exumodal.sensitivity`.
    rrd_or_stream : str, os.PathLike or rerun.RecordingStream
        As for :func:`log_frequency_response`.
    entity : str, optional
        Entity path, default ``"sensitivity/<controller>"``.
    overwrite : bool, optional
        As for :func:`log_frequency_response`.
    """
    from ..sensitivity import LoopSensitivity

    owner = "log_sensitivity"
    if not isinstance(loop, LoopSensitivity):
        raise InputTypeError(f"{owner}: loop must be an exumodal.LoopSensitivity, got {type(loop).__name__}")
    entity = entity_path(owner, "entity", f"sensitivity/{path_part(loop.controller)}" if entity is None else entity)
    write_views(owner, rrd_or_stream, overwrite, lambda stream: log_sensitivity_views(stream, loop, entity))

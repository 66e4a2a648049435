"""A parameter sweep in Rerun: root locus, Campbell diagram, stability map, and each point's modes.

The sweep's points are a sequence timeline: for a sweep over one parameter
the parameter itself, so that the Campbell diagram's x axis reads in it
(times a power of ten where its values are not whole, which the timeline's
name says: ``kd x 100``), else ``point`` (the index in
``SweepResult.points``). Scrubbing it moves the poles and shows the point's
parameters and modal table.

=================================  ==========================================================
``<entity>/root_locus/loci``       per tracked mode a line through its eigenvalues and their
                                   conjugates (static), the points coloured by their position
                                   in the sweep (dark blue first, yellow last)
``<entity>/root_locus/poles``      the point's poles on the timeline, labelled by tracked mode
``<entity>/campbell/frequency``    f_n [Hz] per tracked mode along the sweep (not for a 2-D grid), named
                                   with its whirl (forward/backward) where a body spins
``<entity>/campbell/damping``      zeta per tracked mode along the sweep (not for a 2-D grid)
``<entity>/stability_map/...``     a 2-D grid only: max Re lambda per cell (blue stable, red
                                   unstable, darker further from the boundary, grey failed), the
                                   bisected boundaries and the current cell
``<entity>/point``                 the point's parameters and modes (markdown) on the timeline
=================================  ==========================================================

The root locus is drawn in Rerun's 2-D space, whose y axis points down, at
(Re lambda, -Im lambda) (:func:`complex_plane`): so that +Im is up on the screen.
"""

import numbers

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..errors import InputTypeError
from .modes import _modes as mode_numbers
from .streams import entity_path, scaled_timeline, write_views

#: the first and last colour of the sweep's points (dark blue to yellow), and the tracks' colours
FIRST, LAST = np.array([40, 30, 120]), np.array([250, 220, 40])
PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
STABLE_COLOURS, UNSTABLE_COLOURS, FAILED_COLOUR = ((200, 220, 245), (20, 60, 150)), ((250, 205, 200), (170, 20, 20)), (150, 150, 150)


def timeline_of(result):
    """The sweep's timeline, its name and each point's value on it.

    A one-parameter grid's plots read in its parameter
    (:func:`~exumodal.rerun.streams.scaled_timeline`: ``kd x 100``). Else
    ``point``: the index in ``SweepResult.points``.
    """
    ((name, values),) = result.axes.items() if len(result.axes) == 1 else (("point", ()),)
    if name == "point" or not all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in values):
        return "point", np.arange(len(result))
    label, positions, _ = scaled_timeline(name, values)
    return label, positions


def _ramp(fractions, ends):
    start, end = (np.asarray(colour, dtype=float) for colour in ends)
    return np.round(start + np.clip(fractions, 0.0, 1.0)[:, None] * (end - start)).astype(np.uint8)


def _describe(point):
    return ", ".join(f"{name} = {value:.6g}" if isinstance(value, float) else f"{name} = {value!r}" for name, value in point.items())


def _segments(values, row_length):
    """The runs of consecutive finite entries of a track, not across the rows of a grid: [indices]."""
    finite = np.flatnonzero(np.isfinite(values))
    breaks = (np.diff(finite) > 1) | (finite[1:] // row_length != finite[:-1] // row_length)
    return [run for run in np.split(finite, np.flatnonzero(breaks) + 1) if len(run)]


def complex_plane(values):
    """The 2-D positions of eigenvalues in the root locus: (Re, -Im), +Im up in Rerun's y-down 2-D space."""
    values = np.asarray(values)
    return np.column_stack([values.real, -values.imag])


def _conjugates(values):
    """The positions of eigenvalues and of their conjugates."""
    return np.vstack([complex_plane(values), complex_plane(np.conj(values))])


def _bounds(values):
    """Visual bounds around the eigenvalues, their conjugates and the imaginary axis, with a margin."""
    right, left = max(float(np.max(values.real)), 0.0), min(float(np.min(values.real)), 0.0)
    height = float(np.max(np.abs(values.imag)))
    width = right - left
    height = height or max(width, 1.0) / 4
    margin = 0.08 * max(width, 2 * height)
    return (left - margin, right + margin), (-height - margin, height + margin)


def _log_root_locus(stream, entity, result, timeline, positions, modes):
    """The loci, the points and the axes (static), the poles of each point on the timeline; returns the visual bounds."""
    shown = np.isin(np.arange(result.eigenvalues.shape[1]), modes)
    eigenvalues = np.where(shown[None, :], result.eigenvalues, np.nan)
    row_length = result.shape[-1] if result.axes else len(result)
    strips, colours = [], []
    for mode in range(eigenvalues.shape[1]):
        for run in _segments(eigenvalues[:, mode], row_length):
            strips += [complex_plane(eigenvalues[run, mode]), complex_plane(np.conj(eigenvalues[run, mode]))]
            colours += [PALETTE[mode % len(PALETTE)]] * 2
    if strips:
        stream.log(f"{entity}/root_locus/loci", rr.LineStrips2D(strips, colors=colours, radii=rr.Radius.ui_points(1.5)), static=True)
    rows, modes = np.nonzero(np.isfinite(eigenvalues))
    if not rows.size:
        return None
    values = eigenvalues[rows, modes]
    fraction = np.tile(rows / max(len(result) - 1, 1), 2)
    stream.log(f"{entity}/root_locus/points", rr.Points2D(_conjugates(values), colors=_ramp(fraction, (FIRST, LAST)), radii=rr.Radius.ui_points(2.5)), static=True)
    (left, right), (bottom, top) = bounds = _bounds(values)
    axes = [[[left, 0.0], [right, 0.0]], [[0.0, bottom], [0.0, top]]]  # Re, and Im: the stability boundary
    stream.log(f"{entity}/root_locus/axes", rr.LineStrips2D(axes, colors=[(120, 120, 120), (230, 60, 60)], radii=rr.Radius.ui_points(1.0)), static=True)
    for i in range(len(result)):
        present = np.flatnonzero(np.isfinite(eigenvalues[i]))
        if not present.size:
            continue
        stream.set_time(timeline, sequence=positions[i])
        colours = [PALETTE[mode % len(PALETTE)] for mode in present]
        labels = [f"mode {mode + 1}" for mode in present] + [""] * len(present)  # labels on the upper poles only
        stream.log(f"{entity}/root_locus/poles", rr.Points2D(_conjugates(eigenvalues[i, present]), colors=colours * 2, labels=labels, radii=rr.Radius.ui_points(6.0)))
    stream.reset_time()
    return bounds


def _log_campbell(stream, entity, result, timeline, positions, modes):
    whirl = result.whirl
    names = []
    for mode in modes:  # a rotor's forward and backward whirl told apart (a mode may change its whirl along the sweep)
        senses = [sense for sense in dict.fromkeys(whirl[:, mode]) if sense]
        names.append(f"mode {mode + 1}" + (f" {'/'.join(senses)}" if senses else ""))
    index = rr.TimeColumn(timeline, sequence=positions)
    for group, values in (("frequency", result.natural_frequencies_hz), ("damping", result.damping_ratios)):
        stream.log(f"{entity}/campbell/{group}", rr.SeriesLines(names=names, colors=[PALETTE[m % len(PALETTE)] for m in modes]), static=True)
        stream.send_columns(f"{entity}/campbell/{group}", indexes=[index], columns=rr.Scalars.columns(scalars=values[:, modes]))


def _fractional_index(values, value):
    """Where ``value`` lies between the grid's values, as a fractional index."""
    for k in range(len(values) - 1):
        low, high = values[k], values[k + 1]
        if min(low, high) <= value <= max(low, high) and low != high:
            return k + (value - low) / (high - low)
    return float(values.index(value))


def _log_stability_map(stream, entity, result, timeline):
    """Cells: x along the first axis, y along the second (upwards: row 0 is its last value)."""
    (first, xs), (second, ys) = result.axes.items()
    peaks = result.max_real_parts.reshape(result.shape)  # (x, y)
    scale_stable = max(float(np.nanmax(-peaks, initial=0.0)), 1e-300)
    scale_unstable = max(float(np.nanmax(peaks, initial=0.0)), 1e-300)
    image = np.empty((len(ys), len(xs), 3), dtype=np.uint8)
    stable = np.array([s is True for s in result.is_stable]).reshape(result.shape)
    failed = np.array([s is None for s in result.is_stable]).reshape(result.shape)
    for x in range(len(xs)):
        column = peaks[x]
        row = np.where(stable[x][:, None], _ramp(np.nan_to_num(-column / scale_stable), STABLE_COLOURS), _ramp(np.nan_to_num(column / scale_unstable), UNSTABLE_COLOURS))
        row[failed[x]] = FAILED_COLOUR
        image[::-1, x] = row
    path = f"{entity}/stability_map"
    stream.log(f"{path}/max_real_part", rr.Image(image, color_model="RGB", magnification_filter="Nearest"), static=True)
    corners = [(0.0, len(ys)), (len(xs), len(ys)), (0.0, 0.0)]
    texts = [f"{first} = {xs[0]:.4g}, {second} = {ys[0]:.4g}", f"{first} = {xs[-1]:.4g}", f"{second} = {ys[-1]:.4g}"]
    stream.log(f"{path}/corners", rr.Points2D(corners, labels=texts, radii=rr.Radius.ui_points(2.0), colors=[(0, 0, 0)]), static=True)
    points = []
    for boundary in result.boundaries:
        x = _fractional_index(xs, boundary.value) if boundary.axis == first else xs.index(boundary.stable[first])
        y = _fractional_index(ys, boundary.value) if boundary.axis == second else ys.index(boundary.stable[second])
        points.append((x + 0.5, len(ys) - 0.5 - y))
    if points:
        stream.log(f"{path}/boundaries", rr.Points2D(points, colors=[(255, 255, 255)], radii=rr.Radius.ui_points(3.0)), static=True)
    for i in range(len(result)):
        x, y = np.unravel_index(i, result.shape)
        stream.set_time(timeline, sequence=i)
        stream.log(f"{path}/current", rr.Points2D([(x + 0.5, len(ys) - 0.5 - y)], colors=[(255, 200, 0)], radii=rr.Radius.ui_points(6.0)))
    stream.reset_time()


def _point_text(result, i):
    lines = [f"**point {i}**: {_describe(result.points[i])}", ""]
    modal = result.results[i]
    if modal is None:
        failure = next(f for f in result.failures if f.index == i)
        return "\n".join(lines + [f"failed: {failure.error}"])
    rotor = any(modal.whirl)  # a spinning body: log decrement and whirl, as rotor engineers read them
    lines += [
        "| tracked mode | kind | f_n [Hz] | zeta | Re lambda [1/s] | Im lambda [1/s] |" + (" log dec | whirl |" if rotor else ""),
        "|---:|---|---:|---:|---:|---:|" + ("---:|---|" if rotor else ""),
    ]
    decrements = modal.log_decrements
    for mode in np.flatnonzero(result.order[i] >= 0):
        k = result.order[i, mode]
        value = modal.eigenvalues[k]
        lines.append(
            f"| {mode + 1} | {modal.kinds[k]} | {modal.natural_frequencies_hz[k]:.6g} | {modal.shown_damping_ratios[k]:.4g} | {value.real:.6g} | {value.imag:.6g} |"
            + (f" {decrements[k]:.4g} | {modal.whirl[k]} |" if rotor else "")
        )
    lines += ["", "stable" if modal.is_stable else "**UNSTABLE**"]
    return "\n".join(lines)


def _boundary_text(result):
    if not result.boundaries:
        return "no change of stability"
    varying = result.varying
    lines = ["| along | stable end | unstable end | tracked modes going unstable (f_d) |", "|---|---|---|---|"]
    for boundary in result.boundaries:
        ends = [_describe({name: end[name] for name in varying if name in end}) for end in (boundary.stable, boundary.unstable)]
        modes = ", ".join(f"{m + 1} ({v.imag / (2 * np.pi):.4g} Hz)" if m >= 0 else "a new mode" for m, v in zip(boundary.modes, boundary.eigenvalues))
        lines.append(f"| {boundary.axis or 'the path'} | {ends[0]} | {ends[1]} | {modes} |")
    return "\n".join(lines)


def log_sweep_views(stream, result, entity, modes):
    """Log a sweep into ``stream`` under ``entity`` and return its layout (a blueprint container); see :func:`log_sweep`."""
    timeline, positions = timeline_of(result)
    bounds = _log_root_locus(stream, entity, result, timeline, positions, modes)
    visual = None if bounds is None else rrb.VisualBounds2D(x_range=bounds[0], y_range=bounds[1])
    views = [rrb.Spatial2DView(origin=f"/{entity}/root_locus", name=f"{entity}: root locus (Re, Im lambda [1/s])", visual_bounds=visual)]
    if len(result.axes) == 2:
        _log_stability_map(stream, entity, result, timeline)
        views.append(rrb.Spatial2DView(origin=f"/{entity}/stability_map", name=f"{entity}: stability map (max Re lambda), boundaries"))
    else:
        _log_campbell(stream, entity, result, timeline, positions, modes)
        views += [
            rrb.TimeSeriesView(origin=f"/{entity}/campbell/frequency", name=f"{entity}: natural frequency f_n [Hz] along {timeline}"),
            rrb.TimeSeriesView(origin=f"/{entity}/campbell/damping", name=f"{entity}: damping ratio zeta along {timeline}"),
        ]
    for i in range(len(result)):
        stream.set_time(timeline, sequence=positions[i])
        stream.log(f"{entity}/point", rr.TextDocument(_point_text(result, i), media_type=rr.MediaType.MARKDOWN))
    stream.reset_time()
    stream.log(f"{entity}/boundaries", rr.TextDocument(_boundary_text(result), media_type=rr.MediaType.MARKDOWN), static=True)
    texts = rrb.Vertical(
        rrb.TextDocumentView(origin=f"/{entity}/point", name=f"{entity}: the point"),
        rrb.TextDocumentView(origin=f"/{entity}/boundaries", name=f"{entity}: stability boundaries"),
        row_shares=[3, 1],
    )
    return rrb.Horizontal(rrb.Vertical(*views), texts, column_shares=[3, 2], name=entity), timeline


def log_sweep(result, rrd_or_stream, *, entity="sweep", modes=None, overwrite=False):
    """Write a parameter sweep to a Rerun file or stream: root locus, Campbell diagram or stability map, each point's modes.

    Parameters
    ----------
    result : SweepResult
        The sweep (``exumodal.sweep(...)``).
    rrd_or_stream : str, os.PathLike or rerun.RecordingStream
        A file to write (complete when the function returns) or a stream to
        log into (the caller closes it); each sweep adds a tab to the
        stream's default blueprint.
    entity : str, optional
        Entity path of the sweep, default ``"sweep"``.
    modes : sequence of int, optional
        The tracked modes (1 = ``result.eigenvalues[:, 0]``) drawn in the
        root locus and the Campbell diagram; default all. Each point's table
        lists all.
    overwrite : bool, optional
        Replace a file path that is a file other than a Rerun file; default
        False: refused with an :class:`~exumodal.OutputPathError`.
    """
    from ..sweep import SweepResult  # (the sweep module imports exumodal's solvers; this one only draws)

    owner = "log_sweep"
    if not isinstance(result, SweepResult):
        raise InputTypeError(f"{owner}: result must be an exumodal.SweepResult, got {type(result).__name__}")
    entity = entity_path(owner, "entity", entity)
    modes = [number - 1 for number in mode_numbers(owner, modes, result.eigenvalues.shape[1])]  # checked as log_modes checks them
    write_views(owner, rrd_or_stream, overwrite, lambda stream: log_sweep_views(stream, result, entity, modes))

"""Animated mode shapes: the 3-D scene displaced by Re(phi e^{i theta}) on the ``mode_phase`` timeline.

Each mode is a loop over theta = 0 ... 355 degrees of the scene at the
coordinates q0 + a Re(phi e^{i theta}), evaluated by Exudyn (so rotation
coordinates turn the bodies by small rotations, and a complex shape, a
damped or non-collocated mode, shows each coordinate's phase lag), over the
undeformed scene as a grey ghost (static: shown on every timeline). The amplitude a makes the largest
displacement of any point or body vertex :data:`FRACTION` of the scene's
size.
"""

import numbers

import exudyn as exu
import numpy as np
import rerun as rr

from ..errors import InputTypeError, ParameterError
from ..linearize import coordinate_labels
from ..results import ModalResult
from .blueprints import log_view_coordinates, modes_layout
from .scene import Scene
from .streams import add_views, entity_path, open_file, stream_or_path

#: the largest displacement of an animated mode, as a fraction of the scene's size
FRACTION = 0.1
#: the animation's phases [degrees]
PHASES = np.arange(0, 360, 5)
TIMELINE = "mode_phase"
#: ``modes=None`` animates the lowest this many: each mode is a 3-D view and an entity per body, and a meshed
#: model's hundreds made files Rerun's viewer cannot open (a radar mast of 100 elements, 202 modes at each of
#: three times, 102 bodies: 254 000 chunks, "TooManyTables")
ANIMATED_MODES = 12


def _world_points(frames):
    """Every point and every body vertex (mesh or inertia box) of each frame, frames x points x 3."""
    scene, parts = frames.scene, [frames.positions]
    for j, body in enumerate(scene.bodies):
        vertices = body.vertices(scene.size)
        parts.append(np.einsum("fij,vj->fvi", frames.rotations[:, j], vertices) + frames.translations[:, j, None, :])
    return np.concatenate(parts, axis=1)


def _displacement_per_amplitude(scene, q0, shape):
    """The largest displacement of any point over a cycle per unit amplitude of ``shape`` (linearized: evaluated at a small amplitude).

    A point moves on the ellipse Re(D e^{i theta}) = a cos theta - b sin theta (a = Re D, b = Im D,
    from theta = 0 and 90 degrees); its largest distance from the centre is the ellipse's semi-major axis.
    """
    small = 1e-6 * scene.size
    frames = scene.evaluate(np.vstack([q0, q0 + small * np.real(shape), q0 - small * np.imag(shape)]))
    points = _world_points(frames)
    a, b = (points[1] - points[0]) / small, (points[2] - points[0]) / small
    aa, bb, ab = np.sum(a * a, axis=1), np.sum(b * b, axis=1), np.sum(a * b, axis=1)
    semi_major = np.sqrt((aa + bb) / 2 + np.sqrt(((aa - bb) / 2) ** 2 + ab**2))
    return float(semi_major.max(initial=0.0))


def _modes(owner, modes, count):
    """``modes`` checked as mode numbers 1 ... ``count``, or all of them."""
    if modes is None:
        return list(range(1, count + 1))
    if isinstance(modes, (str, bytes)) or not hasattr(modes, "__iter__"):
        raise InputTypeError(f"{owner}: modes must be a sequence of mode numbers 1 ... {count}, got {modes!r}")
    numbers_ = list(modes)
    for number in numbers_:
        if isinstance(number, bool) or not isinstance(number, numbers.Integral) or not 1 <= number <= count:
            raise ParameterError(f"{owner}: modes must be mode numbers 1 ... {count} (as in the modal table), got {number!r}")
    return [int(number) for number in numbers_]


def _table(result, numbers_, amplitudes):
    rotor = any(result.whirl)  # a spinning body: log decrement and whirl, as rotor engineers read them
    rows = [
        "| mode | kind | f_n [Hz] | f_d [Hz] | zeta | Re lambda [1/s] | Im lambda [1/s] |" + (" log dec | whirl |" if rotor else "") + " amplitude |",
        "|---:|---|---:|---:|---:|---:|---:|" + ("---:|---|" if rotor else "") + "---:|",
    ]
    decrements = result.log_decrements
    for number, amplitude in zip(numbers_, amplitudes):
        i = number - 1
        value = result.eigenvalues[i]
        shown = "not visible (moves no point of the scene)" if amplitude is None else f"{amplitude:.3g}"
        rows.append(
            f"| {number} | {result.kinds[i]} | {result.natural_frequencies_hz[i]:.6g} | {result.damped_frequencies_hz[i]:.6g} | "
            f"{result.shown_damping_ratios[i]:.4g} | {value.real:.6g} | {value.imag:.6g} |"
            + (f" {decrements[i]:.4g} | {result.whirl[i]} |" if rotor else "") + f" {shown} |"
        )
    left_out = len(result) - len(numbers_)
    if left_out:
        rows.append(f"\n{left_out} of the {len(result)} modes are not animated: `exumodal.log_modes(result, mbs, rrd, modes=[...])` animates chosen ones.")
    return "\n".join(rows)


def log_mode_shapes(stream, scene, result, entity, q0, modes=None, amplitude=None, owner="log_modes"):
    """Log animated modes of ``result`` about the coordinates ``q0`` into ``stream`` under ``entity``; see :func:`log_modes`."""
    numbers_ = _modes(owner, modes, len(result))[: ANIMATED_MODES if modes is None else None]
    log_view_coordinates(stream, entity, scene)
    scene.log_static(stream, f"{entity}/undeformed", ghost=True)
    scene.evaluate(q0[None, :]).send(stream, f"{entity}/undeformed", None)  # static: shown on every timeline
    theta = np.radians(PHASES)
    amplitudes, titles = [], []
    for number in numbers_:
        shape = result.shapes[: len(q0), number - 1]  # first-order (ODE1) coordinates come after q0's and move nothing
        per_unit = _displacement_per_amplitude(scene, q0, shape)
        visible = per_unit > 1e-9
        scale = amplitude if amplitude is not None else (FRACTION * scene.size / per_unit if visible else 1.0)
        amplitudes.append(scale if visible else None)
        base = f"{entity}/mode{number}"
        scene.log_static(stream, base)
        frames = scene.evaluate(q0 + scale * np.real(np.outer(np.exp(1j * theta), shape)))
        references = None
        if scene.controllers:  # a mode has no reference motion: the reference stays at the operating point's
            references = np.tile([q0[column] for _, _, _, column in scene.controllers], (len(theta), 1))
        frames.send(stream, base, rr.TimeColumn(TIMELINE, sequence=PHASES), references)
        i = number - 1
        titles.append(
            (number, f"mode {number}: f_n {result.natural_frequencies_hz[i]:.4g} Hz, f_d {result.damped_frequencies_hz[i]:.4g} Hz, "
             f"zeta {result.shown_damping_ratios[i]:.3g} ({result.kinds[i]}{', ' + result.whirl[i] + ' whirl' if result.whirl[i] else ''})")
        )
    stream.log(f"{entity}/table", rr.TextDocument(_table(result, numbers_, amplitudes), media_type=rr.MediaType.MARKDOWN), static=True)
    return modes_layout(entity, scene, titles), amplitudes


def log_modes(result, mbs, rrd_or_stream, modes=None, amplitude=None, *, entity="modes", at=None, overwrite=False):
    """Write mode shapes as looping animations of the 3-D scene to a Rerun file or stream.

    Each mode is an animation on the ``mode_phase`` timeline (0 ... 355
    degrees) of the scene at q0 + a Re(phi e^{i theta}), with the
    undeformed scene as a grey ghost, one 3-D view per mode in the default
    blueprint (titled with its frequencies and damping ratio) and a table of
    the modes (``<entity>/table``).

    Parameters
    ----------
    result : ModalResult
        The modes of ``mbs`` (``exumodal.modal_analysis(mbs)``).
    mbs : exudyn.MainSystem
        The system whose scene is animated; its coordinates must be those
        of ``result.labels``.
    rrd_or_stream : str, os.PathLike or rerun.RecordingStream
        A file to write (complete when the function returns) or a stream to
        log into (the caller closes it).
    modes : sequence of int, optional
        Mode numbers as in the modal table (1 = the lowest); default the
        lowest :data:`ANIMATED_MODES` (12; the table says how many are left
        out).
    amplitude : float, optional
        The factor a of the shapes (scaled to a largest entry of 1); default
        such that the largest displacement is :data:`FRACTION` of the
        scene's size.
    entity : str, optional
        Entity path of the modes, default ``"modes"``.
    at : array_like, optional
        The coordinates q0 the modes are about; default the result's
        operating point (``result.operating_point``, the linearization's),
        or the system's initial coordinates where it has none.
    overwrite : bool, optional
        Replace a file path that is a file other than a Rerun file; default
        False: refused with an :class:`~exumodal.OutputPathError`.

    Returns
    -------
    list of float or None
        The amplitude of each mode; None where the mode moves no point of
        the scene (e.g. a controller state).
    """
    owner = "log_modes"
    if not isinstance(result, ModalResult):
        raise InputTypeError(f"{owner}: result must be an exumodal.ModalResult, got {type(result).__name__}")
    if not isinstance(mbs, exu.MainSystem):
        raise InputTypeError(f"{owner}: mbs must be an exudyn.MainSystem, got {type(mbs).__name__}")
    entity = entity_path(owner, "entity", entity)
    if amplitude is not None:
        if isinstance(amplitude, bool) or not isinstance(amplitude, numbers.Real) or not np.isfinite(amplitude) or amplitude <= 0:
            raise ParameterError(f"{owner}: amplitude must be a finite number > 0 or None, got {amplitude!r}")
        amplitude = float(amplitude)
    stream, path = stream_or_path(owner, rrd_or_stream)
    scene = Scene(mbs)
    labels = coordinate_labels(mbs)
    if tuple(result.labels) != labels:
        raise ParameterError(f"{owner}: result's coordinates ({len(result.labels)}) are not those of mbs ({len(labels)}): the modes are of another system")
    if at is None:
        at = scene.base if result.operating_point is None else result.operating_point.coordinates
    try:
        q0 = np.array(at, dtype=float)
    except (TypeError, ValueError):  # a word ("static": linearize's), a mapping
        raise ParameterError(f"{owner}: at must be {len(labels)} finite coordinates (None: the result's operating point), got {at!r}") from None
    if q0.shape != (len(labels),) or not np.all(np.isfinite(q0)):
        raise ParameterError(f"{owner}: at must be {len(labels)} finite coordinates, got shape {q0.shape}")
    _modes(owner, modes, len(result))
    if path is not None:
        stream = open_file(path, overwrite=overwrite, owner=owner)
        if stream is None:  # RERUN=off, warned
            return []
    try:
        layout, amplitudes = log_mode_shapes(stream, scene, result, entity, q0, modes, amplitude, owner)
        add_views(stream, layout, timeline=TIMELINE)
    finally:
        if path is not None:
            stream.disconnect()
    return amplitudes

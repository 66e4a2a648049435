"""Rerun recordings of exumodal: files, the ``time`` timeline, checked entity paths, the growing default blueprint.

exumodal writes with its own ``rerun.RecordingStream``, never with Rerun's
global recording. Every run or mode set logged into a stream adds its views to
the stream's default blueprint, so that a file holding several runs (Table 1's
six) shows each in a tab of its own without the caller writing a blueprint.
"""

import os
import re
import uuid
import warnings
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..errors import InputTypeError, OutputPathError, ParameterError, RerunDisabledWarning

APPLICATION_ID = "exumodal"

# the parts Rerun takes without escaping: letters, digits, '_', '-', '.'
_ENTITY_PATH = re.compile(r"[A-Za-z0-9_.\-]+(/[A-Za-z0-9_.\-]+)*")

# the views logged so far into each recording (by its recording id, a fresh uuid4 per stream)
_VIEWS = {}


def disabled():
    """True if ``RERUN=off`` (or 0, false, no) in the environment disables Rerun."""
    return os.environ.get("RERUN", "").strip().lower() in ("off", "0", "false", "no")


def rerun_enabled(what):
    """Return False, with a :class:`RerunDisabledWarning` naming ``what``, if ``RERUN=off`` disables Rerun."""
    if disabled():
        warnings.warn(f"{what}: RERUN={os.environ['RERUN']} in the environment: nothing is written to Rerun", RerunDisabledWarning, stacklevel=3)
        return False
    return True


def entity_path(owner, name, value):
    """Return ``value`` if it is a Rerun entity path exumodal writes as given, or raise naming ``owner`` and ``name``.

    An entity path is one or more parts of letters, digits, ``_``, ``-``
    and ``.`` separated by single slashes, e.g. ``"one_dof/VI"``: no empty
    part (``""``, ``"/lead/"``, ``"a//b"``) and no character Rerun would
    have to escape (``"a b"``).
    """
    if not isinstance(value, str):
        raise InputTypeError(f"{owner}: {name} must be a Rerun entity path (a str such as 'one_dof/VI'), got {value!r} ({type(value).__name__})")
    if not _ENTITY_PATH.fullmatch(value):
        raise ParameterError(
            f"{owner}: {name} must be a Rerun entity path such as 'one_dof/VI': parts of letters, digits, '_', '-', '.' "
            f"separated by single '/', without a leading or trailing '/', got {value!r}"
        )
    return value


def recording_stream(owner, recording):
    """Return ``recording`` if it is a ``rerun.RecordingStream``, or raise an :class:`InputTypeError` naming ``owner``."""
    if not isinstance(recording, rr.RecordingStream):
        raise InputTypeError(f"{owner}: recording must be a rerun.RecordingStream, got {type(recording).__name__}")
    return recording


def stream_or_path(owner, rrd_or_stream):
    """(stream, None) for a ``rerun.RecordingStream``, (None, path) for a file path, or an InputTypeError naming ``owner``."""
    if isinstance(rrd_or_stream, rr.RecordingStream):
        return rrd_or_stream, None
    if isinstance(rrd_or_stream, (str, os.PathLike)):
        return None, rrd_or_stream
    raise InputTypeError(f"{owner}: rrd_or_stream must be a file path or a rerun.RecordingStream, got {type(rrd_or_stream).__name__}")


def write_views(owner, rrd_or_stream, overwrite, log_views):
    """Log into a file (opened here, complete on return; nothing where ``RERUN=off``) or a stream, and add the views.

    ``log_views(stream)`` logs and returns (layout, timeline) for :func:`add_views`."""
    stream, path = stream_or_path(owner, rrd_or_stream)
    if path is not None:
        stream = open_file(path, overwrite=overwrite, owner=owner)
        if stream is None:  # RERUN=off, warned
            return
    try:
        layout, timeline = log_views(stream)
        add_views(stream, layout, timeline=timeline)
    finally:
        if path is not None:
            stream.disconnect()


#: the first bytes of a Rerun file, per version of its format
RRD_MAGIC = (b"RRF2", b"RRF1", b"RRF0")


def is_replaceable(path):
    """Whether writing a Rerun file to ``path`` loses nothing but a Rerun file: none there, an empty one, or a Rerun file."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        return True
    try:
        with path.open("rb") as file:
            return file.read(4) in RRD_MAGIC
    except OSError:
        return False


def check_replaceable(owner, path, overwrite=False):
    """Raise an :class:`OutputPathError` naming ``owner`` where writing ``path`` would replace a file other than a Rerun file."""
    if not overwrite and not is_replaceable(path):
        raise OutputPathError(f"{owner}: {str(path)!r} exists and is not a Rerun file: not replaced (overwrite=True replaces it)")


def open_file(path, blueprint=None, *, overwrite=False, owner="open_file"):
    """Open a new Rerun recording saved to ``path``; the caller calls ``.disconnect()`` to complete the file.

    Parameters
    ----------
    path : str or os.PathLike
        The .rrd file; created (or replaced) now, so that an unwritable path
        fails before any work is done.
    blueprint : rerun.blueprint.Blueprint, optional
        Stored in the file as its default view. Default: the views of what
        exumodal logs into the stream (see :func:`add_views`).
    overwrite : bool, optional
        Replace an existing file that is not a Rerun file; default False:
        refused (a Rerun file is replaced).
    owner : str, optional
        The function named in errors.

    Returns
    -------
    rerun.RecordingStream or None
        None if ``RERUN=off`` disables writing (with a warning).

    Raises
    ------
    OutputPathError
        If the file cannot be written, or is a file other than a Rerun file
        and ``overwrite`` is False.
    """
    path = Path(path)
    if not rerun_enabled(f"Rerun file {str(path)!r}"):
        return None
    check_replaceable(owner, path, overwrite)
    try:
        path.open("wb").close()
    except OSError as error:
        raise OutputPathError(f"cannot write the Rerun file {str(path)!r}: {error.strerror}") from error
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    stream.save(path, default_blueprint=blueprint)
    return stream


def add_views(stream, container, timeline=None):
    """Add a tab of views to the stream's default blueprint and send the blueprint.

    Parameters
    ----------
    stream : rerun.RecordingStream
        The recording.
    container : rerun.blueprint.Container
        The views of one run or one set of modes, e.g. ``rrb.Horizontal(...)``.
    timeline : str, optional
        A timeline to select and play in a loop when the viewer opens
        (e.g. ``"mode_phase"``); the first content of a stream decides.
    """
    views, selected = _VIEWS.setdefault(stream.get_recording_id(), ([], [timeline]))
    views.append(container)
    root = views[0] if len(views) == 1 else rrb.Tabs(*views)
    parts = [root]
    if selected[0] is not None:
        parts.append(rrb.TimePanel(timeline=selected[0], play_state="playing", loop_mode="all", state="collapsed"))
    stream.send_blueprint(rrb.Blueprint(*parts, collapse_panels=True), make_active=False, make_default=True)


def time_column(seconds, timeline="time"):
    """A duration timeline in whole nanoseconds, rounded (Rerun would truncate 2.0315 s to 2.031499999 s)."""
    return rr.TimeColumn(timeline, duration=np.round(np.asarray(seconds, dtype=float) * 1e9).astype("timedelta64[ns]"))


def scaled_timeline(name, values):
    """A sequence timeline that reads in ``values`` (a parameter, frequencies): its name, each value's position, the factor.

    A sequence timeline holds whole numbers, so the positions are the values
    times the least power of ten (up to 10^6) that makes them whole, or that
    puts 100 steps between the closest ones (rounded), and the name says the
    factor (``kd x 100``, ``kd x 1000 (rounded)``).
    """
    values = np.asarray(values, dtype=float)
    exact = next((digits for digits in range(7) if _is_whole(values * 10**digits)), None)
    if exact is not None:
        digits, rounded = exact, ""
    else:  # 100 steps between the closest values (or of the one value)
        spacing = np.diff(np.unique(values))
        closest = spacing.min() if len(spacing) else float(np.max(np.abs(values)))
        digits, rounded = min(6, max(0, int(np.ceil(np.log10(100.0 / closest))))), " (rounded)"
    label = name if digits == 0 else f"{name} x {10**digits}{rounded}"
    return label, np.round(values * 10**digits).astype(np.int64), 10**digits


def _is_whole(values):
    """Whether every value is a whole number (to round-off: 1e-12 of the largest, where a double has 1e-16)."""
    return np.allclose(values, np.round(values), rtol=0.0, atol=1e-12 * max(1.0, float(np.max(np.abs(values)))))

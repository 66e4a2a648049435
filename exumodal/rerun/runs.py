"""A transient run in Rerun, logged block by block while Exudyn integrates: plots, the 3-D scene, the modes along it."""

import numpy as np

from ..controllers import controllers_of
from ..linearize import coordinate_names, global_index, rotation_coordinates
from .blueprints import log_view_coordinates, run_layout
from .modes import log_mode_shapes
from .plots import SignalLog
from .scene import Scene
from .streams import add_views, time_column


def _combination_name(mbs, names, controller, index):
    """What a tracked signal is, in coordinate names: ``azimuth``, ``node2/angle - node1/angle``, ``0.5 x + ...``, ``rate of ...``."""
    terms, rate = controller.signal_terms(index)
    parts = []
    for number, (coordinate, weight) in enumerate(terms):
        name = names[global_index(mbs, *coordinate)]
        sign = "-" if weight < 0 else ("+" if number else "")
        magnitude = "" if abs(weight) == 1.0 else f"{abs(weight):g} "
        parts.append(f"{sign} {magnitude}{name}".strip() if number or sign else f"{magnitude}{name}")
    text = " ".join(parts)
    return f"rate of {text}" if rate else text


def tracked_signals(mbs, names):
    """Per tracked controller signal (``TimeHistory.signal_names``): its name and what it senses."""
    return [
        (name, _combination_name(mbs, names, controller, signal))
        for controller in controllers_of(mbs)
        for name, (signal, _) in zip(controller.tracked_names, controller.tracked)
    ]


class RunLog:
    """Logs one run of ``exumodal.simulate`` into a stream.

    Parameters
    ----------
    stream : rerun.RecordingStream
        The recording.
    mbs : exudyn.MainSystem
        The system (assembled, with its recording sensors).
    entity : str
        The run's entity path (checked).
    step : float
        The time step [s].
    scene_rate : float or None
        Frames of the 3-D scene per second of simulated time; None: no scene.
    """

    def __init__(self, stream, mbs, entity, step, scene_rate):
        self.stream, self.mbs, self.entity = stream, mbs, entity
        self.names = coordinate_names(mbs)
        force_names = [name for controller in controllers_of(mbs) for name in controller.force_names]
        self.signals = SignalLog(stream, entity, self.names, tracked_signals(mbs, self.names), force_names, rotation_coordinates(mbs))
        scene = None if scene_rate is None else Scene(mbs)
        self.scene = None if scene is None or scene.is_empty else scene  # nothing to draw: no empty 3-D view
        if self.scene is not None:
            log_view_coordinates(stream, f"{entity}/scene", self.scene)
            self.scene.log_static(stream, f"{entity}/scene")
            self.every = max(1, round(1.0 / (scene_rate * step)))
        self.rows = 0  # rows logged so far

    def send(self, block, last=False):
        """Log the next rows of the run (a :class:`exumodal.TimeHistory`); ``last``: the run's final block.

        Rerun stores 32-bit floats: a diverging run's values beyond their range are stored as infinite, without
        numpy's overflow warning (the run's error says how far it grew).
        """
        with np.errstate(over="ignore"):
            self._send(block, last)

    def _send(self, block, last):
        self.signals.send(block)
        if self.scene is not None and len(block):
            rows = np.arange(len(block))
            frames = rows[(self.rows + rows) % self.every == 0]
            if last and (frames.size == 0 or frames[-1] != rows[-1]):
                frames = np.append(frames, rows[-1])  # the final state, whatever the rate
            if frames.size:
                evaluated = self.scene.evaluate(block.coordinates[frames])
                evaluated.send(self.stream, f"{self.entity}/scene", time_column(block.time[frames]), block.controller_references[frames][:, self.scene.reference_columns])
        self.rows += len(block)

    def finish(self, history, t_end):
        """Log the modes along the run (``history.modes``) and add the run's views to the stream's blueprint."""
        layouts = []
        if history.modes:
            self.signals.send_frequencies(history.modes)
            for time, result in history.modes:
                row = int(np.argmin(np.abs(history.time - time)))
                entity = f"{self.entity}/mode_shapes/t{time:g}s"
                layout, _ = log_mode_shapes(self.stream, self.scene or Scene(self.mbs), result, entity, history.coordinates[row], owner="simulate")
                layouts.append(layout)
        views = self.signals.views(0.0, t_end, bool(history.modes))
        add_views(self.stream, run_layout(self.entity, self.scene, views))
        for layout in layouts:
            add_views(self.stream, layout)

"""Time-series plots of a run: coordinates, velocities, each controller's sensed signal beside its reference, forces, modes.

One entity per group, each row holding all of the group's values at one
time (multi-scalar rows sharing one time column: 2-3 times faster and
smaller than a series per value):

==============================  =====================================================
``<run>/coordinates``           every ODE2 coordinate, named after the Exudyn items (lengths and
                                rotations in views of their own where a model has both)
``<run>/velocities``            their velocities, same names
``<run>/controllers``           per tracked controller signal: the sensed signal and its reference
``<run>/controller_forces``     every controller force (a PD's kp (x_ref - x) + kd (v_ref - v))
``<run>/modes/frequencies``     per mode f_n and f_d [Hz] at the ``modal_at`` times (markers)
==============================  =====================================================
"""

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .streams import time_column


class SignalLog:
    """Logs the signals of one run, block by block, into a stream.

    Parameters
    ----------
    stream : rerun.RecordingStream
        The recording.
    entity : str
        The run's entity path (checked).
    names : sequence of str
        A name per coordinate column.
    controllers : sequence of (str, str)
        Per tracked controller signal its name and what it senses (``azimuth``).
    force_names : sequence of str
        A name per controller force.
    rotations : sequence of bool
        Per coordinate column, whether it parameterizes a rotation: those
        are plotted in views of their own, apart from lengths.
    """

    def __init__(self, stream, entity, names, controllers, force_names, rotations):
        self.stream, self.entity = stream, entity
        self.controllers = tuple(controllers)
        self.rotations = np.asarray(rotations, dtype=bool)
        stream.log(f"{entity}/coordinates", rr.SeriesLines(names=list(names)), static=True)
        stream.log(f"{entity}/velocities", rr.SeriesLines(names=list(names)), static=True)
        if self.controllers:
            tracking = [label for name, sensed in self.controllers for label in (f"{name}: sensed {sensed}", f"{name}: reference")]
            stream.log(f"{entity}/controllers", rr.SeriesLines(names=tracking), static=True)
            stream.log(f"{entity}/controller_forces", rr.SeriesLines(names=list(force_names)), static=True)

    def send(self, block):
        """Log the rows of a :class:`exumodal.TimeHistory` (a block of a run)."""
        if not len(block):
            return
        times, send = time_column(block.time), self.stream.send_columns
        send(f"{self.entity}/coordinates", indexes=[times], columns=rr.Scalars.columns(scalars=block.coordinates))
        send(f"{self.entity}/velocities", indexes=[times], columns=rr.Scalars.columns(scalars=block.velocities))
        if self.controllers:
            # sensed signal and reference side by side, per tracked signal
            tracking = np.stack([block.controller_signals, block.controller_references], axis=2).reshape(len(block), -1)
            send(f"{self.entity}/controllers", indexes=[times], columns=rr.Scalars.columns(scalars=tracking))
            send(f"{self.entity}/controller_forces", indexes=[times], columns=rr.Scalars.columns(scalars=block.controller_forces))

    def send_frequencies(self, modes):
        """Log f_n and f_d of each mode at the linearization times; ``modes`` as in ``TimeHistory.modes``."""
        count = min(len(result) for _, result in modes)
        names = [f"mode{mode + 1} {kind} [Hz]" for mode in range(count) for kind in ("f_n", "f_d")]
        values = np.array([np.column_stack([r.natural_frequencies_hz[:count], r.damped_frequencies_hz[:count]]).ravel() for _, r in modes])
        path = f"{self.entity}/modes/frequencies"
        # markers: the modes are known at these times only (a line would stop at the last one, or interpolate)
        self.stream.log(path, rr.SeriesPoints(names=names, marker_sizes=[4.0] * len(names)), static=True)
        self.stream.send_columns(path, indexes=[time_column([time for time, _ in modes])], columns=rr.Scalars.columns(scalars=values))

    def views(self, t_start, t_end, with_modes):
        """The run's time-series views: only those that have data, time axes from the run's start to its end."""
        axis = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seconds=t_start), end=rrb.TimeRangeBoundary.absolute(seconds=t_end)))
        views = []
        for group in ("coordinates", "velocities"):
            path = f"/{self.entity}/{group}"
            if self.rotations.any() and not self.rotations.all():  # lengths and rotations apart: their units differ
                for shown, title in ((~self.rotations, group), (self.rotations, f"{group}: rotations")):
                    visible = {path: rr.SeriesLines.from_fields(visible_series=shown.tolist())}
                    views.append(rrb.TimeSeriesView(origin=path, name=f"{self.entity}: {title}", axis_x=axis, overrides=visible))
            else:
                views.append(rrb.TimeSeriesView(origin=path, name=f"{self.entity}: {group}", axis_x=axis))
        groups = []
        if self.controllers:
            groups += [("controllers", "controllers: sensed and reference"), ("controller_forces", "controller forces")]
        if with_modes:
            groups.append(("modes/frequencies", "modes at the modal_at times: natural f_n and damped f_d [Hz]"))
        return views + [rrb.TimeSeriesView(origin=f"/{self.entity}/{group}", name=f"{self.entity}: {title}", axis_x=axis) for group, title in groups]

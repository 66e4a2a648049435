"""Transient runs of an Exudyn system with every step recorded, optionally logged to Rerun."""

import copy
import dataclasses
import math
import time as clock
import warnings
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import exudyn as exu
from exudyn.itemInterface import SensorNode

from .checks import positive_number, real_number
from .controllers import controllers_of
from .eigen import solve_modes
from .errors import AccuracyWarning, InputTypeError, NonEquilibriumWarning, ParameterError, SimulationError
from .progress import checked_progress, progress_bar
from .linearize import consistent_initial_state, coordinate_labels, coordinate_names, initial_first_order_rates, linearize
from .rerun import RunLog, entity_path, open_file, recording_stream, rerun_enabled
from .tracking import in_track_order

#: the key under which simulate keeps its sensors in ``mbs.variables`` (one pair per node, reused)
SENSORS_KEY = "exumodal.sensors"
#: Exudyn integrates a run in blocks, each logged to Rerun (and shown in the progress bar) while the next
#: is integrated: the first block's steps, the least steps of a block, the wall time [s] a block aims at
FIRST_BLOCK, LEAST_BLOCK, BLOCK_SECONDS = 1000, 1000, 0.25


@dataclass(frozen=True)
class TimeHistory:
    """The recorded transient of an Exudyn system, one row per time step.

    Attributes
    ----------
    time : numpy.ndarray
        Times [s], shape (N,).
    coordinates, velocities : numpy.ndarray
        All ODE2 coordinates and their velocities, shape (N, n), columns in
        Exudyn's global order, as in :class:`exumodal.LinearizedSystem`.
    labels : tuple of CoordinateLabel
        The coordinate of each column.
    names : tuple of str
        A name per column after the Exudyn items, as in the Rerun file: a
        named ``MarkerNodeCoordinate`` on the coordinate (``"azimuth"``),
        else the node's name and the coordinate (``"node1/x"``).
    controller_names : tuple of str
        A name per force of the exumodal controllers of the system: the
        controller's name, ``name/u<k>`` for a controller with several forces.
    controller_forces : numpy.ndarray
        Those forces as applied (saturated where a controller saturates),
        shape (N, number of forces); a PD controller's kp (x_ref - x) + kd (v_ref - v).
    signal_names : tuple of str
        A name per tracked signal of the controllers (a PID's sensed signal,
        each signal of a state-space controller): the controller's name, or
        ``name/y<k>`` for several.
    controller_signals, controller_references : numpy.ndarray
        Those signals as sensed and their references, shape (N, number of
        tracked signals).
    modes : tuple of (float, ModalResult)
        With ``simulate(..., modal_at=times)``: the closed-loop modes
        linearized about the recorded state at each of those times, tracked
        from time to time (:func:`exumodal.track_modes`): mode k is the same
        mode at every time where it can be followed, not the k-th by frequency.
    """

    time: np.ndarray
    coordinates: np.ndarray
    velocities: np.ndarray
    labels: tuple
    names: tuple
    controller_names: tuple
    controller_forces: np.ndarray
    controller_references: np.ndarray
    signal_names: tuple = ()
    controller_signals: np.ndarray = None
    modes: tuple = ()

    def __len__(self):
        return len(self.time)

    def column(self, label):
        """Return the index of the column of a coordinate label, its string form (``"node1/q0"``) or its name (``"node1/x"``)."""
        return self.columns_of(self.labels, self.names)(label)

    @staticmethod
    def columns_of(labels, names):
        """A function label -> column index over coordinates with these labels and names (raises ParameterError)."""
        labels = [str(item) for item in labels]

        def column(label):
            for known in (labels, list(names)):
                if str(label) in known:
                    return known.index(str(label))
            named = ", ".join(f"{label} ({name})" if name != label else label for label, name in zip(labels, names))
            raise ParameterError(f"TimeHistory: no coordinate {str(label)!r}; it has {named}")

        return column


def _node_sensors(mbs):
    """One pair of sensors (coordinates, velocities) with internal storage per node with ODE2 coordinates."""
    sensors = mbs.variables.setdefault(SENSORS_KEY, {})
    if not mbs.systemIsConsistent:
        mbs.Assemble()
    added = False
    for node in range(mbs.systemData.NumberOfNodes()):
        if node in sensors or not len(mbs.systemData.GetNodeLTGODE2(node)):
            continue
        sensors[node] = tuple(
            mbs.AddSensor(SensorNode(nodeNumber=node, outputVariableType=output, storeInternal=True, writeToFile=False))
            for output in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
        )
        added = True
    if added:
        mbs.Assemble()
    return sensors


# a failed run whose largest |coordinate| grew by more than this factor from its first percent is said to diverge
_DIVERGED = 1e6


def _settings(base, t_end, steps, spectral_radius):
    if base is None:
        settings = exu.SimulationSettings()
        settings.timeIntegration.verboseMode = 0
        # the Jacobian of a linear(ized) model does not change: reuse it while Newton converges
        settings.timeIntegration.newton.useModifiedNewton = True
    elif isinstance(base, exu.SimulationSettings):
        settings = copy.deepcopy(base)
        newton = settings.timeIntegration.newton
        if newton.useModifiedNewton and newton.residualMode == 1:
            warnings.warn(
                "simulate: modified Newton (useModifiedNewton = True) converges slowly, and with its test on the "
                "increments (residualMode = 1) it stops where an increment is small, not the error: the run can be off "
                "by far more than the tolerance (1e-2 of the velocities of an 8-element ANCF cantilever after 3 s at "
                "relativeTolerance 1e-9); set settings.timeIntegration.newton.useModifiedNewton = False",
                AccuracyWarning,
                stacklevel=3,
            )
    else:
        raise InputTypeError(f"simulate: settings must be an exudyn.SimulationSettings, got {type(base).__name__}")
    integration = settings.timeIntegration
    integration.endTime = t_end
    integration.numberOfSteps = steps
    integration.adaptiveStep = False  # a constant step: every row is one step of the given size
    integration.generalizedAlpha.spectralRadius = spectral_radius
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = t_end / steps
    return settings


class _Recorder:
    """Collects the sensors' stored data of each block of steps into the run's arrays (allocated once)."""

    def __init__(self, mbs, sensors, steps):
        self.mbs, self.sensors = mbs, sensors
        self.labels, self.names = coordinate_labels(mbs), coordinate_names(mbs)
        self.columns = {node: np.array(mbs.systemData.GetNodeLTGODE2(node), dtype=int) for node in sensors}
        self.controllers = controllers_of(mbs)
        self.force_names = tuple(name for controller in self.controllers for name in controller.force_names)
        self.signal_names = tuple(name for controller in self.controllers for name in controller.tracked_names)
        rows, n = steps + 1, len(self.labels)
        self.time, self.coordinates, self.velocities = np.zeros(rows), np.zeros((rows, n)), np.zeros((rows, n))
        self.forces, self.commanded = np.zeros((rows, len(self.force_names))), np.zeros((rows, len(self.force_names)))
        self.signals, self.references = np.zeros((rows, len(self.signal_names))), np.zeros((rows, len(self.signal_names)))
        self.filled = 0

    def block(self, skip):
        """The rows stored since the last solve (Exudyn resets the sensors' storage), without the first ``skip``,
        up to the first non-finite one; (the rows as a TimeHistory, whether a non-finite row ended them)."""
        stored = {
            # nothing stored (a failure in the first step) comes as an empty array: no rows
            node: [np.asarray(self.mbs.GetSensorStoredData(sensor)).reshape(-1, 1 + len(self.columns[node]))[skip:] for sensor in pair]
            for node, pair in self.sensors.items()
        }
        rows = min((len(data[0]) for data in stored.values()), default=0)
        rows = min(rows, len(self.time) - self.filled)
        block = slice(self.filled, self.filled + rows)
        if stored:
            self.time[block] = next(iter(stored.values()))[0][:rows, 0]
        for node, (position_data, velocity_data) in stored.items():
            self.coordinates[block, self.columns[node]] = position_data[:rows, 1:]
            self.velocities[block, self.columns[node]] = velocity_data[:rows, 1:]
        finite = np.all(np.isfinite(self.coordinates[block]), axis=1) & np.all(np.isfinite(self.velocities[block]), axis=1)
        diverged = not finite.all()
        if diverged:
            block = slice(self.filled, self.filled + int(np.argmin(finite)))
        time, coordinates, velocities = self.time[block], self.coordinates[block], self.velocities[block]
        force, signal = 0, 0
        for controller in self.controllers:
            forces = slice(force, force + len(controller.force_names))
            references = np.atleast_2d(controller.references_at(time))  # once: the user's r(t) may be costly
            self.forces[block, forces], self.commanded[block, forces] = controller.forces(self.mbs, time, coordinates, velocities, references)
            tracked = np.array(controller.tracked).reshape(-1, 2)
            signals = slice(signal, signal + len(tracked))
            self.signals[block, signals] = controller.signals(self.mbs, coordinates, velocities)[:, tracked[:, 0]]
            self.references[block, signals] = references[:, tracked[:, 1]]
            force, signal = forces.stop, signals.stop
        self.filled = block.stop
        return self.history(block), diverged

    def history(self, rows=None):
        """The rows ``rows`` (default: all recorded so far) as a TimeHistory (views of the run's arrays)."""
        rows = slice(0, self.filled) if rows is None else rows
        return TimeHistory(
            time=self.time[rows],
            coordinates=self.coordinates[rows],
            velocities=self.velocities[rows],
            labels=self.labels,
            names=self.names,
            controller_names=self.force_names,
            controller_forces=self.forces[rows],
            controller_references=self.references[rows],
            signal_names=self.signal_names,
            controller_signals=self.signals[rows],
        )

    def warn_if_saturated(self, owner):
        """A SaturationWarning per controller whose commanded forces exceeded its limits in the recorded steps."""
        force = 0
        for controller in self.controllers:
            forces = slice(force, force + len(controller.force_names))
            controller.warn_if_saturated(owner, self.time[: self.filled], self.commanded[: self.filled, forces])
            force = forces.stop


def _modes_along(mbs, history, times):
    """(time, ModalResult) linearized about the recorded state at each of the given times, the modes in track order.

    States along a transient are rarely equilibria: one NonEquilibriumWarning names them all.
    """
    modes, moving = [], []
    for time in times:
        row = int(np.argmin(np.abs(history.time - time)))
        state = (history.coordinates[row], history.velocities[row], history.time[row])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", NonEquilibriumWarning)
            result = solve_modes(linearize(mbs, at=state, sparse=False))  # every mode, tracked: a dense problem
        for warning in caught:
            if issubclass(warning.category, NonEquilibriumWarning):
                said = str(warning.message)
            else:
                warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
        if not result.is_equilibrium:
            moving.append(float(history.time[row]))
        modes.append((float(history.time[row]), result))
    if moving:
        written_in = said[said.index("they are those of the equations in") :]
        warnings.warn(
            f"simulate: modal_at: the states at t = {', '.join(f'{t:g}' for t in moving)} s are not equilibria: their modes "
            f"are frozen and depend on the coordinates; {written_in}",
            NonEquilibriumWarning,
            stacklevel=3,
        )
    # mode k is the same mode at every time, where it can be followed (exumodal.tracking)
    return tuple(zip([time for time, _ in modes], in_track_order([result for _, result in modes])))


def _modal_times(owner, modal_at, t_end):
    if isinstance(modal_at, (str, bytes)) or not isinstance(modal_at, Iterable):
        raise InputTypeError(f"{owner}: modal_at must be a sequence of times [s], e.g. [0.5], got {modal_at!r} ({type(modal_at).__name__})")
    times = [real_number(owner, f"modal_at[{i}]", time) for i, time in enumerate(modal_at)]
    outside = [time for time in times if not 0.0 <= time <= t_end]
    if outside:
        raise ParameterError(f"{owner}: modal_at times must be within 0 ... t_end={t_end} s, got {outside}")
    return times


def _solve_block(mbs, settings, start, steps, step):
    """Integrate ``steps`` steps from ``start`` [s] from the system's initial state; (failure, cause).

    After a successful block the end state becomes the initial state, with
    generalized-alpha's algorithmic accelerations as the initial
    accelerations of the next block, which starts from them instead of
    computing consistent ones: with spectral radius 0 or 1 this continues
    the run exactly (for spectral radius 1 they are the true accelerations).
    """
    integration = settings.timeIntegration
    integration.startTime, integration.endTime, integration.numberOfSteps = start, start + steps * step, steps
    try:
        if not mbs.SolveDynamic(settings, storeSolver=True):
            return "Exudyn's solver did not converge", None
    except Exception as error:  # Exudyn raises its own types (SolverError, ModelError, user errors)
        # Exudyn's message starts with a paragraph on what failed, then a Python trace: keep the paragraph
        summary = " ".join(str(error).strip().split("\n\n")[0].split())
        return f"Exudyn's solver failed ({summary})", error
    initial = exu.ConfigurationType.Initial
    mbs.systemData.SetSystemState(systemStateList=mbs.systemData.GetSystemState(), configuration=initial)
    mbs.systemData.SetODE2Coordinates_tt(coordinates=mbs.sys["dynamicSolver"].GetAAlgorithmic(), configuration=initial)
    integration.generalizedAlpha.computeInitialAccelerations = False
    return None, None


def _divergence(history):
    """(largest |coordinate| in the run's first percent, at its end) where it grew by more than :data:`_DIVERGED`
    (or became infinite), else None."""
    largest = np.abs(history.coordinates).max(axis=1)
    first = largest[: max(1, len(largest) // 100)].max()
    if np.isfinite(largest[-1]) and largest[-1] <= _DIVERGED * max(first, np.finfo(float).tiny):
        return None
    return first, largest[-1]


def simulate(
    mbs,
    t_end,
    step=5e-4,
    *,
    rrd=None,
    overwrite=False,
    recording=None,
    entity="model",
    spectral_radius=1.0,
    modal_at=(),
    settings=None,
    scene_rate=60.0,
    progress=None,
):
    """Run a transient of an Exudyn system with Exudyn's implicit solver and record every step.

    The solver is Exudyn's generalized-alpha method with a constant step,
    by default with spectral radius 1 (the trapezoidal rule: no numerical
    damping, period error (omega h)^2 / 12), from the system's initial state.
    Exudyn integrates in blocks of steps (each block's end state and
    algorithmic accelerations are the next one's initial state; the
    system's initial state is restored afterwards), and each block is
    logged to Rerun while the next is integrated: with spectral radius 1
    (and 0) this is the uninterrupted run to round-off. Between 0 and 1 the
    method keeps state a restart cannot carry, and the run is one block (no
    progress until it ends, logged after it).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system. Sensors (one pair per node, stored in memory) are added
        to it on the first call and reused afterwards; with a Rerun output,
        a marker per kinematic-tree link as well.
    t_end : float
        End time [s]. Where it is not a whole multiple of ``step``, the run
        goes on to the first step after it (``history.time[-1]``): every
        step has the size asked for.
    step : float, optional
        Time step [s], default 5e-4 (the reference's).
    rrd : str or os.PathLike, optional
        Write the run to this Rerun file, with a default blueprint. Checked
        for writability before the run; a file there that is not a Rerun
        file is not replaced (:class:`~exumodal.OutputPathError`).
    overwrite : bool, optional
        Replace ``rrd`` even where it is a file other than a Rerun file;
        default False.
    recording : rerun.RecordingStream, optional
        Log into this stream instead (e.g. several runs into one file, each
        adding a tab to the stream's default blueprint); the caller saves
        and closes it. Not together with ``rrd``.
    entity : str, optional
        Rerun entity path of this run, e.g. ``"one_dof/VI"``: parts of
        letters, digits, ``_``, ``-``, ``.`` separated by ``/``.
    spectral_radius : float, optional
        Generalized-alpha spectral radius at infinity in [0, 1]; below 1 adds
        numerical damping of high frequencies.
    modal_at : sequence of float, optional
        Times [s] at which to linearize about the transient's state and solve
        the closed-loop modes (``TimeHistory.modes``; logged to Rerun: their
        natural and damped frequencies under ``<entity>/modes`` and the
        lowest twelve modes (``exumodal.rerun.modes.ANIMATED_MODES``)
        animated about that state under ``<entity>/mode_shapes``, on the
        ``mode_phase`` timeline): how the modes change along a trajectory.
    settings : exudyn.SimulationSettings, optional
        Solver settings to start from (copied), e.g. Newton tolerances: a
        model with very stiff elements may need
        ``timeIntegration.newton.residualMode = 1`` with full Newton,
        ``useModifiedNewton = False`` (Exudyn's default is modified Newton,
        whose small increments are no small error: an AccuracyWarning says
        so). exumodal sets the start
        and end time, the number of steps, a constant step, the spectral
        radius, the sensors' write period and no solution file. Default:
        quiet, modified Newton, Exudyn's defaults otherwise.
    scene_rate : float or None, optional
        Frames per second of simulated time of the 3-D scene in the Rerun
        output (default 60, what a viewer shows; the final state is always
        a frame); None: no 3-D scene of the run (the modes of ``modal_at``
        are still animated). The plots keep every step.
    progress : bool or None, optional
        A progress bar on stderr (steps, simulated time, rate, time left):
        None (default) on a terminal for runs of more than 2 s, True
        always, False never.

    Returns
    -------
    TimeHistory

    Raises
    ------
    SimulationError
        If Exudyn's solver fails or the solution becomes non-finite; the
        error's ``time`` says when. What was computed before is in the
        Rerun file, which is complete.
    OutputPathError
        If ``rrd`` cannot be written (before the run starts).

    Warns
    -----
    RerunDisabledWarning
        If a Rerun file or stream is given while ``RERUN=off`` disables it.
    SaturationWarning
        If a controller's force reached its saturation during the run.

    Notes
    -----
    Massless coordinates (controller states, massless nodes) make the mass
    matrix singular, where Exudyn's initial accelerations would be zeros:
    the run then starts from consistent ones, and from the velocities of the
    massless coordinates that their rows demand (a controller state's rate
    x_c' = A x_c + B e), whatever the initial velocities there were.
    First-order (ODE1) coordinates start at their rates x' = f1 likewise;
    they are not recorded (the history has the ODE2 coordinates).
    """
    owner = "simulate"
    t_end, step = positive_number(owner, "t_end", t_end), positive_number(owner, "step", step)
    spectral_radius = positive_number(owner, "spectral_radius", spectral_radius) if spectral_radius else 0.0
    if spectral_radius > 1.0:
        raise ParameterError(f"{owner}: spectral_radius must be in [0, 1], got {spectral_radius}")
    steps = round(t_end / step)
    if steps < 1 or not math.isclose(steps * step, t_end, rel_tol=1e-9):  # to the first step at or after t_end
        steps = math.ceil(t_end / step)
        t_end = steps * step
    if rrd is not None and recording is not None:
        raise InputTypeError(f"{owner}: give rrd or recording, not both")
    if recording is not None:
        recording_stream(owner, recording)
    entity = entity_path(owner, "entity", entity)
    modal_at = _modal_times(owner, modal_at, t_end)
    if scene_rate is not None:
        scene_rate = positive_number(owner, "scene_rate", scene_rate)
    checked_progress(owner, progress)

    solver_settings = _settings(settings, t_end, steps, spectral_radius)
    sensors = _node_sensors(mbs)
    bar = None
    if rrd is not None:
        stream = open_file(rrd, overwrite=overwrite, owner=owner)
    else:
        stream = recording if recording is not None and rerun_enabled(owner) else None
    initial = mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Initial)
    initial_accelerations = mbs.systemData.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.Initial)
    initial_rates = mbs.systemData.GetODE1Coordinates_t(configuration=exu.ConfigurationType.Initial)  # not in GetSystemState
    failure = cause = None
    try:
        consistent = consistent_initial_state(mbs)
        if consistent is not None:  # massless coordinates: Exudyn's own initial accelerations would be zeros
            mbs.systemData.SetODE2Coordinates_t(consistent[0], exu.ConfigurationType.Initial)
            mbs.systemData.SetODE2Coordinates_tt(consistent[1], exu.ConfigurationType.Initial)
            solver_settings.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
        rates = initial_first_order_rates(mbs)
        if rates is not None:  # first-order (ODE1) coordinates start at their consistent rates
            mbs.systemData.SetODE1Coordinates_t(rates, exu.ConfigurationType.Initial)
        log = None if stream is None else RunLog(stream, mbs, entity, step, scene_rate)
        recorder = _Recorder(mbs, sensors, steps)
        bar = progress_bar(owner, progress, steps, "step")
        # between spectral radius 0 and 1, generalized-alpha has state a restart cannot carry: one block
        restartable = spectral_radius in (0.0, 1.0)
        done, size = 0, min(FIRST_BLOCK, steps) if restartable else steps
        while done < steps and failure is None:
            size = min(size, steps - done)
            started = clock.perf_counter()
            failure, cause = _solve_block(mbs, solver_settings, done * step, size, step)
            failed_at = mbs.systemData.GetTime()
            block, diverged = recorder.block(skip=1 if done else 0)  # a later block's first row is the previous block's last
            if diverged:
                failed_at = recorder.time[recorder.filled]
                failure = failure or "the solution became non-finite"
            done += size
            if log is not None:
                log.send(block, last=failure is not None or done == steps)
            if bar is not None:
                bar.update(size)
                bar.set_postfix_str(f"t = {done * step:.4g} of {t_end:g} s", refresh=False)
            # blocks of about BLOCK_SECONDS of wall time: each block costs a solver start and a Rerun call per entity
            per_step = max(clock.perf_counter() - started, 1e-9) / size
            size = max(LEAST_BLOCK, int(BLOCK_SECONDS / per_step))
        history = recorder.history()
        recorder.warn_if_saturated(owner)
        if failure is None and modal_at:
            history = dataclasses.replace(history, modes=_modes_along(mbs, history, modal_at))
        if log is not None:
            log.finish(history, t_end)
    finally:
        if bar is not None:
            bar.close()
        mbs.systemData.SetSystemState(systemStateList=initial, configuration=exu.ConfigurationType.Initial)
        mbs.systemData.SetODE2Coordinates_tt(coordinates=initial_accelerations, configuration=exu.ConfigurationType.Initial)
        mbs.systemData.SetODE1Coordinates_t(initial_rates, exu.ConfigurationType.Initial)
        if rrd is not None and stream is not None:
            stream.disconnect()  # flushes and writes the footer: the file is complete, also after a failure
    if failure is not None:
        message = f"{owner}: at t = {failed_at:.6g} s (after {len(history)} recorded steps): {failure}"
        if len(history) > 1 and (growth := _divergence(history)) is not None:
            message += (
                f"; before it the largest |coordinate| grew from {growth[0]:.3g} (the run's first percent) to "
                f"{growth[1]:.3g}: the model diverges (an unstable mode? exumodal modes tells)"
            )
        if failed_at <= step * (1 + 1e-9) and solver_settings.timeIntegration.newton.residualMode == 0:
            message += (
                "; at the first step: a model with very stiff elements (a beam's axial stiffness) may need Newton "
                "convergence on increments, settings.timeIntegration.newton.residualMode = 1 with full Newton "
                "(useModifiedNewton = False; on the command line --newton-residual-mode 1), or a smaller step"
            )
        raise SimulationError(message, failed_at) from cause
    return history

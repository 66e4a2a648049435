"""Transient runs: Exudyn's integrator, every step recorded, Rerun files complete and readable.

Expected values: closed forms of the 1-DOF step response of the reference
(Eq. 24: static deflection F / (k + Kp)), the trapezoidal rule's exact
discrete solution of an undamped oscillator (its energy conserved, its
frequency (2 / h) atan(omega h / 2)) and the TimeHistory itself for the
round trip through Rerun's own reader.
"""

import math
import os
import stat
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D
from helpers import blueprint_views, read_rrd, rrd_entities, rrd_verifies
from numpy.testing import assert_allclose

import exumodal
import exumodal.rerun
from exumodal import transient
from exumodal.models import one_dof
from exumodal.transient import simulate


def scenario(mbs, name):
    return one_dof.build(mbs, **{s.name: s for s in one_dof.TABLE1}[name].parameters())


def test_history_records_every_step(mbs):
    handles = scenario(mbs, "VI")
    history = simulate(mbs, 8.0, step=5e-4)
    assert len(history) == 16001
    assert_allclose(np.diff(history.time), 5e-4, rtol=1e-9)
    assert history.labels == exumodal.linearize(mbs, at="static").labels
    assert history.controller_names == (handles.controller.name,)
    assert_allclose(history.coordinates[-1], [10.0 / 144.0], rtol=1e-7)  # Eq. 24 at rest: F / (k + Kp)
    x, v = history.coordinates[:, 0], history.velocities[:, 0]
    assert_allclose(history.controller_forces[:, 0], -44.0 * x - 4.8 * v, rtol=1e-12, atol=1e-15)
    assert_allclose(history.controller_references, 0.0)
    assert_allclose(np.gradient(x, history.time)[100:-100], v[100:-100], rtol=1e-3, atol=1e-6)


def test_repeated_runs_reuse_sensors_and_agree(mbs):
    scenario(mbs, "III")
    first = simulate(mbs, 1.0)
    sensors = mbs.systemData.NumberOfSensors()
    second = simulate(mbs, 1.0)
    assert mbs.systemData.NumberOfSensors() == sensors
    assert np.array_equal(first.coordinates, second.coordinates)


def test_rrd_round_trip(mbs, tmp_path):
    """The file verifies, and Rerun's reader gives back the rows, times and values of the TimeHistory."""
    scenario(mbs, "V")
    path = tmp_path / "run.rrd"
    history = simulate(mbs, 2.0, rrd=path, entity="one_dof/V")
    assert rrd_verifies(path)
    series = read_rrd(path)
    name = history.names[0]
    assert name == "node0/x"  # the Node1D's Exudyn name and what its coordinate is
    expected = {
        f"/one_dof/V/coordinates/{name}": history.coordinates[:, 0],
        f"/one_dof/V/velocities/{name}": history.velocities[:, 0],
        f"/one_dof/V/controllers/pd0: sensed {name}": history.coordinates[:, 0],
        "/one_dof/V/controllers/pd0: reference": history.controller_references[:, 0],
        "/one_dof/V/controller_forces/pd0": history.controller_forces[:, 0],
    }
    assert set(series) == set(expected)
    for path_, values in expected.items():
        times, logged = series[path_]
        assert len(times) == len(history) == 4001
        assert_allclose(times, history.time, rtol=0, atol=5e-10)  # Rerun stores whole nanoseconds
        assert_allclose(logged, values, rtol=0, atol=0)


def test_several_runs_into_one_recording(tmp_path):
    """Each run logged into one stream adds its tab to the file's default blueprint; a run without controllers has no controller views."""
    path = tmp_path / "two.rrd"
    stream = exumodal.rerun.open_file(path)
    systems = []
    for entity, name in (("a", "I"), ("b", "II")):
        container = exu.SystemContainer()
        systems.append(container)
        mbs = container.AddSystem()
        scenario(mbs, name)
        simulate(mbs, 0.5, recording=stream, entity=entity)
    stream.disconnect()
    assert rrd_verifies(path)
    assert {entity.split("/")[1] for entity in read_rrd(path)} == {"a", "b"}
    titles = {title for _, title, _ in blueprint_views(path)}
    assert titles == {"a: 3-D", "a: coordinates", "a: velocities", "b: 3-D", "b: coordinates", "b: velocities", "b: controllers: sensed and reference", "b: controller forces"}


def failing_system(mbs, fail_after):
    """A mass on a spring whose force user function raises after ``fail_after`` seconds."""
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialVelocities=[1.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    calls = []

    def spring(mbs_, t, item, u, v, k, d, offset):
        calls.append(t)
        if t > fail_after:
            raise ValueError("the spring broke")
        return k * u

    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=100.0, springForceUserFunction=spring))
    return calls


def test_failure_part_way_leaves_a_complete_file(mbs, tmp_path):
    failing_system(mbs, fail_after=0.3)
    path = tmp_path / "failed.rrd"
    with pytest.raises(exumodal.SimulationError, match=r"simulate: at t = 0\.3005 s \(after 601 recorded steps\): Exudyn's solver failed \(.*ValueError: the spring broke\)$") as caught:
        simulate(mbs, 2.0, rrd=path, entity="broken")
    assert caught.value.time == pytest.approx(0.3005)
    assert isinstance(caught.value.__cause__, Exception)
    assert rrd_verifies(path)
    times, values = read_rrd(path)["/broken/coordinates/node1/x"]
    assert len(times) == 601 and times[-1] == pytest.approx(0.3)
    assert_allclose(values[:50], np.sin(10.0 * times[:50]) / 10.0, atol=1e-5)  # x = v0 sin(w t) / w before the failure


def test_diverging_run_reports_when(mbs, tmp_path):
    """k = -4e6 N/m on 1 kg: x grows like e^{2000 t} and overflows long before t_end."""
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialVelocities=[1.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=-4e6))
    path = tmp_path / "diverged.rrd"
    with pytest.raises(exumodal.SimulationError) as caught:
        simulate(mbs, 2.0, rrd=path)
    assert 0.1 < caught.value.time < 0.5  # e^{2000 t} passes 1e300 at t ~ 0.35 s
    assert rrd_verifies(path)
    times, values = read_rrd(path)["/model/coordinates/node1/x"]
    assert np.all(np.isfinite(values)) and times[-1] < caught.value.time


@pytest.mark.parametrize("where", ["missing-folder", "read-only-folder"])
def test_unwritable_rrd_fails_before_the_run(mbs, tmp_path, where):
    calls = failing_system(mbs, fail_after=1e9)
    if where == "missing-folder":
        path = tmp_path / "nowhere" / "run.rrd"
    else:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
        if os.access(folder, os.W_OK):  # root writes into read-only folders: use a read-only file system
            folder = Path("/sys")
        path = folder / "run.rrd"
    with pytest.raises(exumodal.OutputPathError, match="cannot write the Rerun file"):
        simulate(mbs, 1.0, rrd=path)
    assert calls == []  # the solver never ran


def test_rerun_off_is_reported(mbs, tmp_path, monkeypatch):
    scenario(mbs, "I")
    monkeypatch.setenv("RERUN", "off")
    path = tmp_path / "off.rrd"
    with pytest.warns(exumodal.RerunDisabledWarning, match="RERUN=off in the environment: nothing is written"):
        history = simulate(mbs, 0.1, rrd=path)
    assert len(history) == 201 and not path.exists()


def test_an_end_between_steps_runs_to_the_next_step(mbs):
    """Issue 22: --step 3e-4 --t-end 10 was refused (10 / 3e-4 is no whole number). Now the run takes steps of 3e-4
    to the first one after t_end: 33334 steps, to 10.0002 s, every one of the size asked for."""
    one_dof.build(mbs, k=100.0, force=10.0)
    mbs.Assemble()
    history = simulate(mbs, 10.0, step=3e-4)
    assert len(history) == 33335
    assert_allclose(np.diff(history.time), 3e-4, rtol=1e-9)
    assert_allclose(history.time[-1], 33334 * 3e-4, rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(t_end=-1.0), exumodal.ParameterError, "simulate: t_end must be > 0, got -1.0"),
        (dict(t_end=1.0, step=0.0), exumodal.ParameterError, "simulate: step must be > 0, got 0.0"),
        (dict(t_end="1"), exumodal.InputTypeError, "simulate: t_end must be a real number"),
        (dict(t_end=1.0, spectral_radius=1.5), exumodal.ParameterError, r"spectral_radius must be in \[0, 1\]"),
        (dict(t_end=1.0, rrd="a.rrd", recording=object()), exumodal.InputTypeError, "give rrd or recording, not both"),
        (dict(t_end=1.0, recording=object()), exumodal.InputTypeError, "simulate: recording must be a rerun.RecordingStream, got object"),
        (dict(t_end=1.0, modal_at=0.5), exumodal.InputTypeError, r"simulate: modal_at must be a sequence of times \[s\], e.g. \[0.5\], got 0.5 \(float\)"),
        (dict(t_end=1.0, modal_at="0.5"), exumodal.InputTypeError, "simulate: modal_at must be a sequence of times"),
        (dict(t_end=1.0, modal_at=[None]), exumodal.InputTypeError, r"simulate: modal_at\[0\] must be a real number, got None"),
        (dict(t_end=1.0, scene_rate=0.0), exumodal.ParameterError, "simulate: scene_rate must be > 0, got 0.0"),
        (dict(t_end=1.0, progress="yes"), exumodal.InputTypeError, r"simulate: progress must be True, False or None"),
        (dict(t_end=1.0, entity=""), exumodal.ParameterError, "simulate: entity must be a Rerun entity path such as 'one_dof/VI'.*got ''"),
        (dict(t_end=1.0, entity="/lead/"), exumodal.ParameterError, "without a leading or trailing '/', got '/lead/'"),
        (dict(t_end=1.0, entity="a b"), exumodal.ParameterError, "got 'a b'"),
        (dict(t_end=1.0, entity="a//b"), exumodal.ParameterError, "separated by single '/'.*got 'a//b'"),
        (dict(t_end=1.0, entity=3), exumodal.InputTypeError, r"simulate: entity must be a Rerun entity path \(a str such as 'one_dof/VI'\), got 3 \(int\)"),
    ],
    ids=[
        "negative-time", "zero-step", "string-time", "spectral-radius", "rrd-and-recording", "recording-not-a-stream",
        "modal-at-scalar", "modal-at-string", "modal-at-none", "scene-rate-zero", "progress-string", "entity-empty", "entity-slashes",
        "entity-space", "entity-double-slash", "entity-int",
    ],
)
def test_bad_arguments(mbs, kwargs, error, message):
    scenario(mbs, "I")
    with pytest.raises(error, match=message):
        simulate(mbs, **kwargs)


def test_modal_at_is_logged(mbs, tmp_path):
    """Modes at chosen times are in the history and in the Rerun file (scenario VI: linear, so constant), drawn as
    markers at those times (as lines they stopped at the last one while the run went on: issue 22)."""
    scenario(mbs, "VI")
    path = tmp_path / "modes.rrd"
    with pytest.warns(exumodal.NonEquilibriumWarning):  # the states along the run are not equilibria
        history = simulate(mbs, 1.0, rrd=path, modal_at=[0.0, 0.5, 1.0])
    assert [time for time, _ in history.modes] == [0.0, 0.5, 1.0]
    for _, result in history.modes:
        assert_allclose(result.damping_ratios, [0.5], atol=1e-12)
    series = read_rrd(path)
    times, values = series["/model/modes/frequencies/mode1 f_d [Hz]"]
    assert_allclose(times, [0.0, 0.5, 1.0])
    assert_allclose(values, 12.0 * np.sqrt(0.75) / (2 * np.pi), rtol=1e-12)  # Table 1, VI: f_d = 1.654 Hz
    assert_allclose(series["/model/modes/frequencies/mode1 f_n [Hz]"][1], 12.0 / (2 * np.pi), rtol=1e-12)  # f_n = sqrt(144) / 2 pi
    assert "SeriesPoints:names" in rrd_entities(path)["/model/modes/frequencies"]
    with pytest.raises(exumodal.ParameterError, match=r"modal_at times must be within 0 ... t_end=1.0 s, got \[2.0\]"):
        simulate(mbs, 1.0, modal_at=[2.0])


def test_settings_are_copied_and_used(mbs):
    """The caller's Exudyn settings are the base (here Newmark's average acceleration by another name) and stay unchanged."""
    scenario(mbs, "III")
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.newton.useModifiedNewton = False
    settings.timeIntegration.endTime = 123.0
    history = simulate(mbs, 1.0, settings=settings)
    assert len(history) == 2001 and settings.timeIntegration.endTime == 123.0
    assert_allclose(history.coordinates, simulate(mbs, 1.0).coordinates, rtol=1e-9, atol=1e-12)
    with pytest.raises(exumodal.InputTypeError, match="settings must be an exudyn.SimulationSettings, got dict"):
        simulate(mbs, 1.0, settings={})


def beam_settings(*, modified, tolerance):
    """Newton converging on the increments (residualMode 1), modified or full, at a relative tolerance."""
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    newton = settings.timeIntegration.newton
    newton.residualMode, newton.useModifiedNewton, newton.relativeTolerance = 1, modified, tolerance
    return settings


def test_modified_newton_on_increments_is_warned_and_off_by_more_than_its_tolerance():
    """The loaded ANCF cantilever of test_static_search.py, 0.2 s: with modified Newton and the test on increments
    (the flexible-body settings the README recommended before issue 21) the velocities are 4.7e-4 off those of full
    Newton at 1e-12 (1.1e-2 after 3 s, which made verify fail in 4 of 8 runs), though the tolerance is 1e-9: a small
    increment of a slowly converging iteration is no small error. simulate warns; full Newton at 1e-9 is the 1e-12
    run."""
    from test_static_search import CANTILEVER, cantilever

    def velocities(settings):
        mbs = exu.SystemContainer().AddSystem()
        cantilever(mbs, **CANTILEVER)
        return simulate(mbs, 0.2, 1e-4, spectral_radius=0.9, settings=settings).velocities

    reference = velocities(beam_settings(modified=False, tolerance=1e-12))
    with pytest.warns(exumodal.AccuracyWarning, match=r"useModifiedNewton = False"):
        modified = velocities(beam_settings(modified=True, tolerance=1e-9))
    full = velocities(beam_settings(modified=False, tolerance=1e-9))
    assert np.linalg.norm(modified - reference) > 1e-4 * np.linalg.norm(reference)
    assert np.linalg.norm(full - reference) < 1e-8 * np.linalg.norm(reference)


@pytest.mark.parametrize("spectral_radius", [1.0, 0.0, 0.5], ids=["trapezoidal", "rho-0", "rho-0.5"])
def test_blocks_continue_the_run(monkeypatch, spectral_radius):
    """A run integrated in blocks (each from the previous one's end state and algorithmic accelerations) equals the run in one block.

    Spectral radius 0 and 1 to round-off; in between, generalized-alpha keeps state a restart
    cannot carry (restarts changed the chain's run by 4e-6 relative): such runs are one block."""
    from exumodal.models import chain

    def run(first, least, seconds):
        monkeypatch.setattr(transient, "FIRST_BLOCK", first)
        monkeypatch.setattr(transient, "LEAST_BLOCK", least)
        monkeypatch.setattr(transient, "BLOCK_SECONDS", seconds)
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        chain.build(mbs, n=5, damping=0.5, controllers=[dict(sensor=1, actuator=4, kp=30.0, kd=1.0)])
        return simulate(mbs, 2.0, spectral_radius=spectral_radius)

    whole, blocks = run(10**9, 10**9, 1e9), run(137, 137, 0.0)  # one block; blocks of 137 steps (30 of them)
    assert len(whole) == len(blocks) == 4001
    assert_allclose(blocks.time, whole.time, rtol=0, atol=1e-12)
    scale = np.abs(whole.coordinates).max()
    assert_allclose(blocks.coordinates, whole.coordinates, rtol=0, atol=1e-12 * scale)


def oscillator_energy(history, m, k, x_static):
    """E = m v^2 / 2 + k (x - x_static)^2 / 2 per step: constant for the exact undamped motion about the equilibrium."""
    x, v = history.coordinates[:, 0], history.velocities[:, 0]
    return 0.5 * m * v**2 + 0.5 * k * (x - x_static) ** 2


@pytest.mark.parametrize("step", [0.01, 0.02], ids=["omega-h-0.1", "omega-h-0.2"])
def test_default_run_is_the_trapezoidal_rule_without_numerical_damping(mbs, step):
    """An undamped 1-DOF oscillator (m = 1 kg, k = 100 N/m, omega = 10 rad/s) released from rest under F = 10 N
    swings about x_s = F / k with amplitude x_s, for about 20 periods. simulate's documented default, spectral
    radius 1, is the trapezoidal rule, whose step map has |z| = 1 for an undamped mode: the samples are exactly
    x_n = x_s (1 - cos(omega_h t_n)), v_n = x_s omega sin(omega_h t_n), omega_h = (2 / h) atan(omega h / 2)
    (on a linear system the rule is the implicit midpoint rule, which conserves quadratic invariants: Hairer,
    Lubich, Wanner, "Geometric Numerical Integration", 2nd ed. 2006, Sec. IV.2), so the energy
    m v^2 / 2 + k (x - x_s)^2 / 2 = k x_s^2 / 2 is conserved and the amplitude after N periods is x_s, to
    round-off: 1e-12 (observed 5e-15 over 1300 steps). Its period is 2 pi / omega_h, longer
    than 2 pi / omega by (omega h)^2 / 12 relative to leading order (next term (omega h)^2 / 15 of it). Numerical
    damping (spectral radius 0.9) loses energy: 2.4e-5 and 1.6e-4 here."""
    m, k, force = 1.0, 100.0, 10.0
    omega, x_static, t_end = math.sqrt(k / m), force / k, 13.0
    one_dof.build(mbs, m=m, k=k, c=0.0, force=force)
    history = simulate(mbs, t_end, step=step)  # the default spectral radius
    assert len(history) == round(t_end / step) + 1
    energy = oscillator_energy(history, m, k, x_static)
    assert_allclose(energy, 0.5 * k * x_static**2, rtol=1e-12)
    x, v = history.coordinates[:, 0], history.velocities[:, 0]
    amplitude = np.hypot(x - x_static, v / omega)  # sqrt(2 E / k)
    assert_allclose(amplitude[-1], x_static, rtol=1e-12)
    omega_h = 2.0 / step * math.atan(omega * step / 2.0)
    assert_allclose(x, x_static * (1.0 - np.cos(omega_h * history.time)), rtol=0, atol=1e-11 * x_static)
    assert_allclose(v, x_static * omega * np.sin(omega_h * history.time), rtol=0, atol=1e-11 * x_static * omega)
    # the period from the samples alone: a sampled sinusoid d_n obeys d_(n+1) + d_(n-1) = 2 cos(omega_h h) d_n
    d = x - x_static
    cosine = np.sum(d[1:-1] * (d[2:] + d[:-2])) / (2.0 * np.sum(d[1:-1] ** 2))
    period = 2.0 * math.pi * step / math.acos(cosine)
    assert_allclose(period, 2.0 * math.pi / omega_h, rtol=1e-10)
    assert_allclose(period * omega / (2.0 * math.pi) - 1.0, (omega * step) ** 2 / 12.0, rtol=(omega * step) ** 2 / 10.0)
    damped = simulate(mbs, t_end, step=step, spectral_radius=0.9)
    assert oscillator_energy(damped, m, k, x_static)[-1] < (1.0 - 1e-5) * energy[0]


def test_progress_bar(mbs, capsys):
    """progress=True shows tqdm's bar on stderr (steps and simulated time); None shows none when stderr is not a terminal."""
    scenario(mbs, "I")
    simulate(mbs, 1.0, progress=True)
    err = capsys.readouterr().err
    assert "simulate: 100%" in err and "2000/2000" in err and "t = 1 of 1 s" in err
    simulate(mbs, 1.0)
    simulate(mbs, 1.0, progress=False)
    assert capsys.readouterr().err == ""


def test_a_diverging_run_says_so_without_numpy_overflow_warnings(mbs, tmp_path):
    """Issue 22: a diverging transient showed only numpy's "overflow encountered in cast" (Rerun's 32-bit floats).
    The mass held by a PD of negative gains (kp = -50, kd = -20 on k = 100: lambda^2 - 20 lambda + 50 = 0, a real
    root 17.07 1/s) grows as e^(17.07 t) until Exudyn's solver fails: the error says how far it grew, and logging
    the run to Rerun raises no RuntimeWarning."""
    import warnings

    one_dof.build(mbs, k=100.0, kp=-50.0, kd=-20.0, force=10.0)
    mbs.Assemble()
    assert_allclose(max(exumodal.modal_analysis(mbs, at="static").eigenvalues.real), 10.0 + np.sqrt(50.0), rtol=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(exumodal.SimulationError, match=r"the largest \|coordinate\| grew from .* \(the run's first percent\) to .*e\+\d+: the model diverges") as failure:
            simulate(mbs, 40.0, rrd=tmp_path / "diverging.rrd")
    assert 10.0 < failure.value.time < 40.0
    assert rrd_verifies(tmp_path / "diverging.rrd")  # complete, also after the failure

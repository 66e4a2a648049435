"""exumodal in Rerun: the 3-D scene of a transient and the animated mode shapes, read back with Rerun's reader.

Expected values: closed forms of the models' kinematics (a Mass1D at x, a planar node at its reference
plus displacement, the radar's joint rotations Rx Ry Rz Rx), Exudyn's own positions at the same
coordinates (beam centre lines), and q0 + a Re(phi e^{i theta}) of the computed shapes.
Rerun stores positions and rotations in 32 bits: they agree to 1e-6 relative.
"""

import math
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
import rerun as rr
from helpers import blueprint_views, rrd_components, rrd_entities, rrd_verifies
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import chain, flexible_arm, hinged_box, radar
from exumodal.linearize import rotation_coordinates
from exumodal.rerun import coordinate_names
from exumodal.rerun.modes import ANIMATED_MODES, FRACTION, PHASES
from exumodal.rerun.scene import BEAM_SAMPLES

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FLOAT32 = 1e-6  # relative precision of what Rerun stores in 32 bits
V = exu.ConfigurationType.Visualization


def frames(path, entity, component):
    """{time: array of the rows' values} of a component, sorted by time."""
    rows = rrd_components(path, entity, component)
    return {key: np.array(value[0] if component.endswith("mat3x3") or component.endswith("translation") else value, dtype=float) for key, value in sorted(rows.items())}


def rows_at(history, times):
    return [int(np.argmin(np.abs(history.time - t))) for t in times]


def rotation_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def arm_settings():
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.newton.residualMode = 1  # the beam's stiff axial terms (models/flexible_arm.py) ...
    settings.timeIntegration.newton.useModifiedNewton = False  # ... with full Newton: small increments, small error
    return settings


# --------------------------------------------------------------------------
# the 3-D scene of a transient
# --------------------------------------------------------------------------


def test_chain_masses_springs_and_controller_points(mbs, tmp_path):
    """A chain of Mass1D: each mass at (x_i, 0, 0); each spring a line from the previous mass (ground: the origin);
    the controller's sensed point at its mass and its reference point at (x_ref, 0, 0), a line between them, and one
    label (two overlapped where the error is small: issue 22)."""
    chain.build(mbs, n=3, damping=0.5, controllers=[dict(sensor=1, actuator=2, kp=30.0, kd=1.0, reference=0.02)])
    path = tmp_path / "chain.rrd"
    history = exumodal.simulate(mbs, 1.0, 1e-3, rrd=path, entity="chain", scene_rate=20.0)
    assert rrd_verifies(path)
    masses = frames(path, "/chain/scene/masses", "Points3D:positions")
    springs = frames(path, "/chain/scene/connectors", "LineStrips3D:strips")
    points = frames(path, "/chain/scene/controllers", "Points3D:positions")
    errors = frames(path, "/chain/scene/controller_errors", "LineStrips3D:strips")
    (labels,) = rrd_components(path, "/chain/scene/controllers", "Points3D:labels").values()
    assert list(labels) == ["pd0: sensed (green), reference (red)", ""]
    assert list(masses) == pytest.approx(np.arange(0.0, 1.0001, 0.05))  # 20 frames per simulated second, the last one included
    for (time, logged), row in zip(masses.items(), rows_at(history, masses)):
        x = history.coordinates[row]
        expected = np.column_stack([x, np.zeros(3), np.zeros(3)])
        assert_allclose(logged, expected, rtol=0, atol=FLOAT32 * 0.2)
        ends = np.array([[[0.0, 0.0, 0.0], expected[0]], [expected[0], expected[1]], [expected[1], expected[2]]])
        assert_allclose(springs[time], ends, rtol=0, atol=FLOAT32 * 0.2)
        assert_allclose(points[time], [expected[1], [0.02, 0.0, 0.0]], rtol=0, atol=FLOAT32 * 0.2)
        assert_allclose(errors[time], [[expected[1], [0.02, 0.0, 0.0]]], rtol=0, atol=FLOAT32 * 0.2)


def test_a_joint_is_drawn_at_its_pivot(mbs, tmp_path):
    """The hinged box swings about its revolute joint at the origin: the joint's two markers coincide there in every
    frame, so its line has no length; its ends are drawn, and its axis, z, through them (before issue 22 the box hung
    from nothing)."""
    hinged_box.build(mbs, angle=0.1)
    path = tmp_path / "box.rrd"
    exumodal.simulate(mbs, 0.5, rrd=path, scene_rate=10.0)
    ends = frames(path, "/model/scene/connector_ends", "Points3D:positions")
    axes = frames(path, "/model/scene/joint_axes", "LineStrips3D:strips")
    assert len(ends) == len(axes) == 6
    for points, (axis,) in zip(ends.values(), axes.values()):
        assert_allclose(points, np.zeros((2, 3)), atol=FLOAT32)
        assert_allclose(axis[:, :2], 0.0, atol=FLOAT32)  # the hinge's axis: z, through the pivot
        assert axis[0, 2] == pytest.approx(-axis[1, 2]) and axis[1, 2] > 0


@pytest.mark.parametrize("node_type, rotations", [("rxyz", 3), ("euler-parameters", 4), ("rotation-vector", 3)])
def test_rotations_are_plotted_apart_from_lengths(mbs, tmp_path, node_type, rotations):
    """A rigid body's position (m) and rotation parameters (rad, or Euler parameters) in views of their own, coordinates
    and velocities alike (before issue 22 one plot mixed them)."""
    hinged_box.build(mbs, node_type=node_type)
    assert rotation_coordinates(mbs) == (False,) * 3 + (True,) * rotations
    path = tmp_path / "box.rrd"
    exumodal.simulate(mbs, 0.1, rrd=path)
    titles = {title for kind, title, _ in blueprint_views(path) if kind == "TimeSeries"}
    assert {"model: coordinates", "model: coordinates: rotations", "model: velocities", "model: velocities: rotations"} <= titles


def test_flexible_arm_bodies_and_beam_centre_lines(mbs, tmp_path):
    """The hub's pose is its node's (origin, rotation about z by the hub angle); each beam element's centre line
    runs from its first to its last node (reference + displacement) through Exudyn's own positions along it;
    the tip sensor's points are the tip node and the tip moved to the reference."""
    arm = flexible_arm.build(mbs, n_elements=4, kp=8.0, kd=0.5, sensor="tip", tip_mass=0.05, reference=lambda t: (0.1 * t, 0.1))
    path = tmp_path / "arm.rrd"
    history = exumodal.simulate(mbs, 0.5, 1e-3, rrd=path, entity="arm", settings=arm_settings(), scene_rate=10.0)
    assert rrd_verifies(path)
    hub = mbs.GetObject(arm.hub)["name"]
    translations = frames(path, f"/arm/scene/bodies/{hub}", "Transform3D:translation")
    rotations = frames(path, f"/arm/scene/bodies/{hub}", "Transform3D:mat3x3")
    strips = frames(path, "/arm/scene/beams", "LineStrips3D:strips")
    points = frames(path, "/arm/scene/controllers", "Points3D:positions")
    assert len(translations) == len(strips) == 6
    hub_angle, tip_y = history.column(exumodal.CoordinateLabel(arm.hub_node, 2)), history.column(exumodal.CoordinateLabel(arm.tip_node, 1))
    for time, row in zip(translations, rows_at(history, translations)):
        q = history.coordinates[row]
        assert_allclose(translations[time], [0.0, 0.0, 0.0], atol=1e-12)  # the hub's joint
        assert_allclose(np.reshape(rotations[time], (3, 3)).T, rotation_z(q[hub_angle]), rtol=0, atol=FLOAT32)  # column-major
        lines = strips[time]
        assert lines.shape == (4, BEAM_SAMPLES, 3)
        mbs.systemData.SetODE2Coordinates(q, configuration=V)
        for element, line in zip(arm.elements, lines):
            first, last = mbs.GetObject(element)["nodeNumbers"][0], mbs.GetObject(element)["nodeNumbers"][-1]
            for node, logged in ((first, line[0]), (last, line[-1])):
                reference = mbs.GetNode(node)["referenceCoordinates"]
                x, y = (history.coordinates[row, history.column(exumodal.CoordinateLabel(node, k))] for k in (0, 1))
                assert_allclose(logged, [reference[0] + x, reference[1] + y, 0.0], rtol=0, atol=FLOAT32)
            length = mbs.GetObject(element)["length"]
            middle = mbs.GetObjectOutputBody(element, exu.OutputVariableType.Position, [length / 8, 0.0, 0.0], configuration=V)
            assert_allclose(line[BEAM_SAMPLES // 2 + 1], middle, rtol=0, atol=FLOAT32)  # sample 5 of 9: x = L/8 from the centre
        tip = np.array([1.0 + q[tip_y - 1], q[tip_y], 0.0])
        assert_allclose(points[time], [tip, tip + [0.0, 0.1 * time - q[tip_y], 0.0]], rtol=0, atol=FLOAT32)  # x_ref = 0.1 t


def test_radar_links_follow_the_joint_angles(mbs, tmp_path):
    """The dish's pose is the kinematic tree's: at the elevation axis, rotated by Rx(bend_x) Ry(bend_y) Rz(azimuth) Rx(elevation)."""
    trajectory = radar.SatellitePass(max_elevation=1.2, culmination_time=2.0, time_scale=3.0)
    handles = radar.build(mbs, azimuth_reference=trajectory.azimuth, elevation_reference=trajectory.elevation)
    path = tmp_path / "radar.rrd"
    history = exumodal.simulate(mbs, 2.0, 5e-3, rrd=path, entity="radar")
    assert rrd_verifies(path)
    assert {"/radar/scene/bodies/mast", "/radar/scene/bodies/turntable", "/radar/scene/bodies/dish"} <= set(rrd_entities(path))
    translations = frames(path, "/radar/scene/bodies/dish", "Transform3D:translation")
    rotations = frames(path, "/radar/scene/bodies/dish", "Transform3D:mat3x3")
    # 60 frames per simulated second are every 3.33 steps of 5 ms: every 3rd step, and the last
    assert_allclose(list(rotations), np.append(history.time[::3], history.time[-1]), rtol=0, atol=1e-9)
    columns = {name: history.column(name) for name in ("bend_x", "bend_y", "azimuth", "elevation")}
    for time, row in zip(rotations, rows_at(history, rotations)):
        angle = {name: history.coordinates[row, column] for name, column in columns.items()}
        mast = rotation_x(angle["bend_x"]) @ rotation_y(angle["bend_y"])
        expected = mast @ rotation_z(angle["azimuth"]) @ rotation_x(angle["elevation"])
        assert_allclose(np.reshape(rotations[time], (3, 3)).T, expected, rtol=0, atol=FLOAT32)
        assert_allclose(translations[time], mast @ [0.0, 0.0, 6.0], rtol=0, atol=6 * FLOAT32)  # mast 5 m + elevation axis 1 m
    assert history.names == ("bend_x", "bend_y", "azimuth", "elevation")
    assert handles.boresight(mbs) @ handles.boresight(mbs) == pytest.approx(1.0)


def test_rigid_body_pose_and_mesh(mbs, tmp_path):
    """A 3-D pendulum on Euler parameters with Exudyn graphics: its pose is (its node's position, the rotation of its
    Euler parameters), and a vertex of its mesh, moved by that pose, is where Exudyn puts that body point."""
    import exudyn.graphics as graphics
    from exudyn.utilities import InertiaCuboid
    from scipy.spatial.transform import Rotation

    ground = mbs.CreateGround()
    body = mbs.CreateRigidBody(
        inertia=InertiaCuboid(1000.0, [0.1, 0.6, 0.1]).Translated([0.0, -0.3, 0.0]),
        initialAngularVelocity=[0.5, 0.0, 2.0],
        gravity=[0.0, -9.81, 0.0],
        graphicsDataList=[graphics.Brick([0.0, -0.3, 0.0], [0.1, 0.6, 0.1], color=graphics.color.red)],
    )
    mbs.CreateSphericalJoint(itemNumbers=[ground, body], position=[0.0, 0.0, 0.0])
    path = tmp_path / "pendulum.rrd"
    history = exumodal.simulate(mbs, 1.0, 1e-3, rrd=path, entity="pendulum", scene_rate=10.0)
    assert rrd_verifies(path)
    name = mbs.GetObject(body)["name"]
    translations = frames(path, f"/pendulum/scene/bodies/{name}", "Transform3D:translation")
    rotations = frames(path, f"/pendulum/scene/bodies/{name}", "Transform3D:mat3x3")
    vertices = np.array(rrd_components(path, f"/pendulum/scene/bodies/{name}", "Mesh3D:vertex_positions")[None])
    node = mbs.GetObject(body)["nodeNumber"]
    columns = list(mbs.systemData.GetNodeLTGODE2(node))
    for time, row in zip(rotations, rows_at(history, rotations)):
        q = history.coordinates[row, columns] + mbs.GetNode(node)["referenceCoordinates"]
        e0, e1, e2, e3 = q[3:]
        assert_allclose(translations[time], q[:3], rtol=0, atol=FLOAT32)
        rotation = np.reshape(rotations[time], (3, 3)).T
        assert_allclose(rotation, Rotation.from_quat([e1, e2, e3, e0]).as_matrix(), rtol=0, atol=2 * FLOAT32)
        mbs.systemData.SetODE2Coordinates(history.coordinates[row], configuration=V)
        corner = vertices[0]
        exudyn_corner = mbs.GetObjectOutputBody(body, exu.OutputVariableType.Position, list(corner), configuration=V)
        assert_allclose(translations[time] + rotation @ corner, exudyn_corner, rtol=0, atol=2 * FLOAT32)
    assert np.ptp([r[0] for r in rotations.values()]) > 0.05  # it swings (R_xx from 1 to 0.92)


def test_no_scene_and_no_empty_views(tmp_path):
    """scene_rate=None leaves the 3-D scene out; Table 1's file has a view per run and group that has data, none for
    scenario I's absent controller, and the modes panel of modal_at names f_n and f_d."""
    from exumodal import table1

    path = tmp_path / "table1.rrd"
    table1.reproduce(rrd=path)
    entities = rrd_entities(path)
    views = blueprint_views(path)
    assert {title for _, title, _ in views if title.startswith("one_dof/I:")} == {"one_dof/I: 3-D", "one_dof/I: coordinates", "one_dof/I: velocities"}
    for kind, title, origin in views:
        assert any(entity == origin or entity.startswith(origin + "/") for entity in entities), f"empty view {title!r} of {origin}"
    assert len(views) == 6 * 5 - 2  # per scenario: 3-D, coordinates, velocities, controllers, forces; scenario I has no controller


def test_scene_rate_none(mbs, tmp_path):
    chain.build(mbs, n=2)
    path = tmp_path / "plots.rrd"
    exumodal.simulate(mbs, 0.1, rrd=path, scene_rate=None)
    assert not any("/scene" in entity for entity in rrd_entities(path))
    assert "3D" not in {kind for kind, _, _ in blueprint_views(path)}


def test_nothing_to_draw_gives_no_3d_view(mbs, tmp_path):
    """Coordinates without a position (an ObjectGenericODE2 on a NodeGenericODE2): plots only, modes as a table only."""
    from exudyn.itemInterface import NodeGenericODE2, ObjectGenericODE2

    node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0, 0.0], initialCoordinates=[0.1, 0.0], initialCoordinates_t=[0.0, 0.0], numberOfODE2Coordinates=2))
    mbs.AddObject(ObjectGenericODE2(nodeNumbers=[node], massMatrix=np.eye(2), stiffnessMatrix=[[200.0, -100.0], [-100.0, 100.0]], dampingMatrix=np.zeros((2, 2))))
    path = tmp_path / "generic.rrd"
    exumodal.simulate(mbs, 0.5, 1e-3, rrd=path)
    assert {kind for kind, _, _ in blueprint_views(path)} == {"TimeSeries"}
    modes_path = tmp_path / "generic_modes.rrd"
    assert exumodal.log_modes(exumodal.modal_analysis(mbs, at="static"), mbs, modes_path) == [None, None]
    assert [kind for kind, _, _ in blueprint_views(modes_path)] == ["TextDocument"]
    assert "not visible" in next(iter(rrd_components(modes_path, "/modes/table", "TextDocument:text").values()))[0]


# --------------------------------------------------------------------------
# names
# --------------------------------------------------------------------------


def test_coordinate_names_follow_the_exudyn_items(mbs):
    """A named coordinate marker names its coordinate; otherwise the node's name and what the coordinate is;
    two coordinates of one name are told apart by their labels."""
    from exudyn.itemInterface import MarkerNodeCoordinate, NodePoint2D, NodeRigidBody2D

    a = mbs.AddNode(NodeRigidBody2D(name="hub", referenceCoordinates=[0.0, 0.0, 0.0]))
    b = mbs.AddNode(NodePoint2D(referenceCoordinates=[1.0, 0.0]))
    mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=a, coordinate=2, name="hub_angle"))
    mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=b, coordinate=0, name="hub/y"))  # the name hub's y gets
    mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=a, coordinate=0))  # Exudyn's default name: no name of its own
    mbs.Assemble()
    assert coordinate_names(mbs) == ("hub/x", "hub/y (node0/q1)", "hub_angle", "hub/y (node1/q0)", "node1/y")


# --------------------------------------------------------------------------
# animated mode shapes
# --------------------------------------------------------------------------


def test_mode_shapes_of_a_chain(mbs, tmp_path):
    """A non-collocated chain (complex shapes): the masses at phase theta are at q0 + a Re(phi e^{i theta}), q0 the
    static equilibrium the modes are about (the result's operating point, by default), with a such that the largest
    displacement is FRACTION of the scene's size (1 m: the masses' reference positions are all 0)."""
    chain.build(mbs, n=3, damping=0.2, controllers=[dict(sensor=0, actuator=2, kp=40.0, kd=2.0)])
    result = exumodal.modal_analysis(mbs, at="static")
    path = tmp_path / "modes.rrd"
    amplitudes = exumodal.log_modes(result, mbs, path, modes=[1, 3])
    assert rrd_verifies(path)
    for number, amplitude in zip((1, 3), amplitudes):
        shape = result.shapes[:, number - 1]
        assert np.abs(shape.imag).max() > 1e-3  # a complex shape: the masses move out of phase
        logged = frames(path, f"/modes/mode{number}/masses", "Points3D:positions")
        assert sorted(logged) == list(PHASES)
        for phase, positions in logged.items():
            x = result.operating_point.coordinates + amplitude * np.real(shape * np.exp(1j * math.radians(phase)))
            assert_allclose(positions, np.column_stack([x, np.zeros(3), np.zeros(3)]), rtol=0, atol=FLOAT32 * 0.1)
        largest = max(np.abs(positions[:, 0] - result.operating_point.coordinates).max() for positions in logged.values())
        assert largest == pytest.approx(FRACTION * 1.0, rel=1e-3)  # sampled every 5 degrees: cos(2.5 deg) = 0.999
    ghost = frames(path, "/modes/undeformed/masses", "Points3D:positions")
    assert list(ghost) == [None]  # static
    q0 = result.operating_point.coordinates  # the static equilibrium the modes are about: the ghost stands there
    assert_allclose(ghost[None], np.column_stack([q0, np.zeros(3), np.zeros(3)]), rtol=0, atol=FLOAT32 * 0.1)
    text = rrd_components(path, "/modes/table", "TextDocument:text")
    assert "| 3 | oscillatory |" in next(iter(text.values()))[0]
    titles = {title for kind, title, _ in blueprint_views(path) if kind == "3D"}
    expected = {
        f"mode {n}: f_n {result.natural_frequencies_hz[n - 1]:.4g} Hz, f_d {result.damped_frequencies_hz[n - 1]:.4g} Hz, "
        f"zeta {result.damping_ratios[n - 1]:.3g} (oscillatory)"
        for n in (1, 3)
    }
    assert titles == expected


def test_mode_shapes_of_the_flexible_arm(mbs, tmp_path):
    """The arm's bending modes: the beam centre line at each phase is Exudyn's at q0 + a Re(phi e^{i theta})."""
    arm = flexible_arm.build(mbs, n_elements=4, kp=20.0, kd=0.5)
    result = exumodal.modal_analysis(mbs, n_modes=3)
    path = tmp_path / "arm_modes.rrd"
    amplitudes = exumodal.log_modes(result, mbs, path, entity="arm/modes")
    assert rrd_verifies(path) and all(a is not None for a in amplitudes)
    q0 = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
    for number, amplitude in enumerate(amplitudes, start=1):
        logged = frames(path, f"/arm/modes/mode{number}/beams", "LineStrips3D:strips")
        for phase in (0, 45, 200):
            q = q0 + amplitude * np.real(result.shapes[:, number - 1] * np.exp(1j * math.radians(phase)))
            mbs.systemData.SetODE2Coordinates(q, configuration=V)
            element = arm.elements[-1]
            length = mbs.GetObject(element)["length"]
            expected = [mbs.GetObjectOutputBody(element, exu.OutputVariableType.Position, [x, 0.0, 0.0], configuration=V) for x in np.linspace(-length / 2, length / 2, BEAM_SAMPLES)]
            assert_allclose(logged[phase][-1], expected, rtol=0, atol=FLOAT32)


def animated_modes(path):
    """The names ("mode3") of the animated modes under /modes of a Rerun file."""
    return {entity.split("/")[2] for entity in rrd_entities(path) if entity.startswith("/modes/mode")}


def test_log_modes_animates_the_lowest_twelve_unless_told(mbs, tmp_path):
    """Each animated mode is a 3-D view and an entity per body (a radar mast of 100 elements logged 202 modes at three
    times into a file the viewer could not open): by default the lowest twelve, and the table says how many are left
    out; ``modes=`` animates any."""
    chain.build(mbs, n=15, damping=0.2, controllers=[dict(sensor=0, kp=20.0, kd=1.0)])
    result = exumodal.modal_analysis(mbs, at="static")
    assert len(result) == 15
    path = tmp_path / "modes.rrd"
    assert len(exumodal.log_modes(result, mbs, path)) == ANIMATED_MODES == 12
    assert rrd_verifies(path)
    assert animated_modes(path) == {f"mode{number}" for number in range(1, 13)}
    (text,) = rrd_components(path, "/modes/table", "TextDocument:text").values()
    assert "| 12 | oscillatory |" in text[0] and "| 13 |" not in text[0]
    assert "3 of the 15 modes are not animated" in text[0]
    chosen = tmp_path / "chosen.rrd"
    exumodal.log_modes(result, mbs, chosen, modes=[15])
    assert animated_modes(chosen) == {"mode15"}
    (text,) = rrd_components(chosen, "/modes/table", "TextDocument:text").values()
    assert "14 of the 15 modes are not animated" in text[0]


def test_modal_at_animates_the_modes_about_the_runs_state(mbs, tmp_path):
    chain.build(mbs, n=2, damping=0.3, force=5.0, controllers=[dict(sensor=0, kp=20.0, kd=1.0)])
    path = tmp_path / "run.rrd"
    with pytest.warns(exumodal.NonEquilibriumWarning, match=r"simulate: modal_at: the states at t = 0.5 s are not equilibria"):
        history = exumodal.simulate(mbs, 1.0, 1e-3, rrd=path, entity="run", modal_at=[0.5])
    q0 = history.coordinates[500]
    (time, result), = history.modes
    logged = frames(path, "/run/mode_shapes/t0.5s/undeformed/masses", "Points3D:positions")
    assert_allclose(logged[None][:, 0], q0, rtol=0, atol=FLOAT32)
    assert {title for _, title, _ in blueprint_views(path)} >= {"run: 3-D", "run/mode_shapes/t0.5s: modes"}


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda r, mbs, p: exumodal.log_modes("modes", mbs, p), exumodal.InputTypeError, "log_modes: result must be an exumodal.ModalResult, got str"),
        (lambda r, mbs, p: exumodal.log_modes(r, "mbs", p), exumodal.InputTypeError, "log_modes: mbs must be an exudyn.MainSystem, got str"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, 3), exumodal.InputTypeError, "rrd_or_stream must be a file path or a rerun.RecordingStream, got int"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, modes=[0]), exumodal.ParameterError, r"modes must be mode numbers 1 ... 2 \(as in the modal table\), got 0"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, modes=2), exumodal.InputTypeError, "modes must be a sequence of mode numbers 1 ... 2, got 2"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, amplitude=-1.0), exumodal.ParameterError, "amplitude must be a finite number > 0 or None, got -1.0"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, entity="a b"), exumodal.ParameterError, "log_modes: entity must be a Rerun entity path"),
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, at=[0.0]), exumodal.ParameterError, r"at must be 2 finite coordinates, got shape \(1,\)"),
        # linearize's word for the operating point: a numpy ValueError before issue 22
        (lambda r, mbs, p: exumodal.log_modes(r, mbs, p, at="static"), exumodal.ParameterError, r"at must be 2 finite coordinates \(None: the result's operating point\), got 'static'"),
    ],
    ids=["result", "mbs", "target", "mode-zero", "modes-scalar", "amplitude", "entity", "at", "at-word"],
)
def test_log_modes_bad_input(mbs, tmp_path, call, error, message):
    chain.build(mbs, n=2, controllers=[dict(sensor=0, kp=20.0)])
    result = exumodal.modal_analysis(mbs, at="static")
    with pytest.raises(error, match=message):
        call(result, mbs, tmp_path / "bad.rrd")


def test_log_modes_of_another_system(mbs, tmp_path):
    chain.build(mbs, n=2)
    other = exu.SystemContainer()
    other_mbs = other.AddSystem()
    chain.build(other_mbs, n=3)
    with pytest.raises(exumodal.ParameterError, match=r"result's coordinates \(3\) are not those of mbs \(2\)"):
        exumodal.log_modes(exumodal.modal_analysis(other_mbs, at="static"), mbs, tmp_path / "other.rrd")


def test_cli_modes_rrd(tmp_path, capsys):
    from exumodal.cli import main

    path = tmp_path / "two.rrd"
    assert main(["modes", str(EXAMPLES / "two_mass_noncollocated.py"), "--at", "static", "--rrd", str(path)]) == 0
    assert "mode" in capsys.readouterr().out and rrd_verifies(path)
    assert [kind for kind, _, _ in blueprint_views(path)].count("3D") == 2
    assert {"/modes/mode1/masses", "/modes/mode2/masses"} <= set(rrd_entities(path))


@pytest.mark.parametrize("size, offset", [([0.1, 0.6, 0.1], [0.0, -0.3, 0.0]), ([0.4, 0.2, 0.3], [0.1, 0.2, -0.05])], ids=["hanging-bar", "offset-brick"])
def test_inertia_box_of_a_body_without_graphics(mbs, size, offset):
    """A body without graphics is drawn as the box of its inertia: for a uniform cuboid's inertia
    (about the reference point, its centre of mass offset), that cuboid."""
    from exudyn.utilities import InertiaCuboid

    from exumodal.rerun import Scene

    mbs.CreateRigidBody(inertia=InertiaCuboid(1000.0, size).Translated(offset))
    mbs.Assemble()
    vertices = Scene(mbs).bodies[0].vertices(1.0)
    assert_allclose(vertices.min(axis=0), np.subtract(offset, np.divide(size, 2)), rtol=0, atol=1e-7)
    assert_allclose(vertices.max(axis=0), np.add(offset, np.divide(size, 2)), rtol=0, atol=1e-7)


def test_a_planar_body_without_graphics_is_drawn_as_a_link(mbs):
    """A 2-D rigid body of mass m and inertia m L^2 / 12 (a rod of length L = 0.8): a bar from -L/2 to L/2 along its
    x axis, 1/20 as thick (before issue 22 a square plate of side L / sqrt(2) standing in the view)."""
    from exudyn.itemInterface import NodeRigidBody2D, ObjectRigidBody2D

    from exumodal.rerun import Scene

    length, mass = 0.8, 2.0
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0])), mass=mass, inertia=mass * length**2 / 12))
    mbs.Assemble()
    vertices = Scene(mbs).bodies[0].vertices(1.0)
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    assert_allclose(extent[0], length, rtol=2e-3)  # the bar's own thickness takes 1/400 of the inertia
    assert_allclose(extent[1:], length / 20, rtol=1e-9)


def test_the_mode_table_shows_an_undamped_zeta_as_0(mbs, tmp_path):
    """An undamped 3-mass chain: zeta = 0 exactly (closed form); the solve's Re lambda is round-off within its error
    bound, and the Rerun table and titles show 0 (before issue 22 noise such as -4.984e-13); a damped chain keeps its
    zeta."""
    chain.build(mbs, n=3, force=0.0)
    result = exumodal.modal_analysis(mbs)
    assert np.all(result.shown_damping_ratios == 0.0)
    path = tmp_path / "undamped.rrd"
    exumodal.log_modes(result, mbs, path)
    ((table,),) = rrd_components(path, "/modes/table", "TextDocument:text").values()
    rows = [line.split("|") for line in table.splitlines() if line.startswith("| 1 ") or line.startswith("| 2 ") or line.startswith("| 3 ")]
    assert [row[5].strip() for row in rows] == ["0", "0", "0"]
    titles = [title for kind, title, _ in blueprint_views(path) if kind == "3D"]
    assert len(titles) == 3 and all(", zeta 0 (oscillatory)" in title for title in titles)
    other = exu.SystemContainer().AddSystem()
    chain.build(other, n=3, damping=0.5, force=0.0)
    damped = exumodal.modal_analysis(other)
    assert_allclose(damped.shown_damping_ratios, damped.damping_ratios, rtol=0)


@pytest.mark.parametrize("count, columns", [(1, 1), (2, 2), (4, 3), (12, 4)])
def test_mode_panes_are_wider_than_high(mbs, tmp_path, count, columns):
    """The mode views' grid has ceil(sqrt(1.25 n)) columns (at most n): panes 1-2 times as wide as high in a 16:10 window
    (Rerun chose one row of four narrow panes for four modes, which cropped a beam to its middle: issue 22)."""
    chain.build(mbs, n=12, force=0.0)
    result = exumodal.modal_analysis(mbs)
    path = tmp_path / "modes.rrd"
    exumodal.log_modes(result, mbs, path, modes=list(range(1, count + 1)))
    reader = rr.chunk.RrdReader(str(path))
    grids = [
        chunk.to_record_batch().column("ContainerBlueprint:grid_columns").to_pylist()[-1][0]
        for store in reader.blueprints()
        for chunk in reader.stream(store=store)
        if "ContainerBlueprint:grid_columns" in chunk.to_record_batch().schema.names
    ]
    assert grids == [columns]


def test_radar_example_draws_the_satellite_and_the_line_of_sight(mbs, tmp_path):
    """examples/radar.py's satellite is at SIGHT_DISTANCE from the dish in the pass's direction
    (-sin az cos el, cos az cos el, sin el); the line of sight ends next to it, off by the tracking error."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("example_radar", EXAMPLES / "radar.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    handles = radar.build(mbs, azimuth_reference=example.PASS.azimuth, elevation_reference=example.PASS.elevation)
    path = tmp_path / "pass.rrd"
    stream = exumodal.rerun.open_file(path)
    history = exumodal.simulate(mbs, 2.0, example.STEP, recording=stream, entity="radar")
    example.log_line_of_sight(stream, mbs, handles, history)
    stream.disconnect()
    assert rrd_verifies(path)
    satellite = frames(path, "/radar/scene/satellite", "Points3D:positions")
    origins = frames(path, "/radar/scene/line_of_sight", "Arrows3D:origins")
    vectors = frames(path, "/radar/scene/line_of_sight", "Arrows3D:vectors")
    assert len(satellite) == len(vectors) == 58  # about 30 per second: every 7th step of 5 ms
    distance = example.SIGHT_DISTANCE
    for time in satellite:
        az, el = example.PASS.azimuth(time)[0], example.PASS.elevation(time)[0]
        direction = [-math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)]
        assert_allclose(satellite[time][0], origins[time][0] + distance * np.array(direction), rtol=0, atol=10 * FLOAT32)
        row = rows_at(history, [time])[0]
        error = max(abs(az - history.coordinates[row, history.column("azimuth")]), abs(el - history.coordinates[row, history.column("elevation")]))
        miss = np.linalg.norm(origins[time][0] + vectors[time][0] - satellite[time][0])
        assert miss <= distance * (2 * error + 1e-4)  # the mast's tilt (1e-5 rad) and the tracking error, 32-bit positions

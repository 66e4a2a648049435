"""Linearization with controllers: the gains must come out of Exudyn's Jacobians.

Expected values: the gains themselves (a PD law F = kp (x_ref - x) + kd (v_ref - v)
adds kp to K and kd to D in the actuator row and sensor column) and an
independent dense eigen-solve of hand-assembled M, D, K.
"""

import math

import exudyn as exu
import exudyn.itemInterface as items
import numpy as np
import pytest
from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerBodyPosition,
    MarkerNodeCoordinate,
    Node1D,
    NodePoint,
    NodePoint2D,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectGround,
    ObjectMass1D,
)
from numpy.testing import assert_allclose
from helpers import add_chain, chain_matrices, companion_eigenvalues, upper_half

import exumodal
from exumodal.linearize.sparse import _ZERO_LHS
from exumodal.models import one_dof


@pytest.mark.parametrize("kp, kd", [(44.0, 0.0), (44.0, 4.8), (-30.0, 2.0)], ids=["P", "PD", "negative-kp"])
def test_controller_adds_its_gains_to_K_and_D_exactly(mbs, kp, kd):
    handles = one_dof.build(mbs, k=100.0, c=7.2, kp=kp, kd=kd)
    closed = exumodal.linearize(mbs, at="static")
    classical = exumodal.linearize(mbs, include_controllers=False, at="static")
    assert_allclose(classical.K, [[100.0]], rtol=1e-12)
    assert_allclose(classical.D, [[7.2]], rtol=1e-12)
    assert_allclose(closed.K - classical.K, [[kp]], rtol=1e-12)
    assert_allclose(closed.D - classical.D, [[kd]], rtol=1e-12)
    assert_allclose(closed.M, [[1.0]])
    assert closed.labels == (exumodal.CoordinateLabel(int(handles.node), 0),)


def test_user_written_load_with_declared_dependencies_is_differentiated(mbs):
    """A non-collocated PD law written as a plain Exudyn load user function, as an Exudyn user would.

    Exudyn differentiates it numerically once the sensed coordinate is
    declared with AddODE2LoadDependencies; the numerical K, D must equal kp,
    kd to 1e-6.
    """
    kp, kd = 44.0, 4.8
    markers = add_chain(mbs, [1.0, 1.0], [100.0, 50.0], [0.0, 0.0])
    sensed_node = mbs.GetMarker(markers[0])["nodeNumber"]

    def pd_load(mbs_, t, load):
        x = mbs_.GetNodeOutput(sensed_node, exu.OutputVariableType.Coordinates)
        v = mbs_.GetNodeOutput(sensed_node, exu.OutputVariableType.Coordinates_t)
        return kp * (0.0 - x) + kd * (0.0 - v)

    load = mbs.AddLoad(LoadCoordinate(markerNumber=markers[1], loadUserFunction=pd_load))
    mbs.Assemble()
    classical = exumodal.linearize(mbs, include_controllers=False)
    with pytest.warns(exumodal.ClosedLoopWarning, match=r"load user function\(s\) 1 \(load1\) change with the state by 100% more"):
        undeclared = exumodal.linearize(mbs)
    assert_allclose(undeclared.K, classical.K, rtol=1e-12)  # Exudyn cannot know what the function reads
    mbs.systemData.AddODE2LoadDependencies(load, [0])
    closed = exumodal.linearize(mbs)
    assert_allclose(closed.K - classical.K, [[0.0, 0.0], [kp, 0.0]], rtol=1e-6, atol=1e-6 * kp)
    assert_allclose(closed.D - classical.D, [[0.0, 0.0], [kd, 0.0]], rtol=1e-6, atol=1e-6 * kd)


def test_non_collocated_chain_matches_independent_dense_solve(mbs):
    """3 masses; one PD senses mass 0 and pushes mass 2, one senses mass 2 and pushes mass 1."""
    masses, springs, dampers = [1.0, 2.0, 0.5], [100.0, 60.0, 80.0], [0.5, 0.2, 0.3]
    markers = add_chain(mbs, masses, springs, dampers)
    exumodal.PDController(mbs, sensor=markers[0], actuator=markers[2], kp=30.0, kd=1.5)
    exumodal.PDController(mbs, sensor=markers[2], actuator=markers[1], kp=20.0, kd=0.8)
    M, D, K = chain_matrices(masses, springs, dampers)
    K[2, 0] += 30.0
    D[2, 0] += 1.5
    K[1, 2] += 20.0
    D[1, 2] += 0.8

    lin = exumodal.linearize(mbs)
    assert_allclose(lin.K, K, rtol=1e-12, atol=1e-12)
    assert_allclose(lin.D, D, rtol=1e-12, atol=1e-12)
    assert not np.allclose(lin.K, lin.K.T)  # non-collocated control: non-symmetric

    result = exumodal.solve_modes(lin)
    expected = upper_half(companion_eigenvalues(M, D, K))
    assert result.kinds == ("oscillatory",) * 3
    assert_allclose(np.sort_complex(result.eigenvalues), expected, rtol=1e-8)
    assert np.all(result.backward_errors < 1e-13)
    for value, shape in zip(result.eigenvalues, result.shapes.T):
        assert_allclose((value**2 * M + value * D + K) @ shape, 0.0, atol=1e-9 * np.linalg.norm(K))


def solve_dynamic(mbs, node, t_end):
    """Exudyn's own SolveDynamic with default settings (quiet); returns the node's coordinate at t_end."""
    mbs.Assemble()
    settings = exu.SimulationSettings()
    settings.timeIntegration.numberOfSteps = 2000
    settings.timeIntegration.endTime = t_end
    settings.timeIntegration.verboseMode = 0
    settings.solution.file.write = False
    settings.solution.sensors.active = False
    mbs.SolveDynamic(settings)
    return mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates)


def test_controller_works_in_exudyn_transient(mbs):
    """Scenario VI under F = 10 N settles at the static deflection F / (k + kp) (Eq. 24)."""
    handles = one_dof.build(mbs, k=100.0, c=7.2, kp=44.0, kd=4.8, force=10.0)
    x = solve_dynamic(mbs, handles.node, 10.0)
    assert_allclose(x, 10.0 / 144.0, rtol=1e-9)


def test_reference_callable_drives_the_setpoint(mbs):
    """x_ref(t) = 0.2 m from t = 0: a P-controlled mass settles at kp x_ref / (k + kp)."""
    handles = one_dof.build(mbs, k=100.0, c=20.0, kp=44.0, kd=4.8, force=0.0, reference=lambda t: (0.2, 0.0))
    lin = exumodal.linearize(mbs, at="static")
    assert_allclose(lin.K, [[144.0]], rtol=1e-12)  # a reference is an input, not a stiffness
    x = solve_dynamic(mbs, handles.node, 10.0)
    assert_allclose(x, 44.0 * 0.2 / 144.0, rtol=1e-9)
    assert_allclose(handles.controller.force(10.0, x, 0.0), 100.0 * x, rtol=1e-9)


def test_operating_point_is_reported(mbs):
    handles = one_dof.build(mbs, k=100.0)
    mbs.SetNodeParameter(handles.node, "initialCoordinates", [0.25])
    mbs.SetNodeParameter(handles.node, "initialVelocities", [-1.5])
    with pytest.warns(exumodal.NonEquilibriumWarning, match=r"the operating point is not an equilibrium \(unbalanced force"):
        lin = exumodal.linearize(mbs)
    assert not lin.is_equilibrium
    assert_allclose(lin.coordinates, [0.25])
    assert_allclose(lin.velocities, [-1.5])
    assert lin.time == 0.0


class TestBadInput:
    @pytest.mark.parametrize(
        "gains, error, message",
        [
            (dict(kp=math.nan), exumodal.ParameterError, "PDController: kp must be finite, got nan"),
            (dict(kp=1.0, kd=math.inf), exumodal.ParameterError, "PDController: kd must be finite, got inf"),
            (dict(kp="44"), exumodal.InputTypeError, "PDController: kp must be a real number, got '44'"),
            (dict(kp=None), exumodal.InputTypeError, "PDController: kp must be a real number, got None"),
            (dict(kp=True), exumodal.InputTypeError, "PDController: kp must be a real number, got True"),
        ],
        ids=["nan-kp", "inf-kd", "string-kp", "None-kp", "bool-kp"],
    )
    def test_gains(self, mbs, gains, error, message):
        handles = one_dof.build(mbs)
        with pytest.raises(error, match=message.replace("(", r"\(")):
            exumodal.PDController(mbs, sensor=handles.marker, **gains)

    def test_errors_are_builtin_subclasses(self):
        assert issubclass(exumodal.ParameterError, ValueError)
        assert issubclass(exumodal.ModelError, ValueError)
        assert issubclass(exumodal.InputTypeError, TypeError)

    def test_missing_marker(self, mbs):
        one_dof.build(mbs)
        with pytest.raises(exumodal.ModelError, match=r"PDController: sensor marker 7 does not exist \(the system has 2 markers\)"):
            exumodal.PDController(mbs, sensor=7, kp=1.0)

    def test_marker_of_wrong_type(self, mbs):
        handles = one_dof.build(mbs, k=0.0)
        ground = mbs.AddObject(ObjectGround())
        marker = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground))
        with pytest.raises(exumodal.ModelError, match="actuator marker 1 must be a MarkerNodeCoordinate, got a MarkerBodyPosition"):
            exumodal.PDController(mbs, sensor=handles.marker, actuator=marker, kp=1.0)

    def test_marker_not_an_index(self, mbs):
        with pytest.raises(exumodal.InputTypeError, match=r"PDController: sensor must be an Exudyn marker index, a \(child, parent\) pair of them or a Sensor, got 0.5"):
            exumodal.PDController(mbs, sensor=0.5, kp=1.0)

    def test_marker_on_ground_node(self, mbs):
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
        with pytest.raises(exumodal.ModelError, match=r"sensor marker 0 is on node 0 \(NodePointGround\), which has no ODE2 coordinates"):
            exumodal.PDController(mbs, sensor=marker, kp=1.0)

    def test_marker_coordinate_out_of_range(self, mbs):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=2))
        with pytest.raises(exumodal.ModelError, match="uses coordinate 2 of node 0, which has 1 coordinates"):
            exumodal.PDController(mbs, sensor=marker, kp=1.0)

    def test_bad_reference(self, mbs):
        handles = one_dof.build(mbs)
        with pytest.raises(exumodal.InputTypeError, match=r"reference\(t\) must return a pair \(x_ref, v_ref\)"):
            exumodal.PDController(mbs, sensor=handles.marker, kp=1.0, reference=lambda t: 0.0)
        with pytest.raises(exumodal.ParameterError, match=r"reference\(0\)\[1\] \(v_ref\) must be finite"):
            exumodal.PDController(mbs, sensor=handles.marker, kp=1.0, reference=lambda t: (0.0, math.nan))

    def test_duplicate_name(self, mbs):
        handles = one_dof.build(mbs, kp=1.0)
        with pytest.raises(exumodal.ModelError, match="name 'pd0' is already used"):
            exumodal.PDController(mbs, sensor=handles.marker, kp=1.0, name="pd0")

    def test_system_that_cannot_be_assembled(self, mbs):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[0, 1], stiffness=1.0))
        with pytest.raises(exumodal.ModelError, match="linearize: the Exudyn system cannot be assembled"):
            exumodal.linearize(mbs)


def test_exudyn_own_analysis_misses_a_load_controller(mbs):
    """The mission statement: a mass held only by a P-controller written as a load user function.

    Exudyn's own eigen-analysis gives 0 Hz (no stiffness at all); exumodal, with the
    load's coordinate declared, gives sqrt(Kp / m) / 2 pi = 1.06 Hz (Table 1, scenario II).
    """
    handles = one_dof.build(mbs, k=0.0, force=0.0)
    node = handles.node

    def p_load(mbs_, t, load):
        return 44.0 * (0.0 - mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates))

    load = mbs.AddLoad(LoadCoordinate(markerNumber=handles.marker, loadUserFunction=p_load))
    mbs.Assemble()
    mbs.systemData.AddODE2LoadDependencies(load, [0])
    exudyn_own, _ = mbs.ComputeODE2Eigenvalues()
    assert_allclose(exudyn_own, [0.0], atol=1e-12)
    result = exumodal.modal_analysis(mbs)
    assert round(result.damped_frequencies_hz[0], 2) == 1.06
    assert_allclose(result.damped_frequencies_hz, [math.sqrt(44.0) / (2 * math.pi)], rtol=1e-6)


@pytest.mark.parametrize(
    "kind, node, size",
    [("MassPoint", NodePoint, 3), ("MassPoint2D", NodePoint2D, 2), ("Mass1D", Node1D, 1), ("RotationalMass1D", Node1D, 1)],
)
def test_the_objects_the_sparse_linearization_does_not_probe_have_no_lhs(mbs, kind, node, size):
    """The sparse backend neither probes nor differentiates the ODE2LHS of the point masses in its table (their
    equations are M q'' = f): Exudyn's own LHS of each is zero at random moving states, and a chain of them with a
    spring has the stiffness of the spring alone."""
    assert kind in _ZERO_LHS
    rng = np.random.default_rng(24)
    numbers = []
    for _ in range(3):
        reference, initial, velocity = (list(rng.uniform(-2.0, 2.0, size)) for _ in range(3))
        number = mbs.AddNode(node(referenceCoordinates=reference, initialCoordinates=initial, initialVelocities=velocity))
        inertia = dict(inertia=1.5) if kind == "RotationalMass1D" else dict(mass=1.5)
        numbers.append(mbs.AddObject(getattr(items, f"Object{kind}")(nodeNumber=number, **inertia)))
    markers = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.GetObject(o)["nodeNumber"], coordinate=0)) for o in numbers[:2]]
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=markers, stiffness=7.0, damping=0.3))
    mbs.Assemble()
    for number in numbers:
        assert mbs.GetObject(number)["objectType"] == kind
        assert np.all(np.asarray(mbs.ComputeItem(number, exu.ComputeItemType.ODE2LHS)) == 0.0)
    with pytest.warns(exumodal.errors.NonEquilibriumWarning):  # moving, the spring stretched
        lin = exumodal.linearize(mbs, sparse=True)
    expected = np.zeros((lin.size, lin.size))
    expected[np.ix_([0, size], [0, size])] = [[7.0, -7.0], [-7.0, 7.0]]
    assert_allclose(lin.K.toarray(), expected, rtol=0, atol=1e-12)

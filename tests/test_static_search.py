"""The static search on ordinary models (issue 21, items 1 and 2): an equilibrium test that loads cannot hide behind,
and an equilibrium where Exudyn's static solver alone stops short or fails.

References: the cantilever's tip deflection P L^3 / (3 EI) (Euler-Bernoulli; the ANCF cable is exact for a cubic
deflection, its geometric nonlinearity at a deflection of 7.6e-4 L adds about that squared) and Exudyn's own
SolveStatic; the hanging pendulums' coordinates and frequencies sqrt(g / L) (point mass) and
sqrt(m g d / I_pivot) = 3.83582177 rad/s (the bar of tests/rigid_bodies.py); a pendulum held off its hanging
position by a PD on its angle: kp (theta_ref - theta) = m g d sin(theta) (scipy's brentq), omega^2 =
(kp + m g d cos(theta)) / I_pivot.
"""

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    CoordinateConstraint,
    LoadForceVector,
    MarkerNodeCoordinate,
    MarkerNodePosition,
    NodePoint2DSlope1,
    NodePointGround,
    ObjectANCFCable2D,
)
from exudyn.rigidBodyUtilities import RotationMatrixZ
from numpy.testing import assert_allclose
from scipy.optimize import brentq

import exumodal
from rigid_bodies import GRAVITY, NODE_TYPES, TURNS, physical_pendulum
from test_constraints import add_pendulum

CANTILEVER = dict(length=1.0, n_elements=8, axial_stiffness=2.1e7, bending_stiffness=43.75, mass_per_length=7.8, tip_force=0.1)


def cantilever(mbs, *, length, n_elements, axial_stiffness, bending_stiffness, mass_per_length, tip_force):
    """An ANCF cable clamped at x = 0 (position and slope held), a force down at its tip. Returns the tip's y coordinate."""
    element = length / n_elements
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * element, 0.0, 1.0, 0.0])) for i in range(n_elements + 1)]
    for first, second in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(ObjectANCFCable2D(length=element, massPerLength=mass_per_length, bendingStiffness=bending_stiffness,
                                        axialStiffness=axial_stiffness, nodeNumbers=[first, second]))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    for coordinate in (0, 1, 3):  # x, y and the slope's y: clamped
        mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=coordinate))]))
    mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1])), loadVector=[0.0, -tip_force, 0.0]))
    mbs.Assemble()
    return int(mbs.systemData.GetNodeLTGODE2(nodes[-1])[1])


def test_a_small_tip_load_on_a_stiff_beam_is_no_equilibrium(mbs):
    """0.1 N at the tip of a beam with E A = 2.1e7 N: the undeformed state is no equilibrium (before issue 21 it was,
    by ||r|| / (||K|| L), and at='static' stayed there with the tip at 0); the static search finds P L^3 / (3 EI)."""
    tip = cantilever(mbs, **CANTILEVER)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="not an equilibrium"):
        initial = exumodal.linearize(mbs, at="initial")
    assert not initial.is_equilibrium
    lin = exumodal.linearize(mbs, at="static")
    assert lin.is_equilibrium
    c = CANTILEVER
    deflection = c["tip_force"] * c["length"] ** 3 / (3 * c["bending_stiffness"])
    assert_allclose(deflection, 7.619e-4, rtol=1e-4)  # the number
    assert_allclose(-lin.coordinates[tip], deflection, rtol=2e-6)  # the geometric nonlinearity: (7.6e-4)^2
    settings = exu.SimulationSettings()  # Exudyn's defaults (with relativeTolerance 1e-10 its solver fails here)
    settings.staticSolver.verboseMode = 0
    mbs.SolveStatic(settings)
    exudyn = np.array(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Current))
    assert_allclose(lin.coordinates, exudyn, rtol=0, atol=1e-8 * deflection)


def test_a_point_mass_pendulum_released_from_an_angle_hangs_at_static(mbs):
    """A mass on a rod (distance constraint) placed at 0.3 rad: Exudyn's static solver has no stiffness for its swing
    at the first load step (the constraint's preload is not in its Jacobian); the search hangs it at (0, -L), omega =
    sqrt(g / L)."""
    length, mass, angle = 2.0, 3.0, 0.3
    marker = add_pendulum(mbs, length, mass)
    node = mbs.GetObject(mbs.GetMarker(marker)["bodyNumber"])["nodeNumber"]
    mbs.SetNodeParameter(node, "initialCoordinates", [length * np.sin(angle), length * (1.0 - np.cos(angle))])
    mbs.Assemble()
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.is_equilibrium
    assert_allclose(result.operating_point.coordinates, [0.0, 0.0], atol=1e-10 * length)
    assert_allclose(result.natural_frequencies, [np.sqrt(GRAVITY / length)], rtol=1e-8)


@pytest.mark.parametrize("node_type", list(NODE_TYPES.values()), ids=list(NODE_TYPES))
def test_a_rigid_pendulum_released_from_an_angle_hangs_at_static(mbs, node_type):
    """The bar on a revolute joint about z, started 0.3 rad off its hanging position, every parameterization and a
    turned body frame: hanging, omega = sqrt(m g d / I_pivot)."""
    _, omega = physical_pendulum(mbs, node_type=node_type, turn=TURNS["tilted"], hang=RotationMatrixZ(-np.pi / 2 + 0.3))
    mbs.Assemble()
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.is_equilibrium
    assert_allclose(result.natural_frequencies, [omega], rtol=1e-8)
    assert_allclose(omega, 3.83582177, rtol=1e-8)


def test_a_pendulum_held_off_its_hanging_position_by_a_pd(mbs):
    """Rxyz, its angle about z a node coordinate: a PD on it with reference 0.5 rad holds the bar where kp (0.5 - theta)
    = m g d sin(theta), swinging at sqrt((kp + m g d cos(theta)) / I_pivot)."""
    body, _ = physical_pendulum(mbs, node_type=NODE_TYPES["rxyz"], turn=np.eye(3))
    node = mbs.GetObject(body)["nodeNumber"]
    kp, reference = 2.0, 0.5
    sensor = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=5))
    exumodal.PDController(mbs, sensor=sensor, kp=kp, kd=0.0, reference=reference)
    mbs.Assemble()
    mass, d = 1000.0 * 1.0 * 0.02**2, 0.5
    pivot = mass * (1.0 + 0.02**2) / 12.0 + mass * d**2
    theta = brentq(lambda t: kp * (reference - t) - mass * GRAVITY * d * np.sin(t), 0.0, reference)
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.is_equilibrium
    ltg = np.array(mbs.systemData.GetNodeLTGODE2(node))
    assert_allclose(result.operating_point.coordinates[ltg[5]], theta, rtol=1e-9)
    assert_allclose(result.natural_frequencies, [np.sqrt((kp + mass * GRAVITY * d * np.cos(theta)) / pivot)], rtol=1e-8)


@pytest.mark.parametrize("node_type", ["euler-parameters", "rxyz", "rotation-vector"])
def test_a_box_held_off_its_hanging_position_by_a_pd_on_its_centre(mbs, node_type):
    """models/hinged_box.py with kp = 200 N/m and the PD's target x = 0.15 m (the centre at d = 0.3 m), every parameterization,
    released at 0.3 rad: at='static' finds the angle where m g d sin(theta) + kp d cos(theta) (d sin(theta) - 0.15)
    = 0 (brentq, hinged_box.equilibrium) and the swing sqrt(V'' / I_pivot), zeta of kd d^2 cos^2(theta), to 1e-8."""
    from exumodal.models import hinged_box

    box = hinged_box.build(mbs, node_type=node_type, angle=0.3, kp=200.0, target=0.15)
    theta = hinged_box.equilibrium(box, kp=200.0, target=0.15)
    omega, zeta = hinged_box.closed_form(box, kp=200.0, target=0.15)
    assert 0.1 < theta < np.arcsin(0.15 / 0.3)  # held off the hanging position, short of the target
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.is_equilibrium
    ltg = np.array(mbs.systemData.GetNodeLTGODE2(box.node))
    centre = result.operating_point.coordinates[ltg[:2]] + np.array(mbs.GetNode(box.node)["referenceCoordinates"][:2])
    assert_allclose(centre, box.distance * np.array([np.sin(theta), -np.cos(theta)]), rtol=0, atol=1e-10)
    assert_allclose(result.natural_frequencies, [omega], rtol=1e-8)
    assert_allclose(result.damping_ratios, [zeta], rtol=1e-8)


def test_the_two_link_arm_sags_to_its_closed_form_equilibrium(mbs):
    """tests/two_link_arm.py: each PD holds its link's absolute angle at 0 against gravity; link 2 about its joint:
    kp2 a2 = -m2 g (l2 / 2) cos(a2); link 1 about the base carries link 2's weight at its tip: kp1 a1 = -(m1 / 2 + m2)
    g l1 cos(a1) (brentq each); at='static' finds both angles to 1e-10 from the arm's horizontal reference."""
    import two_link_arm

    markers = two_link_arm.build(mbs, **two_link_arm.ARM)
    mbs.Assemble()
    arm = two_link_arm.ARM
    (l1, l2), (m1, m2), (kp1, kp2), g = arm["lengths"], arm["masses"], arm["kp"], arm["gravity"]
    a2 = brentq(lambda a: kp2 * a + m2 * g * l2 / 2 * np.cos(a), -1.0, 0.0)
    a1 = brentq(lambda a: kp1 * a + (m1 / 2 + m2) * g * l1 * np.cos(a), -1.0, 0.0)
    lin = exumodal.linearize(mbs, at="static")
    assert lin.is_equilibrium
    angles = [lin.coordinates[mbs.systemData.GetNodeLTGODE2(mbs.GetMarker(marker)["nodeNumber"])[2]] for marker in markers]
    assert_allclose(angles, [a1, a2], rtol=0, atol=1e-10)


def test_a_cart_pendulum_released_from_an_angle_hangs_at_static(mbs):
    """A cart (2-D mass point, y held) free along x with a pendulum bob on a rod (distance constraint), started at 0.2 rad:
    hanging below the cart, the cart's free motion a double zero and the swing at omega^2 = g (M + m) / (M L)."""
    from exudyn.itemInterface import MarkerBodyPosition, NodePoint2D, ObjectConnectorDistance, ObjectMassPoint2D
    from test_constraints import add_mass_point

    cart_mass, bob_mass, length, angle = 4.0, 1.0, 0.8, 0.2
    cart_node = mbs.AddNode(NodePoint2D(referenceCoordinates=[0.0, 0.0]))
    cart = mbs.AddMarker(MarkerBodyPosition(bodyNumber=mbs.AddObject(ObjectMassPoint2D(nodeNumber=cart_node, mass=cart_mass))))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=cart_node, coordinate=1))]))
    bob = add_mass_point(mbs, (0.0, -length), bob_mass)
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[cart, bob], distance=length))
    bob_node = mbs.GetObject(mbs.GetMarker(bob)["bodyNumber"])["nodeNumber"]
    mbs.SetNodeParameter(bob_node, "initialCoordinates", [length * np.sin(angle), length * (1.0 - np.cos(angle))])
    mbs.Assemble()
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.is_equilibrium
    q = result.operating_point.coordinates
    assert_allclose(q[2] - q[0], 0.0, atol=1e-10 * length)  # the bob below the cart
    assert result.kinds.count("rigid") == 2
    swing = [f for f, kind in zip(result.natural_frequencies, result.kinds) if kind != "rigid"]
    assert_allclose(swing, [np.sqrt(GRAVITY * (cart_mass + bob_mass) / (cart_mass * length))], rtol=1e-8)


def test_a_transient_that_fails_at_its_first_step_names_the_setting_to_try(mbs, tmp_path):
    """The stiff beam's transient fails at its first step with Exudyn's default Newton test (on the residual); the
    error names residualMode = 1 with full Newton and the command line's option, with which `exumodal verify` agrees
    (issue 21's acceptance: the loaded cantilever from the command line, 2 s, its unresolved modes damped)."""
    from exumodal.cli import main

    cantilever(mbs, **CANTILEVER)
    with pytest.raises(exumodal.SimulationError, match=r"at the first step: .*residualMode = 1 with full Newton \(useModifiedNewton = False; on the command line --newton-residual-mode 1\)"):
        exumodal.simulate(mbs, 0.01, step=1e-4)
    script = tmp_path / "beam.py"
    script.write_text("from test_static_search import CANTILEVER, cantilever\n\n\ndef build(mbs):\n    cantilever(mbs, **CANTILEVER)\n")
    arguments = ["verify", str(script), "--t-end", "2", "--step", "1e-4", "--spectral-radius", "0.9"]
    assert main(arguments) == 2  # the first step fails
    assert main([*arguments, "--newton-residual-mode", "1"]) == 0

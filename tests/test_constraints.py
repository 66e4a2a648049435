"""Constrained systems and operating points, against closed forms.

- Mathematical pendulum (point mass m on a massless rod of length L, gravity g),
  modelled in redundant Cartesian coordinates with a distance constraint:
  omega = sqrt(g / L), the rod force lambda = m g (at rest) or m v^2 / L (no gravity).
- Double pendulum (point masses m1, m2, lengths l1, l2): small oscillations
  obey M theta'' + K theta = 0 with M = [[(m1+m2) l1^2, m2 l1 l2], [m2 l1 l2, m2 l2^2]],
  K = diag((m1+m2) g l1, m2 g l2) (e.g. Meirovitch, "Fundamentals of Vibrations",
  2001, Sec. 7.1); det(K - omega^2 M) = 0 is a quadratic in omega^2, which for
  m1 = m2, l1 = l2 = l gives omega^2 = (2 -+ sqrt 2) g / l.
- A mass hanging on an elastic spring (unstretched length L0, stiffness k):
  static stretch m g / k; vertical omega = sqrt(k / m); lateral (pendulum)
  omega = sqrt(g / (L0 + m g / k)).
"""

import math

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    LoadMassProportional,
    MarkerBodyMass,
    MarkerBodyPosition,
    NodePoint2D,
    ObjectConnectorDistance,
    ObjectConnectorSpringDamper,
    ObjectGround,
    ObjectMassPoint2D,
)
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof

G = 9.81


def add_mass_point(mbs, position, mass, velocity=(0.0, 0.0), gravity=G):
    node = mbs.AddNode(NodePoint2D(referenceCoordinates=list(position), initialVelocities=list(velocity)))
    body = mbs.AddObject(ObjectMassPoint2D(nodeNumber=node, mass=mass))
    if gravity:
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)), loadVector=[0.0, -gravity, 0.0]))
    return mbs.AddMarker(MarkerBodyPosition(bodyNumber=body))


def ground_marker(mbs):
    return mbs.AddMarker(MarkerBodyPosition(bodyNumber=mbs.AddObject(ObjectGround())))


def add_pendulum(mbs, length, mass, velocity=(0.0, 0.0), gravity=G):
    """A point mass hanging at (0, -length) below the origin on a rigid rod (distance constraint)."""
    marker = add_mass_point(mbs, (0.0, -length), mass, velocity, gravity)
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[ground_marker(mbs), marker], distance=length))
    return marker


@pytest.mark.parametrize("length, mass", [(1.0, 1.0), (2.0, 3.0), (0.25, 0.1)], ids=["1m-1kg", "2m-3kg", "25cm-100g"])
def test_pendulum_in_cartesian_coordinates(mbs, length, mass):
    add_pendulum(mbs, length, mass)
    lin = exumodal.linearize(mbs)
    assert_allclose(lin.multipliers, [mass * G], rtol=1e-12)  # the rod carries the weight
    result = exumodal.solve_modes(lin)
    assert result.kinds == ("oscillatory",)  # 2 coordinates - 1 constraint = 1 mode, no multiplier modes
    assert_allclose(result.natural_frequencies, [math.sqrt(G / length)], rtol=1e-8)
    assert_allclose(result.damping_ratios, [0.0], atol=1e-12)
    assert_allclose(np.abs(result.shapes[:, 0]), [1.0, 0.0], atol=1e-9)  # lateral swing, in the model's x, y


def test_pendulum_without_preload_stiffness_has_no_frequency(mbs):
    """What the reaction-force stiffness adds: Exudyn's own (mechanics) analysis gives 0 for the same model."""
    add_pendulum(mbs, 2.0, 3.0)
    mbs.Assemble()
    eigenvalues, _ = mbs.ComputeODE2Eigenvalues()
    assert_allclose(eigenvalues, [0.0], atol=1e-9)
    assert_allclose(exumodal.modal_analysis(mbs).natural_frequencies, [math.sqrt(G / 2.0)], rtol=1e-8)


def double_pendulum_frequencies(m1, m2, l1, l2):
    """Roots omega of det(K - omega^2 M) = 0 for the double pendulum's small oscillations."""
    a = m1 * m2 * l1**2 * l2**2
    b = (m1 + m2) * m2 * G * l1 * l2 * (l1 + l2)
    c = (m1 + m2) * m2 * G**2 * l1 * l2
    root = math.sqrt(b**2 - 4 * a * c)
    return [math.sqrt((b - root) / (2 * a)), math.sqrt((b + root) / (2 * a))]


@pytest.mark.parametrize("m1, m2, l1, l2", [(1.0, 1.0, 1.0, 1.0), (2.0, 0.5, 1.5, 0.7)], ids=["equal", "unequal"])
def test_double_pendulum(mbs, m1, m2, l1, l2):
    first = add_mass_point(mbs, (0.0, -l1), m1)
    second = add_mass_point(mbs, (0.0, -l1 - l2), m2)
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[ground_marker(mbs), first], distance=l1))
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[first, second], distance=l2))
    result = exumodal.modal_analysis(mbs)
    expected = double_pendulum_frequencies(m1, m2, l1, l2)
    if (m1, l1) == (m2, l2):
        assert_allclose(np.square(expected), [(2 - math.sqrt(2)) * G, (2 + math.sqrt(2)) * G], rtol=1e-14)
    assert result.kinds == ("oscillatory",) * 2
    assert_allclose(result.natural_frequencies, expected, rtol=1e-8)


def test_multiplier_includes_centripetal_force(mbs):
    """No gravity, mass moving at v across the rod: lambda = m v^2 / L."""
    add_pendulum(mbs, 2.0, 3.0, velocity=(4.0, 0.0), gravity=0.0)
    with pytest.warns(exumodal.NonEquilibriumWarning):  # moving
        lin = exumodal.linearize(mbs)
    assert_allclose(lin.multipliers, [3.0 * 4.0**2 / 2.0], rtol=1e-12)
    assert_allclose(lin.velocities, [4.0, 0.0])


def test_static_operating_point_of_a_mass_on_a_spring(mbs):
    """Hanging on a spring: Exudyn's static solver finds the stretch m g / k, then vertical and pendulum modes."""
    mass, stiffness, length = 2.0, 400.0, 1.0
    marker = add_mass_point(mbs, (0.0, -length), mass)
    mbs.AddObject(ObjectConnectorSpringDamper(markerNumbers=[ground_marker(mbs), marker], stiffness=stiffness, referenceLength=length))
    lin = exumodal.linearize(mbs, at="static")
    assert_allclose(lin.coordinates, [0.0, -mass * G / stiffness], atol=1e-10)
    result = exumodal.solve_modes(lin)
    stretched = length + mass * G / stiffness
    assert_allclose(result.natural_frequencies, [math.sqrt(G / stretched), math.sqrt(stiffness / mass)], rtol=1e-8)
    with pytest.warns(exumodal.NonEquilibriumWarning):  # unstretched, not in equilibrium: no lateral stiffness yet
        initial = exumodal.linearize(mbs)
    assert_allclose(initial.coordinates, [0.0, 0.0])
    assert exumodal.solve_modes(initial).kinds[0] == "rigid"


def test_static_operating_point_of_a_hanging_pendulum(mbs):
    """Exudyn's static solver cannot start on a hanging pendulum (singular Jacobian), but it is already in equilibrium."""
    add_pendulum(mbs, 2.0, 3.0)
    result = exumodal.modal_analysis(mbs, at="static")
    assert_allclose(result.natural_frequencies, [math.sqrt(G / 2.0)], rtol=1e-8)


def test_static_operating_point_with_a_controller(mbs):
    """Table 1, scenario VI under F = 10 N: equilibrium F / (k + Kp) (Eq. 24), modes unchanged (linear)."""
    one_dof.build(mbs, **{s.name: s for s in one_dof.TABLE1}["VI"].parameters())
    lin = exumodal.linearize(mbs, at="static")
    assert_allclose(lin.coordinates, [10.0 / 144.0], rtol=1e-10)
    assert_allclose(exumodal.solve_modes(lin).damping_ratios, [0.5], atol=1e-12)


def test_given_operating_point_and_restored_initial_state(mbs):
    add_pendulum(mbs, 1.0, 1.0)
    angle = 0.3
    coordinates = [math.sin(angle), 1.0 - math.cos(angle)]  # displacement from (0, -1) to the rod at 0.3 rad
    with pytest.warns(exumodal.NonEquilibriumWarning):  # at rest off the bottom
        lin = exumodal.linearize(mbs, at=(coordinates, [0.0, 0.0], 0.5))
    assert lin.time == 0.5
    assert_allclose(lin.coordinates, coordinates)
    assert_allclose(lin.multipliers, [G * math.cos(angle)], rtol=1e-10)  # rod force m g cos(angle), lambda per unit direction
    assert_allclose(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial), [0.0, 0.0])


@pytest.mark.parametrize(
    "at, error, message",
    [
        ("equilibrium", exumodal.ParameterError, "at must be 'initial', 'static', 'steady', an OperatingPoint or"),
        (3.0, exumodal.InputTypeError, "at must be 'initial', 'static', 'steady', an OperatingPoint or"),
        (([0.0], [0.0, 0.0]), exumodal.ParameterError, r"at coordinates must have shape \(2,\)"),
        (([0.0, math.nan], [0.0, 0.0]), exumodal.ParameterError, "at coordinates must be finite"),
    ],
    ids=["unknown", "number", "short", "nan"],
)
def test_bad_operating_point(mbs, at, error, message):
    add_pendulum(mbs, 1.0, 1.0)
    with pytest.raises(error, match=message):
        exumodal.linearize(mbs, at=at)


def test_modes_along_a_large_swing(mbs):
    """modal_at: a pendulum in Cartesian coordinates released from theta0 = 60 degrees, linearized along its swing.

    Away from an equilibrium the frozen modes are those of the equations in the independent coordinate,
    which the pivoted constraint Jacobian picks: x where the rod is nearer vertical, y where it is nearer
    horizontal. For x = L sin(theta) the pendulum's own equation theta'' = -(g / L) sin(theta) gives
    x'' = -g (x / L) sqrt(1 - x^2 / L^2) - (x / L) x'^2 / (1 - x^2 / L^2), so at the bottom (x = 0, speed v,
    v^2 = 2 g L (1 - cos theta0)) omega^2 = g / L + v^2 / L^2 = g (3 - 2 cos theta0) / L; for y = -L cos(theta)
    at rest y'' = -g sin^2(theta), so at the turning point omega^2 = 2 g cos(theta0) / L. The swing's period is
    T = 4 sqrt(L / g) K(sin^2(theta0 / 2)) (complete elliptic integral of the first kind).
    """
    from scipy.special import ellipk

    length, theta0 = 1.0, math.radians(60.0)
    marker = add_mass_point(mbs, (0.0, -length), 1.0)
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[ground_marker(mbs), marker], distance=length))
    node = mbs.GetMarker(marker)["bodyNumber"]
    node = mbs.GetObject(node)["nodeNumber"]
    mbs.SetNodeParameter(node, "initialCoordinates", [length * math.sin(theta0), length * (1 - math.cos(theta0))])
    period = 4 * math.sqrt(length / G) * ellipk(math.sin(theta0 / 2) ** 2)
    step = 1e-4
    times = [round(t / step) * step for t in (period / 4, period / 2)]
    with pytest.warns(exumodal.NonEquilibriumWarning, match="independent coordinates node0/q[01]"):
        history = exumodal.simulate(mbs, 0.6 * period // step * step, step=step, modal_at=times)
    (bottom_time, bottom), (turn_time, turn) = history.modes
    assert (bottom_time, turn_time) == pytest.approx(times)
    assert not bottom.is_equilibrium and not turn.is_equilibrium
    # the recorded state is the integrator's (period error ~ (omega h)^2), the nearest step h/2 off: 1e-6
    assert_allclose(bottom.natural_frequencies, [math.sqrt(G * (3 - 2 * math.cos(theta0)) / length)], rtol=1e-6)
    assert_allclose(turn.natural_frequencies, [math.sqrt(2 * G * math.cos(theta0) / length)], rtol=1e-6)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="independent coordinates node0/q1"):
        initial = exumodal.modal_analysis(mbs)  # the initial state is a turning point too
    assert_allclose(initial.natural_frequencies, turn.natural_frequencies, rtol=1e-6)


@pytest.mark.parametrize(
    "independent, expected",
    [
        # x'' = -(g / L) s sqrt(1 - s^2) at rest, s = x / L: d/dx = -(g / L) cos(2 theta) / cos(theta), +g / L at 60 degrees
        ("node0/q0", [-math.sqrt(G), math.sqrt(G)]),
        ("node0/q1", [math.sqrt(2 * G * 0.5) * 1j]),
    ],
    ids=["x", "y"],
)
def test_turning_point_in_either_coordinate(mbs, independent, expected):
    """The same state (at rest at 60 degrees, L = 1) in x and in y: the frozen modes differ, as they must."""
    marker = add_mass_point(mbs, (0.0, -1.0), 1.0)
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[ground_marker(mbs), marker], distance=1.0))
    state = ([math.sin(math.radians(60.0)), 1.0 - math.cos(math.radians(60.0))], [0.0, 0.0])
    with pytest.warns(exumodal.NonEquilibriumWarning, match=f"independent coordinates {independent}; at=.static."):
        lin = exumodal.linearize(mbs, at=state, independent=[independent])
    assert [str(label) for label in lin.labels] == [independent]
    result = exumodal.solve_modes(lin)
    assert_allclose(np.sort_complex(result.eigenvalues), expected, rtol=1e-8)


def test_velocity_level_constraint_is_refused(mbs):
    from exudyn.itemInterface import CoordinateConstraint, MarkerNodeCoordinate, NodePointGround

    marker = add_mass_point(mbs, (0.0, 0.0), 1.0, gravity=0.0)
    node = mbs.GetObject(mbs.GetMarker(marker)["bodyNumber"])["nodeNumber"]
    coordinate = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, coordinate], velocityLevel=True))
    with pytest.raises(exumodal.ModelError, match=r"constraint object 1 is at velocity level \(non-holonomic\)"):
        exumodal.linearize(mbs)

"""A user's own first-order (ODE1) items in the eigenproblem: an actuator state x' = f1(q, x) coupled through user functions.

The model: a mass m on a spring k pushed by an actuator state p (a pressure
force), tau p' = -p - g q, written as an Exudyn ``ObjectGenericODE1``
(system matrix -1/tau, the -g q / tau term a right-hand-side user function
reading the mass) and a ``LoadCoordinate`` user function applying p. No
native Exudyn item couples them; exumodal differentiates Exudyn's residuals.
Independent reference: the roots of (m s^2 + k)(tau s + 1) + g.
"""

import numpy as np
import pytest
import scipy.linalg
from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerNodeCoordinate,
    Node1D,
    NodeGenericODE1,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectGenericODE1,
    ObjectMass1D,
)
import exudyn as exu
from numpy.testing import assert_allclose

import exumodal

M_, K_, TAU, G = 1.0, 100.0, 0.05, -50.0


def actuated_mass(mbs, pressure=0.0):
    """The mass and its actuator state; returns the mass's marker and the ODE1 node."""
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=M_))
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=K_))
    actuator = mbs.AddNode(NodeGenericODE1(referenceCoordinates=[0.0], initialCoordinates=[pressure], numberOfODE1Coordinates=1))

    def rate(mbs_, t, item, p):
        return [-G * float(np.atleast_1d(mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates))[0]) / TAU]

    def force(mbs_, t, load):
        return float(np.atleast_1d(mbs_.GetNodeOutput(actuator, exu.OutputVariableType.Coordinates))[0])

    mbs.AddObject(ObjectGenericODE1(nodeNumbers=[actuator], systemMatrix=[[-1.0 / TAU]], rhsUserFunction=rate))
    mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=0.0, loadUserFunction=force))
    return marker, actuator


def test_first_order_item_against_the_characteristic_polynomial(mbs):
    """(m s^2 + k)(tau s + 1) + g: 1.20 Hz and a real pole at -17.5 1/s (central differences: 1e-9)."""
    actuated_mass(mbs)
    lin = exumodal.linearize(mbs)
    assert [str(label) for label in lin.labels] == ["node0/q0", "node2/q0"]
    assert lin.is_equilibrium
    assert_allclose(lin.K, [[K_, -1.0], [G / TAU, 1.0 / TAU]], rtol=1e-9)
    assert_allclose(lin.D, [[0.0, 0.0], [0.0, 1.0]], atol=1e-9)
    roots = np.roots(np.polyadd(np.polymul([M_, 0.0, K_], [TAU, 1.0]), [G]))
    result = exumodal.solve_modes(lin)
    assert_allclose(np.sort_complex(result.eigenvalues), np.sort_complex(roots[roots.imag >= 0]), rtol=1e-9)


def test_first_order_state_away_from_rest_is_no_equilibrium(mbs):
    """p = 2 pushes the mass: x' = -p / tau = -40 is the ODE1 coordinate's rate, and no equilibrium; at= takes p after q."""
    actuated_mass(mbs)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        lin = exumodal.linearize(mbs, at=([0.0, 2.0], [0.0]))
    assert_allclose(lin.coordinates, [0.0, 2.0])
    assert_allclose(lin.velocities, [0.0, -2.0 / TAU], rtol=1e-9)
    assert not lin.is_equilibrium


def test_first_order_items_stay_in_the_classical_analysis(mbs):
    """include_controllers=False removes exumodal's controllers, not the model's own first-order items."""
    marker, _ = actuated_mass(mbs)
    exumodal.PIDController(mbs, sensor=marker, kp=20.0, ki=10.0, kd=1.0)
    closed, classical = exumodal.linearize(mbs), exumodal.linearize(mbs, include_controllers=False)
    assert closed.size == 3 and classical.size == 2
    roots = np.roots(np.polyadd(np.polymul([M_, 0.0, K_], [TAU, 1.0]), [G]))
    assert_allclose(np.sort_complex(exumodal.solve_modes(classical).eigenvalues), np.sort_complex(roots[roots.imag >= 0]), rtol=1e-9)
    # closed loop: (m s^2 + k + PID(s))(tau s + 1) + g with the PID acting on the mass, over s
    pid = [1.0, 20.0, 10.0]  # kd s^2 + kp s + ki
    characteristic = np.polyadd(np.polymul(np.polyadd([M_, 0.0, K_, 0.0], pid), [TAU, 1.0]), [G, 0.0])
    expected = np.roots(characteristic)
    assert_allclose(np.sort_complex(exumodal.solve_modes(closed).eigenvalues), np.sort_complex(expected[expected.imag >= 0]), rtol=1e-8)


def test_static_is_refused_with_first_order_coordinates(mbs):
    actuated_mass(mbs)
    with pytest.raises(exumodal.ModelError, match="at='static' solves for the ODE2 coordinates only, not for first-order"):
        exumodal.linearize(mbs, at="static")


def test_transient_with_first_order_items_and_their_modes(mbs, tmp_path):
    """A run from p = 1 with the modes along it into a Rerun file, checked by value against references written here.

    - The modes at t = 0.25 s: the system is linear, so they are the roots of (m s^2 + k)(tau s + 1) + g anywhere
      (central differences: rtol 1e-9), and each shape has p / q = -g / (tau lambda + 1) from tau p' = -p - g q.
    - The history: the exact response expm(A t) x0 of the state-space form (q, q', p), p(0) = 1. The trapezoidal
      rule (h = 0.0005 s) delays the oscillation's phase by omega t (omega h)^2 / 12 = 4e-6 over 0.5 s and slows
      the real pole by (17.5 h)^2 / 12 = 6.4e-6, on |x| <= 5.5e-3 m: atol 5e-8 m (measured 1.7e-8 m).
    - The transient's own poles (matrix pencil, :func:`exumodal.identify_modes`) are the modal ones within the
      integrator's 6.4e-6: rtol 1e-5.
    The first-order coordinate's shape entry is not drawn, and the initial rates are as they were.
    """
    actuated_mass(mbs, pressure=1.0)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        history = exumodal.simulate(mbs, 0.5, rrd=tmp_path / "actuator.rrd", modal_at=[0.25])
    assert history.coordinates.shape == (1001, 1)
    ((time, modes),) = history.modes
    assert time == pytest.approx(0.25) and modes.shapes.shape == (2, 2)
    assert mbs.systemData.GetODE1Coordinates_t(exu.ConfigurationType.Initial) == [0.0]  # restored after the run

    roots = np.roots(np.polyadd(np.polymul([M_, 0.0, K_], [TAU, 1.0]), [G]))
    roots = roots[roots.imag >= 0]
    assert modes.kinds == ("oscillatory", "overdamped")
    assert_allclose(np.sort_complex(modes.eigenvalues), np.sort_complex(roots), rtol=1e-9)
    assert_allclose(modes.shapes[1] / modes.shapes[0], -G / (TAU * modes.eigenvalues + 1.0), rtol=1e-8)

    A = np.array([[0.0, 1.0, 0.0], [-K_ / M_, 0.0, 1.0 / M_], [-G / TAU, 0.0, -1.0 / TAU]])
    exact = np.array([scipy.linalg.expm(A * t) @ [0.0, 0.0, 1.0] for t in history.time])
    assert_allclose(history.time[[0, -1]], [0.0, 0.5], atol=1e-12)
    assert_allclose(history.coordinates[:, 0], exact[:, 0], rtol=0, atol=5e-8)

    identified = exumodal.identify_modes(history.time, history.coordinates[:, 0], order=3)
    assert_allclose(np.sort_complex(identified.eigenvalues), np.sort_complex(modes.eigenvalues), rtol=1e-5)

"""Spectra that break naive eigen-solvers, each against an independent value.

Closed forms are those of the damped oscillator m x'' + c x' + k x = 0,
lambda = -zeta w +- w sqrt(zeta^2 - 1), w = sqrt(k/m), zeta = c / (2 sqrt(k m))
(e.g. Inman, "Engineering Vibration", Sec. 1.3), of a ring of n equal masses
(cyclic symmetry: w_j^2 = (k0 + 2 k (1 - cos(2 pi j / n))) / m), and of
characteristic polynomials solved by numpy.roots.
"""

import math

import numpy as np
import pytest
from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D
from helpers import add_chain, companion_eigenvalues
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof


def oscillator(m, k, c):
    return exumodal.LinearizedSystem(M=[[m]], D=[[c]], K=[[k]])


def test_rigid_body_modes(mbs):
    """k = Kp = 0: a free mass, lambda = 0 twice, kind 'rigid', damping ratio 0 (not NaN)."""
    one_dof.build(mbs, k=0.0, kp=0.0, force=0.0)
    result = exumodal.modal_analysis(mbs)
    assert result.kinds == ("rigid", "rigid")
    assert_allclose(result.eigenvalues, [0.0, 0.0], atol=1e-12)
    assert_allclose(result.damping_ratios, [0.0, 0.0])
    assert_allclose(result.damped_frequencies_hz, [0.0, 0.0])
    assert result.is_stable
    assert "nan" not in result.table().lower()


def test_free_mass_with_damper():
    """k = 0, c > 0: lambda = 0 (rigid) and lambda = -c/m (a real, decaying mode)."""
    result = exumodal.solve_modes(oscillator(2.0, 0.0, 3.0))
    assert result.kinds == ("rigid", "overdamped")
    assert_allclose(result.eigenvalues, [0.0, -1.5], atol=1e-12)


def test_critically_damped():
    """zeta = 1: the repeated real eigenvalue -w is reported twice, damped frequency 0."""
    result = exumodal.solve_modes(oscillator(1.0, 100.0, 20.0))
    assert result.kinds == ("overdamped", "overdamped")
    assert_allclose(result.eigenvalues, [-10.0, -10.0], rtol=1e-6)  # a defective root: sqrt(eps) accuracy
    assert_allclose(result.damped_frequencies, [0.0, 0.0], atol=0)
    assert_allclose(result.damping_ratios, [1.0, 1.0], rtol=1e-12)


@pytest.mark.parametrize("zeta", [1.5, 4.0], ids=["zeta-1.5", "zeta-4"])
def test_overdamped(mbs, zeta):
    """zeta > 1: two real eigenvalues -w (zeta -+ sqrt(zeta^2 - 1)), both reported."""
    w = 12.0
    one_dof.build(mbs, k=100.0, kp=44.0, c=2 * zeta * w - 4.8, kd=4.8)
    result = exumodal.modal_analysis(mbs, at="static")
    root = math.sqrt(zeta**2 - 1)
    assert result.kinds == ("overdamped", "overdamped")
    assert_allclose(result.eigenvalues, [-w * (zeta - root), -w * (zeta + root)], rtol=1e-10)
    assert_allclose(result.damped_frequencies, 0.0, atol=0)


def test_negative_damping_is_unstable(mbs):
    """A negative derivative gain (kd < -c): Re lambda = -(c + kd) / 2m > 0."""
    handles = one_dof.build(mbs, k=100.0, c=1.0, kp=44.0, kd=-3.0)
    assert handles.controller.kd == -3.0  # negative gains are legitimate
    result = exumodal.modal_analysis(mbs, at="static")
    assert result.kinds == ("unstable",) and not result.is_stable
    assert_allclose(result.eigenvalues[0].real, 1.0, rtol=1e-12)
    assert_allclose(result.damped_frequencies[0], math.sqrt(144.0 - 1.0), rtol=1e-12)
    assert "UNSTABLE" in result.table()


def test_negative_stiffness_is_unstable():
    """Positive position feedback beyond the spring: k + Kp < 0 gives lambda = +-sqrt(-(k + Kp)/m), a real growing mode."""
    result = exumodal.solve_modes(oscillator(1.0, -25.0, 0.0))
    assert result.kinds == ("unstable", "overdamped")
    assert_allclose(result.eigenvalues, [5.0, -5.0], rtol=1e-12)
    assert not result.is_stable


def test_non_collocated_gain_is_unstable(mbs):
    """Sensor on mass 0, actuator on mass 1: eigenvalues of the hand-assembled matrices have Re > 0."""
    markers = add_chain(mbs, [1.0, 0.5], [100.0, 50.0], [0.4, 0.4])
    exumodal.PDController(mbs, sensor=markers[0], actuator=markers[1], kp=40.0, kd=2.0)
    M, D, K = np.diag([1.0, 0.5]), np.array([[0.8, -0.4], [-0.4 + 2.0, 0.4]]), np.array([[150.0, -50.0], [-50.0 + 40.0, 50.0]])
    expected = companion_eigenvalues(M, D, K)
    assert expected.real.max() > 0
    result = exumodal.modal_analysis(mbs)
    assert not result.is_stable
    unstable = [value for value, kind in zip(result.eigenvalues, result.kinds) if kind == "unstable"]
    assert_allclose(unstable, expected[(expected.real > 0) & (expected.imag > 0)], rtol=1e-10)


def test_repeated_frequencies_of_a_symmetric_ring(mbs):
    """4 equal masses in a ring, each also on a ground spring: modes j = 1 and 3 share a frequency.

    The two shapes of the repeated frequency must span its eigenspace and be orthogonal in M.
    """
    n, m, k, k0 = 4, 2.0, 100.0, 30.0
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    markers = []
    for _ in range(n):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=m))
        markers.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[-1]], stiffness=k0))
    for i in range(n):
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[markers[i], markers[(i + 1) % n]], stiffness=k))
    result = exumodal.modal_analysis(mbs)
    expected = sorted(math.sqrt((k0 + 2 * k * (1 - math.cos(2 * math.pi * j / n))) / m) for j in range(n))
    assert_allclose(result.natural_frequencies, expected, rtol=1e-12)
    assert result.kinds == ("oscillatory",) * 4
    pair = result.shapes[:, 1:3]
    assert np.linalg.matrix_rank(pair, tol=1e-8) == 2
    gram = pair.conj().T @ np.diag([m] * n) @ pair
    assert abs(gram[0, 1]) <= 1e-12 * abs(gram[0, 0])
    lin = exumodal.linearize(mbs)
    for value, shape in zip(result.eigenvalues[1:3], pair.T):
        assert np.linalg.norm((value**2 * lin.M + lin.K) @ shape) <= 1e-12 * np.linalg.norm(lin.K) * np.linalg.norm(shape)


def test_massless_coordinate_gives_no_infinite_eigenvalues(mbs):
    """Mass m -k1- massless node -k2,c- ground: det P = m c l^3 + m (k1 + k2) l^2 + c k1 l + k1 k2, three finite roots."""
    m, k1, k2, c = 2.0, 300.0, 600.0, 5.0
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    heavy = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=heavy, mass=m))
    light = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))  # no mass object: a massless coordinate
    markers = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)) for node in (heavy, light)]
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=markers, stiffness=k1))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[1]], stiffness=k2, damping=c))
    lin = exumodal.linearize(mbs)
    assert np.linalg.matrix_rank(lin.M) == 1
    result = exumodal.solve_modes(lin)
    roots = np.roots([m * c, m * (k1 + k2), c * k1, k1 * k2])
    assert np.all(np.isfinite(result.eigenvalues)) and len(result) == 2  # a pair and a real root
    assert_allclose(np.sort_complex(result.eigenvalues), np.sort_complex(roots[roots.imag >= 0]), rtol=1e-10)


def test_massless_coordinate_without_damper():
    """Massless coordinate between two springs: static condensation, w^2 = (k1 k2 / (k1 + k2)) / m."""
    m, k1, k2 = 2.0, 300.0, 600.0
    lin = exumodal.LinearizedSystem(M=np.diag([m, 0.0]), D=np.zeros((2, 2)), K=[[k1, -k1], [-k1, k1 + k2]])
    result = exumodal.solve_modes(lin)
    assert result.kinds == ("oscillatory",)
    assert_allclose(result.natural_frequencies, [math.sqrt(k1 * k2 / (k1 + k2) / m)], rtol=1e-12)


def test_badly_scaled_system_has_small_backward_errors(mbs):
    """Masses 1e-3 and 1e3 kg, stiffnesses 1e2 and 1e8 N/m in one chain: every mode's backward error <= 1e-10."""
    masses, springs, dampers = [1e-3, 1e3, 1e-3, 1e3], [1e8, 1e2, 1e8, 1e2], [1e-1, 1e2, 1e-2, 1e1]
    markers = add_chain(mbs, masses, springs, dampers)
    exumodal.PDController(mbs, sensor=markers[1], actuator=markers[3], kp=50.0, kd=5.0)
    result = exumodal.modal_analysis(mbs)
    assert len(result) >= 4
    assert np.all(result.backward_errors <= 1e-10), result.backward_errors
    lin = exumodal.linearize(mbs)
    reference = companion_eigenvalues(lin.M, lin.D, lin.K)
    for value in result.eigenvalues:
        assert np.min(np.abs(reference - value)) <= 1e-6 * abs(value)

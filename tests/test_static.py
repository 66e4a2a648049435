"""Static equilibria: found at Exudyn's tolerances, refined to round-off, decided by residual forces (issue 8, item 3).

- A pinned-pinned string (ObjectANCFCable2D, L = 1 m, rho A = 0.1 kg/m,
  EA = 1e6 N, EI = 1e-3 N m^2) under tension T = 100 N, one end free to slide
  axially under the force: at equilibrium it is stretched to L' = L (1 + T / EA),
  and its transverse modes are those of a tensioned beam, mu omega^2 =
  EI k^4 + T k^2 with k = n pi / L' and mu = rho A L / L' the mass per
  stretched length (Meirovitch, "Fundamentals of Vibrations", 2001,
  Sec. 8.12): 99.345817, 198.721038, 298.155053, 397.677222, 497.316864,
  597.103236 rad/s; 64 cubic elements are within 3e-7 of these.
- A mass m on a spring k1 to a massless node, which is on a spring k2 to
  ground, with a force F on the mass: x_mass = F (1/k1 + 1/k2), x_node = F / k2.
  Its mass matrix is singular, so Exudyn's acceleration solve fails (and
  returns zeros): only the residual forces tell that the initial state is not
  at rest.
"""

import math
import sys
import warnings

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    CoordinateConstraint,
    LoadCoordinate,
    MarkerNodeCoordinate,
    Node1D,
    NodePoint2DSlope1,
    NodePointGround,
    ObjectANCFCable2D,
    ObjectConnectorCoordinateSpringDamper,
    ObjectMass1D,
)
from numpy.testing import assert_allclose

import exumodal

STRING = dict(length=1.0, mass_per_length=0.1, axial_stiffness=1e6, bending_stiffness=1e-3, tension=100.0)


def tensioned_string(mbs, *, length, mass_per_length, axial_stiffness, bending_stiffness, tension, n_elements=64):
    """ANCF cable along x: first node pinned (x, y fixed), last node's y fixed and the tension pulling its x."""
    element = length / n_elements
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * element, 0.0, 1.0, 0.0])) for i in range(n_elements + 1)]
    for first, second in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(
            ObjectANCFCable2D(
                nodeNumbers=[first, second],
                length=element,
                massPerLength=mass_per_length,
                axialStiffness=axial_stiffness,
                bendingStiffness=bending_stiffness,
            )
        )
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    for node, coordinates in ((nodes[0], (0, 1)), (nodes[-1], (1,))):
        for coordinate in coordinates:
            mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))]))
    mbs.AddLoad(LoadCoordinate(markerNumber=mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[-1], coordinate=0)), load=tension))
    return nodes


def string_frequencies(count, *, length, mass_per_length, axial_stiffness, bending_stiffness, tension):
    stretched = length * (1 + tension / axial_stiffness)
    k = np.arange(1, count + 1) * np.pi / stretched
    return np.sqrt((bending_stiffness * k**4 + tension * k**2) / (mass_per_length * length / stretched))


def test_tensioned_string(mbs):
    expected = string_frequencies(6, **STRING)
    assert_allclose(expected, [99.345817, 198.721038, 298.155053, 397.677222, 497.316864, 597.103236], rtol=1e-8)  # the issue's
    nodes = tensioned_string(mbs, **STRING)
    with pytest.warns(exumodal.NonEquilibriumWarning):  # unstretched, the tension is not balanced
        assert not exumodal.linearize(mbs).is_equilibrium
    lin = exumodal.linearize(mbs, at="static")
    assert lin.is_equilibrium
    end = mbs.systemData.GetNodeLTGODE2(nodes[-1])[0]
    assert_allclose(lin.coordinates[end], STRING["length"] * STRING["tension"] / STRING["axial_stiffness"], rtol=1e-9)
    result = exumodal.solve_modes(lin, n_modes=6)
    assert result.kinds == ("oscillatory",) * 6
    assert_allclose(result.natural_frequencies, expected, rtol=3e-7)  # the mesh's error


def test_static_settings_are_used_and_checked(mbs):
    tensioned_string(mbs, **STRING, n_elements=8)
    settings = exu.SimulationSettings()
    settings.staticSolver.numberOfLoadSteps = 4
    settings.staticSolver.verboseMode = 0
    lin = exumodal.linearize(mbs, at="static", static_settings=settings)
    assert lin.is_equilibrium
    assert settings.staticSolver.numberOfLoadSteps == 4  # copied, not changed
    with pytest.raises(exumodal.InputTypeError, match="static_settings must be an exudyn.SimulationSettings, got dict"):
        exumodal.linearize(mbs, at="static", static_settings={})


def test_no_static_equilibrium_is_an_error(mbs):
    """A free mass under a constant force has no equilibrium: Exudyn's static solver fails, and says so."""
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
    mbs.AddLoad(LoadCoordinate(markerNumber=mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)), load=1.0))
    with pytest.raises(exumodal.ModelError, match="static solver"):
        exumodal.linearize(mbs, at="static")


def test_static_equilibrium_with_a_massless_node(mbs):
    m, k1, k2, force = 2.0, 300.0, 600.0, 12.0
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    heavy, light = (mbs.AddNode(Node1D(referenceCoordinates=[0.0])) for _ in range(2))
    mbs.AddObject(ObjectMass1D(nodeNumber=heavy, mass=m))  # the other node has no mass object
    markers = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)) for node in (heavy, light)]
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=markers, stiffness=k1))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[1]], stiffness=k2))
    mbs.AddLoad(LoadCoordinate(markerNumber=markers[0], load=force))
    lin = exumodal.linearize(mbs, at="static")
    assert lin.is_equilibrium
    assert_allclose(lin.coordinates, [force * (1 / k1 + 1 / k2), force / k2], rtol=1e-10)
    result = exumodal.solve_modes(lin)
    assert_allclose(result.natural_frequencies, [math.sqrt(k1 * k2 / (k1 + k2) / m)], rtol=1e-12)  # static condensation


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_static_linearization_reuses_the_searchs_last_evaluation(mbs, monkeypatch, sparse):
    """at="static" linearizes with the static search's evaluation at the equilibrium it found (two evaluations of
    the model for a chain that starts off its equilibrium, not three): the same matrices as a linearization at those
    coordinates given explicitly; with controllers left out, or a load user function to check, it evaluates again."""
    from exumodal.linearize import operating_point
    from exumodal.models import chain

    chain.build(mbs, n=6, force=2.0, controllers=[dict(sensor=5, kp=30.0, kd=1.5)])
    mbs.Assemble()
    calls = []
    evaluate = operating_point.evaluate
    monkeypatch.setattr(operating_point, "evaluate", lambda *args, **kwargs: calls.append(1) or evaluate(*args, **kwargs))
    monkeypatch.setattr(sys.modules["exumodal.linearize"], "evaluate", operating_point.evaluate)
    static = exumodal.linearize(mbs, at="static", sparse=sparse)
    assert len(calls) == 2 and static.is_equilibrium
    given = exumodal.linearize(mbs, at=(static.coordinates, static.velocities, static.time), sparse=sparse)
    assert len(calls) == 3
    for field in ("M", "D", "K"):
        expected, actual = (getattr(lin, field) for lin in (given, static))
        expected, actual = (A.toarray() if sparse else A for A in (expected, actual))
        assert_allclose(actual, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    exumodal.linearize(mbs, at="static", sparse=sparse, include_controllers=False)
    assert len(calls) == 3 + 3
    # a load user function on the first mass that depends on the last one, which Exudyn's dense Jacobian does not
    # see: linearize's own evaluation checks it (and the dense route warns; the sparse route differentiates it)
    masses = [i for i in range(mbs.systemData.NumberOfNodes()) if len(mbs.systemData.GetNodeLTGODE2(i))]
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=masses[0], coordinate=0))
    last = masses[-1]
    reading_the_last = lambda mbs_, t, load: -3.0 * float(np.atleast_1d(mbs_.GetNodeOutput(last, exu.OutputVariableType.Coordinates))[0])  # noqa: E731
    mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=0.0, loadUserFunction=reading_the_last))
    mbs.Assemble()
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        exumodal.linearize(mbs, at="static", sparse=sparse)
    assert len(calls) == 6 + 3
    assert any(issubclass(warning.category, exumodal.ClosedLoopWarning) for warning in seen) == (not sparse)

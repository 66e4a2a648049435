"""The operating point of ``linearize``: the time it is taken at.

``at="static"`` linearizes at "the end of the solver's load steps, 1 s by
default", ``loadStepStart + loadStepDuration`` (linearize's docstring). A mass
m on a spring k with a constant force F0 and a load user function
F(t, x) = -k1 t x (a stiffness growing with time) has its equilibrium at
x = F0 / (k + k1 t) and the frequency omega = sqrt((k + k1 t) / m) there
(closed form): both tell the time the linearization used.
"""

import math

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerNodeCoordinate,
    Node1D,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectMass1D,
)
from numpy.testing import assert_allclose

import exumodal


def dense(A):
    """A numpy array of a dense or scipy.sparse matrix."""
    return A.toarray() if hasattr(A, "toarray") else np.asarray(A)


# --- 1: the time of the operating point ------------------------------------------------------------------------------

SPRING = {"m": 2.0, "k": 100.0, "k1": 40.0, "force": 10.0}


def stiffening_spring(mbs, *, m, k, k1, force):
    """A mass on a spring k with a constant force and a load user function F(t, x) = -k1 t x, declared to Exudyn."""
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=m))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=k))
    mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=force))

    def stiffening(mbs_, t, load):
        return -k1 * t * mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates)  # a float for a Node1D

    load = mbs.AddLoad(LoadCoordinate(markerNumber=marker, loadUserFunction=stiffening))
    mbs.Assemble()
    # the load reads the node's coordinate: declared after Assemble, so that Exudyn's Jacobian sees -k1 t (README)
    mbs.systemData.AddODE2LoadDependencies(load, [mbs.systemData.GetNodeLTGODE2(node)[0]])


def spring_at(t, *, m, k, k1, force):
    """(equilibrium x, stiffness, omega) at time t, closed form: (k + k1 t) x = F0, omega^2 = (k + k1 t) / m."""
    stiffness = k + k1 * t
    return force / stiffness, stiffness, math.sqrt(stiffness / m)


def static_settings(start, duration, steps):
    settings = exu.SimulationSettings()
    settings.staticSolver.loadStepStart = start
    settings.staticSolver.loadStepDuration = duration
    settings.staticSolver.numberOfLoadSteps = steps
    settings.staticSolver.verboseMode = 0
    return settings


SPARSE = pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])


@SPARSE
@pytest.mark.parametrize("force", [SPRING["force"], 0.0], ids=["preloaded", "unloaded"])
@pytest.mark.parametrize(
    "settings, end",
    [(None, 1.0), ((0.0, 2.5, 1), 2.5), ((1.0, 2.5, 4), 3.5)],
    ids=["default-1s", "duration-2.5", "start-1-duration-2.5-4-steps"],
)
def test_static_operating_point_is_at_the_end_of_the_load_steps(mbs, sparse, force, settings, end):
    """lin.time = loadStepStart + loadStepDuration (Exudyn's defaults 0 + 1 s), and the equilibrium and frequency are
    those of the stiffness k + k1 t there, closed form.

    Preloaded (F0 = 10 N), Exudyn's static solver moves the mass to x = F0 / (k + k1 t_end); unloaded (F0 = 0), x = 0
    is an equilibrium at every time, so only lin.time and the stiffness there tell which time was used.

    Tolerances: x and omega are exact functions of Exudyn's Newton result (refined to round-off, 1e-10 of the force
    scale) and of K, which Exudyn differentiates numerically from a load linear in x (dense: exact; sparse: central
    differences, 3e-13 seen): 1e-9.
    """
    defaults = exu.SimulationSettings().staticSolver
    assert defaults.loadStepStart + defaults.loadStepDuration == 1.0  # the docstring's "1 s by default"
    spring = dict(SPRING, force=force)
    stiffening_spring(mbs, **spring)
    options = {} if settings is None else {"static_settings": static_settings(*settings)}
    lin = exumodal.linearize(mbs, at="static", sparse=sparse, **options)
    x, stiffness, omega = spring_at(end, **spring)
    assert lin.time == end
    assert lin.is_equilibrium
    assert_allclose(lin.coordinates, [x], rtol=1e-9, atol=1e-15)
    assert_allclose(lin.velocities, [0.0], atol=0)
    assert_allclose(dense(lin.K), [[stiffness]], rtol=1e-9)
    result = exumodal.solve_modes(lin, solver="dense")
    assert_allclose(result.natural_frequencies, [omega], rtol=1e-9)
    # the time changes the answer: the frequency at t = 0 is sqrt(k / m), well apart
    assert abs(result.natural_frequencies[0] - spring_at(0.0, **SPRING)[2]) > 0.1 * omega


@SPARSE
@pytest.mark.parametrize("case", ["given-time", "given-no-time", "initial"])
def test_given_and_initial_operating_points_take_their_time(mbs, sparse, case):
    """at=(q, v, t) linearizes at t, at=(q, v) and "initial" at t = 0 (linearize's docstring): the stiffness k + k1 t
    and omega = sqrt((k + k1 t) / m), closed form, tell which t. At the given time, x = F0 / (k + k1 t) is an
    equilibrium (only at that time: the equilibrium test sees the time too); the initial x = 0 is not.

    Tolerance 1e-9 as in test_static_operating_point_is_at_the_end_of_the_load_steps.
    """
    stiffening_spring(mbs, **SPRING)
    if case == "initial":
        time = 0.0
        with pytest.warns(exumodal.NonEquilibriumWarning, match="not an equilibrium"):
            lin = exumodal.linearize(mbs, sparse=sparse)
        assert not lin.is_equilibrium
    else:
        time = 0.7 if case == "given-time" else 0.0
        x = spring_at(time, **SPRING)[0]
        at = ([x], [0.0], time) if case == "given-time" else ([x], [0.0])
        lin = exumodal.linearize(mbs, at=at, sparse=sparse)
        assert lin.is_equilibrium
        assert_allclose(lin.coordinates, [x], rtol=0)
    _, stiffness, omega = spring_at(time, **SPRING)
    assert lin.time == time
    assert_allclose(dense(lin.K), [[stiffness]], rtol=1e-9)
    assert_allclose(exumodal.solve_modes(lin, solver="dense").natural_frequencies, [omega], rtol=1e-9)

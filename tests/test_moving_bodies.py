"""Bodies that move: the stiffness of connectors on moving 3-D rotations (issue 20).

Reference for K: central differences of Exudyn's own forces f(q, q') (``ComputeODE2RHS`` of an Exudyn solver
set up here), K = -df/dq at a moving state, against the linearization's K = -df/dq of each backend. A
connector's damping force c v_marker(q, q') changes with the rotation parameters through the marker
velocity: at rest that derivative is zero, at speed it is c Omega s (Exudyn's analytic ``JacobianODE2``
leaves it out on Euler-parameter and Rxyz nodes).
"""

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    MarkerBodyPosition,
    MarkerBodyRigid,
    ObjectConnectorCartesianSpringDamper,
    ObjectConnectorRigidBodySpringDamper,
    ObjectConnectorSpringDamper,
)
from exudyn.rigidBodyUtilities import AngularVelocity2EulerParameters_t, AngularVelocity2RotXYZ_t, RigidBodyInertia, RotationMatrix2EulerParameters, RotationMatrix2RotXYZ
from numpy.testing import assert_allclose

from exumodal.linearize import OperatingPoint
from exumodal.linearize.dense import DenseBackend
from exumodal.linearize.model import ExudynModel
from exumodal.linearize.sparse import SparseBackend
from rigid_bodies import NODE_TYPES, TURNS


def _connector(kind, body_marker, ground_marker):
    """A spring-damper of ``kind`` between two markers (position markers; rigid ones for the rigid-body connector)."""
    if kind == "cartesian":
        return ObjectConnectorCartesianSpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=[2e4, 3e4, 1e4], damping=[20.0, 30.0, 15.0])
    if kind == "spring-damper":
        return ObjectConnectorSpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=2e4, damping=25.0, referenceLength=0.2)
    stiffness = np.diag([2e4, 3e4, 1e4, 400.0, 500.0, 300.0])
    return ObjectConnectorRigidBodySpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=stiffness.tolist(), damping=(1e-3 * stiffness).tolist())


def moving_body(mbs, node_type, kind):
    """A body turned by TURNS['skew'], moving at 0.3 m/s and spinning at (40, -25, 60) rad/s in its body frame, on two
    connectors of ``kind`` from points off its node to ground (the rotation rates set at the initial rotation)."""
    turn = TURNS["skew"]
    inertia = RigidBodyInertia(mass=2.0, inertiaTensor=np.diag([0.05, 0.08, 0.11]), com=np.zeros(3))
    body = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.1, 0.2, -0.1], referenceRotationMatrix=turn, nodeType=node_type, show=False)
    node = mbs.GetObject(body)["nodeNumber"]
    omega = np.array([40.0, -25.0, 60.0])
    if node_type == exu.NodeType.RotationEulerParameters:
        rates = AngularVelocity2EulerParameters_t(turn @ omega, RotationMatrix2EulerParameters(turn))  # takes the global omega
    elif node_type == exu.NodeType.RotationRxyz:
        rates = AngularVelocity2RotXYZ_t(turn @ omega, RotationMatrix2RotXYZ(turn))
    else:
        rates = omega  # the Lie-group node's velocities are the body-frame angular velocity
    mbs.SetNodeParameter(node, "initialVelocities", [0.3, -0.1, 0.2] + list(rates))
    ground = mbs.CreateGround(show=False)
    marker = MarkerBodyRigid if kind == "rigid-body" else MarkerBodyPosition
    for local in ([0.3, 0.1, 0.0], [-0.1, 0.25, 0.2]):
        on_body = mbs.AddMarker(marker(bodyNumber=body, localPosition=local))
        on_ground = mbs.AddMarker(marker(bodyNumber=ground, localPosition=list(np.array([0.1, 0.2, -0.1]) + turn @ local + 0.05)))
        mbs.AddObject(_connector(kind, on_body, on_ground))
    mbs.Assemble()


def exudyn_stiffness(mbs, coordinates, velocities, relative_step=1e-6):
    """-df/dq by central differences of the forces an Exudyn solver computes (ComputeODE2RHS), velocities held."""
    settings = exu.SimulationSettings()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, settings)
    data = mbs.systemData

    def forces(q):
        data.SetODE2Coordinates(list(q), exu.ConfigurationType.Current)
        data.SetODE2Coordinates_t(list(velocities), exu.ConfigurationType.Current)
        solver.ComputeODE2RHS(mbs)
        return np.array(solver.GetSystemResidual())[: len(q)]

    K = np.zeros((len(coordinates), len(coordinates)))
    for j in range(len(coordinates)):
        step = relative_step * max(1.0, abs(coordinates[j]))
        plus, minus = coordinates.copy(), coordinates.copy()
        plus[j] += step
        minus[j] -= step
        K[:, j] = -(forces(plus) - forces(minus)) / (2 * step)
    solver.FinalizeSolver(mbs, settings)
    return K


@pytest.mark.parametrize("kind", ["cartesian", "spring-damper", "rigid-body"])
@pytest.mark.parametrize("node_type", [NODE_TYPES["euler-parameters"], NODE_TYPES["rxyz"]], ids=["euler-parameters", "rxyz"])
@pytest.mark.parametrize("backend", [DenseBackend, SparseBackend], ids=["dense", "sparse"])
def test_the_stiffness_of_connectors_on_a_moving_body_is_that_of_exudyns_forces(mbs, node_type, kind, backend):
    """K = -df/dq at a moving state, per connector type and rotation parameterization, both backends: to 1e-7 of
    ||K|| (the reference's own central differences: 1e-9). Without the velocity-dependent part the rotation columns
    are off by c |omega| s, about 1e-2 of ||K|| here."""
    moving_body(mbs, node_type, kind)
    data = mbs.systemData
    coordinates = np.array(data.GetODE2Coordinates(exu.ConfigurationType.Initial))
    velocities = np.array(data.GetODE2Coordinates_t(exu.ConfigurationType.Initial))
    expected = exudyn_stiffness(mbs, coordinates, velocities)
    model = ExudynModel(mbs)
    K = backend(model).jacobians(OperatingPoint(coordinates, velocities)).K
    K = K.toarray() if hasattr(K, "toarray") else K
    scale = np.linalg.norm(expected)
    assert_allclose(K, expected, rtol=0, atol=1e-7 * scale)
    # the damping's velocity-dependent part is there to be seen: zero velocities change K by more than the tolerance
    at_rest = exudyn_stiffness(mbs, coordinates, np.zeros_like(velocities))
    assert np.abs(at_rest - expected).max() > 1e-4 * scale


# --- a state that violates its constraints ---------------------------------------------------------------------


def test_a_pendulum_placed_off_its_joint_is_refused(mbs):
    """The issue's case: a bob 0.29 m off its DistanceConstraint. Linearizing it (either route) would project the
    equations onto a manifold the state is not on; the error names the constraint and its residual. At rest on the
    constraint, and at a transient's states, it linearizes."""
    from exudyn.itemInterface import MarkerNodePosition, NodePoint, ObjectConnectorDistance, ObjectMassPoint

    import exumodal

    ground = mbs.CreateGround(show=False)
    node = mbs.AddNode(NodePoint(referenceCoordinates=[1.0, 0.0, 0.0], initialCoordinates=[0.0, 0.29, 0.0]))
    mbs.AddObject(ObjectMassPoint(mass=2.0, nodeNumber=node))
    bob = mbs.AddMarker(MarkerNodePosition(nodeNumber=node))
    pivot = mbs.AddMarker(exu.itemInterface.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[pivot, bob], distance=1.0, name="rod"))
    mbs.Assemble()
    residual = np.hypot(1.0, 0.29) - 1.0  # the rod's length error
    for independent in (None, ["node0/q1"]):
        with pytest.raises(exumodal.ModelError, match=rf"violates constraint object 2 \(rod\) by {residual:.3g}.*at='static'"):
            exumodal.linearize(mbs, at="initial", independent=independent)
    # on the constraint, swinging: accepted
    angle = 0.3
    mbs.SetNodeParameter(node, "initialCoordinates", [np.cos(angle) - 1.0, np.sin(angle), 0.0])
    mbs.SetNodeParameter(node, "initialVelocities", [-np.sin(angle) * 0.5, np.cos(angle) * 0.5, 0.0])
    mbs.Assemble()
    with pytest.warns(exumodal.NonEquilibriumWarning):
        exumodal.linearize(mbs, at="initial")

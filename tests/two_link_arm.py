"""A planar two-link arm of rigid bars on revolute joints under gravity, a PD on each link's absolute angle.

ObjectRigidBody2D + ObjectJointRevolute2D (Exudyn's redundant coordinates:
x, y, phi of each link's centre of mass); the links lie along x in the
reference configuration. ``state(...)`` gives the model's coordinates and
velocities for given link angles and rates by the arm's own kinematics, and
``joint_space_jacobian`` the independent reference: central differences of
Exudyn's consistent accelerations of the link angles (the arm's equations of
motion in joint space, as Exudyn solves them).
"""

import exudyn as exu
import numpy as np
from exudyn.itemInterface import (
    LoadMassProportional,
    MarkerBodyMass,
    MarkerBodyPosition,
    MarkerNodeCoordinate,
    NodeRigidBody2D,
    ObjectGround,
    ObjectJointRevolute2D,
    ObjectRigidBody2D,
)

import exumodal

ARM = dict(lengths=(1.0, 0.8), masses=(2.0, 1.0), kp=(200.0, 80.0), kd=(10.0, 4.0), gravity=9.81)


def build(mbs, *, lengths, masses, kp, kd, gravity, absolute_pd=True):
    """Add the arm to ``mbs``; returns the two links' angle markers. ``absolute_pd=False``: no controllers."""
    ground = mbs.AddObject(ObjectGround())
    previous, x = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0])), 0.0
    angles = []
    for length, mass, gain, damping in zip(lengths, masses, kp, kd):
        node = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x + length / 2, 0.0, 0.0]))
        body = mbs.AddObject(ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=mass * length**2 / 12.0))
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)), loadVector=[0.0, -gravity, 0.0]))
        start = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[-length / 2, 0.0, 0.0]))
        mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[previous, start]))
        previous = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[length / 2, 0.0, 0.0]))
        angles.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=2)))
        if absolute_pd:
            exumodal.PDController(mbs, sensor=angles[-1], kp=gain, kd=damping)
        x += length
    return angles


def state(angles, rates, lengths):
    """Model coordinates and velocities (x, y, phi displacements of both links) for link angles and rates."""
    (a1, a2), (w1, w2), (l1, l2) = angles, rates, lengths
    centres = [(l1 / 2 * np.cos(a1), l1 / 2 * np.sin(a1)), (l1 * np.cos(a1) + l2 / 2 * np.cos(a2), l1 * np.sin(a1) + l2 / 2 * np.sin(a2))]
    velocities = [
        (-l1 / 2 * np.sin(a1) * w1, l1 / 2 * np.cos(a1) * w1),
        (-l1 * np.sin(a1) * w1 - l2 / 2 * np.sin(a2) * w2, l1 * np.cos(a1) * w1 + l2 / 2 * np.cos(a2) * w2),
    ]
    references = [(l1 / 2, 0.0), (l1 + l2 / 2, 0.0)]
    coordinates = [c - r for centre, ref, angle in zip(centres, references, angles) for c, r in zip((*centre, angle), (*ref, 0.0))]
    speeds = [v for velocity, rate in zip(velocities, rates) for v in (*velocity, rate)]
    return np.array(coordinates), np.array(speeds)


def joint_accelerations(mbs, angles, rates, lengths):
    """The link angles' accelerations that Exudyn's dynamic solver finds consistent with the state."""
    coordinates, velocities = state(angles, rates, lengths)
    data = mbs.systemData
    data.SetODE2Coordinates(coordinates, exu.ConfigurationType.Initial)
    data.SetODE2Coordinates_t(velocities, exu.ConfigurationType.Initial)
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    settings.solution.file.write = False
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, settings)
    accelerations = np.array(data.GetODE2Coordinates_tt())[[2, 5]]
    solver.FinalizeSolver(mbs, settings)
    return accelerations


def joint_space_jacobian(mbs, angles, rates, lengths, step=1e-6):
    """State matrix [[0, I], [d a / d angles, d a / d rates]] of the arm's joint-space equations, by central differences."""
    columns = []
    for j in range(4):
        e = np.zeros(4)
        e[j] = step
        plus = joint_accelerations(mbs, np.add(angles, e[:2]), np.add(rates, e[2:]), lengths)
        minus = joint_accelerations(mbs, np.subtract(angles, e[:2]), np.subtract(rates, e[2:]), lengths)
        columns.append((plus - minus) / (2 * step))
    return np.block([[np.zeros((2, 2)), np.eye(2)], [np.array(columns).T]])

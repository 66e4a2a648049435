"""Rigid-body models for the tests of rotations: each with Euler parameters, Tait-Bryan angles and rotation vectors.

The same physical body is built with its body frame turned by ``turn``
relative to the principal axes (inertia and centre of mass are expressed in
that frame), so that the node's rotation coordinates are not trivial while
the physics stays the same.
"""

import exudyn as exu
import numpy as np
from exudyn.rigidBodyUtilities import InertiaCuboid, RigidBodyInertia, RotationMatrixX, RotationMatrixY, RotationMatrixZ

GRAVITY = 9.81

NODE_TYPES = {
    "euler-parameters": exu.NodeType.RotationEulerParameters,
    "rxyz": exu.NodeType.RotationRxyz,
    "rotation-vector": exu.NodeType.RotationRotationVector,
}

#: body frames relative to the principal axes: none, a tilt, and one near no axis (Rxyz far from gimbal lock)
TURNS = {
    "aligned": np.eye(3),
    "tilted": RotationMatrixX(0.7) @ RotationMatrixY(0.3),
    "skew": RotationMatrixZ(1.0) @ RotationMatrixX(-0.4) @ RotationMatrixY(0.9),
}


def turned_inertia(inertia, turn):
    """A RigidBodyInertia expressed in a body frame turned by ``turn`` (columns: the new axes in the old frame)."""
    return RigidBodyInertia(mass=inertia.Mass(), inertiaTensor=turn.T @ inertia.InertiaCOM() @ turn, com=turn.T @ inertia.COM(), inertiaTensorAtCOM=True)


def physical_pendulum(mbs, *, node_type, turn, length=1.0, side=0.02, density=1000.0, gravity=GRAVITY, hang=RotationMatrixZ(-np.pi / 2)):
    """A bar (length x side x side) hanging from a revolute joint about the global z axis at its end, under gravity -y.

    Returns the body number and the closed form omega = sqrt(m g d / I_pivot).
    """
    bar = InertiaCuboid(density, [length, side, side]).Translated([length / 2, 0.0, 0.0])
    body = mbs.CreateRigidBody(
        inertia=turned_inertia(bar, turn),
        referencePosition=[0.0, 0.0, 0.0],
        referenceRotationMatrix=hang @ turn,
        gravity=[0.0, -gravity, 0.0],
        nodeType=node_type,
        show=False,
    )
    ground = mbs.CreateGround(show=False)
    mbs.CreateRevoluteJoint(itemNumbers=[ground, body], position=[0.0, 0.0, 0.0], axis=[0.0, 0.0, 1.0], show=False)
    mass, distance = bar.Mass(), length / 2
    pivot = mass * (length**2 + side**2) / 12.0 + mass * distance**2
    return body, np.sqrt(mass * gravity * distance / pivot)


#: principal moments of inertia of the spinning box [kg m^2] (minor, intermediate, major)
BOX_INERTIA = (0.025, 0.05, 0.065)


def spinning_box(mbs, *, node_type, turn, axis, spin=10.0, inertia=BOX_INERTIA, mass=1.0):
    """A free, torque-free rigid body spinning at ``spin`` [rad/s] about its principal axis ``axis`` (0, 1, 2).

    Returns the body number and Euler's nutation eigenvalue for the axis:
    lambda^2 = spin^2 (I_a - I_b)(I_a - I_c) / (I_b I_c) with the sign
    convention that lambda^2 > 0 (a real pair) is the intermediate axis.
    """
    principal = RigidBodyInertia(mass=mass, inertiaTensor=np.diag(inertia), com=np.zeros(3), inertiaTensorAtCOM=True)
    omega_principal = np.zeros(3)
    omega_principal[axis] = spin
    body = mbs.CreateRigidBody(
        inertia=turned_inertia(principal, turn),
        referencePosition=[0.1, -0.2, 0.3],
        referenceRotationMatrix=turn,
        initialAngularVelocity=omega_principal,  # the principal axes are the global ones whatever the body frame
        nodeType=node_type,
        show=False,
    )
    a, b, c = inertia[axis], inertia[(axis + 1) % 3], inertia[(axis + 2) % 3]
    return body, np.sqrt(complex(-spin**2 * (a - b) * (a - c) / (b * c)))

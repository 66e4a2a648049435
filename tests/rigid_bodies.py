"""Rigid-body models for the tests of rotations: each with Euler parameters, Tait-Bryan angles and rotation vectors.

The same physical body is built with its body frame turned by ``turn``
relative to the principal axes (inertia and centre of mass are expressed in
that frame), so that the node's rotation coordinates are not trivial while
the physics stays the same.
"""

import exudyn as exu
import numpy as np
from exudyn.itemInterface import MarkerBodyPosition, ObjectConnectorCartesianSpringDamper
from exudyn.rigidBodyUtilities import (
    AngularVelocity2EulerParameters_t,
    AngularVelocity2RotXYZ_t,
    InertiaCuboid,
    InertiaCylinder,
    RigidBodyInertia,
    RotationMatrix2EulerParameters,
    RotationMatrix2RotXYZ,
    RotationMatrixX,
    RotationMatrixY,
    RotationMatrixZ,
)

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


#: a steel cylinder (radius 0.1 m, length 0.5 m) on two bearings at +-0.25 m along its axis, each a Cartesian
#: spring-damper to ground (k = 1e7 N/m across, 5e6 N/m along the axis), spinning at 300 rad/s
ROTOR = dict(density=7800.0, radius=0.1, length=0.5, k=1e7, k_axial=5e6, offset=0.25, spin=300.0)


def initial_rates(node_type, omega, rotation):
    """The rotation velocity coordinates of a node at rotation matrix ``rotation`` spinning at the global angular
    velocity ``omega`` (see DESIGN, 2026-12-18: CreateRigidBody's initialAngularVelocity uses the reference rotation)."""
    if node_type == exu.NodeType.RotationEulerParameters:
        return AngularVelocity2EulerParameters_t(omega, RotationMatrix2EulerParameters(rotation))
    if node_type == exu.NodeType.RotationRxyz:
        return AngularVelocity2RotXYZ_t(omega, RotationMatrix2RotXYZ(rotation))
    return rotation.T @ omega  # the Lie-group node's velocities are the body-frame angular velocity


def spinning_rotor(mbs, *, node_type, axis, spin=ROTOR["spin"], stiffness=None, damping=0.0, turn=np.eye(3), stored="reference"):
    """The rotor of :data:`ROTOR` spinning at ``spin`` about the global axis ``axis`` (0, 1, 2) on two bearings.

    ``stiffness``, ``damping``: each bearing's, per global direction (default k across, k_axial along; damping
    a number or three); the body frame is turned by ``turn`` relative to the rotor's axes, stored in the
    reference coordinates or (``stored="initial"``) in the initial ones, the rotation rates set at it.
    Returns (node, mass, transverse moment, polar moment).
    """
    e = np.eye(3)[axis]
    principal = InertiaCylinder(density=ROTOR["density"], length=ROTOR["length"], outerRadius=ROTOR["radius"], axis=axis)
    if stiffness is None:
        stiffness = np.full(3, ROTOR["k"])
        stiffness[axis] = ROTOR["k_axial"]
    rotation = {"reference": dict(referenceRotationMatrix=turn), "initial": dict(initialRotationMatrix=turn)}[stored]
    body = mbs.CreateRigidBody(inertia=turned_inertia(principal, turn), referencePosition=[0.0, 0.0, 0.0], nodeType=node_type, show=False, **rotation)
    node = mbs.GetObject(body)["nodeNumber"]
    mbs.SetNodeParameter(node, "initialVelocities", [0.0, 0.0, 0.0] + list(initial_rates(node_type, spin * e, turn)))
    ground = mbs.CreateGround(show=False)
    for s in (-ROTOR["offset"], ROTOR["offset"]):
        bearing = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=list(s * turn.T @ e)))
        seat = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=list(s * e)))
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(markerNumbers=[bearing, seat], stiffness=list(stiffness), damping=list(np.broadcast_to(damping, 3))))
    moments = principal.Inertia()
    return node, principal.Mass(), moments[(axis + 1) % 3, (axis + 1) % 3], moments[axis, axis]


def rotor_model(mass, transverse, polar, *, bearings, spin, offset=ROTOR["offset"], extra_stiffness=None, extra_damping=None):
    """M, D + G, K of the textbook rigid rotor (Genta, Dynamics of Rotating Systems, ch. 4) in inertial coordinates.

    q = (x_a, x_b, theta_a, theta_b): the centre's lateral displacements and the small tilts along lateral axes
    a, b with a x b = e (the spin axis). A bearing at axial position s moves by u = (x_a + s theta_b,
    x_b - s theta_a); ``bearings`` = (k_a, k_b, c_a, c_b) of each; M = diag(m, m, I_t, I_t); the gyroscopic
    moment I_p Omega (theta_b', -theta_a') gives G[2, 3] = -G[3, 2] = I_p Omega; ``extra_*``: 4 x 4 added
    (a controller on the centre).
    """
    k_a, k_b, c_a, c_b = bearings
    K, D = np.zeros((4, 4)), np.zeros((4, 4))
    for s in (-offset, offset):
        row_a, row_b = np.array([1.0, 0.0, 0.0, s]), np.array([0.0, 1.0, -s, 0.0])
        K += k_a * np.outer(row_a, row_a) + k_b * np.outer(row_b, row_b)
        D += c_a * np.outer(row_a, row_a) + c_b * np.outer(row_b, row_b)
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = polar * spin, -polar * spin
    M = np.diag([mass, mass, transverse, transverse])
    return M, D + G + (0.0 if extra_damping is None else extra_damping), K + (0.0 if extra_stiffness is None else extra_stiffness)


def upper_eigenvalues(M, D, K):
    """The eigenvalues with Im >= 0 of M q'' + D q' + K q = 0 (numpy's state matrix), sorted."""
    n = len(M)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    values = np.linalg.eigvals(state)
    return np.sort_complex(values[values.imag >= 0.0])

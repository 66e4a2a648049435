"""A rigid rotor on two bearings with an active magnetic bearing (AMB) on one axis, spinning about its axis x.

    ground -[bearing]- o==========(rotor)==========o -[bearing]- ground
                                    ^ AMB: a PD controller on the rotor's y

A steel cylinder (radius 0.1 m, length 0.5 m, 122.5 kg) on two
Cartesian spring-dampers at +-0.25 m along its axis, stiffer along y than
along z (anisotropic), and an exumodal PD controller acting on the
displacement y of its centre, as an AMB acting on one axis does; gravity
-y. Built as an Exudyn user builds it (``CreateRigidBody``), with the
initial rotation rates set from the spin: ``CreateRigidBody``'s
``initialAngularVelocity`` converts it with the *reference* rotation (see
the README, "Rotating bodies").

Spinning, its modes are the inertial forward and backward whirl in
exumodal's spatial rotation increments; ``exumodal modes models/rotor.py
--at steady --param spin=500`` prints them about the sag at speed.
"""

from dataclasses import dataclass

import exudyn as exu
import numpy as np
from exudyn.itemInterface import LoadMassProportional, MarkerBodyMass, MarkerBodyPosition, MarkerNodeCoordinate, ObjectConnectorCartesianSpringDamper
from exudyn.rigidBodyUtilities import AngularVelocity2EulerParameters_t, AngularVelocity2RotXYZ_t, InertiaCylinder, RotationMatrix2EulerParameters, RotationMatrix2RotXYZ

from exumodal.checks import nonnegative_number, positive_number, real_number
from exumodal.controllers import PDController
from exumodal.errors import ParameterError

#: the rotation parameterizations a rotor can be built with
NODE_TYPES = {
    "euler-parameters": exu.NodeType.RotationEulerParameters,
    "rxyz": exu.NodeType.RotationRxyz,
    "rotation-vector": exu.NodeType.RotationRotationVector,
}
GRAVITY = 9.81


@dataclass(frozen=True)
class Rotor:
    """Handles to the rotor's items and its inertia: mass [kg], transverse and polar moments [kg m^2]."""

    node: int
    body: int
    controller: object
    mass: float
    transverse: float
    polar: float


def spin_rates(node_type, rotation, omega):
    """The node's rotation velocity coordinates of the global angular velocity ``omega`` at rotation matrix ``rotation``."""
    if node_type == exu.NodeType.RotationEulerParameters:
        return AngularVelocity2EulerParameters_t(omega, RotationMatrix2EulerParameters(rotation))
    if node_type == exu.NodeType.RotationRxyz:
        return AngularVelocity2RotXYZ_t(omega, RotationMatrix2RotXYZ(rotation))
    return rotation.T @ omega  # Exudyn's Lie-group node: its velocities are the body-frame angular velocity


def build(
    mbs,
    *,
    spin=300.0,
    bearing_stiffness=(1.0e7, 6.0e6),
    bearing_damping=(2.0e3, 1.0e3),
    axial_stiffness=5.0e6,
    kp=4.0e6,
    kd=1.5e3,
    gravity=GRAVITY,
    node_type="euler-parameters",
    radius=0.1,
    length=0.5,
    density=7800.0,
):
    """Add the rotor to ``mbs``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to.
    spin : float, optional
        Angular velocity about x [rad/s].
    bearing_stiffness, bearing_damping : (float, float), optional
        Each bearing's stiffness [N/m] and damping [N s/m] along y and z.
    axial_stiffness : float, optional
        Each bearing's stiffness along x [N/m] (damped as along y).
    kp, kd : float, optional
        The AMB's PD gains on the centre's y [N/m, N s/m]; 0 and 0 leave it out.
    gravity : float, optional
        [m/s^2] along -y.
    node_type : str, optional
        ``"euler-parameters"``, ``"rxyz"`` or ``"rotation-vector"``.
    radius, length, density : float, optional
        The cylinder [m, m, kg/m^3]; the bearings sit at its ends' midpoints +-length / 2.

    Returns
    -------
    Rotor
    """
    owner = "rotor.build"
    if node_type not in NODE_TYPES:
        raise ParameterError(f"{owner}: node_type must be one of {list(NODE_TYPES)}, got {node_type!r}")
    stiffness = [positive_number(owner, f"bearing_stiffness[{i}]", k) for i, k in enumerate(bearing_stiffness)]
    damping = [nonnegative_number(owner, f"bearing_damping[{i}]", c) for i, c in enumerate(bearing_damping)]
    for name, value in (("bearing_stiffness", stiffness), ("bearing_damping", damping)):
        if len(value) != 2:
            raise ParameterError(f"{owner}: {name} must be two values (along y and z), got {len(value)}")
    spin, kp, kd, gravity = (real_number(owner, name, value) for name, value in (("spin", spin), ("kp", kp), ("kd", kd), ("gravity", gravity)))
    inertia = InertiaCylinder(
        density=positive_number(owner, "density", density), length=positive_number(owner, "length", length), outerRadius=positive_number(owner, "radius", radius), axis=0
    )
    body = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.0, 0.0, 0.0], nodeType=NODE_TYPES[node_type], show=False)
    node = mbs.GetObject(body)["nodeNumber"]
    mbs.SetNodeParameter(node, "initialVelocities", [0.0, 0.0, 0.0] + list(spin_rates(NODE_TYPES[node_type], np.eye(3), [spin, 0.0, 0.0])))
    ground = mbs.CreateGround(show=False)
    for side in (-0.5 * length, 0.5 * length):
        journal = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[side, 0.0, 0.0]))
        seat = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[side, 0.0, 0.0]))
        mbs.AddObject(
            ObjectConnectorCartesianSpringDamper(
                markerNumbers=[journal, seat],
                stiffness=[positive_number(owner, "axial_stiffness", axial_stiffness), *stiffness],
                damping=[damping[0], *damping],
            )
        )
    if gravity:
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)), loadVector=[0.0, -gravity, 0.0]))
    controller = None
    if kp or kd:
        sensor = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=1))
        controller = PDController(mbs, sensor=sensor, kp=kp, kd=kd, name="amb_y")
    moments = inertia.Inertia()
    return Rotor(int(node), int(body), controller, inertia.Mass(), moments[1, 1], moments[0, 0])

"""A box hanging from a revolute joint about z, held by a PD on its centre's horizontal position, released at an angle.

        ground (pivot at the origin)
          o
          |  the box (length x side x side), its centre at distance d = length / 2
          |
         [#]  <-- PD: kp (x_ref - x) + kd (0 - x_t) on the centre's x, reference x = 0
    gravity -y

A 3-D rigid body (``CreateRigidBody``, its node at the centre of mass, any
rotation parameterization) on ``CreateRevoluteJoint``, placed at
``angle`` off its hanging position and released from rest: it swings
about the hanging equilibrium. Linearized, the PD on x = d sin(theta)
adds kp d^2 to the swing's stiffness m g d and kd d^2 as its damping
(:func:`closed_form`). ``exumodal verify models/hinged_box.py --param
node_type=rxyz`` checks the modal prediction against the transient.
"""

from dataclasses import dataclass

import numpy as np
import scipy.optimize
from exudyn.itemInterface import MarkerNodeCoordinate
from exudyn.rigidBodyUtilities import InertiaCuboid, RotationMatrixZ

from exumodal.checks import nonnegative_number, positive_number, real_number
from exumodal.controllers import PDController
from exumodal.errors import ParameterError
from exumodal.models.rotor import GRAVITY, NODE_TYPES  # the node types by the names the model scripts take


@dataclass(frozen=True)
class HingedBox:
    """Handles to the box's items and what its closed form needs: mass [kg], pivot inertia [kg m^2], distance d [m]."""

    node: int
    body: int
    controller: object
    mass: float
    pivot_inertia: float
    distance: float


def build(mbs, *, node_type="euler-parameters", angle=0.01, kp=20.0, kd=0.5, target=0.0, length=0.6, side=0.1, density=500.0, gravity=GRAVITY):
    """Add the box to ``mbs`` and assemble it.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to.
    node_type : str, optional
        ``"euler-parameters"``, ``"rxyz"`` or ``"rotation-vector"``.
    angle : float, optional
        Initial angle off the hanging position [rad] (the reference configuration).
    kp, kd : float, optional
        The PD's gains on the centre's x [N/m, N s/m].
    target : float, optional
        The x the PD holds the centre at [m]: away from 0 it holds the box off
        its hanging position (:func:`equilibrium`).
    length, side, density : float, optional
        The box [m, m, kg/m^3], its long side along the pendulum.
    gravity : float, optional
        [m/s^2] along -y.

    Returns
    -------
    HingedBox
    """
    owner = "hinged_box.build"
    if node_type not in NODE_TYPES:
        raise ParameterError(f"{owner}: node_type must be one of {list(NODE_TYPES)}, got {node_type!r}")
    angle, target = real_number(owner, "angle", angle), real_number(owner, "target", target)
    kp, kd = nonnegative_number(owner, "kp", kp), nonnegative_number(owner, "kd", kd)
    length, side, density = (positive_number(owner, name, value) for name, value in (("length", length), ("side", side), ("density", density)))
    gravity = real_number(owner, "gravity", gravity)
    box = InertiaCuboid(density, [length, side, side])
    distance = length / 2
    turned = RotationMatrixZ(-np.pi / 2 + angle)  # the box's long axis x hanging down, turned by angle
    centre = turned @ np.array([distance, 0.0, 0.0])
    body = mbs.CreateRigidBody(
        inertia=box, referencePosition=centre, referenceRotationMatrix=turned, gravity=[0.0, -gravity, 0.0], nodeType=NODE_TYPES[node_type], show=False
    )
    ground = mbs.CreateGround(show=False)
    mbs.CreateRevoluteJoint(itemNumbers=[ground, body], position=[0.0, 0.0, 0.0], axis=[0.0, 0.0, 1.0], show=True)  # drawn: the pivot
    node = mbs.GetObject(body)["nodeNumber"]
    sensor = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    # a sensed coordinate is the displacement from the node's reference: x = target is target - centre[0] from it
    controller = PDController(mbs, sensor=sensor, kp=kp, kd=kd, reference=target - centre[0], name="x")
    mbs.Assemble()
    mass = box.Mass()
    return HingedBox(int(node), int(body), controller, mass, box.InertiaCOM()[2, 2] + mass * distance**2, distance)


def equilibrium(box, *, kp=20.0, target=0.0, gravity=GRAVITY):
    """The angle theta [rad] off the hanging position where the PD holds the box (scipy's brentq).

    The potential V = -m g d cos(theta) + kp (d sin(theta) - target)^2 / 2 is
    stationary: m g d sin(theta) + kp d cos(theta) (d sin(theta) - target) = 0,
    with theta between 0 and the angle whose sine is target / d.
    """
    d, weight = box.distance, box.mass * gravity * box.distance
    slope = lambda theta: weight * np.sin(theta) + kp * d * np.cos(theta) * (d * np.sin(theta) - target)  # noqa: E731
    if target == 0.0:
        return 0.0
    return scipy.optimize.brentq(slope, 0.0, np.arcsin(np.clip(target / d, -1.0, 1.0)))


def closed_form(box, *, kp=20.0, kd=0.5, target=0.0, gravity=GRAVITY):
    """The swing about the equilibrium :func:`equilibrium`: (omega_n [rad/s], zeta).

    I_pivot theta'' + kd d^2 cos^2(theta) theta' + V''(theta) theta = 0, V'' =
    m g d cos(theta) + kp d^2 cos^2(theta) - kp d sin(theta) (d sin(theta) - target).
    """
    d, theta = box.distance, equilibrium(box, kp=kp, target=target, gravity=gravity)
    stiffness = box.mass * gravity * d * np.cos(theta) + kp * d**2 * np.cos(theta) ** 2 - kp * d * np.sin(theta) * (d * np.sin(theta) - target)
    omega = np.sqrt(stiffness / box.pivot_inertia)
    return omega, kd * (d * np.cos(theta)) ** 2 / (2.0 * box.pivot_inertia * omega)

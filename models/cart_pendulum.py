"""A cart free along x with a pendulum bob hanging from it on a rod, the cart pushed: the crane's trolley and load.

    ----[cart M]----> push (initial velocity)
          |  rod, length L (a distance constraint)
          o  bob m
    gravity -y

Two 2-D mass points; the cart's y held by a coordinate constraint, the bob
on an ``ObjectConnectorDistance``. The cart starts with a small velocity
``push``: the cart drifts (its free motion, a double zero of the modal
solve) and the load swings at omega^2 = g (M + m) / (M L)
(:func:`swing_frequency`). ``exumodal verify models/cart_pendulum.py``
checks the swing against the transient.
"""

import numpy as np
from exudyn.itemInterface import (
    CoordinateConstraint,
    LoadForceVector,
    MarkerBodyPosition,
    MarkerNodeCoordinate,
    NodePoint2D,
    NodePointGround,
    ObjectConnectorDistance,
    ObjectMassPoint2D,
)

from exumodal.checks import positive_number, real_number

GRAVITY = 9.81


def build(mbs, *, cart_mass=4.0, bob_mass=1.0, length=0.8, push=1e-4, gravity=GRAVITY):
    """Add the cart and its pendulum to ``mbs`` and assemble it.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to.
    cart_mass, bob_mass : float, optional
        M and m [kg].
    length : float, optional
        The rod L [m].
    push : float, optional
        The cart's initial velocity along x [m/s].
    gravity : float, optional
        [m/s^2] along -y.

    Returns
    -------
    tuple of int
        The cart's and the bob's nodes.
    """
    owner = "cart_pendulum.build"
    cart_mass, bob_mass, length = (positive_number(owner, name, value) for name, value in (("cart_mass", cart_mass), ("bob_mass", bob_mass), ("length", length)))
    push, gravity = real_number(owner, "push", push), real_number(owner, "gravity", gravity)
    cart_node = mbs.AddNode(NodePoint2D(referenceCoordinates=[0.0, 0.0], initialVelocities=[push, 0.0]))
    bob_node = mbs.AddNode(NodePoint2D(referenceCoordinates=[0.0, -length]))
    markers = []
    for node, mass in ((cart_node, cart_mass), (bob_node, bob_mass)):
        body = mbs.AddObject(ObjectMassPoint2D(nodeNumber=node, mass=mass))
        markers.append(mbs.AddMarker(MarkerBodyPosition(bodyNumber=body)))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=cart_node, coordinate=1))]))
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=markers, distance=length))
    mbs.AddLoad(LoadForceVector(markerNumber=markers[1], loadVector=[0.0, -bob_mass * gravity, 0.0]))
    mbs.Assemble()
    return int(cart_node), int(bob_node)


def swing_frequency(*, cart_mass=4.0, bob_mass=1.0, length=0.8, gravity=GRAVITY):
    """omega = sqrt(g (M + m) / (M L)) [rad/s]: the swing of the load under a free cart."""
    return np.sqrt(gravity * (cart_mass + bob_mass) / (cart_mass * length))

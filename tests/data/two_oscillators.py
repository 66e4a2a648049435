"""A model script for the sweep tests: two unit masses on springs k1, k2 to ground, joined by a spring ``coupling``.

Uncoupled, their frequencies sqrt(k1), sqrt(k2) cross where k2 passes k1; weakly coupled, they veer.
``fail_at``: the builder raises for this k2 (a failing point).
"""

from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D


def build(mbs, *, k1=100.0, k2=100.0, coupling=0.0, damping=0.0, fail_at=None):
    if fail_at is not None and k2 == fail_at:
        raise ValueError(f"two_oscillators: no model for k2 = {k2}")
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    markers = []
    for stiffness in (k1, k2):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
        markers.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[-1]], stiffness=stiffness, damping=damping))
    if coupling:
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=markers, stiffness=coupling))
    return markers

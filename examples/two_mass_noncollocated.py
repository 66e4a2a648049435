"""A model script: two masses on springs, a PD controller senses mass 1 and pushes mass 2.

Run its modal table with ``exumodal modes examples/two_mass_noncollocated.py``,
check it against a transient with ``exumodal verify examples/two_mass_noncollocated.py``,
or change a parameter: ``--param kd=2`` makes the loop unstable. Sensing one
mass and pushing another makes K and D non-symmetric, and derivative feedback
that damps a collocated loop can feed energy into this one.
"""

from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerNodeCoordinate,
    Node1D,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectMass1D,
)

import exumodal


def build(mbs, *, m1=1.0, m2=0.5, k1=100.0, k2=50.0, c=0.4, kp=40.0, kd=0.5, force=1.0):
    """Add ground -k1- mass 1 -k2- mass 2, a PD controller from mass 1 to mass 2, a step force on mass 2."""
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    markers = []
    for mass in (m1, m2):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=mass))
        markers.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[0]], stiffness=k1, damping=c))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[markers[0], markers[1]], stiffness=k2, damping=c))
    mbs.AddLoad(LoadCoordinate(markerNumber=markers[1], load=force))
    controller = exumodal.PDController(mbs, sensor=markers[0], actuator=markers[1], kp=kp, kd=kd)
    return dict(markers=markers, controller=controller)


if __name__ == "__main__":
    import exudyn as exu

    container = exu.SystemContainer()
    mbs = container.AddSystem()
    build(mbs)
    print(exumodal.modal_analysis(mbs, at="static").table())  # about the static equilibrium under the force

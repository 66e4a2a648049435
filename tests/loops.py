"""Small controlled models of the frequency-domain tests, each with what the tests compare it with."""

import exudyn as exu
import numpy as np
from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

import exumodal


def filtered_pid_loop(s, m=1.0, k=100.0, c=2.0, kp=60.0, ki=30.0, kd=6.0, tf=0.01):
    """A mass on a spring-damper under a PID with a filtered derivative, and its loop gain at s written out."""
    mbs = exu.SystemContainer().AddSystem()
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=m))
    mass = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, mass], stiffness=k, damping=c))
    controller = exumodal.PIDController(mbs, sensor=mass, kp=kp, ki=ki, kd=kd, derivative_filter=tf, name="pid")
    return mbs, controller, (kp + ki / s + kd * s / (1 + tf * s)) / (m * s**2 + c * s + k)


def two_forces_two_sensors():
    """ground -k- mass 1 -k- mass 2, each sensed and pushed: a 2 x 2 static gain."""
    mbs = exu.SystemContainer().AddSystem()
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    markers, previous = [], ground
    for mass in (1.0, 0.5):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=mass))
        markers.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[previous, markers[-1]], stiffness=80.0, damping=0.3))
        previous = markers[-1]
    gain = np.array([[30.0, 5.0], [-4.0, 20.0]])
    controller = exumodal.StateSpaceController(mbs, sensors=markers, D=gain)
    return mbs, controller, gain, markers


def open_loop_response(mbs, markers, hz):
    """(n_frequencies x 2 x 2) python-control's response of the masses at ``markers`` to forces there, the
    controllers left out of the linearization; and the masses' labels."""
    import control

    names = [f"node{mbs.GetMarker(marker)['nodeNumber']}/q0" for marker in markers]
    plant = exumodal.linearize(mbs, include_controllers=False).to_statespace(inputs=names, outputs=names)
    return np.moveaxis(control.frequency_response(plant, 2 * np.pi * np.asarray(hz)).complex, -1, 0), names

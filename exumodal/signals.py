"""What a controller senses and where it pushes: coordinate markers, their differences and weighted combinations.

A **sensed signal** is a linear combination of ODE2 coordinates (or of their
velocities) given by ``MarkerNodeCoordinate`` markers and weights: a marker
alone is that coordinate, a pair ``(child, parent)`` the difference
child - parent (a joint angle relative to its parent link), :class:`Sensor`
any combination. An **actuated force** is spread over coordinates the same
way (:class:`Actuator`; a pair is a joint torque, +1 on the child, -1 on the
parent).
"""

from dataclasses import dataclass

import numpy as np
import exudyn as exu

from .checks import real_number
from .errors import InputTypeError, ModelError, ParameterError

# node types whose coordinates are not ODE2 coordinates
_NON_ODE2_NODE_TYPES = {"PointGround", "GenericODE1", "GenericAE", "GenericData"}


def coordinate_marker(mbs, marker, owner, role):
    """Return ``(node, coordinate)`` of a ``MarkerNodeCoordinate`` on an ODE2 coordinate.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the marker belongs to.
    marker : exudyn.MarkerIndex or int
        The marker.
    owner, role : str
        Names used in error messages (``"PDController"``, ``"sensor"``).

    Returns
    -------
    tuple of int
        The node number and the node's local ODE2 coordinate index.
    """
    if isinstance(marker, bool) or not isinstance(marker, (int, np.integer, exu.MarkerIndex)):
        raise InputTypeError(f"{owner}: {role} must be an Exudyn marker index, got {marker!r} ({type(marker).__name__})")
    number = int(marker)
    count = mbs.systemData.NumberOfMarkers()
    if not 0 <= number < count:
        raise ModelError(f"{owner}: {role} marker {number} does not exist (the system has {count} markers)")
    data = mbs.GetMarker(number)
    if data["markerType"] != "NodeCoordinate":
        raise ModelError(
            f"{owner}: {role} marker {number} must be a MarkerNodeCoordinate, got a Marker{data['markerType']}"
        )
    node, coordinate = int(data["nodeNumber"]), int(data["coordinate"])
    node_data = mbs.GetNode(node)
    if node_data["nodeType"] in _NON_ODE2_NODE_TYPES:
        raise ModelError(
            f"{owner}: {role} marker {number} is on node {node} (Node{node_data['nodeType']}), "
            "which has no ODE2 coordinates"
        )
    size = len(node_data["referenceCoordinates"])
    if not 0 <= coordinate < size:
        raise ModelError(
            f"{owner}: {role} marker {number} uses coordinate {coordinate} of node {node}, "
            f"which has {size} coordinates"
        )
    return node, coordinate


def is_marker(value):
    return not isinstance(value, bool) and isinstance(value, (int, np.integer, exu.MarkerIndex))


@dataclass(frozen=True)
class Actuator:
    """A generalized force spread over coordinates: ``weights[i]`` of it acts on the coordinate of ``markers[i]``.

    Parameters
    ----------
    markers : exudyn.MarkerIndex or sequence of them
        ``MarkerNodeCoordinate`` markers on ODE2 coordinates.
    weights : sequence of float, optional
        One per marker; default 1 for one marker, (1, -1) for two (a joint
        torque on (child, parent)); required for more.
    """

    markers: tuple
    weights: tuple = None

    def terms(self, mbs, owner, role):
        """((node, coordinate), weight, marker) per marker, after checking them."""
        markers = (self.markers,) if is_marker(self.markers) else tuple(self.markers)
        if not markers:
            raise ParameterError(f"{owner}: {role} needs at least one marker")
        weights = self.weights
        if weights is None:
            if len(markers) > 2:
                raise ParameterError(f"{owner}: {role} has {len(markers)} markers: give their weights")
            weights = (1.0, -1.0)[: len(markers)]
        weights = tuple(real_number(owner, f"{role} weight {i}", w) for i, w in enumerate(weights))
        if len(weights) != len(markers):
            raise ParameterError(f"{owner}: {role} has {len(markers)} markers but {len(weights)} weights")
        return [(coordinate_marker(mbs, m, owner, role), w, int(m)) for m, w in zip(markers, weights)]


@dataclass(frozen=True)
class Sensor(Actuator):
    """A sensed signal y = sum_i weights[i] q_i of the coordinates of ``markers`` (their velocities with ``rate=True``).

    Parameters
    ----------
    markers, weights
        As for :class:`Actuator`: one marker is that coordinate, two are
        child - parent by default.
    rate : bool, optional
        Sense the velocities instead of the coordinates; default False.
    """

    rate: bool = False


def combination(mbs, spec, owner, role, kind):
    """A sensor or actuator given as a marker, a (child, parent) pair or a Sensor/Actuator, as ``kind``."""
    if isinstance(spec, Actuator):
        if kind is Actuator and isinstance(spec, Sensor):
            raise InputTypeError(f"{owner}: {role} must be a marker, a (child, parent) pair or an Actuator, got a Sensor")
        return spec
    if is_marker(spec):
        return kind(markers=(spec,))
    if isinstance(spec, (tuple, list)) and len(spec) == 2 and all(is_marker(m) for m in spec):
        return kind(markers=tuple(spec))
    raise InputTypeError(
        f"{owner}: {role} must be an Exudyn marker index, a (child, parent) pair of them or a {kind.__name__}, got {spec!r}"
    )


def as_given(spec):
    """A sensor or actuator as given, markers as ints: ``3``, ``(4, 2)`` or the Sensor/Actuator."""
    if is_marker(spec):
        return int(spec)
    return spec if isinstance(spec, Actuator) else tuple(int(marker) for marker in spec)


def signal_list(owner, name, value):
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
        raise InputTypeError(f"{owner}: {name} must be a list of signals (markers, (child, parent) pairs or {name[:-1].title()}s), got {value!r}")
    if not value:
        raise ParameterError(f"{owner}: {name} must not be empty")
    return list(value)

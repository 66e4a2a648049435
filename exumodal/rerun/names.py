"""Names of coordinates and items after the Exudyn items, for Rerun's series and entity paths.

A coordinate is named after a ``MarkerNodeCoordinate`` on it that has a name
of its own (``azimuth``), else after its node and what the coordinate is for
the node's type (``node1/x``, ``hub/angle``); Exudyn's default item names
(``marker3``, ``node1``) count as no name of one's own for markers.
"""

import re

import rerun as rr

from ..linearize import coordinate_labels

# what each ODE2 coordinate of a node type is (Exudyn's node types without "Node")
_COORDINATES = {
    "1D": ("x",),
    "Point": ("x", "y", "z"),
    "Point2D": ("x", "y"),
    "RigidBody2D": ("x", "y", "angle"),
    "RigidBodyEP": ("x", "y", "z", "ep0", "ep1", "ep2", "ep3"),
    "RigidBodyRxyz": ("x", "y", "z", "rot_x", "rot_y", "rot_z"),
    "RigidBodyRotVecLG": ("x", "y", "z", "rotv_x", "rotv_y", "rotv_z"),
    "RigidBodyRotVec": ("x", "y", "z", "rotv_x", "rotv_y", "rotv_z"),
    "Point2DSlope1": ("x", "y", "slope_x", "slope_y"),
    "Point3DSlope1": ("x", "y", "z", "slope_x", "slope_y", "slope_z"),
}


def _own_name(item, kind, number):
    """The item's name unless it is Exudyn's default ``<kind><number>``."""
    name = item.get("name", "")
    return None if not name or name == f"{kind}{number}" else name


def coordinate_names(mbs):
    """Return a unique name per global ODE2 coordinate of an assembled system, in Exudyn's global order.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system (assembled).

    Returns
    -------
    tuple of str
    """
    marker_names = {}
    for number in range(mbs.systemData.NumberOfMarkers()):
        marker = mbs.GetMarker(number)
        name = _own_name(marker, "marker", number)
        if marker["markerType"] == "NodeCoordinate" and name is not None:
            marker_names.setdefault((int(marker["nodeNumber"]), int(marker["coordinate"])), name)
    names = []
    for label in coordinate_labels(mbs):
        name = marker_names.get(tuple(label))
        if name is None:
            node = mbs.GetNode(label.node)
            kinds = _COORDINATES.get(node["nodeType"], ())
            kind = kinds[label.coordinate] if label.coordinate < len(kinds) else f"q{label.coordinate}"
            name = f"{node['name']}/{kind}"
        names.append(name)
    # the same name on two coordinates (two markers named alike): say which is which
    return tuple(f"{name} ({label})" if names.count(name) > 1 else name for name, label in zip(names, coordinate_labels(mbs)))


def path_part(name):
    """``name`` as one part of a Rerun entity path: escaped where Rerun needs it (spaces, slashes)."""
    return rr.escape_entity_path_part(re.sub(r"\s+", "_", str(name).strip()) or "_")

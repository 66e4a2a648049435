"""The 3-D scene of an Exudyn system, evaluated by Exudyn at given coordinates and logged to Rerun in columns.

What is drawn, under a base entity path (``<run>/scene``):

==========================  ==========================================================
``bodies/<name>``           each rigid body and kinematic-tree link: its pose over time
                            (``Transform3D``) and, static, its Exudyn graphics
                            (``graphicsDataList`` triangle lists) in body coordinates, or
                            a box of the body's inertia when it has none
``masses``, ``nodes``       mass points (``Mass1D``, ``MassPoint``...) and nodes as points
``beams``                   each beam or cable element's centre line, sampled along the
                            element from Exudyn's own positions (not only at its nodes)
``connectors``              spring-dampers, joints and constraints as lines between
                            their markers
``connector_ends``          the markers' points (a joint's coincide: its line has no length)
``joint_axes``              each revolute joint's axis, through its pivot
``controllers``             each controller whose (first) sensed signal is a position: the
                            sensed point (green, labelled) and the reference point (red)
``controller_errors``       the line from each sensed point to its reference
``ground``                  ground nodes and objects, and a ground plane when gravity
                            says where "up" is
==========================  ==========================================================

Every position is Exudyn's (``GetObjectOutputBody``, ``GetNodeOutput``,
``GetMarkerOutput`` in the visualization configuration, with the system's
coordinates set to each frame's): a point that Exudyn finds affine in its
coordinates (a mass point, a node's position) is evaluated once per
coordinate and then for all frames at once; every other point and every
pose is asked of Exudyn frame by frame.
"""

import math

import exudyn as exu
import numpy as np
import rerun as rr
import scipy.sparse
from exudyn.itemInterface import MarkerKinematicTreeRigid

from ..controllers import controllers_of
from ..linearize import global_index
from .meshes import BODY_COLOR, graphics_mesh, inertia_box, line_strips
from .names import path_part

_V = exu.ConfigurationType.Visualization
_POSITION, _ROTATION = exu.OutputVariableType.Position, exu.OutputVariableType.RotationMatrix
#: the key under which the scene keeps its kinematic-tree link markers in ``mbs.variables`` (reused)
MARKERS_KEY = "exumodal.scene_markers"
#: where a model puts the graphics and names of its kinematic trees' links in ``mbs.variables``:
#: {tree object number: {"graphics": [graphics data list per link], "names": [name per link]}};
#: Exudyn's ``GetObject`` does not give a kinematic tree's ``graphicsDataList`` back
LINK_GRAPHICS_KEY = "exumodal.link_graphics"
#: centre-line samples per beam element
BEAM_SAMPLES = 9

_MASS_POINTS = {"Mass1D", "MassPoint", "MassPoint2D", "PointMass"}
_RIGID_BODIES = {"RigidBody", "RigidBody2D"}
_COLORS = dict(
    body=BODY_COLOR, mass=(235, 140, 40, 255), node=(90, 90, 90, 255), beam=(40, 110, 200, 255),
    connector=(150, 150, 150, 255), sensed=(40, 170, 80, 255), reference=(220, 50, 50, 255), ground=(200, 200, 200, 255),
    ghost=(190, 190, 190, 90),
)


class _Point:
    """A point of the scene: a function asking Exudyn for it, and the global coordinates it depends on."""

    def __init__(self, evaluate, columns):
        self.evaluate, self.columns = evaluate, np.asarray(columns, dtype=int)
        self.affine = None  # (p0, J, q0): p = p0 + J (q - q0), once Exudyn's point is found affine in its coordinates

    def find_affine(self, mbs, base):
        """Set ``self.affine`` if Exudyn's point is affine in its coordinates: steps of 0.1 in each, checked at a mix of all."""
        p0 = _at(mbs, base, self.evaluate)
        J = np.zeros((3, len(self.columns)))
        for k, column in enumerate(self.columns):
            q = base.copy()
            q[column] += 0.1
            J[:, k] = (_at(mbs, q, self.evaluate) - p0) / 0.1
        mix = np.linspace(0.3, 0.7, len(self.columns))
        q = base.copy()
        q[self.columns] += mix
        if np.allclose(_at(mbs, q, self.evaluate), p0 + J @ mix, rtol=0, atol=1e-12 * max(1.0, np.abs(p0).max(), np.abs(J).max(initial=0.0))):
            self.affine = (p0, J, base[self.columns].copy())


def _evaluable(point, mbs, base):
    try:
        _at(mbs, base, point.evaluate)
    except Exception:  # Exudyn raises its own types for an output an item cannot give
        return False
    return True


def _at(mbs, q, evaluate):
    mbs.systemData.SetODE2Coordinates(q, configuration=_V)
    return np.asarray(evaluate(), dtype=float)


class _Body:
    """A rigid body or a kinematic-tree link: its pose from Exudyn and its mesh in body coordinates."""

    def __init__(self, name, position, rotation, mesh, inertia):
        self.name, self.position, self.rotation = name, position, rotation
        self.mesh, self.inertia = mesh, inertia  # inertia: (mass, 3x3, centre) for a box when there is no mesh

    def drawn(self, size):
        """The mesh (vertices, triangles, normals, colours): the body's graphics, else its inertia box for a scene of ``size``."""
        return self.mesh if self.mesh is not None else inertia_box(*self.inertia, size)

    def vertices(self, size):
        """The vertices of the drawn mesh in body coordinates."""
        return self.drawn(size)[0]


def _link_marker(mbs, tree, link):
    markers = mbs.variables.setdefault(MARKERS_KEY, {})
    if (tree, link) not in markers:
        markers[(tree, link)] = int(mbs.AddMarker(MarkerKinematicTreeRigid(objectNumber=tree, linkNumber=link, localPosition=[0.0, 0.0, 0.0])))
    return markers[(tree, link)]


def _name(item, kind, number):
    return item.get("name") or f"{kind}{number}"


class Scene:
    """The drawable items of an Exudyn system and how to evaluate them.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; kinematic trees get a ``MarkerKinematicTreeRigid`` per
        link (added once, then reused) and the system is assembled.
    """

    def __init__(self, mbs):
        self.mbs = mbs
        self.bodies, self.masses, self.nodes, self.beams, self.connectors, self.controllers, self.axes = [], [], [], [], [], [], []
        self.ground_points, self.ground_meshes = [], []
        self.up = None
        objects = [mbs.GetObject(i, addGraphicsData=True) for i in range(mbs.systemData.NumberOfObjects())]
        trees = [i for i, item in enumerate(objects) if item["objectType"] == "KinematicTree"]
        for tree in trees:
            for link in range(len(objects[tree]["linkMasses"])):
                _link_marker(mbs, tree, link)
        if not mbs.systemIsConsistent or trees:
            mbs.Assemble()
        base = self.base = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial), dtype=float)
        self._add_objects(objects)
        self._add_nodes()
        self._add_connectors(objects)
        self._add_gravity(objects)
        self.masses = [point for point in self.masses if _evaluable(point, mbs, base)]
        self.beams = [strip for strip in self.beams if all(_evaluable(point, mbs, base) for point in strip)]
        for point in self.masses + self.nodes + [p for strip in self.beams for p in strip] + [p for pair in self.connectors for p in pair]:
            point.find_affine(mbs, base)
        self._add_controllers()
        self.points = self.masses + self.nodes + [p for strip in self.beams for p in strip] + [p for pair in self.connectors for p in pair]
        self.points += [point for _, point, _, _ in self.controllers]
        # the scene's extent at the initial coordinates: points, ground, body meshes (or inertia boxes) in place
        mbs.systemData.SetODE2Coordinates(base, configuration=_V)
        extent = [np.asarray(point.evaluate(), dtype=float).reshape(1, 3) for point in self.points + self.ground_points]
        extent += [mesh[0] for mesh in self.ground_meshes]
        for body in self.bodies:
            extent.append(body.vertices(0.0) @ body.rotation().T + body.position())
        extent = np.concatenate(extent) if extent else np.zeros((1, 3))
        low, high = extent.min(axis=0), extent.max(axis=0)
        self.size = float(np.linalg.norm(high - low)) or 1.0
        self.center = (low + high) / 2
        self._add_joint_axes(objects)  # their length is the scene's: not part of its extent
        self.points += [point for pair in self.axes for point in pair]
        self.bottom = None if self.up is None else float(np.min(extent @ self.up))  # the lowest point, meshes included

    @property
    def is_empty(self):
        """True if the system has nothing to draw that moves (e.g. only ``NodeGenericODE2`` coordinates without bodies)."""
        return not (self.bodies or self.masses or self.nodes or self.beams or self.connectors)

    # ---- what the system holds -------------------------------------------------------------
    def _add_objects(self, objects):
        mbs = self.mbs
        for number, item in enumerate(objects):
            kind = item["objectType"]
            columns = mbs.systemData.GetObjectLTGODE2(number) if "nodeNumber" in item or "nodeNumbers" in item else []
            name = _name(item, "object", number)
            if kind in _MASS_POINTS:
                self.masses.append(_Point(lambda n=number: mbs.GetObjectOutputBody(n, _POSITION, [0.0, 0.0, 0.0], configuration=_V), columns))
            elif kind in _RIGID_BODIES:
                inertia = item.get("physicsInertia", item.get("inertia", 0.0))
                mass = item.get("physicsMass", item.get("mass", 0.0))
                center = list(item.get("physicsCenterOfMass", item.get("centerOfMass", [0.0, 0.0, 0.0])))
                center = np.array(center + [0.0] * (3 - len(center)))
                if np.ndim(inertia) == 0:  # a planar body (its inertia about z, about its centre of mass) has no shape:
                    # drawn as a link, the slender bar along its x axis with that inertia (as a square plate it stood
                    # in the view like a wall), 1/20 as thick as long
                    inertia = np.diag([inertia / 200, inertia, inertia])
                elif np.size(inertia) == 6:  # Exudyn's [Ixx, Iyy, Izz, Iyz, Ixz, Ixy] about the reference point
                    xx, yy, zz, yz, xz, xy = inertia
                    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
                    inertia = inertia - mass * (center @ center * np.eye(3) - np.outer(center, center))  # about the centre of mass
                self.bodies.append(
                    _Body(
                        name,
                        lambda n=number: np.asarray(mbs.GetObjectOutputBody(n, _POSITION, [0.0, 0.0, 0.0], configuration=_V)),
                        lambda n=number: np.asarray(mbs.GetObjectOutputBody(n, _ROTATION, [0.0, 0.0, 0.0], configuration=_V)).reshape(3, 3),
                        graphics_mesh(item.get("VgraphicsData")),
                        (mass, inertia, center),
                    )
                )
            elif kind == "KinematicTree":
                registered = mbs.variables.get(LINK_GRAPHICS_KEY, {}).get(number, {})
                graphics = item.get("VgraphicsDataList") or registered.get("graphics", [])
                link_names = registered.get("names") or [f"{name}.link{link}" for link in range(len(item["linkMasses"]))]
                for link, mass in enumerate(item["linkMasses"]):
                    mesh = graphics_mesh(graphics[link]) if link < len(graphics) else None
                    if mesh is None and not mass:
                        continue  # a massless frame between joints: nothing to draw
                    marker = mbs.variables[MARKERS_KEY][(number, link)]
                    self.bodies.append(
                        _Body(
                            link_names[link],
                            lambda m=marker: np.asarray(mbs.GetMarkerOutput(m, _POSITION, configuration=_V)),
                            lambda m=marker: np.asarray(mbs.GetMarkerOutput(m, _ROTATION, configuration=_V)).reshape(3, 3),
                            mesh,
                            (mass, np.asarray(item["linkInertiasCOM"][link]), np.asarray(item["linkCOMs"][link])),
                        )
                    )
            elif kind == "Ground":
                mesh = graphics_mesh(item.get("VgraphicsData"))
                if mesh is not None:
                    vertices, triangles, normals, colors = mesh
                    rotation = np.asarray(item.get("referenceRotation", np.eye(3)), dtype=float).reshape(3, 3)
                    position = np.asarray(item.get("referencePosition", [0.0, 0.0, 0.0]), dtype=float)
                    self.ground_meshes.append((vertices @ rotation.T + position, triangles, normals @ rotation.T, colors))
            elif "length" in item and ("Beam" in kind or "Cable" in kind):
                length = float(item["length"])
                # geometrically exact beams are parametrized -L/2 ... L/2, ANCF elements 0 ... L
                start = 0.0 if kind.startswith("ANCF") else -length / 2
                self.beams.append(
                    [
                        _Point(lambda n=number, x=x: mbs.GetObjectOutputBody(n, _POSITION, [x, 0.0, 0.0], configuration=_V), columns)
                        for x in start + np.linspace(0.0, length, BEAM_SAMPLES)
                    ]
                )

    def _add_nodes(self):
        mbs = self.mbs
        for node in range(mbs.systemData.NumberOfNodes()):
            columns = mbs.systemData.GetNodeLTGODE2(node)
            point = _Point(lambda n=node: mbs.GetNodeOutput(n, _POSITION, configuration=_V), columns)
            if not _evaluable(point, mbs, self.base):
                continue
            (self.nodes if len(columns) else self.ground_points).append(point)

    def _marker_point(self, number):
        """The point of a marker: its own position, else that of its node or of the body on its node."""
        mbs, marker = self.mbs, self.mbs.GetMarker(number)
        node = marker.get("nodeNumber")
        body = marker.get("bodyNumber", marker.get("objectNumber"))
        if body is not None:
            columns = mbs.systemData.GetObjectLTGODE2(int(body)) if mbs.GetObject(int(body))["objectType"] != "Ground" else []
        else:
            columns = mbs.systemData.GetNodeLTGODE2(int(node)) if node is not None else []
        candidates = [_Point(lambda: mbs.GetMarkerOutput(number, _POSITION, configuration=_V), columns)]
        if node is not None:
            node = int(node)
            columns = mbs.systemData.GetNodeLTGODE2(node)
            candidates.append(_Point(lambda: mbs.GetNodeOutput(node, _POSITION, configuration=_V), columns))
            for other in self._bodies_on_node.get(node, ()):
                candidates.append(_Point(lambda o=other: mbs.GetObjectOutputBody(o, _POSITION, [0.0, 0.0, 0.0], configuration=_V), columns))
        for candidate in candidates:
            if _evaluable(candidate, mbs, self.base):
                return candidate
        return None

    def _add_connectors(self, objects):
        self._bodies_on_node = {}
        for number, item in enumerate(objects):
            if item["objectType"] in _MASS_POINTS | _RIGID_BODIES:
                self._bodies_on_node.setdefault(int(item["nodeNumber"]), []).append(number)
        for item in objects:
            markers = item.get("markerNumbers")
            if markers is None or len(markers) != 2 or not item.get("Vshow", True):
                continue
            points = [self._marker_point(int(marker)) for marker in markers]
            if None not in points:
                self.connectors.append(points)

    def _add_joint_axes(self, objects):
        """Each revolute joint's axis: a line through its first marker, a tenth of the scene long (Exudyn's
        ``JointRevoluteZ`` turns about the z axis of its first marker's joint frame; planar joints about z)."""
        mbs, half = self.mbs, 0.05 * self.size
        for item in objects:
            kind = item["objectType"]
            if kind not in ("JointRevoluteZ", "JointRevolute2D") or not item.get("Vshow", True):
                continue
            pivot = self._marker_point(int(item["markerNumbers"][0]))
            if pivot is None:
                continue
            marker = int(item["markerNumbers"][0])
            frame = np.asarray(item.get("rotationMarker0", np.eye(3)), dtype=float).reshape(3, 3)

            def axis(marker=marker, frame=frame, planar=kind == "JointRevolute2D"):
                if planar:
                    return np.array([0.0, 0.0, 1.0])
                return np.asarray(mbs.GetMarkerOutput(marker, _ROTATION, configuration=_V)).reshape(3, 3) @ frame[:, 2]

            self.axes.append([_Point(lambda p=pivot, a=axis, sign=sign: np.asarray(p.evaluate()) + sign * half * a(), pivot.columns) for sign in (-1.0, 1.0)])
        for point in (p for pair in self.axes for p in pair):
            point.find_affine(mbs, self.base)

    def _add_gravity(self, objects):
        gravity = np.zeros(3)
        for item in objects:
            if item["objectType"] == "KinematicTree":
                gravity += np.asarray(item["gravity"], dtype=float)
        for number in range(self.mbs.systemData.NumberOfLoads()):
            load = self.mbs.GetLoad(number)
            if load["loadType"] == "MassProportional":
                gravity += np.asarray(load["loadVector"], dtype=float)
        if np.linalg.norm(gravity) > 0:
            self.up = -gravity / np.linalg.norm(gravity)

    def _add_controllers(self):
        """Controllers whose sensed coordinate moves a point along a unit direction: their sensed and reference points."""
        mbs = self.mbs
        points = self.masses + self.nodes
        self.reference_columns = []  # per drawn controller, its column of TimeHistory.controller_references
        tracked = 0
        for controller in controllers_of(mbs):
            first, tracked = tracked, tracked + len(controller.tracked)
            if controller.sensor_coordinate is None:  # a combination of coordinates or a rate: no point of its own
                continue
            column = global_index(mbs, *controller.sensor_coordinate)
            for point in points:
                if column not in point.columns or point.affine is None:
                    continue
                direction = point.affine[1][:, list(point.columns).index(column)]
                if math.isclose(np.linalg.norm(direction), 1.0, rel_tol=1e-9):
                    self.controllers.append((controller, point, direction, column))
                    self.reference_columns.append(first)
                    break

    # ---- evaluation ------------------------------------------------------------------------
    def _affine_map(self):
        """positions = offset + q @ matrix for all affine points at once (zeros elsewhere; sparse: a point
        depends on a few coordinates), and the indices of the points Exudyn is asked for frame by frame."""
        if getattr(self, "_map", None) is None:
            offset, rows, columns, values, asked = np.zeros(3 * len(self.points)), [], [], [], []
            for i, point in enumerate(self.points):
                if point.affine is None:
                    asked.append(i)
                    continue
                p0, J, q0 = point.affine
                offset[3 * i : 3 * i + 3] = p0 - J @ q0
                for k, column in enumerate(point.columns):
                    rows += [column] * 3
                    columns += [3 * i, 3 * i + 1, 3 * i + 2]
                    values += list(J[:, k])
            matrix = scipy.sparse.csc_matrix((values, (rows, columns)), shape=(len(self.base), 3 * len(self.points)))
            self._map = (offset, matrix, asked)
        return self._map

    def evaluate(self, coordinates):
        """Positions of every point (frames x points x 3) and poses of every body (translations, rotations) at each row of ``coordinates``."""
        coordinates = np.atleast_2d(np.asarray(coordinates, dtype=float))
        frames = len(coordinates)
        offset, matrix, asked = self._affine_map()
        positions = (offset + (matrix.T @ coordinates.T).T).reshape(frames, len(self.points), 3)
        translations, rotations = np.zeros((frames, len(self.bodies), 3)), np.zeros((frames, len(self.bodies), 3, 3))
        if asked or self.bodies:
            set_state = self.mbs.systemData.SetODE2Coordinates
            for frame, q in enumerate(coordinates):
                set_state(q, configuration=_V)
                for i in asked:
                    positions[frame, i] = self.points[i].evaluate()
                for j, body in enumerate(self.bodies):
                    translations[frame, j], rotations[frame, j] = body.position(), body.rotation()
        return _Frames(self, coordinates, positions, translations, rotations)

    # ---- logging ---------------------------------------------------------------------------
    def log_static(self, stream, base, ghost=False):
        """Log what does not move: meshes, colours, radii, names; ``ghost``: all in translucent grey."""
        size = self.size

        def color(kind):
            return _COLORS["ghost"] if ghost else _COLORS[kind]

        for body in self.bodies:
            vertices, triangles, normals, colors = body.drawn(size)
            if ghost:
                colors = np.tile(color("body"), (len(vertices), 1)).astype(np.uint8)
            mesh = rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles, vertex_normals=normals, vertex_colors=colors)
            stream.log(f"{base}/bodies/{path_part(body.name)}", mesh, static=True)
        for path, points, kind, radius in (("masses", self.masses, "mass", 0.025), ("nodes", self.nodes, "node", 0.008)):
            if points:
                stream.log(f"{base}/{path}", rr.Points3D.from_fields(radii=radius * size, colors=[color(kind)]), static=True)
        for path, kind, radius, present in (("beams", "beam", 0.006, self.beams), ("connectors", "connector", 0.003, self.connectors)):
            if present:
                stream.log(f"{base}/{path}", rr.LineStrips3D.from_fields(radii=radius * size, colors=[color(kind)]), static=True)
        if self.connectors:
            stream.log(f"{base}/connector_ends", rr.Points3D.from_fields(radii=0.015 * size, colors=[color("connector")]), static=True)
        if self.axes:
            stream.log(f"{base}/joint_axes", rr.LineStrips3D.from_fields(radii=0.006 * size, colors=[color("connector")]), static=True)
        if self.controllers:
            # one label per controller, on its sensed point: two side by side overlap where the error is small
            labels = [label for c, _, _, _ in self.controllers for label in (f"{c.name}: sensed (green), reference (red)", "")]
            colors = [color(role) for _ in self.controllers for role in ("sensed", "reference")]
            stream.log(f"{base}/controllers", rr.Points3D.from_fields(radii=0.015 * size, colors=colors, labels=labels), static=True)
            stream.log(f"{base}/controller_errors", rr.LineStrips3D.from_fields(radii=0.004 * size, colors=[color("reference")]), static=True)
        if ghost:
            return
        if self.ground_points:
            stream.log(f"{base}/ground/nodes", rr.Points3D([p.evaluate() for p in self.ground_points], radii=0.012 * size, colors=[_COLORS["ground"]]), static=True)
        for i, (vertices, triangles, normals, colors) in enumerate(self.ground_meshes):
            mesh = rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles, vertex_normals=normals, vertex_colors=colors)
            stream.log(f"{base}/ground/object{i}", mesh, static=True)
        if self.up is not None:
            self._log_ground_plane(stream, f"{base}/ground/plane")

    def _log_ground_plane(self, stream, path):
        """A square a tenth of the scene's size below its lowest point (a hanging body does not stand on it),
        perpendicular to "up", 0.9 times the scene's size."""
        a = np.cross(self.up, [1.0, 0.0, 0.0] if abs(self.up[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(self.up, a)
        center = self.center - (self.center @ self.up - self.bottom + 0.1 * self.size) * self.up
        half = 0.45 * self.size
        corners = [center + half * (sa * a + sb * b) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        mesh = rr.Mesh3D(vertex_positions=corners, triangle_indices=[[0, 1, 2], [0, 2, 3]], vertex_normals=[self.up] * 4, albedo_factor=_COLORS["ground"])
        stream.log(path, mesh, static=True)


class _Frames:
    """The scene evaluated at a sequence of coordinates: point positions and body poses per frame."""

    def __init__(self, scene, coordinates, positions, translations, rotations):
        self.scene, self.coordinates = scene, coordinates
        self.positions, self.translations, self.rotations = positions, translations, rotations

    def __len__(self):
        return len(self.coordinates)

    def send(self, stream, base, index, references=None):
        """Log the frames at the rows of ``index`` (a ``rr.TimeColumn``; None: one frame, static); ``references``: x_ref per frame and controller."""
        scene, frames = self.scene, len(self)
        indexes = [] if index is None else [index]
        limit = np.finfo(np.float32).max  # Rerun stores 32-bit positions: clip what a diverged run leaves beyond
        positions = np.clip(self.positions, -limit, limit)
        for j, body in enumerate(scene.bodies):
            stream.send_columns(
                f"{base}/bodies/{path_part(body.name)}",
                indexes=indexes,
                columns=rr.Transform3D.columns(translation=self.translations[:, j], mat3x3=self.rotations[:, j]),
            )
        start = 0
        for path, count in (("masses", len(scene.masses)), ("nodes", len(scene.nodes))):
            if count:
                stream.send_columns(f"{base}/{path}", indexes=indexes, columns=rr.Points3D.columns(positions=positions[:, start : start + count].reshape(-1, 3)).partition([count] * frames))
            start += count
        for path, strips, length in (("beams", len(scene.beams), BEAM_SAMPLES), ("connectors", len(scene.connectors), 2)):
            if strips:
                lines = line_strips(positions[:, start : start + strips * length].reshape(frames * strips * length, 3), length)
                stream.send_columns(f"{base}/{path}", indexes=indexes, columns=rr.LineStrips3D.columns(strips=lines).partition([strips] * frames))
            start += strips * length
        if scene.connectors:  # a joint's markers coincide: its line has no length, its ends show where it is
            ends = positions[:, start - 2 * len(scene.connectors) : start].reshape(-1, 3)
            stream.send_columns(f"{base}/connector_ends", indexes=indexes, columns=rr.Points3D.columns(positions=ends).partition([2 * len(scene.connectors)] * frames))
        if scene.controllers:
            columns = [column for _, _, _, column in scene.controllers]
            directions = np.array([direction for _, _, direction, _ in scene.controllers])
            sensed = positions[:, start : start + len(columns)]
            x_ref = references if references is not None else self.coordinates[:, columns]
            reference = sensed + (x_ref - self.coordinates[:, columns])[:, :, None] * directions[None, :, :]
            points = np.stack([sensed, reference], axis=2).reshape(-1, 3)  # per frame: sensed, reference of each controller
            stream.send_columns(f"{base}/controllers", indexes=indexes, columns=rr.Points3D.columns(positions=points).partition([2 * len(columns)] * frames))
            errors = line_strips(points, 2)  # the line from each sensed point to its reference
            stream.send_columns(f"{base}/controller_errors", indexes=indexes, columns=rr.LineStrips3D.columns(strips=errors).partition([len(columns)] * frames))
        start += len(scene.controllers)
        if scene.axes:
            lines = line_strips(positions[:, start : start + 2 * len(scene.axes)].reshape(-1, 3), 2)
            stream.send_columns(f"{base}/joint_axes", indexes=indexes, columns=rr.LineStrips3D.columns(strips=lines).partition([len(scene.axes)] * frames))

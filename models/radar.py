"""A satellite-tracking radar: a dish on an elevation-over-azimuth mount on a flexible mast, PD (or PID) servos on both axes.

Model
-----
One Exudyn ``ObjectKinematicTree`` (Featherstone's composite-rigid-body
algorithm in minimal coordinates: full 3D rigid-body dynamics with the
gyroscopic and centrifugal terms) on one ``NodeGenericODE2`` whose
coordinates are the joint angles, from the foundation up:

======================  ==========  =====================================================
coordinate              joint       what moves
======================  ==========  =====================================================
``torsion`` (optional)  revolute z  the mast twists about its axis (at the foundation)
``bend_x``              revolute x  the mast tilts about the horizontal x axis (base)
``bend_y``              revolute y  the mast tilts about the horizontal y axis (base)
``azimuth``             revolute z  the turntable (yoke) on the mast top
``elevation``           revolute x  the dish in the yoke, about the turntable's x axis
======================  ==========  =====================================================

The mast is a rigid body on rotational springs and dampers at its foot
(Exudyn ``CoordinateSpringDamper`` between ground and the bending
coordinates; likewise for torsion): a lumped model of its first bending
mode in two planes (and of its torsion). With ``mast_elements=N`` the mast
is a beam meshed into N rigid finite elements instead (``bend_x_i``,
``bend_y_i``, ``torsion_i`` from the foot up; see :func:`build`).

z is up; at azimuth 0 the elevation axis is the x axis and the dish's
boresight points along +y; positive azimuth turns counterclockwise seen from
above, positive elevation raises the boresight: boresight = (-sin az cos el,
cos az cos el, sin el).

The dish is balanced (its centre of mass lies on the elevation axis, as
real dishes are counterweighted) and the elevation axis intersects the
azimuth axis, which is the mast's axis: gravity exerts no torque on either
servo, and with the mast upright the initial state is a static equilibrium
at any pointing. Gravity stiffens nothing but the mast, which it softens
(the P-delta effect, -g sum(m z) on each bending coordinate).

The joint angles are plain ODE2 coordinates, so each servo is an
:class:`exumodal.PDController` on a ``MarkerNodeCoordinate`` of its joint
coordinate: a generalized force on a relative joint angle is a torque
between the two bodies of the joint, so the reaction on the mast (the
elevation torque bends it, the azimuth torque twists it) is part of the
tree's dynamics. The angles are Exudyn coordinates without reference values
(the reference configuration is all zeros), so a controller's reference is
the absolute pointing angle.

The kinematic tree's Jacobian is computed by Exudyn by numerical
differentiation: its gravity and velocity terms come out with relative
errors of a few 1e-8, the springs' and the controllers' exactly.

Defaults
--------
A 4 m dish of 300 kg (a thin disk: m R^2 / 4 = 300 kg m^2 about the
elevation axis and the cross axis, m R^2 / 2 = 600 kg m^2 about the
boresight) in a 200 kg yoke on a 5 m, 500 kg mast whose first bending
frequency is about 3.1 Hz (1 % damping). The servos have bandwidths near
1 Hz (azimuth, at 45 deg elevation) and 1.25 Hz (elevation) with damping
ratios near 0.5; the two modes do not cross over the elevation range.
"""

import math
from dataclasses import dataclass

import exudyn as exu
import exudyn.graphics as graphics
import numpy as np
import scipy.linalg
from exudyn.itemInterface import (
    MarkerKinematicTreeRigid,
    MarkerNodeCoordinate,
    NodeGenericODE2,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectKinematicTree,
    VObjectKinematicTree,
)

from exumodal.checks import nonnegative_number, positive_integer, positive_number, real_number
from exumodal.controllers import PDController, PIDController
from exumodal.errors import InputTypeError, ParameterError
from exumodal.linearize import CoordinateLabel
from exumodal.rerun.scene import LINK_GRAPHICS_KEY

#: the coordinates of the radar's node, in order (``torsion`` only with a torsion stiffness)
COORDINATES = ("torsion", "bend_x", "bend_y", "azimuth", "elevation")

_JOINT_TYPES = {
    "torsion": exu.JointType.RevoluteZ,
    "bend_x": exu.JointType.RevoluteX,
    "bend_y": exu.JointType.RevoluteY,
    "azimuth": exu.JointType.RevoluteZ,
    "elevation": exu.JointType.RevoluteX,
}


@dataclass(frozen=True)
class Radar:
    """Handles to the items of a radar.

    Attributes
    ----------
    node : int
        The ``NodeGenericODE2`` holding the joint angles.
    tree : int
        The ``ObjectKinematicTree``.
    coordinate_names : tuple of str
        The node's coordinates in order, a subset of :data:`COORDINATES`.
    markers : tuple of int
        A ``MarkerNodeCoordinate`` per coordinate, in the same order.
    springs : tuple of int
        The mast's ``CoordinateSpringDamper`` objects (bend_x, bend_y[, torsion]),
        per element from the foot for a meshed mast.
    dish : int
        A ``MarkerKinematicTreeRigid`` at the dish's centre (on the elevation
        axis), in the dish's frame: its boresight is the frame's y axis.
    azimuth_controller, elevation_controller : PDController or PIDController
        The servos, named ``"azimuth"`` and ``"elevation"``.
    """

    node: int
    tree: int
    coordinate_names: tuple
    markers: tuple
    springs: tuple
    dish: int
    azimuth_controller: PIDController
    elevation_controller: PIDController

    def coordinate(self, name):
        """The node's local index of coordinate ``name`` (one of :attr:`coordinate_names`)."""
        if name not in self.coordinate_names:
            raise ParameterError(f"Radar: no coordinate {name!r}; it has {', '.join(self.coordinate_names)}")
        return self.coordinate_names.index(name)

    def marker(self, name):
        """The ``MarkerNodeCoordinate`` of coordinate ``name``."""
        return self.markers[self.coordinate(name)]

    def boresight(self, mbs, configuration=exu.ConfigurationType.Current):
        """The dish's line of sight, a unit vector from Exudyn's pose of the dish (mast deflection included)."""
        rotation = np.asarray(mbs.GetMarkerOutput(self.dish, exu.OutputVariableType.RotationMatrix, configuration=configuration)).reshape(3, 3)
        return rotation[:, 1]

    def label(self, name):
        """The :class:`exumodal.CoordinateLabel` of coordinate ``name`` (for ``TimeHistory.column``, mode shapes)."""
        return CoordinateLabel(self.node, self.coordinate(name))


def _principal_inertias(owner, name, value):
    """Three principal moments of inertia [kg m^2], > 0, fulfilling the triangle inequality."""
    if isinstance(value, (str, bytes)) or np.ndim(value) != 1:
        raise InputTypeError(f"{owner}: {name} must be three principal moments of inertia, got {value!r}")
    if len(value) != 3:
        raise ParameterError(f"{owner}: {name} must be three principal moments of inertia, got {len(value)} values")
    values = [positive_number(owner, f"{name}[{i}]", v) for i, v in enumerate(value)]
    for i in range(3):
        others = values[(i + 1) % 3] + values[(i + 2) % 3]
        if values[i] > others * (1.0 + 1e-12):
            raise ParameterError(
                f"{owner}: {name} = {tuple(values)} is not a rigid body's: each principal moment must be at most "
                f"the sum of the other two, but {name}[{i}] = {values[i]} > {others}"
            )
    return values


def _pair(owner, name, value, check):
    """One value for both horizontal axes, or a pair (x, y)."""
    if np.ndim(value) == 0:
        value = check(owner, name, value)
        return value, value
    values = list(value)
    if len(values) != 2:
        raise ParameterError(f"{owner}: {name} must be one value or a pair (about x, about y), got {len(values)} values")
    return tuple(check(owner, f"{name}[{i}]", v) for i, v in enumerate(values))


def _reference(owner, name, value):
    if callable(value):
        return value
    return real_number(owner, name, value)


def _initial(owner, axis, angle, rate, reference):
    """Initial angle and rate of a servo axis: as given, or the reference's at t = 0."""
    if callable(reference) and (angle is None or rate is None):
        try:
            at_start = tuple(reference(0.0))
            if len(at_start) != 2:
                raise ValueError(f"got {len(at_start)} values")
        except (TypeError, ValueError) as error:
            raise InputTypeError(f"{owner}: the {axis} reference must return a pair (angle, rate); at t=0: {error}") from error
    else:
        at_start = (reference, 0.0)
    angle = at_start[0] if angle is None else angle
    rate = at_start[1] if rate is None else rate
    return real_number(owner, axis, angle), real_number(owner, f"{axis}_rate", rate)


def build(
    mbs,
    *,
    mast_height=5.0,
    mast_mass=500.0,
    mast_inertia=(1060.0, 1060.0, 45.0),
    mast_stiffness=8.0e6,
    mast_damping=8.0e3,
    torsion_stiffness=None,
    torsion_damping=0.0,
    mast_elements=None,
    turntable_mass=200.0,
    turntable_inertia=(100.0, 100.0, 150.0),
    turntable_com_height=0.5,
    elevation_height=1.0,
    dish_mass=300.0,
    dish_inertia=(300.0, 600.0, 300.0),
    gravity=9.81,
    azimuth_kp=2.4e4,
    azimuth_kd=3.8e3,
    elevation_kp=1.8e4,
    elevation_kd=2.3e3,
    azimuth_ki=0.0,
    elevation_ki=0.0,
    derivative_filter=0.0,
    azimuth_reference=0.0,
    elevation_reference=math.pi / 4,
    azimuth=None,
    elevation=None,
    azimuth_rate=None,
    elevation_rate=None,
):
    """Add a radar (mast, turntable, dish, azimuth and elevation PD servos) to ``mbs``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to.
    mast_height : float
        Height of the azimuth bearing above the mast's foot [m], > 0.
    mast_mass : float
        Mast mass [kg], > 0; its centre of mass is at half height.
    mast_inertia : sequence of 3 float
        Principal moments of inertia of the mast about its centre of mass
        (about x, y and its axis z) [kg m^2]; default a steel tube of 0.3 m
        radius.
    mast_stiffness, mast_damping : float or pair of float
        Rotational stiffness [N m/rad], > 0, and damping [N m s/rad], >= 0,
        of the mast's foot about x and y (one value for both, or a pair):
        a lumped first bending mode (for a cantilever of bending stiffness
        EI and length L about 3 EI / L). The stiffness must exceed the
        gravity softening g sum(m z) or the mast buckles.
    torsion_stiffness : float, optional
        Torsional stiffness of the mast [N m/rad], > 0; default None: the
        mast is rigid in torsion (no ``torsion`` coordinate). With it, the
        azimuth torque twists the mast, whose polar moment ``mast_inertia[2]``
        is the torsion mode's inertia.
    torsion_damping : float
        Torsional damping [N m s/rad], >= 0 (with ``torsion_stiffness`` only).
    mast_elements : int, optional
        Default None: the lumped mast above (one rigid body on its foot
        springs). N >= 1: the mast as a uniform Euler-Bernoulli beam of
        bending stiffness EI = mast_stiffness H / 3 (the lumped mast's tip
        stiffness under a tip force) and torsional stiffness GJ =
        torsion_stiffness H, meshed by the rigid finite element method into
        N elements: their springs (EI / h, GJ / h, the damping scaled
        alike: stiffness-proportional, so that the high bending modes are
        overdamped, their eigenvalues gathering at -mast_stiffness /
        mast_damping) at the elements' centres, rigid pieces in between (see
        ``_mast_pieces``). The coordinates are then ``bend_x_i``,
        ``bend_y_i`` (and ``torsion_i``), i = 1..N from the foot, then
        ``azimuth`` and ``elevation``; ``mast_inertia`` about x and y must be
        at least the rod's m H^2 / 12. The frequencies converge as 1 / N^2
        to the beam's (a test checks it against the continuum with the
        turntable and dish as its tip body).
    turntable_mass : float
        Mass of the turntable (yoke, elevation drive) [kg], > 0.
    turntable_inertia : sequence of 3 float
        Its principal moments of inertia about its centre of mass, x, y, z [kg m^2].
    turntable_com_height : float
        Height of its centre of mass (on the azimuth axis) above the azimuth bearing [m], >= 0.
    elevation_height : float
        Height of the elevation axis above the azimuth bearing [m], >= 0.
    dish_mass : float
        Mass of the dish with feed and counterweight [kg], > 0; its centre of
        mass lies on the elevation axis, on the azimuth axis.
    dish_inertia : sequence of 3 float
        The dish's principal moments of inertia about its centre of mass
        [kg m^2]: about the elevation axis, the boresight and the cross axis
        (perpendicular to both).
    gravity : float
        Gravitational acceleration [m/s^2] along -z, >= 0.
    azimuth_kp, azimuth_kd, elevation_kp, elevation_kd : float
        PD gains of the servos [N m/rad], [N m s/rad]: the torque
        ``kp (angle_ref - angle) + kd (rate_ref - rate)`` on the joint.
        Negative gains are allowed (positive feedback).
    azimuth_ki, elevation_ki : float
        Integral gains [N m/(rad s)], default 0.
    derivative_filter : float
        Time constant of the servos' derivative filter [s], >= 0: the
        derivative term kd s / (1 + derivative_filter s); default 0 (ideal).
        With an integral gain or a filter the servos are
        :class:`exumodal.PIDController` (with controller states), else
        :class:`exumodal.PDController`.
    azimuth_reference, elevation_reference : float or callable
        Constant pointing angle [rad] or ``t -> (angle, rate)``, e.g. the
        methods of a :class:`SatellitePass`.
    azimuth, elevation : float, optional
        Initial angles [rad]; default the references' at t = 0.
    azimuth_rate, elevation_rate : float, optional
        Initial rates [rad/s]; default the references' at t = 0 (zero for a constant).

    Returns
    -------
    Radar

    Raises
    ------
    ParameterError
        For impossible physical parameters (non-positive masses, inertias
        that violate the triangle inequality, a mast softer than gravity).
    InputTypeError
        For arguments of the wrong type.
    """
    owner = "radar.build"
    mast_height = positive_number(owner, "mast_height", mast_height)
    mast_mass = positive_number(owner, "mast_mass", mast_mass)
    mast_inertia = _principal_inertias(owner, "mast_inertia", mast_inertia)
    mast_stiffness = _pair(owner, "mast_stiffness", mast_stiffness, positive_number)
    mast_damping = _pair(owner, "mast_damping", mast_damping, nonnegative_number)
    torsion = torsion_stiffness is not None
    if torsion:
        torsion_stiffness = positive_number(owner, "torsion_stiffness", torsion_stiffness)
    torsion_damping = nonnegative_number(owner, "torsion_damping", torsion_damping)
    if mast_elements is not None:
        mast_elements = positive_integer(owner, "mast_elements", mast_elements)
    turntable_mass = positive_number(owner, "turntable_mass", turntable_mass)
    turntable_inertia = _principal_inertias(owner, "turntable_inertia", turntable_inertia)
    turntable_com_height = nonnegative_number(owner, "turntable_com_height", turntable_com_height)
    elevation_height = nonnegative_number(owner, "elevation_height", elevation_height)
    dish_mass = positive_number(owner, "dish_mass", dish_mass)
    dish_inertia = _principal_inertias(owner, "dish_inertia", dish_inertia)
    gravity = nonnegative_number(owner, "gravity", gravity)
    gains = {
        name: real_number(owner, name, value)
        for name, value in (
            ("azimuth_kp", azimuth_kp),
            ("azimuth_kd", azimuth_kd),
            ("elevation_kp", elevation_kp),
            ("elevation_kd", elevation_kd),
            ("azimuth_ki", azimuth_ki),
            ("elevation_ki", elevation_ki),
        )
    }
    derivative_filter = nonnegative_number(owner, "derivative_filter", derivative_filter)
    azimuth_reference = _reference(owner, "azimuth_reference", azimuth_reference)
    elevation_reference = _reference(owner, "elevation_reference", elevation_reference)
    initial = {
        "azimuth": _initial(owner, "azimuth", azimuth, azimuth_rate, azimuth_reference),
        "elevation": _initial(owner, "elevation", elevation, elevation_rate, elevation_reference),
    }
    pieces = _mast_pieces(owner, mast_height, mast_mass, mast_inertia, mast_elements)
    # the lumped mast's stiffnesses are its foot springs; a meshed mast's springs are EI / h and GJ / h of
    # its elements, with EI = mast_stiffness H / 3 (the lumped mast's tip stiffness) and GJ = torsion_stiffness H
    bending_scale, torsion_scale = (1.0, 1.0) if mast_elements is None else (mast_elements / 3.0, float(mast_elements))
    tops = ((turntable_mass, turntable_com_height), (dish_mass, elevation_height))
    critical = _buckling_stiffness(pieces, bending_scale, tops, gravity)
    for axis, stiffness in zip("xy", mast_stiffness):
        if stiffness <= critical:
            raise ParameterError(
                f"{owner}: mast_stiffness about {axis} must exceed the stiffness at which gravity buckles the mast, "
                f"{critical:.6g} N m/rad (g sum(m z) for the lumped mast), got {stiffness}"
            )

    # the joints, from the foundation up: (coordinate name, joint type, offset from the parent joint, link, link name);
    # a link is (mass, centre of mass, inertia) in its joint's frame; the torsion and bend_x frames are massless
    massless = (0.0, [0.0, 0.0, 0.0], np.zeros((3, 3)))
    joints, below = [], 0.0
    for number, (height, length, mass, inertia) in enumerate(pieces, start=1):
        suffix = "" if mast_elements is None else f"_{number}"
        offset = [0.0, 0.0, height - below]
        below = height
        for axis in ("torsion", "bend_x")[0 if torsion else 1 :]:
            joints.append((axis + suffix, axis, offset, massless, f"{axis}_frame{suffix}"))
            offset = [0.0, 0.0, 0.0]
        joints.append(("bend_y" + suffix, "bend_y", offset, (mass, [0.0, 0.0, length / 2], np.diag(inertia)), "mast" + suffix))
    joints.append(("azimuth", "azimuth", [0.0, 0.0, mast_height - below], (turntable_mass, [0.0, 0.0, turntable_com_height], np.diag(turntable_inertia)), "turntable"))
    joints.append(("elevation", "elevation", [0.0, 0.0, elevation_height], (dish_mass, [0.0, 0.0, 0.0], np.diag(dish_inertia)), "dish"))
    names = tuple(joint[0] for joint in joints)
    n = len(names)

    start = np.zeros(n)
    start_rates = np.zeros(n)
    for name in ("azimuth", "elevation"):
        start[names.index(name)], start_rates[names.index(name)] = initial[name]
    node = mbs.AddNode(
        NodeGenericODE2(
            name="radar",
            referenceCoordinates=[0.0] * n,
            initialCoordinates=start.tolist(),
            initialCoordinates_t=start_rates.tolist(),
            numberOfODE2Coordinates=n,
        )
    )
    link_graphics = _link_graphics(joints, pieces, elevation_height, dish_mass, dish_inertia)
    tree = mbs.AddObject(
        ObjectKinematicTree(
            name="radar",
            nodeNumber=node,
            jointTypes=[_JOINT_TYPES[joint[1]] for joint in joints],
            linkParents=list(range(-1, n - 1)),
            jointTransformations=exu.Matrix3DList([np.eye(3)] * n),
            jointOffsets=exu.Vector3DList([joint[2] for joint in joints]),
            linkMasses=[joint[3][0] for joint in joints],
            linkCOMs=exu.Vector3DList([joint[3][1] for joint in joints]),
            linkInertiasCOM=exu.Matrix3DList([joint[3][2] for joint in joints]),
            gravity=[0.0, 0.0, -gravity],
            visualization=VObjectKinematicTree(show=True, graphicsDataList=link_graphics),
        )
    )
    # Exudyn does not give a kinematic tree's graphics back (GetObject): exumodal's 3-D scene finds them here
    mbs.variables.setdefault(LINK_GRAPHICS_KEY, {})[int(tree)] = dict(graphics=link_graphics, names=[joint[4] for joint in joints])
    # each coordinate's marker carries the coordinate's name: plots and tables name it so (exumodal.rerun.names)
    markers = tuple(int(mbs.AddMarker(MarkerNodeCoordinate(name=name, nodeNumber=node, coordinate=i))) for i, name in enumerate(names))
    dish = mbs.AddMarker(MarkerKinematicTreeRigid(name="dish", objectNumber=tree, linkNumber=n - 1, localPosition=[0.0, 0.0, 0.0]))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    supports = []
    for number in range(1, len(pieces) + 1):
        suffix = "" if mast_elements is None else f"_{number}"
        supports += [(f"{axis}{suffix}", bending_scale * k, bending_scale * c) for axis, k, c in zip(("bend_x", "bend_y"), mast_stiffness, mast_damping)]
        if torsion:
            supports.append((f"torsion{suffix}", torsion_scale * torsion_stiffness, torsion_scale * torsion_damping))
    springs = tuple(
        int(
            mbs.AddObject(
                ObjectConnectorCoordinateSpringDamper(
                    name=f"mast_{name}",
                    markerNumbers=[ground, markers[names.index(name)]],
                    stiffness=stiffness,
                    damping=damping,
                )
            )
        )
        for name, stiffness, damping in supports
    )
    pid = bool(gains["azimuth_ki"] or gains["elevation_ki"] or derivative_filter)
    controllers = {}
    for axis, reference in (("azimuth", azimuth_reference), ("elevation", elevation_reference)):
        servo = dict(sensor=markers[names.index(axis)], kp=gains[f"{axis}_kp"], kd=gains[f"{axis}_kd"], reference=reference, name=axis)
        if pid:
            controllers[axis] = PIDController(mbs, ki=gains[f"{axis}_ki"], derivative_filter=derivative_filter, **servo)
        else:
            controllers[axis] = PDController(mbs, **servo)
    return Radar(
        node=int(node),
        tree=int(tree),
        coordinate_names=names,
        markers=markers,
        springs=springs,
        dish=int(dish),
        azimuth_controller=controllers["azimuth"],
        elevation_controller=controllers["elevation"],
    )


def _mast_pieces(owner, mast_height, mast_mass, mast_inertia, elements):
    """The mast's moving rigid pieces: (height of the joint below, length, mass, principal inertias) each.

    Lumped (``elements`` None): the whole mast on its foot joint. Meshed: the
    rigid finite element method, its N elements of length h = H / N each
    lumped into a spring at its centre, (i - 1/2) h, with the rigid pieces
    between (the top one h / 2 long, the half element below the first
    spring fixed to the ground). Each piece takes its share of the mass
    and of the polar moment, and about x and y the rod's m l^2 / 12 plus
    its share of the cross-section's rotary inertia, m r^2 with
    r^2 = I / m - H^2 / 12 from the whole mast's ``mast_inertia``.
    """
    if elements is None:
        return [(0.0, mast_height, mast_mass, list(mast_inertia))]
    gyration = [inertia / mast_mass - mast_height**2 / 12 for inertia in mast_inertia[:2]]
    for axis, value, square in zip("xy", mast_inertia, gyration):
        if square < -1e-12 * mast_height**2:
            raise ParameterError(
                f"{owner}: with mast_elements the mast is a rod: mast_inertia about {axis} must be at least a thin rod's "
                f"m H^2 / 12 = {mast_mass * mast_height**2 / 12:.6g} kg m^2, got {value}"
            )
    h = mast_height / elements
    pieces = []
    for number in range(1, elements + 1):
        length = h if number < elements else h / 2
        mass = mast_mass * length / mast_height
        bending = [mass * (length**2 / 12 + max(square, 0.0)) for square in gyration]
        pieces.append(((number - 0.5) * h, length, mass, bending + [mast_inertia[2] * length / mast_height]))
    return pieces


def _buckling_stiffness(pieces, scale, tops, gravity):
    """The ``mast_stiffness`` at which gravity buckles the mast in one plane, [N m/rad].

    In the pieces' absolute tilts phi (joint angles phi_i - phi_(i-1)) the
    springs, ``scale`` times the mast's stiffness k, store k scale sum
    (phi_i - phi_(i-1))^2 / 2, and gravity releases g sum w_i phi_i^2 / 2,
    w_i the first moment about piece i's joint of what tilting it lowers:
    its own mass at half its length, the mass above at its length, and on
    the top piece the turntable and dish (``tops``: mass and height above the
    mast's top) at their heights. k buckles the mast where k S - g W is
    singular: the largest eigenvalue of W v = k S v (g sum(m z) for one piece).
    """
    count = len(pieces)
    masses, lengths = np.array([piece[2] for piece in pieces]), np.array([piece[1] for piece in pieces])
    above = masses[::-1].cumsum()[::-1] - masses + sum(mass for mass, _ in tops)
    moments = masses * lengths / 2 + lengths * above
    moments[-1] += sum(m * z for m, z in tops)
    differences = np.eye(count) - np.eye(count, k=-1)
    springs = scale * differences.T @ differences
    return float(gravity * scipy.linalg.eigh(np.diag(moments), springs, eigvals_only=True, subset_by_index=[count - 1, count - 1])[0])


def _link_graphics(joints, pieces, elevation_height, dish_mass, dish_inertia):
    """Exudyn graphics of each link in its joint frame: the mast's pieces, the turntable with its yoke, the dish with its feed.

    The dish is a thin disk whose radius follows from its inertia about the
    boresight, m R^2 / 2. The first piece is drawn down to the ground (a
    meshed mast's fixed half element: it moves with that piece in the
    picture, by deflections too small to see).
    """
    radius = math.sqrt(2.0 * dish_inertia[1] / dish_mass)
    grey, dark, white = [0.6, 0.6, 0.62, 1.0], [0.25, 0.27, 0.3, 1.0], [0.92, 0.92, 0.95, 1.0]
    yoke = max(elevation_height, 0.3)
    parts = dict(
        azimuth=[
            graphics.Cylinder(pAxis=[0.0, 0.0, 0.0], vAxis=[0.0, 0.0, 0.25], radius=0.7, color=dark, nTiles=24),
            graphics.Brick(centerPoint=[-(radius + 0.15), 0.0, yoke / 2], size=[0.2, 0.4, yoke], color=dark),
            graphics.Brick(centerPoint=[radius + 0.15, 0.0, yoke / 2], size=[0.2, 0.4, yoke], color=dark),
        ],
        elevation=[
            graphics.Cylinder(pAxis=[0.0, -0.1, 0.0], vAxis=[0.0, 0.2, 0.0], radius=radius, color=white, nTiles=48),
            graphics.Cylinder(pAxis=[0.0, 0.1, 0.0], vAxis=[0.0, 0.5 * radius, 0.0], radius=0.05, color=dark, nTiles=8),
            graphics.Cylinder(pAxis=[-(radius + 0.05), 0.0, 0.0], vAxis=[2 * radius + 0.1, 0.0, 0.0], radius=0.08, color=dark, nTiles=12),
        ],
    )
    mast = enumerate(pieces)
    link_graphics = []
    for _, axis, _, _, _ in joints:
        if axis == "bend_y":
            number, (height, length, _, _) = next(mast)
            foot = height if number == 0 else 0.0
            link_graphics.append([graphics.Cylinder(pAxis=[0.0, 0.0, -foot], vAxis=[0.0, 0.0, length + foot], radius=0.3, color=grey, nTiles=24)])
        else:
            link_graphics.append(parts.get(axis, []))
    return link_graphics


@dataclass(frozen=True)
class SatellitePass:
    """Pointing angles of a satellite pass over the radar, usable as the servos' references.

    The satellite flies a straight line at constant height and speed (a
    flat-earth approximation of a pass); its horizontal distance at the
    closest approach is d = H / tan(max_elevation). With u = (t -
    culmination_time) / time_scale:

        azimuth(t)   = culmination_azimuth + direction * atan(u)
        elevation(t) = atan(tan(max_elevation) / sqrt(1 + u^2))

    smooth for all t (rates and accelerations continuous): the elevation
    rises to its maximum at the culmination and sets, while the azimuth
    sweeps by 180 deg in all, fastest (1 / time_scale rad/s) at the
    culmination. A satellite at height H with ground speed V has
    time_scale = H / (V tan(max_elevation)), e.g. 38 s for a 500 km orbit
    (V = 7.6 km/s) culminating at 60 deg; smaller values make a faster
    (more demanding) pass.

    Parameters
    ----------
    max_elevation : float
        Elevation at the culmination [rad], 0 < max_elevation < pi / 2.
    culmination_time : float
        Time of the culmination [s].
    time_scale : float
        The pass's time scale d / V [s], > 0.
    culmination_azimuth : float
        Azimuth at the culmination [rad], default 0.
    direction : int
        +1 (default): azimuth increasing (counterclockwise); -1: decreasing.
    """

    max_elevation: float
    culmination_time: float
    time_scale: float
    culmination_azimuth: float = 0.0
    direction: int = 1

    def __post_init__(self):
        owner = "SatellitePass"
        max_elevation = real_number(owner, "max_elevation", self.max_elevation)
        if not 0.0 < max_elevation < math.pi / 2:
            raise ParameterError(f"{owner}: max_elevation must be in (0, pi/2) rad, got {max_elevation}")
        object.__setattr__(self, "max_elevation", max_elevation)
        object.__setattr__(self, "culmination_time", real_number(owner, "culmination_time", self.culmination_time))
        object.__setattr__(self, "time_scale", positive_number(owner, "time_scale", self.time_scale))
        object.__setattr__(self, "culmination_azimuth", real_number(owner, "culmination_azimuth", self.culmination_azimuth))
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ParameterError(f"{owner}: direction must be +1 or -1, got {self.direction!r}")

    @classmethod
    def from_orbit(cls, *, altitude, speed, max_elevation, culmination_time, culmination_azimuth=0.0, direction=1):
        """The pass of a satellite at ``altitude`` [m] flying at ``speed`` [m/s], culminating at ``max_elevation`` [rad].

        time_scale = altitude / (speed tan(max_elevation)); see :class:`SatellitePass`.
        """
        owner = "SatellitePass.from_orbit"
        altitude, speed = positive_number(owner, "altitude", altitude), positive_number(owner, "speed", speed)
        max_elevation = real_number(owner, "max_elevation", max_elevation)
        if not 0.0 < max_elevation < math.pi / 2:
            raise ParameterError(f"{owner}: max_elevation must be in (0, pi/2) rad, got {max_elevation}")
        return cls(
            max_elevation=max_elevation,
            culmination_time=culmination_time,
            time_scale=altitude / (speed * math.tan(max_elevation)),
            culmination_azimuth=culmination_azimuth,
            direction=direction,
        )

    def _u(self, t):
        return (np.asarray(t, dtype=float) - self.culmination_time) / self.time_scale

    def azimuth(self, t):
        """Azimuth angle [rad] and rate [rad/s] at time(s) ``t``."""
        u = self._u(t)
        return (
            self.culmination_azimuth + self.direction * np.arctan(u),
            self.direction / (self.time_scale * (1.0 + u**2)),
        )

    def elevation(self, t):
        """Elevation angle [rad] and rate [rad/s] at time(s) ``t``."""
        u, tangent = self._u(t), math.tan(self.max_elevation)
        root = np.sqrt(1.0 + u**2)
        return np.arctan(tangent / root), -tangent * u / (self.time_scale * root * (1.0 + u**2 + tangent**2))

    def azimuth_acceleration(self, t):
        """Azimuth acceleration [rad/s^2] at time(s) ``t``."""
        u = self._u(t)
        return -2.0 * self.direction * u / (self.time_scale**2 * (1.0 + u**2) ** 2)

    def elevation_acceleration(self, t):
        """Elevation acceleration [rad/s^2] at time(s) ``t``."""
        u, tangent = self._u(t), math.tan(self.max_elevation)
        a, b = 1.0 + u**2, 1.0 + u**2 + tangent**2
        return -tangent / (self.time_scale**2 * np.sqrt(a) * b) * (1.0 / a - 2.0 * u**2 / b)

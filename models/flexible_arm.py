"""A flexible arm: a hub on a revolute joint carrying a flexible link, with a PD torque at the hub.

The classic single-link flexible manipulator (e.g. Cannon and Schmitz, "Initial
experiments on the end-point control of a flexible one-link robot", Int. J.
Robotics Research 3(3), 1984), planar and without gravity (the arm moves in a
horizontal plane).

Model
-----
The link lies along the global x-axis from the hub axis (the origin) to the
tip at x = L. It is meshed with Exudyn's ``ObjectBeamGeometricallyExact2D``
(Simo and Vu-Quoc's shear-deformable beam) on ``NodeRigidBody2D`` nodes with
coordinates (x, y, theta), stored as displacements from the reference:

- the first beam node *is* the hub: an ``ObjectRigidBody2D`` with the hub
  inertia sits on it, and two ``CoordinateConstraint`` objects fix its x and y
  to ground. That is the revolute joint at the hub axis, exact for any hub
  angle because the node is on the axis. The hub angle is coordinate 2 of
  this node;
- the tip's transverse (global y) displacement and its rotation are
  coordinates 1 and 2 of the last node; a tip mass is a point mass (an
  ``ObjectRigidBody2D`` with zero inertia) on that node.

So every sensor and the actuator are plain ``MarkerNodeCoordinate`` markers,
and the PD controller is an :class:`exumodal.PDController`.

Why this element: the beam's shear and axial stiffness default to ``1e6 EI /
L^2`` (about an aluminium strip with L / t = 300) so that it behaves like an
Euler-Bernoulli beam: shear (about -0.5 (beta_n L)^2 EI / (GA L^2)) and the
rotary inertia below together lower the third bending frequency by 7e-5. The
elements are free of shear locking: Exudyn integrates the stiffness with
reduced Gauss rules (1 point for the 2-node element, 2 points for the 3-node
element). The mass is the consistent mass of the interpolation, with the cross
section's rotary inertia ``rho I = rhoA EI / EA`` (that of a homogeneous
section with these EI, EA; it keeps the mass matrix regular, which Exudyn's
own eigen-solvers need). The default 3-node (quadratic) element converges much
faster than the 2-node one: for the clamped-free arm, the third bending
frequency is 0.18% high with 8 quadratic elements and 0.004% with 16 (the
default, 99 coordinates), against 0.68% with 32 linear elements. An
``ANCFCable2D`` (cubic Hermite) mesh converges faster still but has no
rotation coordinate: clamping its first node to a rigid hub needs a joint
between the hub angle and the cable's slope vector (nonlinear), for which
Exudyn has no native item.

Controller and sign convention
------------------------------
The PD torque on the hub is ``tau = kp (y_ref - y) + kd (v_ref - v)`` with
``y`` the sensed coordinate:

- ``sensor='hub'``: the hub angle (collocated); ``kp`` in N m/rad, ``kd`` in
  N m s/rad. A positive ``kp`` is a rotational spring at the root;
- ``sensor='tip'``: the tip's transverse displacement w(L) (global y, which for
  small motions includes the rigid rotation L theta: an end-point position
  sensor); non-collocated. The gain maps metres to a torque: ``kp`` in
  N m/m = N, ``kd`` in N s. For a rigid arm w(L) = L theta, so the loop acts
  like a hub spring of ``kp L`` N m/rad: positive gains restore. The
  torque-to-tip-displacement path is non-minimum-phase, and beyond a gain the
  loop is unstable;
- ``sensor='tip_angle'``: the rotation of the tip cross section (rad);
  non-collocated, ``kp`` in N m/rad, ``kd`` in N m s/rad.

Transient runs
--------------
The beam's stiff axial and shear terms leave a round-off floor in the internal
forces (between 1e-7 and 1e-6 N for the default arm, EA = 5e6 N) far above
Exudyn's default Newton ``absoluteTolerance`` of 1e-10 N, and for small
motions also above ``relativeTolerance`` times the initial residual: the
implicit solver then never "converges" and fails. Use ``newton.residualMode =
1`` (convergence on the coordinate increments) with full Newton,
``newton.useModifiedNewton = False`` (modified Newton's small increments are
no small error), or raise ``newton.absoluteTolerance``, e.g.
``exumodal.simulate(mbs, t_end, settings=settings)`` with such ``settings``.
"""

from dataclasses import dataclass

from exudyn.itemInterface import (
    CoordinateConstraint,
    MarkerNodeCoordinate,
    NodePointGround,
    NodeRigidBody2D,
    ObjectBeamGeometricallyExact2D,
    ObjectRigidBody2D,
)

from exumodal.checks import nonnegative_number, positive_integer, positive_number, real_number
from exumodal.controllers import PDController
from exumodal.errors import InputTypeError, ParameterError

#: what ``sensor`` may be: the hub angle, the tip's transverse displacement, the tip's rotation
SENSORS = ("hub", "tip", "tip_angle")

#: default shear and axial stiffness in units of EI / L^2
STIFFNESS_RATIO = 1e6

# the node coordinates of a NodeRigidBody2D
_X, _Y, _ANGLE = 0, 1, 2


@dataclass(frozen=True)
class FlexibleArm:
    """Handles to the items of a flexible arm.

    Attributes
    ----------
    nodes : tuple of int
        The beam's ``NodeRigidBody2D`` nodes from hub (first) to tip (last).
    elements : tuple of int
        The ``ObjectBeamGeometricallyExact2D`` elements from hub to tip.
    hub : int
        The hub's ``ObjectRigidBody2D`` (on ``nodes[0]``).
    tip_body : int or None
        The tip mass's ``ObjectRigidBody2D`` (on ``nodes[-1]``); None without tip mass.
    joint : tuple of int
        The two ``CoordinateConstraint`` objects fixing the hub's x and y (the revolute joint).
    hub_angle, tip_displacement, tip_angle : int
        ``MarkerNodeCoordinate`` markers on the hub angle, the tip's transverse
        (y) displacement and the tip's rotation.
    controller : PDController or None
        The hub torque controller; None when ``kp = kd = 0``.
    sensor : str
        The sensed quantity, one of :data:`SENSORS`.
    """

    nodes: tuple
    elements: tuple
    hub: int
    tip_body: int | None
    joint: tuple
    hub_angle: int
    tip_displacement: int
    tip_angle: int
    controller: PDController | None
    sensor: str

    @property
    def hub_node(self):
        """The hub's node (the first beam node)."""
        return self.nodes[0]

    @property
    def tip_node(self):
        """The tip's node (the last beam node)."""
        return self.nodes[-1]

    @property
    def sensor_marker(self):
        """The marker of the sensed coordinate."""
        return {"hub": self.hub_angle, "tip": self.tip_displacement, "tip_angle": self.tip_angle}[self.sensor]


def _sensor(owner, sensor):
    if not isinstance(sensor, str):
        raise InputTypeError(f"{owner}: sensor must be a string, one of {SENSORS}, got {sensor!r} ({type(sensor).__name__})")
    if sensor not in SENSORS:
        raise ParameterError(f"{owner}: sensor must be one of {SENSORS}, got {sensor!r}")
    return sensor


def build(
    mbs,
    *,
    n_elements=16,
    length=1.0,
    EI=5.0,
    rhoA=0.25,
    hub_inertia=0.02,
    tip_mass=0.0,
    kp=0.0,
    kd=0.0,
    sensor="hub",
    reference=0.0,
    EA=None,
    GA=None,
    rotary_inertia=None,
    bending_damping=0.0,
    element_order=2,
):
    """Add a hub with a flexible link and a PD hub torque to ``mbs``.

    The defaults are an aluminium strip 1 m x 30 mm x 3 mm (first clamped-free
    bending frequency 2.50 Hz) on a hub of 0.02 kg m^2.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to.
    n_elements : int
        Number of beam elements, >= 1 (default 16: bending frequencies of the
        first three modes within 0.03% of Euler-Bernoulli).
    length : float
        Link length L [m], > 0.
    EI : float
        Bending stiffness [N m^2], > 0.
    rhoA : float
        Mass per length [kg/m], > 0.
    hub_inertia : float
        Hub moment of inertia about its axis J [kg m^2], >= 0.
    tip_mass : float
        Point mass at the tip [kg], >= 0.
    kp, kd : float
        PD gains of the hub torque (units depend on ``sensor``, see the
        module's notes); both 0 (default): no controller. Negative gains are
        allowed (positive feedback).
    sensor : str
        ``'hub'`` (hub angle, collocated), ``'tip'`` (tip transverse
        displacement) or ``'tip_angle'`` (tip rotation).
    reference : float or callable
        Reference of the sensed coordinate (rad or m), or ``t -> (y_ref, v_ref)``.
    EA, GA : float, optional
        Axial and shear stiffness [N], > 0; default ``1e6 EI / L^2`` each
        (Euler-Bernoulli limit).
    rotary_inertia : float, optional
        Rotary inertia of the cross section rho I [kg m], >= 0; default
        ``rhoA EI / EA``. Zero makes the mass matrix singular.
    bending_damping : float
        Kelvin-Voigt damping of the bending deformation d [N m^2 s], >= 0
        (bending moment EI kappa + d kappa_t); default 0.
    element_order : int
        2 (default): 3-node quadratic elements; 1: 2-node linear elements.

    Returns
    -------
    FlexibleArm
    """
    owner = "flexible_arm.build"
    n_elements = positive_integer(owner, "n_elements", n_elements)
    length = positive_number(owner, "length", length)
    EI = positive_number(owner, "EI", EI)
    rhoA = positive_number(owner, "rhoA", rhoA)
    hub_inertia = nonnegative_number(owner, "hub_inertia", hub_inertia)
    tip_mass = nonnegative_number(owner, "tip_mass", tip_mass)
    kp, kd = real_number(owner, "kp", kp), real_number(owner, "kd", kd)
    sensor = _sensor(owner, sensor)
    EA = STIFFNESS_RATIO * EI / length**2 if EA is None else positive_number(owner, "EA", EA)
    GA = STIFFNESS_RATIO * EI / length**2 if GA is None else positive_number(owner, "GA", GA)
    rotary_inertia = rhoA * EI / EA if rotary_inertia is None else nonnegative_number(owner, "rotary_inertia", rotary_inertia)
    bending_damping = nonnegative_number(owner, "bending_damping", bending_damping)
    if positive_integer(owner, "element_order", element_order) > 2:
        raise ParameterError(f"{owner}: element_order must be 1 (linear) or 2 (quadratic), got {element_order!r}")

    element_length = length / n_elements
    n_nodes = element_order * n_elements + 1
    nodes = tuple(
        int(mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[length * i / (n_nodes - 1), 0.0, 0.0])))
        for i in range(n_nodes)
    )
    elements = []
    for i in range(n_elements):
        beam = ObjectBeamGeometricallyExact2D(
            nodeNumbers=list(nodes[element_order * i : element_order * (i + 1) + 1]),
            length=element_length,
            massPerLength=rhoA,
            crossSectionInertia=rotary_inertia,
            bendingStiffness=EI,
            axialStiffness=EA,
            shearStiffness=GA,
            bendingDamping=bending_damping,
        )
        elements.append(int(mbs.AddObject(beam)))
    # the hub's translation is fixed by the joint, so its mass does not matter
    hub = mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes[0], mass=0.0, inertia=hub_inertia))
    tip_body = None
    if tip_mass:
        tip_body = mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes[-1], mass=tip_mass, inertia=0.0))

    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    joint = tuple(
        mbs.AddObject(
            CoordinateConstraint(
                markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=coordinate))]
            )
        )
        for coordinate in (_X, _Y)
    )
    hub_angle = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=_ANGLE))
    tip_displacement = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[-1], coordinate=_Y))
    tip_angle = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[-1], coordinate=_ANGLE))

    controller = None
    if kp or kd:
        sensed = {"hub": hub_angle, "tip": tip_displacement, "tip_angle": tip_angle}[sensor]
        controller = PDController(mbs, sensor=sensed, actuator=hub_angle, kp=kp, kd=kd, reference=reference)
    return FlexibleArm(
        nodes=nodes,
        elements=tuple(elements),
        hub=int(hub),
        tip_body=None if tip_body is None else int(tip_body),
        joint=tuple(int(item) for item in joint),
        hub_angle=int(hub_angle),
        tip_displacement=int(tip_displacement),
        tip_angle=int(tip_angle),
        controller=controller,
        sensor=sensor,
    )

"""Rotation increments: each 3-D rigid body as increments of its motion, in its body frame or in space.

Away from an equilibrium the frozen modes depend on the coordinates the
equations are written in. exumodal writes every 3-D rigid body in
increments of its motion frozen at the operating point, R(t) = R0 exp(t
[omega0]) (the Lie-group linearization: a steady spin is then an
equilibrium of the increments, and the modes do not depend on the rotation
parameters or on the body's orientation), either in its body frame, x = x0 +
t v0 + R(t) xi and R = R(t) exp([theta]), or in space, x = x0 + t v0 + xi and
R = exp([theta]) R(t). A rotor (a body spinning about an axis of rotational
symmetry) has constant equations in space, also on anisotropic bearings,
whose frequencies are its forward and backward whirl; in its body frame they
would be periodic there, and the frequencies |Omega -+ omega| seen from the
rotor. :class:`NodeCharts` maps these chart coordinates u to the model's
coordinates q, q', q''.
"""

import numpy as np

from .rotations import ROTATION_NODE_TYPES, RotationParameters, exp_map, right_jacobian, skew
from .system import CoordinateLabel

_AXES = ("rx", "ry", "rz")
_TRANSLATIONS = ("tx", "ty", "tz")
#: steps of the maps' central differences: this fraction of the model's length scale (positions) and of a radian
#: (rotation increments); the geometry is smooth, and the fourth-order stencil leaves errors of (step)^4 and
#: round-off / step, about 1e-12 either way
STEP = 1e-3


class _RigidNode:
    """One 3-D rigid-body node in the charts: translation and rotation as increments in its moving body frame or in space.

    The reference motion is the operating point's, frozen: x0 + t v0 and
    R(t) = R0 exp(t [omega0]) (omega0 the body-frame angular velocity). In the
    body frame a configuration is x = x0 + t v0 + R(t) xi, R = R(t) exp([theta]);
    in space (``frame="spatial"``) x = x0 + t v0 + xi, R = exp([theta]) R(t),
    the increments along the inertial axes (at t = 0, the body-frame increment
    is then R0^T theta). Either way a steady spin is an equilibrium of
    (xi, theta) and nothing depends on the rotation parameters or on the
    body's orientation; a rotor's inertial whirl is time-invariant in space only.
    """

    def __init__(self, parameters, translation, rotation, chart, reference, coordinates, velocities, frame):
        self.parameters, self.frame = parameters, frame
        self.translation, self.rotation = translation, rotation
        self.chart_translation, self.chart_rotation = chart[:3], chart[3:]
        self.reference = reference[rotation]
        self.p0 = self.reference + coordinates[rotation]
        self.R0 = parameters.matrix(self.p0)
        self.omega0 = parameters.angular_velocity(self.p0, velocities[rotation])
        self.S = skew(self.omega0)
        spatial = frame == "spatial"
        # body-frame increment x = A theta of a chart rotation theta; translation B xi along axes turning at S_frame
        self.A, self.B = (self.R0.T, np.eye(3)) if spatial else (np.eye(3), self.R0)
        self.S_frame = np.zeros((3, 3)) if spatial else self.S
        self.spin = self.B @ self.omega0 if spatial else self.omega0  # the angular velocity along the chart's axes

    def parameters_at(self, theta):
        """The rotation parameters of R0 exp([A theta])."""
        return self.parameters.parameters(self.R0 @ exp_map(self.A @ theta), self.p0)

    def position(self, q, u):
        q[self.translation] += self.B @ u[self.chart_translation]
        q[self.rotation] = self.parameters_at(u[self.chart_rotation]) - self.reference

    def _angular(self, u, u_t):
        """(parameters, the reference's angular velocity carried by the perturbed body, J_r(x) x', J_r(x) A): body frame."""
        x, x_t = self.A @ u[self.chart_rotation], self.A @ u_t[self.chart_rotation]
        p = self.parameters_at(u[self.chart_rotation])
        # a body turned in space keeps its body-frame spin; one turned in its body frame sees the spin turned back
        carried = self.omega0 if self.frame == "spatial" else exp_map(x).T @ self.omega0
        J = right_jacobian(x)
        return p, carried, J @ x_t, J @ self.A

    def velocity(self, q_t, u, u_t):
        xi, xi_t = u[self.chart_translation], u_t[self.chart_translation]
        q_t[self.translation] += self.B @ (xi_t + self.S_frame @ xi)
        p, carried, relative, _ = self._angular(u, u_t)
        q_t[self.rotation] = self.parameters.velocity_coordinates(p, carried + relative)

    def acceleration(self, q_tt, u, u_t, u_tt):
        xi, xi_t, xi_tt = u[self.chart_translation], u_t[self.chart_translation], u_tt[self.chart_translation]
        S = self.S_frame
        q_tt[self.translation] = self.B @ (xi_tt + 2.0 * S @ xi_t + S @ S @ xi)
        p, carried, relative, J = self._angular(u, u_t)
        # d/dt (carried + J_r(x) x'), the term J_r' x' (second order) left out: the spin carried in the body frame
        # turns with it ([omega0] x'); one turned in space stays, and the relative rate is seen from the spinning body
        turn = -skew(relative) @ carried if self.frame == "body" else -self.S @ relative
        q_tt[self.rotation] = self.parameters.acceleration_coordinates(
            p, self.parameters.velocity_coordinates(p, carried + relative), turn + J @ u_tt[self.chart_rotation]
        )

    def velocity_tangent(self, T, u):
        T[np.ix_(self.translation, self.chart_translation)] = self.B
        p, _, _, J = self._angular(u, np.zeros_like(u))
        T[np.ix_(self.rotation, self.chart_rotation)] = self.parameters.velocity_tangent(p) @ J

    def operating_rates(self, u_tt, accelerations, velocities):
        u_tt[self.chart_translation] = self.B.T @ accelerations[self.translation]
        u_tt[self.chart_rotation] = self.A.T @ self.parameters.angular_acceleration(self.p0, velocities[self.rotation], accelerations[self.rotation])


#: what ``rotation_frame=`` of :func:`exumodal.linearize` may be: None (chosen per node, :func:`choose_frame`), or one
#: frame for every node
ROTATION_FRAMES = (None, "spatial", "body")
# relative tolerance of a rotationally symmetric inertia (about the spin axis, centre of mass on it)
_SYMMETRY = 1e-6


def is_axisymmetric(inertia, center_of_mass, axis, length):
    """True if a body's inertia tensor about its node (and its centre of mass) are symmetric about ``axis`` (a vector).

    The tensor must be I_a a a^T + I_t (1 - a a^T) to :data:`_SYMMETRY` of its norm (a sphere's is, about every
    axis), and the centre of mass on the axis to that fraction of the model's ``length``.
    """
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    along = a @ inertia @ a
    transverse = (np.trace(inertia) - along) / 2.0
    outer = np.outer(a, a)
    symmetric = along * outer + transverse * (np.eye(3) - outer)
    off_axis = np.linalg.norm(np.cross(center_of_mass, a))
    return np.linalg.norm(inertia - symmetric) <= _SYMMETRY * np.linalg.norm(inertia) and off_axis <= _SYMMETRY * length


def choose_frame(rotation_frame, omega, inertia, length):
    """The frame of one node's increments: ``rotation_frame`` if given; else ``"spatial"`` for a body spinning (omega,
    body frame) about an axis of rotational symmetry of its inertia (``inertia``: (tensor about the node, centre of
    mass), or None where the node has no single rigid body), ``"body"`` otherwise."""
    if rotation_frame is not None:
        return rotation_frame
    spinning = inertia is not None and np.any(omega != 0.0)
    return "spatial" if spinning and is_axisymmetric(*inertia, omega, length) else "body"


class NodeCharts:
    """Coordinates u: the model's, with each 3-D rigid-body node as increments in its body frame or in space.

    ``rotation_frame``: see :data:`ROTATION_FRAMES`; ``inertias``: per node, (its rigid body's inertia tensor
    about the node, centre of mass), both in the body frame, where it has one (the default frame's choice).
    ``frames`` and ``spins`` say per rigid node which frame it is written in and its angular velocity along
    that frame's axes.

    The maps take u, u', u'' relative to the operating point: u = 0 is the
    operating point; for a rigid-body node's increments u' = 0, u'' = 0 is
    the reference motion (see :class:`_RigidNode`), for every other
    coordinate u' and u'' are its velocity and acceleration.
    """

    def __init__(self, info, point, rotation_frame=None, inertias=None):
        labels, reference = info.labels, info.reference
        inertias = inertias or {}
        self.q0, self.v0 = np.asarray(point.coordinates, dtype=float), np.asarray(point.velocities, dtype=float)
        self.rigid, self.nodes = [], []
        additive, chart_labels = [], []
        for node, (node_type, ltg) in enumerate(zip(info.node_types, info.node_coordinates)):
            start = len(chart_labels)
            if node_type not in ROTATION_NODE_TYPES:
                additive += [(index, start + k) for k, index in enumerate(ltg)]
                chart_labels += [labels[index] for index in ltg]
                continue
            parameters = RotationParameters(node_type)
            chart = np.arange(start, start + 6)
            chart_labels += [CoordinateLabel(node, axis) for axis in _TRANSLATIONS + _AXES]
            rotation = ltg[3 : 3 + parameters.size]
            omega = parameters.angular_velocity(reference[rotation] + self.q0[rotation], self.v0[rotation])
            frame = choose_frame(rotation_frame, omega, inertias.get(node), info.length)
            self.rigid.append(_RigidNode(parameters, ltg[:3], rotation, chart, reference, self.q0, self.v0, frame))
            self.nodes.append(node)
        self.additive = np.array([a for a, _ in additive], dtype=int).reshape(-1)
        self.additive_chart = np.array([c for _, c in additive], dtype=int).reshape(-1)
        self.labels = tuple(chart_labels)
        self.size = len(chart_labels)
        self.length = info.length
        self.steps = np.full(self.size, STEP * self.length)
        for node in self.rigid:
            self.steps[node.chart_rotation] = STEP
        #: the fastest rotation [rad/s] (at least 1): the scale of the velocities' steps
        self.speed = max([1.0] + [float(np.linalg.norm(node.omega0)) for node in self.rigid])

    @property
    def frames(self):
        """{node: ``"spatial"`` or ``"body"``}: the frame of each rigid node's increments."""
        return {node: rigid.frame for node, rigid in zip(self.nodes, self.rigid)}

    @property
    def spins(self):
        """{node: angular velocity [rad/s] along its frame's axes}: each rigid node's at the operating point."""
        return {node: rigid.spin for node, rigid in zip(self.nodes, self.rigid)}

    def position(self, u):
        """Model coordinates q of chart displacement u."""
        q = self.q0.copy()
        q[self.additive] += u[self.additive_chart]
        for node in self.rigid:
            node.position(q, u)
        return q

    def velocity(self, u, u_t):
        """Model velocity coordinates q' of chart displacement u and velocity u'."""
        q_t = self.v0.copy()
        q_t[self.additive] = u_t[self.additive_chart]
        for node in self.rigid:
            node.velocity(q_t, u, u_t)
        return q_t

    def acceleration(self, u, u_t, u_tt):
        """Model acceleration coordinates q'' of chart displacement u, velocity u' and acceleration u''.

        Exact to first order in (u, u', u'' - u''_0) about the operating point,
        which is what a central difference at the operating point sees.
        """
        q_tt = np.zeros(len(self.q0))
        q_tt[self.additive] = u_tt[self.additive_chart]
        for node in self.rigid:
            node.acceleration(q_tt, u, u_t, u_tt)
        return q_tt

    def velocity_tangent(self, u):
        """dq'/du' (n x n_u) at chart displacement u."""
        T = np.zeros((len(self.q0), self.size))
        T[self.additive, self.additive_chart] = 1.0
        for node in self.rigid:
            node.velocity_tangent(T, u)
        return T

    def operating_rates(self, accelerations):
        """u' and u'' of the operating point (accelerations: Exudyn's q'' there)."""
        u_t, u_tt = np.zeros(self.size), np.zeros(self.size)
        u_t[self.additive_chart] = self.v0[self.additive]
        u_tt[self.additive_chart] = accelerations[self.additive]
        for node in self.rigid:
            node.operating_rates(u_tt, accelerations, self.v0)
        return u_t, u_tt

"""Rotation increments: each 3-D rigid body as increments of its body frame moving with the operating point.

Away from an equilibrium the frozen modes depend on the coordinates the
equations are written in. exumodal writes every 3-D rigid body in
increments of its body frame moving with the operating point, x = x0 + t v0
+ R(t) xi and R = R(t) exp([theta]) with R(t) = R0 exp(t [omega0]) (the
Lie-group linearization: a steady spin is then an equilibrium of the
increments, a spinning rotor on isotropic bearings has constant equations,
and the modes do not depend on the rotation parameters or on the body's
orientation). :class:`NodeCharts` maps these chart coordinates u to the
model's coordinates q, q', q''.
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
    """One 3-D rigid-body node in the charts: translation and rotation as increments in its moving body frame.

    The reference motion is the operating point's, frozen: x0 + t v0 and
    R0 exp(t [omega0]); a configuration is x = x0 + t v0 + R(t) xi,
    R = R(t) exp([theta]) with R(t) = R0 exp(t [omega0]). A steady spin is then
    an equilibrium of (xi, theta), and nothing depends on the rotation
    parameters or on the body's orientation.
    """

    def __init__(self, parameters, translation, rotation, chart, reference, coordinates, velocities):
        self.parameters = parameters
        self.translation, self.rotation = translation, rotation
        self.chart_translation, self.chart_rotation = chart[:3], chart[3:]
        self.reference = reference[rotation]
        self.p0 = self.reference + coordinates[rotation]
        self.R0 = parameters.matrix(self.p0)
        self.omega0 = parameters.angular_velocity(self.p0, velocities[rotation])
        self.S = skew(self.omega0)

    def parameters_at(self, theta):
        """The rotation parameters of R0 exp([theta])."""
        return self.parameters.parameters(self.R0 @ exp_map(theta), self.p0)

    def position(self, q, u):
        q[self.translation] += self.R0 @ u[self.chart_translation]
        q[self.rotation] = self.parameters_at(u[self.chart_rotation]) - self.reference

    def _angular(self, u, u_t):
        theta, theta_t = u[self.chart_rotation], u_t[self.chart_rotation]
        p = self.parameters_at(theta)
        carried = exp_map(theta).T @ self.omega0  # the reference's angular velocity, seen from the perturbed body
        J = right_jacobian(theta)
        return p, carried, J @ theta_t, J

    def velocity(self, q_t, u, u_t):
        xi, xi_t = u[self.chart_translation], u_t[self.chart_translation]
        q_t[self.translation] += self.R0 @ (xi_t + self.S @ xi)
        p, carried, relative, _ = self._angular(u, u_t)
        q_t[self.rotation] = self.parameters.velocity_coordinates(p, carried + relative)

    def acceleration(self, q_tt, u, u_t, u_tt):
        xi, xi_t, xi_tt = u[self.chart_translation], u_t[self.chart_translation], u_tt[self.chart_translation]
        q_tt[self.translation] = self.R0 @ (xi_tt + 2.0 * self.S @ xi_t + self.S @ self.S @ xi)
        p, carried, relative, J = self._angular(u, u_t)
        # d/dt (exp(-theta) omega0 + J_r(theta) theta'), the term J_r' theta' (second order) left out
        alpha = -skew(relative) @ carried + J @ u_tt[self.chart_rotation]
        q_tt[self.rotation] = self.parameters.acceleration_coordinates(p, self.parameters.velocity_coordinates(p, carried + relative), alpha)

    def velocity_tangent(self, T, u):
        T[np.ix_(self.translation, self.chart_translation)] = self.R0
        theta = u[self.chart_rotation]
        T[np.ix_(self.rotation, self.chart_rotation)] = self.parameters.velocity_tangent(self.parameters_at(theta)) @ right_jacobian(theta)

    def operating_rates(self, u_tt, accelerations, velocities):
        u_tt[self.chart_translation] = self.R0.T @ accelerations[self.translation]
        u_tt[self.chart_rotation] = self.parameters.angular_acceleration(self.p0, velocities[self.rotation], accelerations[self.rotation])


class NodeCharts:
    """Coordinates u: the model's, with each 3-D rigid-body node as increments in its moving body frame.

    The maps take u, u', u'' relative to the operating point: u = 0 is the
    operating point; for a rigid-body node's increments u' = 0, u'' = 0 is
    the reference motion (see :class:`_RigidNode`), for every other
    coordinate u' and u'' are its velocity and acceleration.
    """

    def __init__(self, info, point):
        labels, reference = info.labels, info.reference
        self.q0, self.v0 = np.asarray(point.coordinates, dtype=float), np.asarray(point.velocities, dtype=float)
        self.rigid = []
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
            self.rigid.append(_RigidNode(parameters, ltg[:3], ltg[3 : 3 + parameters.size], chart, reference, self.q0, self.v0))
        self.additive = np.array([a for a, _ in additive], dtype=int).reshape(-1)
        self.additive_chart = np.array([c for _, c in additive], dtype=int).reshape(-1)
        self.labels = tuple(chart_labels)
        self.size = len(chart_labels)
        self.length = info.length
        self.steps = np.full(self.size, STEP * self.length)
        for node in self.rigid:
            self.steps[node.chart_rotation] = STEP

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

"""Independent coordinates of a linearization: rotations as body-frame increments, coordinate partitioning.

Away from an equilibrium the frozen modes depend on the coordinates the
equations are written in. exumodal writes them in standard ones:

- every 3-D rigid body in increments of its body frame moving with the
  operating point, x = x0 + t v0 + R(t) xi and R = R(t) exp([theta]) with
  R(t) = R0 exp(t [omega0]) (the Lie-group linearization: a steady spin is then
  an equilibrium of the increments, a spinning rotor on isotropic bearings has
  constant equations, and the modes do not depend on the rotation parameters or
  on the body's orientation);
- with constraints, independent coordinates y (Wehage and Haug's coordinate
  partitioning): the dependent ones follow from the constraints at position,
  velocity and acceleration level.

With q(y), q'(y, y'), q''(y, y', y'') these maps, E(q, q', q'') = M(q) q'' - f(q, q')
the residual of Exudyn's equations and T = dq'/dy' (which annihilates the
constraint forces, G T = 0), the equations T(y)^T E = 0 in y linearize to

    M_y = T^T M T,   D_y = T^T (D T + M dq''/dy'),
    K_y = d(T^T)/dy E0 + T^T ((K + d(M a0)/dq) dq/dy + D dq'/dy + M dq''/dy),

with M, D, K and the constraint Jacobian G from Exudyn (analytic where Exudyn
has them) and only the maps, which are geometry, differentiated numerically
here (fourth-order central differences).
"""

import exudyn as exu
import numpy as np
import scipy.linalg

from ..errors import InputTypeError, ModelError, ParameterError
from .assembly import REFERENCE, coordinate_labels
from .rotations import ROTATION_NODE_TYPES, RotationParameters, exp_map, right_jacobian, skew
from .system import CoordinateLabel

_AXES = ("rx", "ry", "rz")
_TRANSLATIONS = ("tx", "ty", "tz")
# steps of the central differences: this fraction of the model's length scale (positions), of a
# radian (rotation increments) and of the velocity scale; the geometry is smooth, and the
# fourth-order stencil leaves errors of (step)^4 and round-off / step, about 1e-12 either way
_STEP = 1e-3
# relative accuracy of the terms that come from the maps' numerical derivatives (1e-11 was seen)
_MAP_ACCURACY = 1e-10
# relative rank tolerance of the constraint Jacobian (its rows of Euler-parameter norms vanish)
_RANK = 1e-10
_NEWTON_ITERATIONS = 20


def rotation_node_types(mbs):
    """The types of the system's 3-D rigid-body nodes with rotation parameters (``ROTATION_NODE_TYPES`` keys)."""
    return {mbs.GetNode(i)["nodeType"] for i in range(mbs.systemData.NumberOfNodes())} & ROTATION_NODE_TYPES.keys()


def _derivative(function, size, step):
    """Columns d function / d e_j at 0 (j < size) by the fourth-order central difference with the given steps."""
    columns = []
    for j in range(size):
        e = np.zeros(size)
        e[j] = step[j]
        values = [np.asarray(function(s * e)) for s in (-2.0, -1.0, 1.0, 2.0)]
        columns.append((values[0] - 8.0 * values[1] + 8.0 * values[2] - values[3]) / (12.0 * step[j]))
    return np.stack(columns, axis=-1)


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

    def position_rate(self, rate, q, q_t):
        rate[self.rotation] = self.parameters.position_rate(self.reference + q[self.rotation], q_t[self.rotation])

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

    def __init__(self, mbs, coordinates, velocities):
        labels = coordinate_labels(mbs)
        self.q0, self.v0 = np.asarray(coordinates, dtype=float), np.asarray(velocities, dtype=float)
        reference = np.array(mbs.systemData.GetODE2Coordinates(REFERENCE))
        self.rigid = []
        additive, chart_labels, node_types = [], [], []
        for node in range(mbs.systemData.NumberOfNodes()):
            ltg = np.array(mbs.systemData.GetNodeLTGODE2(node), dtype=int)
            node_type = mbs.GetNode(node)["nodeType"]
            node_types.append(node_type)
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
        self.length = _length_scale(mbs, node_types)
        self.steps = np.full(self.size, _STEP * self.length)
        for node in self.rigid:
            self.steps[node.chart_rotation] = _STEP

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

    def position_rate(self, q, q_t):
        """dq/dt of the model's coordinates for velocity coordinates q' (they differ for Lie-group nodes)."""
        rate = np.array(q_t, dtype=float)
        for node in self.rigid:
            node.position_rate(rate, q, q_t)
        return rate

    def operating_rates(self, accelerations):
        """u' and u'' of the operating point (accelerations: Exudyn's q'' there)."""
        u_t, u_tt = np.zeros(self.size), np.zeros(self.size)
        u_t[self.additive_chart] = self.v0[self.additive]
        u_tt[self.additive_chart] = accelerations[self.additive]
        for node in self.rigid:
            node.operating_rates(u_tt, accelerations, self.v0)
        return u_t, u_tt


def _length_scale(mbs, node_types):
    """The model's size [m]: the largest distance of a node from the origin in the reference configuration (1 if all
    are there); ``node_types``: each node's type."""
    size, without_position = 0.0, set()
    for node, node_type in enumerate(node_types):
        if node_type in without_position:
            continue
        try:
            position = mbs.GetNodeOutput(node, exu.OutputVariableType.Position, exu.ConfigurationType.Reference)
        except Exception:  # nodes without a position (generic, data, 1-D nodes) have no size: neither has their type
            without_position.add(node_type)
            continue
        size = max(size, float(np.linalg.norm(position)))
    return size if size > 0 else 1.0


def curvature(model, charts, q, q_t, constraint_jacobian=None):
    """gamma = (d/dt C_q) q': the constraints' acceleration term along the motion (central differences of C_q).

    ``constraint_jacobian``: a function giving C_q at the current configuration (dense or sparse);
    default the model's dense one. The model's current coordinates are left at q.
    """
    constraint_jacobian = model.constraint_jacobian if constraint_jacobian is None else constraint_jacobian
    rate = charts.position_rate(q, q_t)
    size = np.abs(rate).max(initial=0.0)
    if size == 0 or not model.n_constraints:
        return np.zeros(model.n_constraints)
    step = _STEP * charts.length / size

    def jacobian_times_velocity(s):
        model.set_coordinates(q + s[0] * rate)
        return constraint_jacobian() @ q_t

    value = _derivative(jacobian_times_velocity, 1, [step])[:, 0]
    model.set_coordinates(q)
    return value


def independent_indices(charts, independent, model_labels):
    """Chart indices of the coordinates a user named as independent (global indices, labels or their strings)."""
    names = [str(label) for label in charts.labels]
    indices = []
    for item in independent:
        if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            if not 0 <= item < len(model_labels):
                raise ParameterError(f"linearize: independent coordinate {item} is not a global ODE2 index 0 ... {len(model_labels) - 1}")
            item = model_labels[item]
        if isinstance(item, tuple):
            item = CoordinateLabel(*item)
        if not isinstance(item, (str, CoordinateLabel)):
            raise InputTypeError(
                f"linearize: independent coordinates must be global ODE2 indices, CoordinateLabels or strings such as 'node1/q2', got {item!r}"
            )
        name = str(item)
        if name not in names:
            node = name.split("/")[0]
            own = [n for n in names if n.startswith(node + "/")]
            hint = f"; node {node}'s are {', '.join(own)} (a 3-D rigid body's increments in its body frame)" if own else ""
            raise ParameterError(f"linearize: independent coordinate {name!r} is not one of the linearization's coordinates{hint}")
        indices.append(names.index(name))
    if len(set(indices)) != len(indices):
        raise ParameterError(f"linearize: independent coordinates {[names[i] for i in indices]} name a coordinate twice")
    return sorted(indices)


class Partition:
    """Independent coordinates y of the chart coordinates u, the dependent ones following from the constraints."""

    def __init__(self, model, charts, independent=None):
        self.model, self.charts = model, charts
        H = self._constraint_jacobian(np.zeros(charts.size))
        # the scale of C_q and of the chart, not of H: rows that the chart satisfies identically (the
        # Euler parameters' unit norm) are round-off in H and must not count
        scale = np.abs(self.model.constraint_jacobian()).max(initial=0.0) * np.abs(charts.velocity_tangent(np.zeros(charts.size))).max(initial=0.0)
        if H.shape[0] and scale > 0:
            _, R, pivots = scipy.linalg.qr(H, pivoting=True, mode="economic")
            rank = int(np.sum(np.abs(np.diag(R)) > _RANK * scale))
            rows = scipy.linalg.qr(H.T, pivoting=True, mode="economic")[2][:rank]
        else:
            rank, pivots, rows = 0, np.arange(charts.size), np.zeros(0, dtype=int)
        self.rows = np.sort(rows)
        if independent is None:
            self.dependent = np.sort(pivots[:rank])
        else:
            chosen = independent_indices(charts, independent, coordinate_labels(model.mbs))
            self.dependent = np.setdiff1d(np.arange(charts.size), chosen)
            names = [str(charts.labels[i]) for i in chosen]
            if len(self.dependent) != rank:
                raise ParameterError(
                    f"linearize: the constraints leave {charts.size - rank} independent coordinates, got {len(chosen)}: {names}"
                )
            block = H[np.ix_(self.rows, self.dependent)]
            if rank and np.linalg.svd(block, compute_uv=False).min() <= _RANK * scale:
                raise ParameterError(
                    f"linearize: the independent coordinates {names} do not determine the others "
                    "(the constraint Jacobian of the dependent coordinates is singular there); choose others"
                )
        self.independent = np.setdiff1d(np.arange(charts.size), self.dependent)
        self.labels = tuple(charts.labels[i] for i in self.independent)
        self.size = len(self.independent)

    def _constraint_jacobian(self, u):
        """dC/du at chart displacement u (the model's current coordinates are left at q(u))."""
        self.model.set_coordinates(self.charts.position(u))
        return self.model.constraint_jacobian() @ self.charts.velocity_tangent(u)

    def _full(self, y, z):
        u = np.zeros(self.charts.size)
        u[self.independent], u[self.dependent] = y, z
        return u

    def displacement(self, y):
        """Chart displacement u(y): the dependent coordinates solved from the constraints (Newton)."""
        z = np.zeros(len(self.dependent))
        if not len(self.dependent):
            return self._full(y, z)
        tolerance = 1e-13 * self.charts.steps[self.dependent] / _STEP
        for _ in range(_NEWTON_ITERATIONS):
            u = self._full(y, z)
            H = self._constraint_jacobian(u)
            correction = np.linalg.solve(H[np.ix_(self.rows, self.dependent)], self.model.constraint_residual()[self.rows])
            z = z - correction
            if np.all(np.abs(correction) <= tolerance):
                return self._full(y, z)
        raise ModelError(
            "linearize: the constraints cannot be solved for the dependent coordinates near the operating point "
            f"(last Newton correction {np.abs(correction).max():.1e})"
        )

    def _dependent_rates(self, H, known):
        """Dependent rates z with known + (dC/dz) z = 0 (known: the constraint rates without them)."""
        return -np.linalg.solve(H[np.ix_(self.rows, self.dependent)], known[self.rows])

    def motion(self, y, y_t, y_tt):
        """(q, q', q'', dq'/dy') of independent displacement y, velocity y' and acceleration y''."""
        charts = self.charts
        u = self.displacement(y)
        H = self._constraint_jacobian(u)
        G = self.model.constraint_jacobian()
        tangent = charts.velocity_tangent(u)
        u_t, u_tt = self._full(y_t, 0.0), self._full(y_tt, 0.0)
        if len(self.dependent):
            u_t[self.dependent] = self._dependent_rates(H, G @ charts.velocity(u, u_t))
        q, q_t = charts.position(u), charts.velocity(u, u_t)
        if len(self.dependent):
            u_tt[self.dependent] = self._dependent_rates(H, G @ charts.acceleration(u, u_t, u_tt) + curvature(self.model, charts, q, q_t))
        q_tt = charts.acceleration(u, u_t, u_tt)
        basis = np.eye(charts.size)[:, self.independent]
        if len(self.dependent):
            basis[self.dependent] = -np.linalg.solve(H[np.ix_(self.rows, self.dependent)], H[np.ix_(self.rows, self.independent)])
        return q, q_t, q_tt, tangent @ basis


def reduced_matrices(partition, operating_point, matrices, errors):
    """M, D, K in the independent coordinates, dq/dy (the shapes' map to the model's coordinates) and error estimates.

    Parameters
    ----------
    partition : Partition
    operating_point : tuple
        (y_t, y_tt): the independent velocities and accelerations of the operating point.
    matrices : tuple
        (M, D, K_total, residual) at the operating point: Exudyn's mass matrix,
        -df/dq', -df/dq + d(M a0)/dq, and E0 = M a0 - f0.
    errors : tuple
        Error estimates (2-norms) of D and K_total.

    The returned errors (of D_y and K_y) add those of D and K, carried through
    the maps, and :data:`_MAP_ACCURACY` of the terms from the maps' numerical derivatives.
    """
    y_t0, y_tt0 = operating_point
    M, D, K, residual = matrices
    n_y = partition.size
    zero = np.zeros(n_y)
    q0, _, _, T = partition.motion(zero, y_t0, y_tt0)
    charts = partition.charts
    position_steps = charts.steps[partition.independent]
    velocity_steps = np.full(n_y, _STEP * max(1.0, np.abs(y_t0).max(initial=0.0)))

    def along_positions(dy):
        q, q_t, q_tt, T_y = partition.motion(dy, y_t0, y_tt0)
        return np.concatenate([q, q_t, q_tt, T_y.T @ residual])

    def along_velocities(dv):
        return partition.motion(zero, y_t0 + dv, y_tt0)[2]

    n = len(q0)
    by_position = _derivative(along_positions, n_y, position_steps)
    dq, dq_t, dq_tt, d_force = np.split(by_position, [n, 2 * n, 3 * n])
    dq_tt_by_velocity = _derivative(along_velocities, n_y, velocity_steps)
    partition.model.set_coordinates(q0)
    inertial = T.T @ M @ dq_tt_by_velocity
    geometric = d_force + T.T @ (D @ dq_t + M @ dq_tt)  # the maps' curvature: zero for linear maps at rest
    M_y = T.T @ M @ T
    D_y = T.T @ D @ T + inertial
    K_y = T.T @ K @ dq + geometric
    size = np.linalg.norm(T) * max(np.linalg.norm(T), np.linalg.norm(dq))
    error_D = size * errors[0] + _MAP_ACCURACY * np.linalg.norm(inertial)
    error_K = size * errors[1] + _MAP_ACCURACY * np.linalg.norm(geometric)
    return M_y, D_y, K_y, dq, (error_D, error_K)

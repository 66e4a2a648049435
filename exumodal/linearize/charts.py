"""Independent coordinates of a linearization: rotations as body-frame increments, coordinate partitioning.

Away from an equilibrium the frozen modes depend on the coordinates the
equations are written in. exumodal writes them in standard ones:

- every 3-D rotation as a body-frame increment x about the operating point's
  orientation moving with its angular velocity, R = R0 exp(t [omega0]) exp([x])
  (the Lie-group linearization: a steady spin is then an equilibrium of the
  increments, and the modes do not depend on the rotation parameters or on
  the body's orientation);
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

import numpy as np
import scipy.linalg

from ..errors import InputTypeError, ModelError, ParameterError
from .assembly import REFERENCE, coordinate_labels
from .rotations import ROTATION_NODE_TYPES, RotationParameters, exp_map, right_jacobian, skew
from .system import CoordinateLabel

_AXES = ("rx", "ry", "rz")
# steps of the central differences: this fraction of the model's length scale (positions), of a
# radian (rotation increments) and of the velocity scale; the geometry is smooth, and the
# fourth-order stencil leaves errors of (step)^4 and round-off / step, about 1e-12 either way
_STEP = 1e-3
# relative rank tolerance of the constraint Jacobian (its rows of Euler-parameter norms vanish)
_RANK = 1e-10
_NEWTON_ITERATIONS = 20


def has_rotation_nodes(mbs):
    """True if the system has a 3-D rigid-body node with rotation parameters."""
    return any(mbs.GetNode(i)["nodeType"] in ROTATION_NODE_TYPES for i in range(mbs.systemData.NumberOfNodes()))


def _derivative(function, size, step):
    """Columns d function / d e_j at 0 (j < size) by the fourth-order central difference with the given steps."""
    columns = []
    for j in range(size):
        e = np.zeros(size)
        e[j] = step[j]
        values = [np.asarray(function(s * e)) for s in (-2.0, -1.0, 1.0, 2.0)]
        columns.append((values[0] - 8.0 * values[1] + 8.0 * values[2] - values[3]) / (12.0 * step[j]))
    return np.stack(columns, axis=-1)


class NodeCharts:
    """Coordinates u: the model's, with each 3-D rotation's parameters replaced by a body-frame increment.

    The maps take u, u', u'' relative to the operating point: u = 0 is the
    operating point; u' = 0, u'' = 0 of a rotation increment is the motion
    with the operating point's angular velocity.
    """

    def __init__(self, mbs, coordinates, velocities):
        labels = coordinate_labels(mbs)
        self.q0, self.v0 = np.asarray(coordinates, dtype=float), np.asarray(velocities, dtype=float)
        reference = np.array(mbs.systemData.GetODE2Coordinates(REFERENCE))
        self.rotations = []  # (parameters, coordinate indices, chart indices, reference, p0, R0, omega0)
        additive, chart_labels = [], []
        for node in range(mbs.systemData.NumberOfNodes()):
            ltg = [int(i) for i in mbs.systemData.GetNodeLTGODE2(node)]
            node_type = mbs.GetNode(node)["nodeType"]
            if node_type not in ROTATION_NODE_TYPES:
                additive += [(index, len(chart_labels) + k) for k, index in enumerate(ltg)]
                chart_labels += [labels[index] for index in ltg]
                continue
            parameters = RotationParameters(node_type)
            additive += [(index, len(chart_labels) + k) for k, index in enumerate(ltg[:3])]
            chart_labels += [labels[index] for index in ltg[:3]]
            rotation = np.array(ltg[3 : 3 + parameters.size])
            chart = np.arange(len(chart_labels), len(chart_labels) + 3)
            chart_labels += [CoordinateLabel(node, axis) for axis in _AXES]
            p0 = reference[rotation] + self.q0[rotation]
            omega0 = parameters.angular_velocity(p0, self.v0[rotation])
            self.rotations.append((parameters, rotation, chart, reference[rotation], p0, parameters.matrix(p0), omega0))
        self.additive = np.array([a for a, _ in additive], dtype=int).reshape(-1)
        self.additive_chart = np.array([c for _, c in additive], dtype=int).reshape(-1)
        self.labels = tuple(chart_labels)
        self.size = len(chart_labels)
        positions = np.abs(reference + self.q0)[self.additive] if self.additive.size else np.zeros(0)
        self.length = float(positions.max()) if positions.size and positions.max() > 0 else 1.0
        self.steps = np.full(self.size, _STEP * self.length)
        for *_, chart, _, _, _, _ in self.rotations:
            self.steps[chart] = _STEP

    def _rotation_state(self, u, u_t, entry):
        parameters, rotation, chart, reference, p0, R0, omega0 = entry
        x, x_t = u[chart], u_t[chart]
        p = parameters.parameters(R0 @ exp_map(x), p0)
        carried = exp_map(x).T @ omega0  # the operating point's angular velocity, seen from the increment's frame
        J = right_jacobian(x)
        return parameters, p, reference, carried, J, x_t

    def position(self, u):
        """Model coordinates q of chart displacement u."""
        q = self.q0.copy()
        q[self.additive] += u[self.additive_chart]
        for entry in self.rotations:
            parameters, rotation, chart, reference, p0, R0, _ = entry
            q[rotation] = parameters.parameters(R0 @ exp_map(u[chart]), p0) - reference
        return q

    def velocity(self, u, u_t):
        """Model velocity coordinates q' of chart displacement u and velocity u'."""
        q_t = np.zeros(len(self.q0))
        q_t[self.additive] = u_t[self.additive_chart]
        for entry in self.rotations:
            parameters, p, _, carried, J, x_t = self._rotation_state(u, u_t, entry)
            q_t[entry[1]] = parameters.velocity_coordinates(p, carried + J @ x_t)
        return q_t

    def acceleration(self, u, u_t, u_tt):
        """Model acceleration coordinates q'' of chart displacement u, velocity u' and acceleration u''.

        Exact to first order in (u, u', u'' - u''_0) about the operating point,
        which is what a central difference at the operating point sees.
        """
        q_tt = np.zeros(len(self.q0))
        q_tt[self.additive] = u_tt[self.additive_chart]
        for entry in self.rotations:
            parameters, p, _, carried, J, x_t = self._rotation_state(u, u_t, entry)
            omega = carried + J @ x_t
            alpha = -skew(J @ x_t) @ carried + J @ u_tt[entry[2]]
            q_tt[entry[1]] = parameters.acceleration_coordinates(p, parameters.velocity_coordinates(p, omega), alpha)
        return q_tt

    def velocity_tangent(self, u):
        """dq'/du' (n x n_u) at chart displacement u."""
        T = np.zeros((len(self.q0), self.size))
        T[self.additive, self.additive_chart] = 1.0
        for parameters, rotation, chart, reference, p0, R0, _ in self.rotations:
            p = parameters.parameters(R0 @ exp_map(u[chart]), p0)
            T[np.ix_(rotation, chart)] = parameters.velocity_tangent(p) @ right_jacobian(u[chart])
        return T

    def position_tangent(self):
        """dq/du (n x n_u) at the operating point."""
        T = np.zeros((len(self.q0), self.size))
        T[self.additive, self.additive_chart] = 1.0
        for parameters, rotation, chart, _, p0, _, _ in self.rotations:
            T[np.ix_(rotation, chart)] = parameters.position_tangent(p0)
        return T

    def position_rate(self, q, q_t):
        """dq/dt of the model's coordinates for velocity coordinates q' (they differ for Lie-group nodes)."""
        rate = np.array(q_t, dtype=float)
        for parameters, rotation, _, reference, _, _, _ in self.rotations:
            rate[rotation] = parameters.position_rate(reference + q[rotation], q_t[rotation])
        return rate

    def operating_rates(self, accelerations):
        """u' and u'' of the operating point (accelerations: Exudyn's q'' there)."""
        u_t, u_tt = np.zeros(self.size), np.zeros(self.size)
        u_t[self.additive_chart] = self.v0[self.additive]
        u_tt[self.additive_chart] = accelerations[self.additive]
        for parameters, rotation, chart, _, p0, _, _ in self.rotations:
            u_tt[chart] = parameters.angular_acceleration(p0, self.v0[rotation], accelerations[rotation])
        return u_t, u_tt


def curvature(model, charts, q, q_t):
    """gamma = (d/dt C_q) q': the constraints' acceleration term along the motion (central differences of C_q).

    The model's current coordinates are left at q.
    """
    rate = charts.position_rate(q, q_t)
    size = np.abs(rate).max(initial=0.0)
    if size == 0 or not model.n_constraints:
        return np.zeros(model.n_constraints)
    step = _STEP * charts.length / size

    def jacobian_times_velocity(s):
        model.set_coordinates(q + s[0] * rate)
        return model.constraint_jacobian() @ q_t

    value = _derivative(jacobian_times_velocity, 1, [step])[:, 0]
    model.set_coordinates(q)
    return value


def independent_indices(charts, independent):
    """Chart indices of the coordinates a user named as independent (indices, labels or their strings)."""
    names = [str(label) for label in charts.labels]
    indices = []
    for item in independent:
        if isinstance(item, str) or isinstance(item, CoordinateLabel) or isinstance(item, tuple):
            name = str(item if isinstance(item, str) else CoordinateLabel(*item))
        elif isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            if not 0 <= item < len(charts.q0):
                raise ParameterError(f"linearize: independent coordinate {item} is not a global ODE2 index 0 ... {len(charts.q0) - 1}")
            name = next((n for n, label in zip(names, charts.labels) if label in _model_labels_of(charts, item)), None)
            if name is None:
                raise ParameterError(_rotation_parameter_message(charts, item))
        else:
            raise InputTypeError(
                f"linearize: independent coordinates must be global ODE2 indices, CoordinateLabels or strings such as 'node1/q2', got {item!r}"
            )
        if name not in names:
            raise ParameterError(f"linearize: independent coordinate {name!r} does not exist; the coordinates are {', '.join(names)}")
        indices.append(names.index(name))
    if len(set(indices)) != len(indices):
        raise ParameterError(f"linearize: independent coordinates {[names[i] for i in indices]} name a coordinate twice")
    return sorted(indices)


def _model_labels_of(charts, index):
    """The chart labels of model coordinate ``index`` (empty for a rotation parameter)."""
    position = np.flatnonzero(charts.additive == index)
    return {charts.labels[charts.additive_chart[position[0]]]} if position.size else set()


def _rotation_parameter_message(charts, index):
    node = next(chart for _, rotation, chart, *_ in charts.rotations if index in rotation)
    label = charts.labels[node[0]]
    choices = ", ".join(f"'node{label.node}/{axis}'" for axis in _AXES)
    return f"linearize: independent coordinate {index} is a rotation parameter of node {label.node}; name its body-frame rotation increments {choices}"


class Partition:
    """Independent coordinates y of the chart coordinates u, the dependent ones following from the constraints."""

    def __init__(self, model, charts, independent=None):
        self.model, self.charts = model, charts
        H = self._constraint_jacobian(np.zeros(charts.size))
        scale = np.abs(H).max(initial=0.0)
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
            chosen = independent_indices(charts, independent)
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


def reduced_matrices(partition, operating_point, matrices):
    """M, D, K in the independent coordinates, and dq/dy (the shapes' map to the model's coordinates).

    Parameters
    ----------
    partition : Partition
    operating_point : tuple
        (y_t, y_tt): the independent velocities and accelerations of the operating point.
    matrices : tuple
        (M, D, K_total, residual) at the operating point: Exudyn's mass matrix,
        -df/dq', -df/dq + d(M a0)/dq, and E0 = M a0 - f0.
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
    M_y = T.T @ M @ T
    D_y = T.T @ (D @ T + M @ dq_tt_by_velocity)
    K_y = d_force + T.T @ (K @ dq + D @ dq_t + M @ dq_tt)
    return M_y, D_y, K_y, dq

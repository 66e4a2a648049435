"""Independent coordinates of a linearization: coordinate partitioning (Wehage and Haug) of the chart coordinates.

With constraints, independent coordinates y of the chart coordinates u
(:mod:`.increments`): the dependent ones follow from the constraints at
position, velocity and acceleration level. With q(y), q'(y, y'), q''(y, y',
y'') these maps, E(q, q', q'') = M(q) q'' - f(q, q') the residual of Exudyn's
equations and T = dq'/dy' (which annihilates the constraint forces, G T = 0),
the equations T(y)^T E = 0 in y linearize to

    M_y = T^T M T,   D_y = T^T (D T + M dq''/dy'),
    K_y = d(T^T)/dy E0 + T^T ((K + d(M a0)/dq) dq/dy + D dq'/dy + M dq''/dy),

with M, D, K and the constraint Jacobian G from Exudyn (analytic where Exudyn
has them) and only the maps, which are geometry, differentiated numerically
here (fourth-order central differences).
"""

from typing import NamedTuple

import numpy as np
import scipy.linalg

from ..errors import InputTypeError, ModelError, ParameterError
from .differences import columns_with_error
from .evaluation import curvature
from .increments import STEP
from .system import CoordinateLabel

# relative accuracy of the terms that come from the maps' numerical derivatives (1e-11 was seen)
_MAP_ACCURACY = 1e-10
# relative rank tolerance of the constraint Jacobian (its rows of Euler-parameter norms vanish)
_RANK = 1e-10
_NEWTON_ITERATIONS = 20


class Motion(NamedTuple):
    """The model's coordinates, velocities and accelerations of an independent motion, and dq'/dy'."""

    q: np.ndarray
    q_t: np.ndarray
    q_tt: np.ndarray
    tangent: np.ndarray


class Reduced(NamedTuple):
    """M, D, K in the independent coordinates, dq/dy (their map to the model's coordinates) and the error estimates
    (2-norms) of (D, K)."""

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    to_model: np.ndarray
    errors: tuple


def _derivative(function, size, steps):
    """Columns d function / d e_j at 0 (j < size) by the fourth-order central difference with the given steps, and
    their error estimates (:func:`.differences.columns_with_error`)."""
    return columns_with_error(function, np.zeros(size), range(size), steps)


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
            hint = f"; node {node}'s are {', '.join(own)} (a 3-D rigid body's translation and rotation increments)" if own else ""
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
            chosen = independent_indices(charts, independent, model.info.labels)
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
        tolerance = 1e-13 * self.charts.steps[self.dependent] / STEP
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
        """The :class:`Motion` (q, q', q'', dq'/dy') of independent displacement y, velocity y' and acceleration y''."""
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
            u_tt[self.dependent] = self._dependent_rates(H, G @ charts.acceleration(u, u_t, u_tt) + curvature(self.model, q, q_t, self.model.constraint_jacobian))
        q_tt = charts.acceleration(u, u_t, u_tt)
        basis = np.eye(charts.size)[:, self.independent]
        if len(self.dependent):
            basis[self.dependent] = -np.linalg.solve(H[np.ix_(self.rows, self.dependent)], H[np.ix_(self.rows, self.independent)])
        return Motion(q, q_t, q_tt, tangent @ basis)


def reduced_matrices(partition, operating_point, matrices, errors):
    """M, D, K in the independent coordinates, dq/dy (the shapes' map to the model's coordinates) and error estimates
    (:class:`Reduced`).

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
    the maps, the maps' differences' own (measured at two steps), and
    :data:`_MAP_ACCURACY` of the terms from them.
    """
    y_t0, y_tt0 = operating_point
    M, D, K, residual = matrices
    n_y = partition.size
    zero = np.zeros(n_y)
    reference = partition.motion(zero, y_t0, y_tt0)
    q0, T = reference.q, reference.tangent
    charts = partition.charts
    position_steps = charts.steps[partition.independent]
    # q'' is linear and quadratic in the velocities (Coriolis, centripetal, the constraints' curvature), which the
    # stencil differentiates exactly at any step: steps on the scale of the motion keep round-off (of q'' ~ Omega^2) small
    velocity_steps = np.full(n_y, STEP * max(1.0, np.abs(y_t0).max(initial=0.0), charts.speed))

    def along_positions(dy):
        motion = partition.motion(dy, y_t0, y_tt0)
        return np.concatenate([motion.q, motion.q_t, motion.q_tt, motion.tangent.T @ residual])

    def along_velocities(dv):
        return partition.motion(zero, y_t0 + dv, y_tt0).q_tt

    n = len(q0)
    by_position, position_errors = _derivative(along_positions, n_y, position_steps)
    dq, dq_t, dq_tt, d_force = np.split(by_position, [n, 2 * n, 3 * n])
    dq_tt_by_velocity, velocity_errors = _derivative(along_velocities, n_y, velocity_steps)
    partition.model.set_coordinates(q0)
    inertial = T.T @ M @ dq_tt_by_velocity
    geometric = d_force + T.T @ (D @ dq_t + M @ dq_tt)  # the maps' curvature: zero for linear maps at rest
    M_y = T.T @ M @ T
    D_y = T.T @ D @ T + inertial
    K_y = T.T @ K @ dq + geometric
    size = np.linalg.norm(T) * max(np.linalg.norm(T), np.linalg.norm(dq))
    # what the maps' differences leave, carried into D_y and K_y as each term carries them
    e_q, e_q_t, e_q_tt, e_force = (np.linalg.norm(part) for part in np.split(position_errors, [n, 2 * n, 3 * n]))
    transposed = [np.linalg.norm(T.T @ A) for A in (K, D, M)]
    error_D = size * errors[0] + transposed[2] * np.linalg.norm(velocity_errors) + _MAP_ACCURACY * np.linalg.norm(inertial)
    error_K = size * errors[1] + transposed[0] * e_q + transposed[1] * e_q_t + transposed[2] * e_q_tt + e_force + _MAP_ACCURACY * np.linalg.norm(geometric)
    return Reduced(M_y, D_y, K_y, dq, (error_D, error_K))

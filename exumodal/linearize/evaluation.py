"""An Exudyn system evaluated at an operating point: M, D, K, G, forces, consistent accelerations, multipliers.

:func:`evaluate` is one sequence of steps for either backend: the dense one
(:class:`.dense.DenseBackend`, Exudyn's system matrices) or the sparse one
(:class:`.sparse.SparseBackend`, Exudyn's per-item quantities); what differs
between them is how each matrix is assembled, behind the same methods.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..numerics import random_generator
from .differences import CENTRAL_6, FORWARD_2, columns, directional, relative_steps

#: relative error of what central differences of Exudyn's quantities add (reaction forces, inertia forces,
#: first-order couplings: truncation and round-off, 1e-11 .. 1e-12 was seen)
DIFFERENCE_ACCURACY = 1e-9
# the curvature term's step: this fraction of the model's length scale along the motion, with the sixth-order stencil
# (truncation 1e-12 on a pendulum; the round-off of C_q q' over it, amplified where a fast spin makes its terms large,
# was 1e-7 of a top's stiffness with the fourth-order stencil at a tenth of the step)
_STEP = 1e-2
_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class Jacobians:
    """K = -df/dq and D = -df/dq' of the closed loop at a state, with the parts the classical analysis leaves out.

    ``K_open``, ``D_open``: what exumodal's controllers and the state dependence
    of load user functions add (``K - K_open`` is the mechanics only);
    ``K_user``, ``D_user``: the load user functions' part of that alone, for
    the check that it is all there; ``errors`` and ``mechanics_errors``:
    estimates (2-norms) of the errors numerical derivatives left in (D, K)
    and in the mechanics' (D - D_open, K - K_open).
    """

    K: object
    D: object
    K_open: object
    D_open: object
    K_user: object
    D_user: object
    errors: tuple
    mechanics_errors: tuple


@dataclass(frozen=True)
class FirstOrder:
    """The first-order (ODE1) coordinates x at a state, their rates f1 (x' = f1) and couplings to the ODE2 ones."""

    coordinates: np.ndarray
    rates: np.ndarray
    forces_by_x: np.ndarray
    rates_by_q: np.ndarray
    rates_by_v: np.ndarray
    rates_by_x: np.ndarray


@dataclass(frozen=True)
class Evaluation:
    """An Exudyn system evaluated at one operating point, in the model's coordinates.

    ``K`` is -df/dq plus, where the accelerations are not negligible, d(M a)/dq;
    ``K_constraints`` the stiffness of the preloaded constraints (d(C_q^T lambda)/dq);
    ``G`` the constraint Jacobian C_q; ``errors`` estimates of the errors
    (2-norms) numerical derivatives left in (D, K); ``curved_constraints``
    whether C_q changes with the configuration; ``unseen_loads`` the fraction of
    the load user functions' state dependence Exudyn's Jacobian misses (0:
    none, or not checked); ``constraint_residual`` the algebraic equations
    C(q) at the point (position level). The matrices are numpy arrays, or ``scipy.sparse``
    ones from the sparse backend (:attr:`is_sparse`).
    """

    point: object
    M: object
    D: object
    K: object
    K_constraints: object
    G: object
    forces: np.ndarray
    accelerations: np.ndarray
    multipliers: np.ndarray
    errors: tuple
    curved_constraints: bool
    first_order: FirstOrder = None
    unseen_loads: float = 0.0
    constraint_residual: np.ndarray = None

    @property
    def is_sparse(self):
        """Whether the matrices are ``scipy.sparse``."""
        return scipy.sparse.issparse(self.M)


def matrix_norm(A):
    """The Frobenius norm of a dense or sparse matrix."""
    return float(scipy.sparse.linalg.norm(A)) if scipy.sparse.issparse(A) else float(np.linalg.norm(A))


def evaluate(model, point, backend, *, include_controllers=True, check_loads=True):
    """The system's matrices, forces and consistent accelerations at ``point`` (an :class:`Evaluation`).

    Parameters
    ----------
    model : ExudynModel
    point : OperatingPoint
    backend : DenseBackend or SparseBackend
        How the matrices are assembled.
    include_controllers : bool
        False leaves out exumodal's controllers and the state dependence of
        every load user function (the mechanics only); the accelerations are
        those of the whole system either way.
    check_loads : bool
        Measure how much of the load user functions' state dependence
        Exudyn's Jacobian misses (``Evaluation.unseen_loads``).
    """
    info = model.info
    with model.session(point, sparse=backend.sparse):
        M = backend.mass_matrix()  # M(q): the same in the evaluations below
    massless = massless_coordinates(M).any()
    if not massless:  # Exudyn's solve fails on a singular mass matrix (and says so on the console)
        accelerations, multipliers = model.exudyn_accelerations(point, sparse=backend.sparse)
    # a controller's saturation is nonlinear: its load user functions are left out of the Jacobians (the unsaturated slope)
    with model.without_load_user_functions(info.saturation_loads):
        jacobians = backend.jacobians(point)
        unseen = 0.0
        if include_controllers and check_loads and info.feedback_loads:
            unseen = load_user_function_check(model, point, jacobians.K_user, jacobians.D_user, backend.sparse)
    if include_controllers:
        K, D, (error_D, error_K) = jacobians.K, jacobians.D, jacobians.errors
    else:
        K, D, (error_D, error_K) = jacobians.K - jacobians.K_open, jacobians.D - jacobians.D_open, jacobians.mechanics_errors
    with model.session(point, sparse=backend.sparse):
        G, forces, residual = backend.constraint_jacobian(), model.forces(), model.constraint_residual()
        gamma = curvature(model, point.coordinates, point.velocities, backend.constraint_jacobian)
        if massless:
            force_rate = _force_rate(model, point)
            accelerations, multipliers = consistent_accelerations(M, jacobians.D, jacobians.K, G, forces, force_rate, point.velocities, gamma)
        else:
            accelerations, multipliers = _checked_accelerations(M, G, forces, gamma, accelerations, multipliers)
        if G.shape[0]:
            K_constraints = backend.constraint_stiffness(multipliers)
            curved = changes_with_configuration(model, backend.constraint_jacobian)
        else:
            K_constraints, curved = (scipy.sparse.csr_array(K.shape) if backend.sparse else np.zeros_like(K)), False
        error_K += DIFFERENCE_ACCURACY * matrix_norm(K_constraints)
        if not _negligible(accelerations, M, K + K_constraints, info.length):
            inertia = backend.inertia_stiffness(accelerations)
            K = K + inertia
            error_K += DIFFERENCE_ACCURACY * matrix_norm(inertia)
    first_order = None
    if info.n_first_order:
        first_order = first_order_couplings(model, point)
        error_K += DIFFERENCE_ACCURACY * np.linalg.norm(first_order.forces_by_x)
    return Evaluation(point, M, D, K, K_constraints, G, forces, accelerations, multipliers, (error_D, error_K), curved, first_order, unseen, residual)


def changes_with_configuration(model, evaluate_matrix):
    """True if ``evaluate_matrix()`` (dense or sparse, at the current state) changes when every coordinate changes a little.

    One change of all coordinates at once tells a constant mass matrix (masses, ANCF
    elements, generic objects) or a constant constraint Jacobian (linear constraints)
    from one that depends on the configuration.
    """
    coordinates = model.coordinates()
    before = evaluate_matrix()
    model.set_coordinates(coordinates + probe_change(coordinates))
    after = evaluate_matrix()
    model.set_coordinates(coordinates)
    if scipy.sparse.issparse(before):
        return before.shape != after.shape or (before != after).nnz > 0
    return not np.array_equal(after, before)


# the size of a probe's random change of the coordinates, relative to max(1, max |q|)
_PROBE = 1e-3


def probe_change(x):
    """A random change of ``x`` of relative size :data:`_PROBE` (of max(1, max |x|)), the same for the same size."""
    scale = max(1.0, float(np.abs(x).max(initial=0.0)))
    return _PROBE * scale * random_generator().uniform(-1.0, 1.0, len(x))


def load_user_function_check(model, point, K_user, D_user, sparse=False):
    """How much of the load user functions' state dependence Exudyn's Jacobian misses.

    Compares the central difference of those loads' forces (all the system's
    forces with and without them) along a fixed random direction of the state
    with what their Jacobians ``K_user``, ``D_user`` (dense or sparse) predict.
    Returns the relative mismatch: 0 when Exudyn sees all of it, 1 when it sees none.
    """
    loads = model.info.feedback_loads
    n = model.info.n
    rng = random_generator()
    dq = rng.uniform(-1.0, 1.0, n) * max(1.0, float(np.abs(point.coordinates).max(initial=0.0)))
    dv = rng.uniform(-1.0, 1.0, n) * max(1.0, float(np.abs(point.velocities).max(initial=0.0)))
    step = 1e-6
    state = np.concatenate([point.coordinates, point.velocities])

    def forces(x):
        model.set_state(x[:n], x[n:], point.time)
        return model.forces()

    with model.session(point, sparse=sparse):
        total = directional(forces, state, step * np.concatenate([dq, dv])) / step
        size = np.abs(forces(state)).max(initial=0.0)
        with model.without_load_user_functions(loads):
            actual = total - directional(forces, state, step * np.concatenate([dq, dv])) / step
    # the central difference of all forces carries their round-off over the step: below that, nothing is seen
    noise = 1e3 * _EPS * size / step * np.sqrt(n)
    mismatch = np.linalg.norm(actual - (-(K_user @ dq + D_user @ dv)))
    return 0.0 if mismatch <= noise else float(mismatch / max(np.linalg.norm(actual), noise))


def first_order_couplings(model, point, relative_step=1e-6):
    """How the first-order (ODE1) coordinates x couple, by central differences of Exudyn's residuals.

    Exudyn's Jacobians of ODE1 right-hand sides are zeros (an empty stub in
    1.13), and no native item couples x to ODE2 coordinates, so these come
    from the forces f2 (ODE2) and the rates f1 (x' = f1) that Exudyn computes
    with the state changed.
    """
    n = model.info.n
    state = np.concatenate([point.coordinates, point.velocities, point.first_order])

    def residuals(x):
        model.set_state(x[:n], x[n : 2 * n], point.time)
        model.set_first_order(x[2 * n :])
        return np.concatenate([model.forces(), model.first_order_rates()])

    with model.session(point, first_order=True):
        rates = model.first_order_rates()
        derivatives = columns(residuals, state, range(len(state)), relative_steps(state, range(len(state)), relative_step))
    by_q, by_v, by_x = derivatives[:, :n], derivatives[:, n : 2 * n], derivatives[:, 2 * n :]
    return FirstOrder(np.array(point.first_order), rates, by_x[:n], by_q[n:], by_v[n:], by_x[n:])


def curvature(model, q, q_t, constraint_jacobian):
    """gamma = (d/dt C_q) q': the constraints' acceleration term along the motion (q, q') (central differences of C_q).

    ``constraint_jacobian``: a function giving C_q at the current configuration (dense or sparse).
    The model's current coordinates are left at q.
    """
    m = model.info.n_constraints
    q, q_t = np.asarray(q, dtype=float), np.asarray(q_t, dtype=float)
    rate = model.info.position_rate(q, q_t)
    size = np.abs(rate).max(initial=0.0)
    if size == 0 or not m:
        return np.zeros(m)

    def jacobian_times_velocity(s):
        model.set_coordinates(q + s[0] * rate)
        return constraint_jacobian() @ q_t

    step = _STEP * model.info.length / size
    value = columns(jacobian_times_velocity, np.zeros(1), [0], [step], CENTRAL_6)[:, 0]
    model.set_coordinates(q)
    return value


def massless_coordinates(M):
    """A mask of the coordinates without mass (zero row and column of M, dense or sparse): controller states, massless nodes."""
    magnitude = abs(M)
    return (np.asarray(magnitude.sum(axis=0)).ravel() == 0) & (np.asarray(magnitude.sum(axis=1)).ravel() == 0)


def _least_squares(system, rhs):
    """A least-squares solution of a dense or sparse linear system (the exact one where the sparse system is regular)."""
    if not scipy.sparse.issparse(system):
        return scipy.linalg.lstsq(system, rhs)[0]
    try:
        return scipy.sparse.linalg.splu(scipy.sparse.csc_array(system)).solve(rhs)
    except RuntimeError:  # SuperLU: "Factor is exactly singular"
        return scipy.sparse.linalg.lsqr(system, rhs, atol=1e-15, btol=1e-15, iter_lim=10 * system.shape[0])[0]


def _saddle_point(rows, constraint_rows, G):
    """[[rows, constraint_rows], [G, 0]], dense or sparse as ``rows``."""
    if scipy.sparse.issparse(rows):
        return scipy.sparse.block_array([[rows, constraint_rows], [G, None]], format="csc")
    m = G.shape[0]
    return np.block([[rows, constraint_rows], [G, np.zeros((m, m))]])


def static_step(evaluation, position_jacobian):
    """The Newton step dq toward the static equilibrium from an evaluation at rest (dense or sparse).

    [K_t G^T; G_q 0][dq; dlambda] = [f - G^T lambda; -C(q)] with K_t = K + K_constraints, the
    linearization's tangent, which Exudyn's static solver lacks (the preloaded constraints' stiffness:
    a pendulum's, at rest and off its hanging position), and G_q = dC/dq (``position_jacobian``; G
    itself is by the velocity coordinates, which differ at Lie-group nodes); solved in the
    least-squares sense, so that nothing moves along a direction that nothing holds (a free rotation).
    """
    e = evaluation
    rhs = np.concatenate([e.forces - e.G.T @ e.multipliers, -e.constraint_residual])
    return _least_squares(_saddle_point(e.K + e.K_constraints, e.G.T, position_jacobian), rhs)[: len(e.forces)]


def _checked_accelerations(M, G, forces, gamma, accelerations, multipliers):
    """Exudyn's accelerations and multipliers where they solve [M C^T; C 0][a; lambda] = [f; -gamma], else that system's
    least-squares solution.

    Exudyn's initial accelerations leave out part of gamma = (d/dt C_q) q' at
    some joints (a revolute joint in 2-D at speed: 2e-4 in the accelerations' Jacobian).
    """
    residuals = (M @ accelerations + G.T @ multipliers - forces, G @ accelerations + gamma)
    scales = (
        np.linalg.norm(forces) + np.linalg.norm(M @ accelerations) + np.linalg.norm(G.T @ multipliers),
        np.linalg.norm(G @ accelerations) + np.linalg.norm(gamma),
    )
    if all(np.linalg.norm(r) <= 1e-9 * max(scale, np.finfo(float).tiny) for r, scale in zip(residuals, scales)):
        return accelerations, multipliers
    solution = _least_squares(_saddle_point(M, G.T, G), np.concatenate([forces, -gamma]))
    return solution[: M.shape[0]], solution[M.shape[0] :]


def consistent_accelerations(M, D, K, G, forces, force_rate, velocities, gamma):
    """Accelerations and multipliers of a system with massless coordinates (M, D, K, G dense or sparse).

    The rows with mass are [M C^T; C 0][a; lambda] = [f; -gamma]; a massless
    row f_z(q, q', t) = 0 has no acceleration term, so it enters once
    differentiated in time, D_z a = df_z/dt - K_z q' (K = -df/dq, D = -df/dq').
    Solved in the least-squares sense: exact where that system is regular
    (controller states: D_zz = I), the smallest accelerations where it is not
    (a massless node between springs).
    """
    massless = massless_coordinates(M)
    rhs = np.array(forces, dtype=float)
    rhs[massless] = force_rate[massless] - (K @ velocities)[massless]
    if scipy.sparse.issparse(M):
        with_mass, without_mass = scipy.sparse.diags_array((~massless).astype(float)), scipy.sparse.diags_array(massless.astype(float))
        rows, constraint_rows = with_mass @ M + without_mass @ D, with_mass @ G.T
    else:
        rows, constraint_rows = M.copy(), G.T.copy()
        rows[massless], constraint_rows[massless] = D[massless], 0.0
    solution = _least_squares(_saddle_point(rows, constraint_rows, G), np.concatenate([rhs, -gamma]))
    return solution[: M.shape[0]], solution[M.shape[0] :]


def _force_rate(model, point):
    """df/dt at a fixed state (loads that are functions of time) by a one-sided second-order difference."""
    step = 1e-5 * max(1.0, abs(point.time))

    def forces(t):
        model.set_state(point.coordinates, point.velocities, t[0])
        return model.forces()

    rate = directional(forces, [point.time], [step], FORWARD_2) / step
    model.set_state(point.coordinates, point.velocities, point.time)
    return rate


def _negligible(accelerations, M, K, length):
    """True if the accelerations are round-off of the model's scale omega^2 L (omega^2 = ||K|| / ||M||)."""
    norm_M = matrix_norm(M)
    scale = matrix_norm(K) / norm_M * length if norm_M > 0 else 0.0
    return np.abs(accelerations).max(initial=0.0) <= 1e3 * _EPS * scale


def consistent_initial_state(model, point):
    """Velocities and accelerations of ``point`` consistent with its massless coordinates, or None without any.

    Exudyn's initial-acceleration solve fails on a singular mass matrix and
    uses zeros. Here the velocities of the massless coordinates are those
    their rows demand (a controller state's rate: x_c' = A x_c + B e), and
    the accelerations those of :func:`consistent_accelerations` (Exudyn's
    dense matrices).
    """
    with model.session(point):
        M = model.mass_matrix()
        massless = np.flatnonzero(massless_coordinates(M))
        if not massless.size:
            return None
        K, D = model.stiffness_and_damping()
        velocities = np.array(point.velocities, dtype=float)
        velocities[massless] += scipy.linalg.lstsq(D[np.ix_(massless, massless)], model.forces()[massless])[0]
        moving = dataclasses.replace(point, velocities=velocities)
        model.set_state(moving.coordinates, velocities, moving.time)
        G, forces = model.constraint_jacobian(), model.forces()
        gamma = curvature(model, moving.coordinates, velocities, model.constraint_jacobian)
        accelerations, _ = consistent_accelerations(M, D, K, G, forces, _force_rate(model, moving), velocities, gamma)
    return velocities, accelerations


def first_order_rates(model, point):
    """The rates x' = f1 of the first-order (ODE1) coordinates at ``point`` (None without any).

    Exudyn's implicit solver starts from the initial rates it is given (zero
    unless set), where the trapezoidal rule needs the consistent ones.
    """
    if not model.info.n_first_order:
        return None
    with model.session(point, first_order=True):
        return model.first_order_rates()

"""The operating point of a linearization: the state, its consistent accelerations, and whether it is an equilibrium."""

import copy
import warnings
from typing import NamedTuple

import numpy as np
import exudyn as exu
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..checks import real_number
from ..errors import ClosedLoopWarning, InputTypeError, ModelError, ParameterError
from .assembly import (
    CURRENT,
    INITIAL,
    ExudynModel,
    assemble,
    changes_with_configuration,
    first_order_couplings,
    quiet_console,
    constraint_stiffness,
    controller_matrices,
    extrapolated_jacobians,
    inertia_stiffness,
    initial_state,
    load_user_function_check,
    quiet_settings,
    saturation_loads,
    user_function_loads,
    without_load_user_functions,
)
from .charts import NodeCharts, curvature
from .sparse import DIFFERENCE_ACCURACY, ObjectTable, SparseAssembly
from .system import frozen_array

# relative size (of the force scale ||K|| L) of unbalanced forces and velocity terms that count as balanced
EQUILIBRIUM_TOLERANCE = 1e-10
# relative error of the central differences of reaction and inertia forces (step 1e-6: round-off / step)
_CENTRAL_DIFFERENCE_ACCURACY = 1e-9
# a load user function whose forces change with the state by more than this fraction beyond what
# Exudyn's Jacobian of it predicts reads coordinates Exudyn was not told of
_UNSEEN = 1e-3
_EPS = np.finfo(float).eps


class FirstOrder(NamedTuple):
    """The first-order (ODE1) coordinates x at a state, their rates f1 (x' = f1) and couplings (see first_order_couplings)."""

    coordinates: np.ndarray
    rates: np.ndarray
    forces_by_x: np.ndarray
    rates_by_q: np.ndarray
    rates_by_v: np.ndarray
    rates_by_x: np.ndarray


class State(NamedTuple):
    """An Exudyn system evaluated at one state: Exudyn's matrices, forces, consistent accelerations.

    ``K`` is -df/dq plus, where the accelerations are not negligible, d(M a)/dq;
    ``K_constraints`` the stiffness of the preloaded constraints (d(C_q^T lambda)/dq);
    ``errors`` estimates of the errors (2-norms) that numerical derivatives left in D and K;
    ``curved_constraints`` whether the constraint Jacobian changes with the configuration.
    The matrices are numpy arrays, or ``scipy.sparse`` ones from :func:`evaluate` with ``sparse=True``.
    """

    coordinates: np.ndarray
    velocities: np.ndarray
    time: float
    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    K_constraints: np.ndarray
    G: np.ndarray
    forces: np.ndarray
    accelerations: np.ndarray
    multipliers: np.ndarray
    errors: tuple
    curved_constraints: bool
    first_order: FirstOrder = None


def requested_state(mbs, at, static_settings=None, sparse=False):
    """(coordinates, velocities, time, first-order coordinates, State) of ``at``: "initial", "static" or
    (coordinates, velocities[, time]).

    The first-order (ODE1) coordinates are the initial ones, or follow the
    ODE2 coordinates in ``at``'s coordinates. The :class:`State` is the
    static search's evaluation at the equilibrium it found (``at="static"``),
    None otherwise.
    """
    state = mbs.systemData
    n, n_first = state.ODE2Size(), state.ODE1Size()
    first_order = np.array(state.GetODE1Coordinates(INITIAL)) if n_first else np.zeros(0)
    if isinstance(at, str):
        if at == "initial":
            return np.array(state.GetODE2Coordinates(INITIAL)), np.array(state.GetODE2Coordinates_t(INITIAL)), 0.0, first_order, None
        if at == "static":
            if n_first:
                raise ModelError(
                    "linearize: at='static' needs Exudyn's static solver, which does not solve first-order (ODE1) "
                    "coordinates: give the equilibrium as at=(coordinates, velocities[, time]), the ODE1 coordinates after the ODE2 ones"
                )
            equilibrium = static_equilibrium(mbs, static_settings, sparse)
            return equilibrium.coordinates, equilibrium.velocities, equilibrium.time, first_order, equilibrium
        raise ParameterError(f"linearize: at must be 'initial', 'static' or (coordinates, velocities[, time]), got {at!r}")
    try:
        coordinates, velocities, *rest = at
    except (TypeError, ValueError) as error:
        raise InputTypeError(f"linearize: at must be 'initial', 'static' or (coordinates, velocities[, time]), got {at!r}") from error
    time = real_number("linearize", "at time", rest[0]) if rest else 0.0
    if n_first and np.size(coordinates) == n + n_first:
        coordinates, first_order = np.asarray(coordinates, dtype=float)[:n], np.array(frozen_array("linearize", "at coordinates", coordinates, (n + n_first,)))[n:]
    return (
        np.array(frozen_array("linearize", "at coordinates", coordinates, (n,))),
        np.array(frozen_array("linearize", "at velocities", velocities, (n,))),
        time,
        first_order,
        None,
    )


def _exudyn_accelerations(mbs, time, sparse=False):
    """Accelerations and multipliers consistent with the initial state, by Exudyn's dynamic solver."""
    settings = quiet_settings(start_time=time, sparse=sparse)
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, settings)  # solves [M C^T; C 0][a; lambda] = [f; g] at the initial state
    try:
        return np.array(mbs.systemData.GetODE2Coordinates_tt()), np.array(mbs.systemData.GetAECoordinates())
    finally:
        solver.FinalizeSolver(mbs, settings)


def matrix_norm(A):
    """The Frobenius norm of a dense or sparse matrix."""
    return float(scipy.sparse.linalg.norm(A)) if scipy.sparse.issparse(A) else float(np.linalg.norm(A))


def _least_squares(system, rhs):
    """A least-squares solution of a dense or sparse linear system (the exact one where the sparse system is regular)."""
    if not scipy.sparse.issparse(system):
        return scipy.linalg.lstsq(system, rhs)[0]
    try:
        return scipy.sparse.linalg.splu(scipy.sparse.csc_array(system)).solve(rhs)
    except RuntimeError:  # SuperLU: "Factor is exactly singular"
        return scipy.sparse.linalg.lsqr(system, rhs, atol=1e-15, btol=1e-15, iter_lim=10 * system.shape[0])[0]


def _consistent_accelerations(model, charts, M, G, forces, accelerations, multipliers, constraint_jacobian=None):
    """Exudyn's accelerations and multipliers where they solve [M C^T; C 0][a; lambda] = [f; -gamma], else that system's
    least-squares solution.

    Exudyn returns zeros for a singular M, and its initial accelerations leave out
    part of gamma = (d/dt C_q) q' at some joints (a revolute joint in 2-D at speed:
    2e-4 in the accelerations' Jacobian). M, G dense or sparse (then ``constraint_jacobian``
    gives the sparse G at the current configuration).
    """
    gamma = curvature(model, charts, model.coordinates(), charts.v0, constraint_jacobian)
    residuals = (M @ accelerations + G.T @ multipliers - forces, G @ accelerations + gamma)
    scales = (
        np.linalg.norm(forces) + np.linalg.norm(M @ accelerations) + np.linalg.norm(G.T @ multipliers),
        np.linalg.norm(G @ accelerations) + np.linalg.norm(gamma),
    )
    if all(np.linalg.norm(r) <= 1e-9 * max(scale, np.finfo(float).tiny) for r, scale in zip(residuals, scales)):
        return accelerations, multipliers
    n, m = M.shape[0], G.shape[0]
    if scipy.sparse.issparse(M):
        system = scipy.sparse.block_array([[M, G.T], [G, None]], format="csc")
    else:
        system = np.block([[M, G.T], [G, np.zeros((m, m))]])
    solution = _least_squares(system, np.concatenate([forces, -gamma]))
    return solution[:n], solution[n:]


def massless_coordinates(M):
    """A mask of the coordinates without mass (zero row and column of M, dense or sparse): controller states, massless nodes."""
    magnitude = abs(M)
    return (np.asarray(magnitude.sum(axis=0)).ravel() == 0) & (np.asarray(magnitude.sum(axis=1)).ravel() == 0)


def _force_rate(model, coordinates, velocities, time):
    """df/dt at a fixed state (loads that are functions of time) by a one-sided second-order difference."""
    step = 1e-5 * max(1.0, abs(time))
    values = []
    for k in range(3):
        model.set_state(coordinates, velocities, time + k * step)
        values.append(model.forces())
    model.set_state(coordinates, velocities, time)
    return (-3.0 * values[0] + 4.0 * values[1] - values[2]) / (2.0 * step)


def consistent_accelerations(M, D, K, G, forces, force_rate, velocities, gamma):
    """Accelerations and multipliers of a system with massless coordinates (M, D, K, G dense or sparse).

    The rows with mass are [M C^T; C 0][a; lambda] = [f; -gamma]; a massless
    row f_z(q, q', t) = 0 has no acceleration term, so it enters once
    differentiated in time, D_z a = df_z/dt - K_z q' (K = -df/dq, D = -df/dq').
    Solved in the least-squares sense: exact where that system is regular
    (controller states: D_zz = I), the smallest accelerations where it is not
    (a massless node between springs).
    """
    n, m = M.shape[0], G.shape[0]
    massless = massless_coordinates(M)
    rhs = np.array(forces, dtype=float)
    rhs[massless] = force_rate[massless] - (K @ velocities)[massless]
    if scipy.sparse.issparse(M):
        with_mass, without_mass = scipy.sparse.diags_array((~massless).astype(float)), scipy.sparse.diags_array(massless.astype(float))
        rows, constraint_rows = with_mass @ M + without_mass @ D, with_mass @ G.T
        system = scipy.sparse.block_array([[rows, constraint_rows], [G, None]], format="csc")
    else:
        rows, constraint_rows = M.copy(), G.T.copy()
        rows[massless], constraint_rows[massless] = D[massless], 0.0
        system = np.block([[rows, constraint_rows], [G, np.zeros((m, m))]])
    solution = _least_squares(system, np.concatenate([rhs, -gamma]))
    return solution[:n], solution[n:]


def consistent_initial_state(mbs, time=0.0):
    """Initial velocities and accelerations of a system with massless coordinates, consistent with its initial state.

    Exudyn's initial-acceleration solve fails on a singular mass matrix and
    uses zeros. Here the velocities of the massless coordinates are those
    their rows demand (a controller state's rate: x_c' = A x_c + B e), and
    the accelerations those of :func:`consistent_accelerations`. Returns
    None for a system whose every coordinate has mass (Exudyn's solve works).
    """
    data = mbs.systemData
    coordinates, velocities = np.array(data.GetODE2Coordinates(INITIAL)), np.array(data.GetODE2Coordinates_t(INITIAL))
    with ExudynModel(mbs) as model:
        model.set_state(coordinates, velocities, time)
        M = model.mass_matrix()
        massless = np.flatnonzero(massless_coordinates(M))
        if not massless.size:
            return None
        K, D = model.stiffness_and_damping()
        velocities[massless] += scipy.linalg.lstsq(D[np.ix_(massless, massless)], model.forces()[massless])[0]
        model.set_state(coordinates, velocities, time)
        G, forces = model.constraint_jacobian(), model.forces()
        gamma = curvature(model, NodeCharts(mbs, coordinates, velocities), coordinates, velocities) if G.shape[0] else np.zeros(0)
        accelerations, _ = consistent_accelerations(M, D, K, G, forces, _force_rate(model, coordinates, velocities, time), velocities, gamma)
    return velocities, accelerations


def initial_first_order_rates(mbs, time=0.0):
    """The rates x' = f1 of the first-order (ODE1) coordinates at the system's initial state (None without any).

    Exudyn's implicit solver starts from the initial rates it is given (zero
    unless set), where the trapezoidal rule needs the consistent ones.
    """
    data = mbs.systemData
    if not data.ODE1Size():
        return None
    with ExudynModel(mbs, first_order=True) as model:
        model.set_state(data.GetODE2Coordinates(INITIAL), data.GetODE2Coordinates_t(INITIAL), time)
        return model.first_order_rates()


def _negligible(accelerations, M, K, length):
    """True if the accelerations are round-off of the model's scale omega^2 L (omega^2 = ||K|| / ||M||)."""
    norm_M = matrix_norm(M)
    scale = matrix_norm(K) / norm_M * length if norm_M > 0 else 0.0
    return np.abs(accelerations).max(initial=0.0) <= 1e3 * _EPS * scale


def _warn_unseen(mbs, loads, unseen, stacklevel):
    """Warn if the load user functions' forces change with the state by more than their Jacobian says."""
    if unseen > _UNSEEN:
        names = ", ".join(f"{i} ({mbs.GetLoad(i)['name']})" for i in loads)
        warnings.warn(
            f"linearize: the forces of load user function(s) {names} change with the state by "
            f"{unseen:.0%} more than Exudyn's Jacobian of them says: that part of their feedback is left "
            "out of the closed loop. Declare the coordinates a load reads after Assemble with "
            "mbs.systemData.AddODE2LoadDependencies(load, coordinates)",
            ClosedLoopWarning,
            stacklevel=stacklevel,
        )


def evaluate(mbs, coordinates, velocities, time, include_controllers=True, check_loads=True, sparse=False, charts=None):
    """The system's matrices, forces and consistent accelerations at one state (see :class:`State`).

    ``include_controllers=False`` leaves out exumodal's controllers and the
    state dependence of every load user function (the mechanics only); the
    accelerations are those of the whole system either way. ``check_loads``:
    warn (:class:`ClosedLoopWarning`) where a load user function's state
    dependence is not in Exudyn's Jacobian. ``sparse``: assemble sparse
    matrices from Exudyn's per-item quantities (:mod:`.sparse`). ``charts``:
    the :class:`NodeCharts` of this state, where the caller has them.
    """
    charts = NodeCharts(mbs, coordinates, velocities) if charts is None else charts
    if sparse:
        return _evaluate_sparse(mbs, coordinates, velocities, time, include_controllers, check_loads, charts)
    with ExudynModel(mbs) as model:
        model.set_state(coordinates, velocities, time)
        M = model.mass_matrix()  # M(q): the same in the evaluations below
        massless = massless_coordinates(M).any()
    if not massless:  # Exudyn's solve fails on a singular mass matrix (and says so on the console)
        with initial_state(mbs, coordinates, velocities), quiet_console(mbs.systemData.ODE1Size()):
            accelerations, multipliers = _exudyn_accelerations(mbs, time)
    # a controller's saturation is nonlinear: its load user functions are left out of the Jacobians (the unsaturated slope)
    saturation = saturation_loads(mbs)
    with without_load_user_functions(mbs, saturation):
        K, D, (error_K, error_D) = extrapolated_jacobians(mbs, coordinates, velocities, time)
        K_all, D_all = K, D
        loads = [load for load in user_function_loads(mbs) if load not in saturation]
        if loads:
            with without_load_user_functions(mbs, loads):
                K_passive, D_passive, passive_errors = extrapolated_jacobians(mbs, coordinates, velocities, time)
            unseen = include_controllers and check_loads and load_user_function_check(mbs, coordinates, velocities, time, K - K_passive, D - D_passive, loads)
            _warn_unseen(mbs, loads, unseen, stacklevel=4)
            if not include_controllers:
                K, D, (error_K, error_D) = K_passive, D_passive, passive_errors
    if not include_controllers:
        K_controllers, D_controllers = controller_matrices(mbs)
        K, D = K - K_controllers, D - D_controllers
    with ExudynModel(mbs) as model:
        model.set_state(coordinates, velocities, time)
        G, forces = model.constraint_jacobian(), model.forces()
        if massless:
            gamma = curvature(model, charts, coordinates, velocities) if G.shape[0] else np.zeros(0)
            force_rate = _force_rate(model, coordinates, velocities, time)
            accelerations, multipliers = consistent_accelerations(M, D_all, K_all, G, forces, force_rate, velocities, gamma)
        else:
            accelerations, multipliers = _consistent_accelerations(model, charts, M, G, forces, accelerations, multipliers)
        K_constraints = constraint_stiffness(model, multipliers, coordinates) if G.shape[0] else np.zeros_like(K)
        curved = bool(G.shape[0]) and changes_with_configuration(model, coordinates, model.constraint_jacobian)
        error_K += _CENTRAL_DIFFERENCE_ACCURACY * np.linalg.norm(K_constraints)
        if not _negligible(accelerations, M, K + K_constraints, charts.length):
            inertia = inertia_stiffness(model, coordinates, accelerations)
            K = K + inertia
            error_K += _CENTRAL_DIFFERENCE_ACCURACY * np.linalg.norm(inertia)
    first_order = None
    if mbs.systemData.ODE1Size():
        x = np.array(mbs.systemData.GetODE1Coordinates(INITIAL))
        first_order = FirstOrder(x, *first_order_couplings(mbs, coordinates, velocities, time))
        error_K += _CENTRAL_DIFFERENCE_ACCURACY * np.linalg.norm(first_order.forces_by_x)
    return State(coordinates, velocities, time, M, D, K, K_constraints, G, forces, accelerations, multipliers, (error_D, error_K), curved, first_order)


def with_first_order(M, D, K, G, first):
    """M, D, K, G of the ODE2 coordinates q and first-order ones x (x' = f1) together, x as massless rows.

    Linearized, x' - df1/dq q - df1/dq' q' - df1/dx x = 0 and the ODE2 rows
    gain -df2/dx x: M = diag(M, 0), D = [[D, 0], [-df1/dq', I]],
    K = [[K, -df2/dx], [-df1/dq, -df1/dx]]; the constraints do not act on x.
    """
    n1 = len(first.rates)
    zeros = np.zeros((M.shape[0], n1))
    return (
        np.block([[M, zeros], [zeros.T, np.zeros((n1, n1))]]),
        np.block([[D, zeros], [-first.rates_by_v, np.eye(n1)]]),
        np.block([[K, -first.forces_by_x], [-first.rates_by_q, -first.rates_by_x]]),
        np.hstack([G, np.zeros((G.shape[0], n1))]),
    )


def _evaluate_sparse(mbs, coordinates, velocities, time, include_controllers, check_loads, charts):
    """:func:`evaluate` with sparse matrices from Exudyn's per-item quantities (:class:`.sparse.SparseAssembly`).

    A load user function is differentiated by the coordinates and velocities
    its value changes with (found by evaluating it), declared or not; the
    check of :func:`evaluate` then confirms that its forces change as the
    Jacobian says.
    """
    with ExudynModel(mbs, sparse=True) as model:
        model.set_state(coordinates, velocities, time)
        table = ObjectTable(mbs)
        M = table.mass_matrix()  # M(q): the same in the evaluations below
    massless = massless_coordinates(M).any()
    if not massless:  # Exudyn's solve fails on a singular mass matrix (and says so on the console)
        with initial_state(mbs, coordinates, velocities):
            accelerations, multipliers = _exudyn_accelerations(mbs, time, sparse=True)
    saturation = saturation_loads(mbs)
    with ExudynModel(mbs, sparse=True) as model:
        model.set_state(coordinates, velocities, time)
        with without_load_user_functions(mbs, saturation):
            assembly = SparseAssembly(model, table)
            jacobians = assembly.stiffness_and_damping()
        K, D = (jacobians.K, jacobians.D) if include_controllers else (jacobians.K - jacobians.K_open, jacobians.D - jacobians.D_open)
        error_K, error_D = jacobians.errors
        G, forces = assembly.constraint_jacobian(), model.forces()
        if massless:
            gamma = curvature(model, charts, coordinates, velocities, assembly.constraint_jacobian) if G.shape[0] else np.zeros(0)
            force_rate = _force_rate(model, coordinates, velocities, time)
            accelerations, multipliers = consistent_accelerations(M, jacobians.D, jacobians.K, G, forces, force_rate, velocities, gamma)
        else:
            accelerations, multipliers = _consistent_accelerations(
                model, charts, M, G, forces, accelerations, multipliers, assembly.constraint_jacobian
            )
        K_constraints = assembly.constraint_stiffness(multipliers) if G.shape[0] else scipy.sparse.csr_array(K.shape)
        curved = bool(G.shape[0]) and changes_with_configuration(model, coordinates, assembly.constraint_jacobian)
        error_K += DIFFERENCE_ACCURACY * matrix_norm(K_constraints)
        if not _negligible(accelerations, M, K + K_constraints, charts.length):
            inertia = assembly.inertia_stiffness(accelerations)
            K = K + inertia
            error_K += DIFFERENCE_ACCURACY * matrix_norm(inertia)
    loads = [load for load in user_function_loads(mbs) if load not in saturation]
    if loads and include_controllers and check_loads:
        with without_load_user_functions(mbs, saturation):
            unseen = load_user_function_check(mbs, coordinates, velocities, time, jacobians.K_user, jacobians.D_user, loads, sparse=True)
        _warn_unseen(mbs, loads, unseen, stacklevel=5)
    return State(coordinates, velocities, time, M, D, K, K_constraints, G, forces, accelerations, multipliers, (error_D, error_K), curved)


def _free_part(G, vector):
    """||N^T vector|| for an orthonormal basis N of the null space of G: the part of ``vector`` the constraints cannot carry."""
    if not G.shape[0]:
        return float(np.linalg.norm(vector))
    if not scipy.sparse.issparse(G):
        return float(np.linalg.norm(scipy.linalg.null_space(G).T @ vector))
    carried = scipy.sparse.linalg.lsqr(G.T, vector, atol=1e-15, btol=1e-15, iter_lim=10 * G.shape[0])[0]
    return float(np.linalg.norm(vector - G.T @ carried))


def equilibrium_residuals(state, length):
    """(unbalanced force, velocity term) relative to the force scale ||K|| L of the motions the constraints allow.

    The unbalanced force is the part of f that the constraints cannot carry;
    the velocity term ||v|| max(||D||, sqrt(||M|| ||K||)) measures the forces
    the velocities make. Both are zero at an equilibrium. Norms of M, D, K are
    those in the null space of the constraints; of sparse matrices, the whole
    matrices' (an upper bound). First-order coordinates add their rates
    x' = f1 to the unbalanced force, relative to the rates that the
    coordinates' scales make.
    """
    matrices = (state.M, state.D, state.K + state.K_constraints)
    if scipy.sparse.issparse(state.M):
        norms = [matrix_norm(A) for A in matrices]
    else:
        basis = scipy.linalg.null_space(state.G) if state.G.shape[0] else np.eye(len(state.coordinates))
        norms = [np.linalg.norm(A) if A.size else 0.0 for A in (basis.T @ A @ basis for A in matrices)]
    scale = norms[2] * length
    unbalanced = _free_part(state.G, state.forces)
    velocity_term = np.linalg.norm(state.velocities) * max(norms[1], np.sqrt(norms[0] * norms[2]))
    relative = lambda value, scale: value / scale if scale > 0 else (0.0 if value == 0 else np.inf)  # noqa: E731
    unbalanced, velocity_term = relative(unbalanced, scale), relative(velocity_term, scale)
    first = state.first_order
    if first is not None:  # x' = f1 = 0, against the rates the coordinates' scales make
        scale_first = (np.linalg.norm(first.rates_by_q) * length + np.linalg.norm(first.rates_by_x) * np.linalg.norm(first.coordinates)
                       + np.linalg.norm(first.rates_by_v) * np.linalg.norm(state.velocities))
        unbalanced = max(unbalanced, relative(np.linalg.norm(first.rates), scale_first))
    return unbalanced, velocity_term


def is_equilibrium(residuals):
    """True if both of :func:`equilibrium_residuals` are below :data:`EQUILIBRIUM_TOLERANCE`."""
    return max(residuals) <= EQUILIBRIUM_TOLERANCE


def static_equilibrium(mbs, settings=None, sparse=False):
    """The static equilibrium under the model's loads, by Exudyn's static solver.

    Returns the :class:`State` there (``evaluate``'s, without its check of
    load user functions): its coordinates, and the time they are an
    equilibrium at, the end of Exudyn's load steps, ``loadStepStart +
    loadStepDuration`` (1 s with Exudyn's defaults), which matters for loads
    that are functions of time.
    A system already in equilibrium there (by its residual forces) is taken
    as it is: Exudyn's static solver needs a regular Jacobian, which a hanging
    pendulum does not have. Otherwise the solver is run (again from its result
    while the residual is above :data:`EQUILIBRIUM_TOLERANCE`, at most twice).
    """
    assemble(mbs)
    if settings is None:
        settings = quiet_settings(sparse=sparse)
        # a mass-proportional term in the Jacobian only (the equilibrium is unchanged) lets Newton
        # start where the stiffness is singular, e.g. a slack spring that stiffens laterally under load
        settings.staticSolver.stabilizerODE2term = 1.0
    elif isinstance(settings, exu.SimulationSettings):
        settings = copy.deepcopy(settings)
        settings.solution.file.write = False
        if sparse:
            settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    else:
        raise InputTypeError(f"linearize: static_settings must be an exudyn.SimulationSettings, got {type(settings).__name__}")
    time = settings.staticSolver.loadStepStart + settings.staticSolver.loadStepDuration
    n = mbs.systemData.ODE2Size()
    coordinates = np.array(mbs.systemData.GetODE2Coordinates(INITIAL))
    charts = NodeCharts(mbs, coordinates, np.zeros(n))  # at the initial coordinates; its length scale holds for all
    length = charts.length
    state = evaluate(mbs, coordinates, np.zeros(n), time, check_loads=False, sparse=sparse, charts=charts)
    residuals = equilibrium_residuals(state, length)
    if is_equilibrium(residuals):
        return state
    for _ in range(2):
        with initial_state(mbs, coordinates, np.zeros(n)):
            try:
                converged = mbs.SolveStatic(settings)
            except Exception as error:  # Exudyn raises its own types when the Newton iteration fails
                summary = " ".join(str(error).strip().split("\n\n")[0].split())
                raise ModelError(f"linearize: Exudyn's static solver found no equilibrium: {summary}") from error
            if not converged:
                raise ModelError(
                    "linearize: Exudyn's static solver found no equilibrium (Newton did not converge); "
                    "pass static_settings= (e.g. load steps, staticSolver.newton tolerances)"
                )
            coordinates = np.array(mbs.systemData.GetODE2Coordinates(CURRENT))
        state = evaluate(mbs, coordinates, np.zeros(n), time, check_loads=False, sparse=sparse)
        residuals = equilibrium_residuals(state, length)
        if is_equilibrium(residuals):
            return state
    raise ModelError(
        f"linearize: Exudyn's static solver stopped at a state whose unbalanced force is {residuals[0]:.1e} of the "
        f"force scale ||K|| L (an equilibrium has < {EQUILIBRIUM_TOLERANCE:g}); pass static_settings= with tighter "
        "staticSolver.newton tolerances"
    )

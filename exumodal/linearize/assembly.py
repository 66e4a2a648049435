"""Exudyn plumbing of the linearization: states, forces, Jacobians, mass and constraint matrices.

Everything here evaluates the Exudyn system at a given state through one
initialized static solver (``exu.MainSolverStatic``), whose ``Compute...``
functions work on the system's *current* configuration; :class:`ExudynModel`
sets that configuration and restores the system afterwards.
"""

from contextlib import contextmanager

import numpy as np
import scipy.sparse
import exudyn as exu

from ..controllers import controllers_of
from ..errors import ModelError
from .rotations import right_jacobian
from .system import CoordinateLabel

INITIAL = exu.ConfigurationType.Initial
CURRENT = exu.ConfigurationType.Current
REFERENCE = exu.ConfigurationType.Reference

# relative step of Exudyn's (forward-difference) numerical Jacobians of loads and of objects
# without analytic Jacobians; two steps, h and h/2, combined by Richardson extrapolation give
# O(h^2) + round-off / h: about 1e-10 relative, where Exudyn's default (1e-7, one step) gives 1e-7
_RICHARDSON_STEP = 1e-4


def coordinate_labels(mbs):
    """Return the :class:`CoordinateLabel` of every ODE2 coordinate of an assembled system.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        An assembled system.

    Returns
    -------
    tuple of CoordinateLabel
        One label per global ODE2 coordinate, in Exudyn's order.
    """
    labels = {}
    for node in range(mbs.systemData.NumberOfNodes()):
        for local, index in enumerate(mbs.systemData.GetNodeLTGODE2(node)):
            labels[int(index)] = CoordinateLabel(node, local)
    return tuple(labels[i] for i in range(len(labels)))


def global_index(mbs, node, coordinate):
    """Return the global ODE2 index of a node's local coordinate in an assembled system."""
    return int(mbs.systemData.GetNodeLTGODE2(node)[coordinate])


def quiet_settings(start_time=0.0, sparse=False):
    """Exudyn settings for solvers used only to evaluate the system: no output, no files, no sensors.

    ``sparse``: Exudyn's sparse linear solver, whose solvers allocate no n x n dense matrix (the
    dense one's dynamic solver took 9.6 GB at n = 20 000).
    """
    settings = exu.SimulationSettings()
    if sparse:
        settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    settings.staticSolver.verboseMode = 0
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.startTime = start_time
    settings.solution.file.write = False
    settings.solution.sensors.active = False
    return settings


def assemble(mbs, owner="linearize"):
    """Assemble ``mbs`` if it is not consistent, turning Exudyn's errors into :class:`ModelError`."""
    if mbs.systemIsConsistent:
        return
    try:
        mbs.Assemble()
    except Exception as error:  # Exudyn raises its own exception types for inconsistent systems
        raise ModelError(f"{owner}: the Exudyn system cannot be assembled: {error}") from error


@contextmanager
def quiet_console(active=True):
    """Exudyn's console output off for the block where ``active``, then as it was: its solvers warn at every start
    that first-order (ODE1) equations are untested, which exumodal's evaluations need not repeat."""
    saved = exu.config.printToConsole
    if active:
        exu.config.printToConsole = False
    try:
        yield
    finally:
        exu.config.printToConsole = saved


@contextmanager
def initial_first_order(mbs, coordinates):
    """Make ``coordinates`` the initial first-order (ODE1) coordinates for the block, then restore them."""
    state = mbs.systemData
    if not state.ODE1Size():
        yield
        return
    saved = np.array(state.GetODE1Coordinates(INITIAL))
    state.SetODE1Coordinates(np.asarray(coordinates, dtype=float), INITIAL)
    try:
        yield
    finally:
        state.SetODE1Coordinates(saved, INITIAL)


def first_order_labels(mbs):
    """The :class:`CoordinateLabel` of every first-order (ODE1) coordinate of an assembled system, in Exudyn's order."""
    labels = {}
    for node in range(mbs.systemData.NumberOfNodes()):
        for local, index in enumerate(mbs.systemData.GetNodeLTGODE1(node)):
            labels[int(index)] = CoordinateLabel(node, local)
    return tuple(labels[i] for i in range(len(labels)))


def first_order_couplings(mbs, coordinates, velocities, time, relative_step=1e-6):
    """How the first-order (ODE1) coordinates x couple, by central differences of Exudyn's residuals.

    Exudyn's Jacobians of ODE1 right-hand sides are zeros (an empty stub in
    1.13), and no native item couples x to ODE2 coordinates, so these come
    from the forces f2 (ODE2) and the rates f1 (x' = f1) that Exudyn computes
    with the state changed: returns f1 at the state, df2/dx, df1/dq,
    df1/dq' and df1/dx, at the initial first-order coordinates.
    """
    with ExudynModel(mbs, first_order=True) as model:
        first_order = np.array(mbs.systemData.GetODE1Coordinates(INITIAL))
        state = [np.asarray(coordinates, dtype=float), np.asarray(velocities, dtype=float), first_order]

        def evaluate(values):
            model.set_state(values[0], values[1], time)
            model.set_first_order(values[2])
            return model.forces(), model.first_order_rates()

        forces, rates = evaluate(state)
        derivatives = [[], [], []]  # per group perturbed: (df2, df1) columns
        for group, values in enumerate(state):
            for column in range(len(values)):
                step = relative_step * max(1.0, abs(values[column]))
                pair = []
                for sign in (1.0, -1.0):
                    perturbed = [v.copy() for v in state]
                    perturbed[group][column] += sign * step
                    pair.append(evaluate(perturbed))
                derivatives[group].append([(plus - minus) / (2.0 * step) for plus, minus in zip(*pair)])
        evaluate(state)
    columns = lambda group, part, rows: np.array([d[part] for d in derivatives[group]]).T.reshape(rows, -1)  # noqa: E731
    n2, n1 = len(forces), len(rates)
    return rates, columns(2, 0, n2), columns(0, 1, n1), columns(1, 1, n1), columns(2, 1, n1)


@contextmanager
def initial_state(mbs, coordinates, velocities):
    """Make (coordinates, velocities) the system's initial state for the block, then restore it."""
    state = mbs.systemData
    saved = np.array(state.GetODE2Coordinates(INITIAL)), np.array(state.GetODE2Coordinates_t(INITIAL))
    state.SetODE2Coordinates(coordinates, INITIAL)
    state.SetODE2Coordinates_t(velocities, INITIAL)
    try:
        yield
    finally:
        state.SetODE2Coordinates(saved[0], INITIAL)
        state.SetODE2Coordinates_t(saved[1], INITIAL)


def user_function_loads(mbs):
    """Numbers of the loads that have a load user function (Python or symbolic)."""
    return [i for i in range(mbs.systemData.NumberOfLoads()) if mbs.GetLoad(i).get("loadUserFunction", 0) != 0]


@contextmanager
def without_load_user_functions(mbs, loads):
    """Switch off the user functions of ``loads`` for the block (each then applies its constant ``load``)."""
    saved = {load: mbs.GetLoad(load)["loadUserFunction"]["function"] for load in loads}
    try:
        for load in loads:
            mbs.SetLoadParameter(load, "loadUserFunction", 0)
        yield
    finally:
        for load, function in saved.items():
            mbs.SetLoadParameter(load, "loadUserFunction", function)


class ExudynModel:
    """An assembled Exudyn system evaluated at chosen states, with its state restored on exit.

    Use as a context manager; ``set_state`` chooses the current configuration
    that the evaluations (forces, mass matrix, Jacobians, constraints) refer to.
    """

    def __init__(self, mbs, numerical_step=None, first_order=False, sparse=False):
        self.mbs = mbs
        self._settings = quiet_settings(sparse=sparse)
        if numerical_step is not None:
            self._settings.staticSolver.newton.numericalDifferentiation.relativeEpsilon = numerical_step
        # Exudyn's static solver cannot evaluate first-order right-hand sides; its implicit one can (started without
        # its initial-acceleration solve, which a singular mass matrix fails)
        self._settings.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
        self._solver = exu.MainSolverImplicitSecondOrder() if first_order else exu.MainSolverStatic()

    def __enter__(self):
        state = self.mbs.systemData
        self._saved = [
            (np.array(state.GetODE2Coordinates(config)), np.array(state.GetODE2Coordinates_t(config)))
            for config in (INITIAL, CURRENT)
        ]
        self._saved_time = state.GetTime(CURRENT)
        self._saved_multipliers = np.array(state.GetAECoordinates(CURRENT))
        self.n_first_order = state.ODE1Size()
        if self.n_first_order:  # evaluated at the initial first-order coordinates (see initial_first_order)
            self._saved_first_order = np.array(state.GetODE1Coordinates(CURRENT))
            state.SetODE1Coordinates(state.GetODE1Coordinates(INITIAL), CURRENT)
        with quiet_console(self.n_first_order):
            self._solver.InitializeSolver(self.mbs, self._settings)
        self.n = self._solver.GetODE2size()
        self.n_constraints = self._solver.GetAEsize()
        return self

    def __exit__(self, *exception):
        with quiet_console(self.n_first_order):
            self._solver.FinalizeSolver(self.mbs, self._settings)
        state = self.mbs.systemData
        for config, (coordinates, velocities) in zip((INITIAL, CURRENT), self._saved):
            state.SetODE2Coordinates(coordinates, config)
            state.SetODE2Coordinates_t(velocities, config)
        if self.n_first_order:
            state.SetODE1Coordinates(self._saved_first_order, CURRENT)
        state.SetTime(self._saved_time, CURRENT)
        state.SetAECoordinates(self._saved_multipliers, CURRENT)
        return False

    def set_first_order(self, coordinates):
        """Change only the current first-order (ODE1) coordinates."""
        self.mbs.systemData.SetODE1Coordinates(np.asarray(coordinates, dtype=float), CURRENT)

    def first_order_rates(self):
        """The right-hand side f1 of x' = f1(q, q', x, t) of the first-order coordinates (``first_order=True`` only)."""
        self._solver.ComputeODE1RHS(self.mbs)
        return self._solver.GetSystemResidual()[self.n : self.n + self.n_first_order].copy()

    def set_state(self, coordinates, velocities, time):
        """Make (coordinates, velocities, time) the current configuration."""
        state = self.mbs.systemData
        state.SetODE2Coordinates(np.asarray(coordinates, dtype=float), CURRENT)
        state.SetODE2Coordinates_t(np.asarray(velocities, dtype=float), CURRENT)
        state.SetTime(float(time), CURRENT)

    def set_coordinates(self, coordinates):
        """Change only the current coordinates."""
        self.mbs.systemData.SetODE2Coordinates(np.asarray(coordinates, dtype=float), CURRENT)

    def set_velocities(self, velocities):
        """Change only the current velocities."""
        self.mbs.systemData.SetODE2Coordinates_t(np.asarray(velocities, dtype=float), CURRENT)

    def coordinates(self):
        """The current coordinates."""
        return np.array(self.mbs.systemData.GetODE2Coordinates(CURRENT))

    def velocities(self):
        """The current velocities."""
        return np.array(self.mbs.systemData.GetODE2Coordinates_t(CURRENT))

    def mass_matrix(self):
        """M(q) at the current configuration (dense)."""
        self._solver.ComputeMassMatrix(self.mbs)
        return self._solver.GetSystemMassMatrix()[: self.n, : self.n].copy()

    def forces(self):
        """The right-hand side f(q, q', t) of M q'' = f - C^T lambda at the current configuration."""
        self._solver.ComputeODE2RHS(self.mbs)
        return self._solver.GetSystemResidual()[: self.n].copy()

    def _jacobian(self, factor_ode2, factor_ode2_t, loads_jacobian):
        self._solver.ComputeJacobianODE2RHS(
            self.mbs,
            scalarFactor_ODE2=factor_ode2,
            scalarFactor_ODE2_t=factor_ode2_t,
            scalarFactor_ODE1=0.0,
            computeLoadsJacobian=loads_jacobian,
        )
        return self._solver.GetSystemJacobian()[: self.n, : self.n].copy()

    def stiffness_and_damping(self):
        """K = -df/dq and D = -df/dq' at the current configuration, every load's state dependence included.

        At Exudyn's Lie-group nodes (``RigidBodyRotVecLG``) Exudyn's Jacobians mix conventions: the
        analytic Jacobians of objects are by body-frame rotation increments x, the numerical ones of
        loads by the rotation vector nu (checked on exudyn 1.13.6); the objects' part of those columns
        is turned into d/dnu = d/dx J_r(nu) here, so that all of K is by the node's coordinates.
        """
        K, D = (self._jacobian(*factors, loads_jacobian=2) for factors in ((-1.0, 0.0), (0.0, -1.0)))
        rotations = self._lie_group_rotations()
        if rotations:
            K_objects = self._jacobian(-1.0, 0.0, loads_jacobian=0)
            for columns, jacobian in rotations:
                K[:, columns] += K_objects[:, columns] @ (jacobian - np.eye(3))
        return K, D

    def _lie_group_rotations(self):
        """(rotation-vector columns, J_r(nu)) of every Lie-group node at the current configuration."""
        mbs = self.mbs
        total = np.array(mbs.systemData.GetODE2Coordinates(REFERENCE)) + self.coordinates()
        rotations = []
        for node in range(mbs.systemData.NumberOfNodes()):
            if mbs.GetNode(node)["nodeType"] == "RigidBodyRotVecLG":
                columns = np.array(mbs.systemData.GetNodeLTGODE2(node)[3:6], dtype=int)
                rotations.append((columns, right_jacobian(total[columns])))
        return rotations

    def constraint_jacobian(self):
        """C_q (m x n) of the algebraic equations at the current configuration."""
        if not self.n_constraints:
            return np.zeros((0, self.n))
        size = self.n + self.n_constraints
        self._solver.SetSystemJacobian(np.zeros((size, size)))  # ComputeJacobianAE adds to what is there
        self._solver.ComputeJacobianAE(self.mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0, velocityLevel=False)
        return self._solver.GetSystemJacobian()[self.n :, : self.n].copy()

    def constraint_residual(self):
        """The algebraic equations C(q) (position level) at the current configuration."""
        if not self.n_constraints:
            return np.zeros(0)
        self._solver.ComputeAlgebraicEquations(self.mbs, velocityLevel=False)
        return self._solver.GetSystemResidual()[self.n :].copy()


def extrapolated_jacobians(mbs, coordinates, velocities, time):
    """K, D of :meth:`ExudynModel.stiffness_and_damping` by Richardson extrapolation of two step sizes.

    Exudyn differentiates loads (and objects without analytic Jacobians) by
    forward differences, O(step); two steps h, h/2 give 2 J(h/2) - J(h) = J + O(h^2).
    The third value estimates the errors left (2-norms of K and D): J(h) - J(h/2) is the
    first-order error at h/2, the remainder is about that times the relative step (times 10).
    """
    results = []
    for step in (_RICHARDSON_STEP, _RICHARDSON_STEP / 2):
        with ExudynModel(mbs, numerical_step=step) as model:
            model.set_state(coordinates, velocities, time)
            results.append(model.stiffness_and_damping())
    (K1, D1), (K2, D2) = results
    errors = tuple(10.0 * _RICHARDSON_STEP * np.linalg.norm(a - b) for a, b in ((K1, K2), (D1, D2)))
    return 2.0 * K2 - K1, 2.0 * D2 - D1, errors


def controller_matrices(mbs):
    """K and D (n x n) that exumodal's controllers add: their objects' matrices at their coordinates."""
    n = mbs.systemData.ODE2Size()
    K, D = np.zeros((n, n)), np.zeros((n, n))
    for controller in controllers_of(mbs):
        item = mbs.GetObject(controller.feedback)
        ltg = np.array(mbs.systemData.GetObjectLTGODE2(int(controller.feedback)), dtype=int)
        np.add.at(K, (ltg[:, None], ltg[None, :]), np.asarray(item["stiffnessMatrix"].Convert2DenseMatrix()))
        np.add.at(D, (ltg[:, None], ltg[None, :]), np.asarray(item["dampingMatrix"].Convert2DenseMatrix()))
    return K, D


def saturation_loads(mbs):
    """The loads of exumodal's controllers' saturation: nonlinear, so left out of every Jacobian (the unsaturated slope)."""
    return [int(load) for controller in controllers_of(mbs) for load in controller.saturation_loads]


def controller_state_mask(mbs, labels):
    """Per coordinate of ``labels``, whether it is a state of one of exumodal's controllers."""
    nodes = {int(controller.states) for controller in controllers_of(mbs) if controller.states is not None}
    return np.array([label.node in nodes for label in labels], dtype=bool)


def constraint_objects(mbs, offers=None):
    """The objects with reaction forces (constraints); refuses velocity-level (non-holonomic) ones.

    ``offers``: per object, what ``mbs.ComputeItem`` offers for it (the item types' integer values), where known already.
    """
    reaction = int(exu.ComputeItemType.ReactionForces)
    if offers is None:
        offers = [frozenset(map(int, mbs.ComputeItem(exu.ObjectIndex(i)))) for i in range(mbs.systemData.NumberOfObjects())]
    constraints = [i for i, offered in enumerate(offers) if reaction in offered]
    for item in constraints:
        if mbs.GetObject(item).get("velocityLevel", False):
            raise ModelError(f"linearize: constraint object {item} is at velocity level (non-holonomic), which is not supported")
    return constraints


def central_differences(model, coordinates, columns, evaluate, relative_step=1e-6):
    """Derivatives of ``evaluate()`` (a vector at the model's current state) by the given coordinates.

    The current coordinates are set to ``coordinates`` +- a step in each column in turn, and
    restored; returns the derivatives as columns of a matrix.
    """
    derivatives = []
    try:
        for column in columns:
            step = relative_step * max(1.0, abs(coordinates[column]))
            values = []
            for sign in (1.0, -1.0):
                perturbed = coordinates.copy()
                perturbed[column] += sign * step
                model.set_coordinates(perturbed)
                values.append(np.asarray(evaluate()))
            derivatives.append((values[0] - values[1]) / (2.0 * step))
    finally:
        model.set_coordinates(coordinates)
    return np.array(derivatives).T.reshape(-1, len(columns))


def constraint_stiffness(model, multipliers, coordinates):
    """d(C_q^T lambda)/dq with lambda fixed: the stiffness of preloaded constraints.

    Exudyn's Jacobians leave this term out; without it a pendulum in Cartesian coordinates has no
    lateral stiffness (omega = 0 instead of sqrt(g / L)).
    """
    mbs = model.mbs
    n = len(coordinates)
    stiffness = np.zeros((n, n))
    mbs.systemData.SetAECoordinates(multipliers, CURRENT)
    for item in constraint_objects(mbs):
        # the reaction forces act on the item's coordinates, which may repeat a global one
        ltg = np.array(mbs.systemData.GetObjectLTGODE2(item), dtype=int)
        columns = np.unique(ltg)
        reaction = lambda: mbs.ComputeItem(exu.ObjectIndex(item), exu.ComputeItemType.ReactionForces)  # noqa: E731
        np.add.at(stiffness, (ltg[:, None], columns[None, :]), central_differences(model, coordinates, columns, reaction))
    return stiffness


def changes_with_configuration(model, coordinates, evaluate):
    """True if ``evaluate()`` (a dense or sparse matrix at the current state) changes when every coordinate changes a little.

    One change of all coordinates at once tells a constant mass matrix (masses, ANCF
    elements, generic objects) or a constant constraint Jacobian (linear constraints)
    from one that depends on the configuration.
    """
    before = evaluate()
    rng = np.random.default_rng(20261213)
    scale = max(1.0, float(np.abs(coordinates).max(initial=0.0)))
    model.set_coordinates(coordinates + 1e-3 * scale * rng.uniform(-1.0, 1.0, len(coordinates)))
    after = evaluate()
    model.set_coordinates(coordinates)
    if scipy.sparse.issparse(before):
        return before.shape != after.shape or (before != after).nnz > 0
    return not np.array_equal(after, before)


def inertia_stiffness(model, coordinates, accelerations):
    """d(M(q) a)/dq with the accelerations a fixed (zero where the mass matrix does not depend on q).

    Exudyn's Jacobians are those of the right-hand side; off an equilibrium (a != 0) the
    configuration dependence of the mass matrix adds this term to the stiffness.
    """
    n = len(coordinates)
    if not changes_with_configuration(model, coordinates, model.mass_matrix):
        return np.zeros((n, n))
    return central_differences(model, coordinates, range(n), lambda: model.mass_matrix() @ accelerations)


def load_user_function_check(mbs, coordinates, velocities, time, K_loads, D_loads, loads, sparse=False):
    """How much of the user-function loads' state dependence Exudyn's Jacobian misses.

    Compares the central difference of the loads' forces along a fixed
    direction of the state with what their Jacobians ``K_loads``, ``D_loads``
    (Exudyn's, with minus without those loads; dense or sparse) predict. Returns the relative
    mismatch: 0 when Exudyn sees all of it, 1 when it sees none.
    """
    rng = np.random.default_rng(20261213)
    n = len(coordinates)
    dq = rng.uniform(-1.0, 1.0, n) * max(1.0, float(np.abs(coordinates).max(initial=0.0)))
    dv = rng.uniform(-1.0, 1.0, n) * max(1.0, float(np.abs(velocities).max(initial=0.0)))
    step = 1e-6

    def change(model):
        values = []
        for sign in (1.0, -1.0):
            model.set_state(coordinates + sign * step * dq, velocities + sign * step * dv, time)
            values.append(model.forces())
        return (values[0] - values[1]) / (2.0 * step)

    with ExudynModel(mbs, sparse=sparse) as model:
        total = change(model)
        forces = np.abs(model.forces()).max(initial=0.0)
        with without_load_user_functions(mbs, loads):
            actual = total - change(model)
    # the central difference of all forces carries their round-off over the step: below that, nothing is seen
    noise = 1e3 * np.finfo(float).eps * forces / step * np.sqrt(n)
    mismatch = np.linalg.norm(actual - (-(K_loads @ dq + D_loads @ dv)))
    return 0.0 if mismatch <= noise else float(mismatch / max(np.linalg.norm(actual), noise))

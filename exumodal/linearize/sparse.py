"""Sparse assembly of a linearization from Exudyn's per-item quantities: no n x n dense array.

Exudyn's solvers export dense system matrices only (20 000 coordinates: 3.2 GB
per matrix). Here M, D, K, the constraint Jacobian G and the stiffnesses are
assembled as ``scipy.sparse`` matrices from each object's own matrices,
``mbs.ComputeItem(object, exu.ComputeItemType.X)`` in the object's coordinates,
mapped by ``GetObjectLTGODE2`` (rows of G by ``GetObjectLTGAE``):

- M from ``MassMatrix``;
- K, D from ``JacobianODE2``, ``JacobianODE2_t`` where Exudyn has them
  analytically (springs, beams, generic objects: exumodal's controllers among
  them); an object that offers only its ``ODE2LHS`` (a kinematic tree, an
  object with user functions) is differentiated here, as Exudyn's own system
  Jacobian differentiates it;
- G from ``ConstraintJacobian``, the stiffness of preloaded constraints
  d(C_q^T lambda)/dq from differences of ``ReactionForces``; an Euler-parameter
  node's own equation p^T p - 1 = 0 (a node's, which ``ComputeItem`` does not
  see) has the rows 2 p^T and the stiffness 2 lambda I;
- d(M(q) a)/dq from differences of ``MassMatrix @ a``, only for the objects
  whose mass matrix changes with the coordinates;
- loads, which are not items: by differences of their contribution
  f_loads = f + sum of the LHS of the objects they act on, in their rows, by
  their marker's coordinates and, for a load user function, by the
  coordinates and velocities its value changes with (found by evaluating it);
  a constant ``LoadCoordinate`` has none.

Differences are fourth-order central (relative step 1e-5) with many items at
once: items that share no coordinate are perturbed together (a greedy
colouring), so that the number of Exudyn state changes stays small, and an
item whose value does not change under one random change of the state is not
differentiated at all (a constant mass matrix, a point mass's zero LHS).
"""

from collections import defaultdict
from typing import NamedTuple

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import ModelError
from ..numerics import random_generator
from .differences import CENTRAL_4, directional
from .evaluation import DIFFERENCE_ACCURACY, Jacobians
from .model import ITEM

#: the item types whose absence the LHS's differences make up for
_DIFFERENTIATED = frozenset({int(ITEM.JacobianODE2), int(ITEM.JacobianODE2_t)})
# relative step of the fourth-order central differences: truncation (h / l)^4 for a nonlinearity on a
# length scale l, round-off eps / h: about 1e-11 for l >= 1e-2 (m or rad)
_STEP = 1e-5
# the random change of the state that tells a changing item from a constant one
_PROBE = 1e-3
#: local matrices up to this size are kept whole (cutting them costs more than scattering their zeros)
_CUT_ABOVE = 16
#: objects whose MassMatrix ``mbs.ComputeItem`` does not give in exudyn 1.13.6 ("MatrixContainer::GetInternalDenseMatrix
#: failed": Exudyn writes their constant mass matrices as sparse triplets), with their number of coordinates
_POINT_MASSES = {"MassPoint": 3, "MassPoint2D": 2, "RigidBody2D": 3}
#: objects whose ODE2LHS is zero in every state (a point mass's equations are M q'' = f; tests/test_linearize.py checks
#: it against Exudyn at random moving states): not probed, nor differentiated (a chain's masses were half its
#: ComputeItem calls)
_ZERO_LHS = frozenset({"Mass1D", "MassPoint", "MassPoint2D", "RotationalMass1D"})


class _Item(NamedTuple):
    """A vector-valued quantity of one object: its global rows (may repeat), the global coordinates it depends on, its
    value, the object's number."""

    rows: np.ndarray
    columns: np.ndarray
    value: object  # callable () -> numpy.ndarray of len(rows), at the current state
    number: int


class _Load(NamedTuple):
    number: int
    rows: np.ndarray
    user_function: bool


def _sparse(rows, columns, values, shape):
    """A csr_array from triplets (duplicates summed)."""
    rows, columns, values = (np.concatenate(parts) if parts else np.zeros(0) for parts in (rows, columns, values))
    return scipy.sparse.csr_array((values, (rows.astype(int), columns.astype(int))), shape=shape)


class _Group(NamedTuple):
    """The local matrices of objects of one type and size: their numbers (g), global coordinates (g x s), matrices
    (g x s x s)."""

    numbers: np.ndarray
    ltgs: np.ndarray
    matrices: np.ndarray

    def of(self, numbers):
        """The group's objects among ``numbers``."""
        keep = np.isin(self.numbers, list(numbers))
        return _Group(self.numbers[keep], self.ltgs[keep], self.matrices[keep])


def _coupled(group):
    """``group`` as groups of the coordinates each matrix couples (a row or column not all zero), one per object above
    ``_CUT_ABOVE`` coordinates."""
    if group.ltgs.shape[1] <= _CUT_ABOVE:
        return [group]
    cut = []
    for number, ltg, local in zip(*group):
        used = np.flatnonzero(local.any(axis=0) | local.any(axis=1))
        cut.append(_Group(np.array([number]), ltg[None, used], local[None][:, used[:, None], used]))
    return cut


def _colouring(column_sets):
    """Groups of item positions whose column sets are disjoint (greedy, in order)."""
    colours_at = defaultdict(set)
    groups = []
    for position, columns in enumerate(column_sets):
        taken = set().union(*(colours_at[c] for c in columns)) if len(columns) else set()
        colour = next(c for c in range(len(groups) + 1) if c not in taken)
        if colour == len(groups):
            groups.append([])
        groups[colour].append(position)
        for c in columns:
            colours_at[c].add(colour)
    return groups


class _State:
    """Get and set the model's current coordinates or velocities (``by``), restoring them at the end."""

    def __init__(self, model, by):
        self.model, self.by = model, by
        self.x0 = model.coordinates() if by == "coordinates" else model.velocities()

    def set(self, x):
        if self.by == "coordinates":
            self.model.set_coordinates(x)
        else:
            self.model.set_velocities(x)

    def steps(self, columns):
        return _STEP * np.maximum(1.0, np.abs(self.x0[columns]))

    def stencil(self, columns, steps, evaluate, center):
        """The derivative times the step along the perturbed ``columns`` (fourth-order central; see
        :func:`.differences.directional`), x0 restored afterwards."""
        direction = np.zeros(len(self.x0))
        direction[columns] = steps

        def at(x):
            self.set(x)
            return evaluate()

        try:
            return directional(at, self.x0, direction, CENTRAL_4, center)
        finally:
            self.set(self.x0)


def item_derivatives(model, items, by, shape):
    """d value / d (coordinates or velocities) of every item, assembled into one sparse matrix.

    Items that share no coordinate are differentiated together: their
    columns are perturbed at once and each item's value changes only with its own.
    """
    state = _State(model, by)
    rows, columns, values = [], [], []
    for group in _colouring([item.columns for item in items]):
        centers = {i: items[i].value() for i in group}
        for j in range(max(len(items[i].columns) for i in group)):
            members = [i for i in group if len(items[i].columns) > j]
            perturbed = np.array([items[i].columns[j] for i in members], dtype=int)
            steps = state.steps(perturbed)
            sizes = [len(items[i].rows) for i in members]
            evaluate = lambda: np.concatenate([items[i].value() for i in members])  # noqa: E731
            derivative = state.stencil(perturbed, steps, evaluate, np.concatenate([centers[i] for i in members]))
            derivative = derivative / np.repeat(steps, sizes)
            rows += [items[i].rows for i in members]
            columns.append(np.repeat(perturbed, sizes))
            values.append(derivative)
    return _sparse(rows, columns, values, shape)


def moving_connector_stiffness(model):
    """The stiffness Exudyn's analytic connector Jacobians leave out on moving Euler-parameter and Rxyz nodes.

    A connector's damping force c v_marker(q, q') changes with the rotation parameters through the marker
    velocity, and its force in a marker frame with that frame; ``JacobianODE2`` leaves these derivatives
    out (zero at rest, c Omega s at speed: 1e4 N/rad for c = 20 N s/m, Omega = 1000 rad/s, s = 0.5 m).
    For each object with an analytic ``JacobianODE2`` on such a node's rotation coordinates whose own
    coordinates move at the current state (exumodal's controllers, linear in q, aside), the central
    differences of its LHS by its coordinates replace that Jacobian.

    Returns
    -------
    correction : scipy.sparse.csr_array
        n x n: what to add to Exudyn's K (its differences minus its analytic Jacobians).
    error : float
        An estimate (2-norm) of the error the differences leave in it.
    """
    info, n = model.info, model.info.n
    moving = model.velocities() != 0.0
    if not (info.parameter_rotations.any() and moving.any()):
        return scipy.sparse.csr_array((n, n)), 0.0
    jacobian = int(ITEM.JacobianODE2)
    items, analytic = [], []
    for number, offered in enumerate(model.object_offers):
        ltg = model.object_coordinates(number)
        if jacobian not in offered or number in info.controller_objects or not (info.parameter_rotations[ltg].any() and moving[ltg].any()):
            continue
        try:
            local = model.compute_item(number, ITEM.JacobianODE2)
        except ValueError:  # not analytic here: every route differentiates its LHS already
            continue
        analytic.append((ltg, local))
        items.append(_Item(ltg, np.unique(ltg), lambda number=number: model.compute_item(number, ITEM.ODE2LHS), number))
    if not items:
        return scipy.sparse.csr_array((n, n)), 0.0
    differentiated = item_derivatives(model, items, "coordinates", (n, n))
    exudyn = _sparse([np.repeat(ltg, len(ltg)) for ltg, _ in analytic], [np.tile(ltg, len(ltg)) for ltg, _ in analytic], [local.ravel() for _, local in analytic], (n, n))
    return differentiated - exudyn, DIFFERENCE_ACCURACY * float(scipy.sparse.linalg.norm(differentiated))


def _changing(model, items, *by):
    """The items whose value changes under one random change of the coordinates or velocities (``by``: either or
    both at once), bitwise."""
    if not items:
        return []
    states = [_State(model, what) for what in by]
    before = [item.value() for item in items]
    rng = random_generator()
    try:
        for state in states:
            x0 = state.x0
            state.set(x0 + _PROBE * np.maximum(1.0, np.abs(x0)) * rng.uniform(-1.0, 1.0, len(x0)))
        after = [item.value() for item in items]
    finally:
        for state in states:
            state.set(state.x0)
    return [item for item, a, b in zip(items, before, after) if not np.array_equal(a, b)]


def _column_derivatives(state, pattern, evaluate, shape):
    """d evaluate / d x on a known pattern {column: rows}, columns coloured so that no two in a group share a row."""
    columns = sorted(pattern)
    rows_of = [np.array(sorted(pattern[c]), dtype=int) for c in columns]
    rows, cols, values = [], [], []
    center = evaluate()
    for group in _colouring(rows_of):
        perturbed = np.array([columns[i] for i in group], dtype=int)
        steps = state.steps(perturbed)
        derivative = state.stencil(perturbed, steps, evaluate, center)
        for k, i in enumerate(group):
            rows.append(rows_of[i])
            cols.append(np.full(len(rows_of[i]), perturbed[k]))
            values.append(derivative[rows_of[i]] / steps[k])
    return _sparse(rows, cols, values, shape)


class SparseBackend:
    """M, D, K, G and their stiffness terms as ``scipy.sparse`` matrices from each object's own quantities.

    Parameters
    ----------
    model : ExudynModel

    Notes
    -----
    The objects' coordinates and what ``mbs.ComputeItem`` offers for each are
    read once; the matrices are evaluated at the model's current state (in a
    session with Exudyn's sparse linear solver).
    """

    sparse = True

    def __init__(self, model):
        self.model = model
        self.n = model.info.n
        offers = model.object_offers
        self._objects = [(number, model.object_coordinates(number), offered) for number, offered in enumerate(offers)]
        self._loads = self._differentiated_loads()

    # --- objects ----------------------------------------------------------------------------------------

    def _offers(self, number, what):
        """Whether ``mbs.ComputeItem`` offers ``what`` for object ``number``."""
        return int(what) in self._objects[number][2]

    def _compute(self, number, what):
        """A function that returns the object's ``what`` at the current state."""
        if what == ITEM.MassMatrix and self.model.object_types[number] in _POINT_MASSES:
            return _point_mass(self.model.object(number), number)
        return lambda: self.model.compute_item(number, what)

    def _local_matrices(self, what):
        """:class:`_Group` of the objects with coordinates that offer ``what``, by object type and size, with their
        ``what`` matrices (:meth:`ExudynModel.compute_items`: one array per group).

        Each matrix of a large object is cut to the coordinates it couples (:func:`_coupled`): an object on one
        coordinate of a large node (a spring on one joint of a kinematic tree's ``NodeGenericODE2``) has the
        whole node's coordinates, and its n x n matrix would otherwise be scattered (and kept) whole.
        """
        key = int(what)
        groups = defaultdict(list)
        for number, ltg, offers in self._objects:
            if key in offers and len(ltg):
                groups[self.model.object_types[number], len(ltg)].append(number)
        matrices = []
        for (kind, size), numbers in groups.items():
            if what == ITEM.MassMatrix and kind in _POINT_MASSES:
                computed = numbers, np.array([self._compute(number, what)() for number in numbers])
            else:
                try:
                    computed = numbers, self.model.compute_items(numbers, what)
                except ValueError:
                    computed = self._analytic(numbers, what)
            numbers, local = computed
            if len(numbers):
                ltgs = np.array([self._objects[number][1] for number in numbers], dtype=int)
                matrices += _coupled(_Group(np.array(numbers), ltgs, local.reshape(len(numbers), size, size)))
        return matrices

    def _analytic(self, numbers, what):
        """The objects among ``numbers`` where ``what`` is analytic at this state and their ``what``; the others no longer
        offer it (a connector on a marker without its Jacobian's derivative, e.g. on a reduced flexible body's mesh
        nodes: its LHS is differentiated instead, as Exudyn's system Jacobian does)."""
        analytic, matrices = [], []
        for number in numbers:
            try:
                matrices.append(self.model.compute_item(number, what))
                analytic.append(number)
            except ValueError:
                if int(what) not in _DIFFERENTIATED:
                    raise
                number, ltg, offers = self._objects[number]
                self._objects[number] = (number, ltg, offers - {int(what)})
        return analytic, np.array(matrices, dtype=float)

    def _assembled(self, groups):
        """The sum of the matrices of :meth:`_local_matrices` (or of a selection of them), n x n."""
        rows, columns, values = [], [], []
        for group in groups:
            shape = group.matrices.shape
            rows.append(np.broadcast_to(group.ltgs[:, :, None], shape).ravel())
            columns.append(np.broadcast_to(group.ltgs[:, None, :], shape).ravel())
            values.append(group.matrices.ravel())
        return _sparse(rows, columns, values, (self.n, self.n))

    def _items(self, what, keep=lambda number, ltg, offers: True):
        """:class:`_Item` of ``what`` of every object that offers it, has coordinates and that ``keep(number, ltg, offers)`` accepts."""
        key = int(what)
        return [
            _Item(ltg, ltg if len(set(ltg.tolist())) == len(ltg) else np.unique(ltg), self._compute(number, what), number)
            for number, ltg, offers in self._objects
            if key in offers and len(ltg) and keep(number, ltg, offers)
        ]

    def _lhs_items(self, without=(), rows=None):
        """ODE2LHS items of the objects that lack any of the item types ``without`` and act on any of ``rows``, but those
        whose LHS is zero in every state (:data:`_ZERO_LHS`)."""
        without = frozenset(map(int, without))
        types = self.model.object_types
        return self._items(
            ITEM.ODE2LHS,
            lambda number, ltg, offers: types[number] not in _ZERO_LHS
            and (not without or not offers.issuperset(without))
            and (rows is None or np.isin(ltg, rows).any()),
        )

    # --- the backend's quantities -----------------------------------------------------------------------

    def mass_matrix(self):
        """M(q), n x n, at the current state."""
        return self._assembled(self._local_matrices(ITEM.MassMatrix))

    def constraint_jacobian(self):
        """C_q (m x n) of the algebraic equations at the current state."""
        model = self.model
        rows, columns, values = [], [], []
        for number in model.constraint_objects:
            ltg = self._objects[number][1]
            local = self._compute(number, ITEM.ConstraintJacobian)().reshape(-1, len(ltg))
            ae = model.object_equations(number)
            if local.shape[0] != len(ae):
                raise ModelError(f"{model.owner}: constraint object {number} has {len(ae)} algebraic equations but a Jacobian of {local.shape[0]} rows")
            rows.append(np.repeat(ae, len(ltg)))
            columns.append(np.tile(ltg, len(ae)))
            values.append(local.ravel())
        q = model.coordinates()
        for ae, ltg, reference in self.model.euler_parameter_nodes:
            rows.append(np.full(len(ltg), ae))
            columns.append(ltg)
            values.append(2.0 * (reference + q[ltg]))
        return _sparse(rows, columns, values, (model.info.n_constraints, self.n))

    def jacobians(self, point):
        """K = -df/dq, D = -df/dq' (objects, controllers, loads) of the closed loop at ``point`` and its open-loop parts
        (:class:`.evaluation.Jacobians`)."""
        with self.model.session(point, sparse=True):
            return self._jacobians()

    def _jacobians(self):
        shape = (self.n, self.n)
        controllers = self.model.info.controller_objects
        (K, K_controllers), (D, D_controllers) = (
            (self._assembled(local), self._assembled([group.of(controllers) for group in local]))
            for local in (self._local_matrices(what) for what in (ITEM.JacobianODE2, ITEM.JacobianODE2_t))
        )
        # objects without analytic Jacobians: their LHS differentiated here (Exudyn's own system Jacobian does that);
        # one probe of coordinates and velocities together first drops the constant ones (a point mass's zero LHS)
        pairs = ((ITEM.JacobianODE2, "coordinates"), (ITEM.JacobianODE2_t, "velocities"))
        lacking = _changing(self.model, self._lhs_items(without=[jacobian for jacobian, _ in pairs]), "coordinates", "velocities")
        K_lhs, D_lhs = (
            item_derivatives(self.model, _changing(self.model, [item for item in lacking if not self._offers(item.number, jacobian)], by), by, shape)
            for jacobian, by in pairs
        )
        user = [load for load in self._loads if load.user_function]
        with self.model.without_load_user_functions([load.number for load in user]):
            K_passive, D_passive = self._load_jacobians(self._loads, dependencies=False)
        K_loads, D_loads = self._load_jacobians(self._loads, dependencies=True) if user else (K_passive, D_passive)
        numerical_parts = (D_lhs + D_loads, K_lhs + K_loads)
        errors = tuple(DIFFERENCE_ACCURACY * scipy.sparse.linalg.norm(A) for A in numerical_parts)
        K_user, D_user = K_loads - K_passive, D_loads - D_passive
        moving, moving_error = moving_connector_stiffness(self.model)
        errors = (errors[0], errors[1] + moving_error)
        K, D = K + numerical_parts[1] + moving, D + numerical_parts[0]
        return Jacobians(K, D, K_controllers + K_user, D_controllers + D_user, K_user, D_user, errors, errors)

    def constraint_stiffness(self, multipliers):
        """d(C_q^T lambda)/dq with lambda fixed: the stiffness of preloaded constraints (Exudyn's Jacobians leave it out)."""
        multipliers = np.asarray(multipliers, dtype=float)
        self.model.set_multipliers(multipliers)
        reactions = self._items(ITEM.ReactionForces)
        nodes = self.model.euler_parameter_nodes
        ltgs = [ltg for _, ltg, _ in nodes]
        normalizations = _sparse(ltgs, ltgs, [np.full(len(ltg), 2.0 * multipliers[ae]) for ae, ltg, _ in nodes], (self.n, self.n))
        return item_derivatives(self.model, reactions, "coordinates", (self.n, self.n)) + normalizations

    def inertia_stiffness(self, accelerations):
        """d(M(q) a)/dq with the accelerations a fixed, for the objects whose mass matrix changes with q."""
        a = np.asarray(accelerations, dtype=float)
        items = self._items(ITEM.MassMatrix)
        moving = [item._replace(value=lambda item=item: item.value() @ a[item.rows]) for item in _changing(self.model, items, "coordinates")]
        return item_derivatives(self.model, moving, "coordinates", (self.n, self.n))

    # --- loads ------------------------------------------------------------------------------------------

    def _marker_coordinates(self, marker):
        """The global ODE2 coordinates a marker reads (its node's or body's; one for a node-coordinate marker)."""
        data = self.model.marker(marker)
        if "nodeNumber" in data:
            ltg = self.model.info.node_coordinates[int(data["nodeNumber"])]
            if data["markerType"] == "NodeCoordinate" and len(ltg):
                return ltg[[int(data["coordinate"])]]
            return ltg
        body = data.get("bodyNumber", data.get("objectNumber"))
        if body is None:
            raise ModelError(f"{self.model.owner}: load marker {marker} (Marker{data['markerType']}) has neither a node nor a body")
        return self._objects[int(body)][1]

    def _differentiated_loads(self):
        """The loads whose generalized force can change with the state: all but constant LoadCoordinates (a
        controller's saturation is one: its user function is left out of every Jacobian)."""
        user = set(self.model.info.feedback_loads)
        loads = []
        for number in range(self.model.n_loads):
            data = self.model.load(number)
            if data["loadType"] == "Coordinate" and number not in user:
                continue  # value times a constant coordinate direction
            rows = self._marker_coordinates(int(data["markerNumber"]))
            if len(rows):
                loads.append(_Load(number, rows, number in user))
        return loads

    def _load_contribution(self, objects):
        """f_loads in every row: f plus the LHS of the objects the loads act on (their other rows are not used)."""
        f = self.model.forces()
        for item in objects:
            np.add.at(f, item.rows, item.value())
        return f

    def _load_jacobians(self, loads, dependencies):
        """-d f_loads / dq and -d f_loads / dq' over each load's marker coordinates (and, with ``dependencies``,
        what its user function reads), by column-coloured differences of f_loads."""
        shape = (self.n, self.n)
        if not loads:
            return scipy.sparse.csr_array(shape), scipy.sparse.csr_array(shape)
        objects = self._lhs_items(rows=np.concatenate([load.rows for load in loads]))
        contribution = lambda: self._load_contribution(objects)  # noqa: E731
        results = []
        for by in ("coordinates", "velocities"):
            pattern = {}  # column -> rows whose loads depend on it
            for load in loads:
                columns = load.rows if by == "coordinates" else np.zeros(0, dtype=int)
                if dependencies and load.user_function:
                    columns = np.union1d(columns, self._read_by(load.number, by))
                for column in columns:
                    pattern.setdefault(int(column), set()).update(int(r) for r in load.rows)
            results.append(-_column_derivatives(_State(self.model, by), pattern, contribution, shape))
        return tuple(results)

    def _read_by(self, load, by):
        """The global coordinates (or velocities) whose change changes the load user function's value.

        Bisection of the candidates: a random change of a set of them changes the value (bitwise) if
        the function reads any of them; about 2 log2(n) evaluations per coordinate it reads.
        """
        state = _State(self.model, by)
        x0 = state.x0
        reference = self.model.load_values(load)
        rng = random_generator(load)
        change = _PROBE * np.maximum(1.0, np.abs(x0)) * rng.uniform(0.5, 1.0, len(x0)) * rng.choice([-1.0, 1.0], len(x0))

        def reads(candidates):
            x = x0.copy()
            x[candidates] += change[candidates]
            state.set(x)
            return not np.array_equal(self.model.load_values(load), reference)

        found, pending = [], [np.arange(len(x0))]
        try:
            while pending:
                candidates = pending.pop()
                if not len(candidates) or not reads(candidates):
                    continue
                if len(candidates) == 1:
                    found.append(int(candidates[0]))
                else:
                    half = len(candidates) // 2
                    pending += [candidates[:half], candidates[half:]]
        finally:
            state.set(x0)
        return np.array(sorted(found), dtype=int)


def _point_mass(data, number):
    """The constant mass matrix of a point mass or of a 2-D rigid body with its centre of mass at its node (``data``:
    the object's parameters)."""
    kind = data["objectType"]
    if kind == "RigidBody2D":
        if np.any(np.asarray(data.get("centerOfMass", (0.0, 0.0))) != 0.0):
            raise ModelError(
                f"linearize: object {number} (ObjectRigidBody2D) has its centre of mass off its node, whose mass matrix "
                "Exudyn 1.13 does not give per object; linearize it with sparse=False"
            )
        diagonal = [data["mass"], data["mass"], data["inertia"]]
    else:
        diagonal = [data["mass"]] * _POINT_MASSES[kind]
    matrix = np.diag(np.asarray(diagonal, dtype=float))
    return lambda: matrix

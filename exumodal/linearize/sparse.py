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

import exudyn as exu
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..controllers import controllers_of
from ..errors import ModelError
from .assembly import CURRENT, constraint_objects, user_function_loads, without_load_user_functions

_ITEM = exu.ComputeItemType
#: the item types whose absence the LHS's differences make up for
_DIFFERENTIATED = frozenset({int(_ITEM.JacobianODE2), int(_ITEM.JacobianODE2_t)})
# relative step of the fourth-order central differences: truncation (h / l)^4 for a nonlinearity on a
# length scale l, round-off eps / h: about 1e-11 for l >= 1e-2 (m or rad)
_STEP = 1e-5
_STENCIL = ((-2.0, 1.0 / 12.0), (-1.0, -8.0 / 12.0), (1.0, 8.0 / 12.0), (2.0, -1.0 / 12.0))
#: relative error of what the differences here add (truncation and round-off; 1e-11 .. 1e-12 was seen)
DIFFERENCE_ACCURACY = 1e-9
# the random change of the state that tells a changing item from a constant one (as the dense path's)
_PROBE = 1e-3
_SEED = 20261213


class _Item(NamedTuple):
    """A vector-valued quantity of one object: its global rows (may repeat), the global coordinates it depends on, its
    value, the object's number."""

    rows: np.ndarray
    columns: np.ndarray
    value: object  # callable () -> numpy.ndarray of len(rows), at the current state
    number: int


def _sparse(rows, columns, values, shape):
    """A csr_array from triplets (duplicates summed)."""
    rows, columns, values = (np.concatenate(parts) if parts else np.zeros(0) for parts in (rows, columns, values))
    return scipy.sparse.csr_array((values, (rows.astype(int), columns.astype(int))), shape=shape)


#: local matrices up to this size are kept whole (cutting them costs more than scattering their zeros)
_CUT_ABOVE = 16


def _coupled(number, ltg, local):
    """(number, the global coordinates the local matrix couples, the matrix in them), for matrices above ``_CUT_ABOVE``."""
    if len(ltg) <= _CUT_ABOVE:
        return number, ltg, local
    used = np.flatnonzero(local.any(axis=0) | local.any(axis=1))
    return number, ltg[used], local[np.ix_(used, used)]


def _euler_parameter_nodes(mbs):
    """(algebraic equation, global coordinates of the four Euler parameters, their reference values) of every
    ``RigidBodyEP`` node: its equation p^T p - 1 = 0 is the node's own, not an object's."""
    data = mbs.systemData
    nodes = []
    for number in range(data.NumberOfNodes()):
        node = mbs.GetNode(number)
        if node["nodeType"] == "RigidBodyEP":
            ltg = np.array(data.GetNodeLTGODE2(number), dtype=int)[3:]
            nodes.append((int(data.GetNodeLTGAE(number)[0]), ltg, np.array(node["referenceCoordinates"], dtype=float)[3:]))
    return nodes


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
        """sum_k w_k (evaluate(x0 + s_k steps e_columns) - center): the derivative times the step, per perturbed column.

        ``center`` is evaluate() at x0: what does not change then differences to exactly zero.
        """
        total = 0.0
        try:
            for offset, weight in _STENCIL:
                x = self.x0.copy()
                x[columns] += offset * steps
                self.set(x)
                total = total + weight * (evaluate() - center)
        finally:
            self.set(self.x0)
        return total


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


def _changing(model, items, *by):
    """The items whose value changes under one random change of the coordinates or velocities (``by``: either or
    both at once), bitwise."""
    if not items:
        return []
    states = [_State(model, what) for what in by]
    before = [item.value() for item in items]
    rng = np.random.default_rng(_SEED)
    try:
        for state in states:
            x0 = state.x0
            state.set(x0 + _PROBE * np.maximum(1.0, np.abs(x0)) * rng.uniform(-1.0, 1.0, len(x0)))
        after = [item.value() for item in items]
    finally:
        for state in states:
            state.set(state.x0)
    return [item for item, a, b in zip(items, before, after) if not np.array_equal(a, b)]


class ObjectTable:
    """The objects of an assembled system: their global ODE2 coordinates and what ``mbs.ComputeItem`` offers for each
    (as the item types' integer values: a set of those is tested 30 times faster than one of the enumeration's)."""

    def __init__(self, mbs):
        data = mbs.systemData
        self.mbs = mbs
        self.n = data.ODE2Size()
        self.objects = []
        for number in range(data.NumberOfObjects()):
            index = exu.ObjectIndex(number)
            self.objects.append((index, np.array(data.GetObjectLTGODE2(number), dtype=int), frozenset(map(int, mbs.ComputeItem(index)))))
        self.constraints = constraint_objects(mbs, [offers for _, _, offers in self.objects])
        self.euler_parameters = _euler_parameter_nodes(mbs)

    def mass_matrix(self):
        """M(q), n x n, at the current state."""
        return self.assembled(self.local_matrices(_ITEM.MassMatrix))

    def local_matrices(self, what):
        """(object number, global coordinates, ``what`` matrix in them) of every object with coordinates that offers ``what``.

        Each matrix is cut to the coordinates it couples (a row or column not all zero): an object on one
        coordinate of a large node (a spring on one joint of a kinematic tree's ``NodeGenericODE2``) has the
        whole node's coordinates, and its n x n matrix would otherwise be scattered (and kept) whole.
        """
        key = int(what)
        matrices = []
        for position, (index, ltg, offers) in enumerate(self.objects):
            if key not in offers or not len(ltg):
                continue
            try:
                matrices.append(_coupled(int(index), ltg, self.compute(index, what)()))
            except exu.ExudynValueError:
                # offered but not analytic here (a connector on a marker without its Jacobian's derivative, e.g. on
                # a reduced flexible body's mesh nodes): its LHS is differentiated instead, as Exudyn's system Jacobian does
                if key not in _DIFFERENTIATED:
                    raise
                self.objects[position] = (index, ltg, offers - {key})
        return matrices

    def assembled(self, local_matrices):
        """The sum of :meth:`local_matrices` (or a selection of them), n x n; same-sized ones are scattered at once."""
        by_size = defaultdict(list)
        for _, ltg, local in local_matrices:
            by_size[len(ltg)].append((ltg, local))
        rows, columns, values = [], [], []
        for size, group in by_size.items():
            ltgs = np.array([ltg for ltg, _ in group], dtype=int)
            shape = (len(group), size, size)
            rows.append(np.broadcast_to(ltgs[:, :, None], shape).ravel())
            columns.append(np.broadcast_to(ltgs[:, None, :], shape).ravel())
            values.append(np.array([local for _, local in group], dtype=float).reshape(shape).ravel())
        return _sparse(rows, columns, values, (self.n, self.n))

    def items(self, what, keep=lambda number, ltg, offers: True):
        """:class:`_Item` of ``what`` of every object that offers it, has coordinates and that ``keep(number, ltg, offers)`` accepts."""
        key = int(what)
        return [
            _Item(ltg, ltg if len(set(ltg.tolist())) == len(ltg) else np.unique(ltg), self.compute(index, what), int(index))
            for index, ltg, offers in self.objects
            if key in offers and len(ltg) and keep(int(index), ltg, offers)
        ]

    def compute(self, index, what):
        """A function that returns the object's ``what`` at the current state."""
        if what == _ITEM.MassMatrix and self.mbs.GetObject(int(index))["objectType"] in _POINT_MASSES:
            return _point_mass(self.mbs, int(index))
        return lambda: np.asarray(self.mbs.ComputeItem(index, what), dtype=float)

    def lhs_items(self, without=(), rows=None):
        """ODE2LHS items of the objects that lack any of the item types ``without`` and act on any of ``rows``."""
        without = frozenset(map(int, without))
        return self.items(
            _ITEM.ODE2LHS,
            lambda number, ltg, offers: (not without or not offers.issuperset(without)) and (rows is None or np.isin(ltg, rows).any()),
        )

    def offers(self, number, what):
        """Whether ``mbs.ComputeItem`` offers ``what`` for object ``number``."""
        return int(what) in self.objects[number][2]


#: objects whose MassMatrix ``mbs.ComputeItem`` does not give in exudyn 1.13.6 ("MatrixContainer::GetInternalDenseMatrix
#: failed": Exudyn writes their constant mass matrices as sparse triplets), with their number of coordinates
_POINT_MASSES = {"MassPoint": 3, "MassPoint2D": 2, "RigidBody2D": 3}


def _point_mass(mbs, number):
    """The constant mass matrix of a point mass or of a 2-D rigid body with its centre of mass at its node."""
    data = mbs.GetObject(number)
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


def marker_coordinates(mbs, marker):
    """The global ODE2 coordinates a marker reads (its node's or body's; one for a node-coordinate marker)."""
    data = mbs.GetMarker(marker)
    if "nodeNumber" in data:
        ltg = np.array(mbs.systemData.GetNodeLTGODE2(int(data["nodeNumber"])), dtype=int)
        if data["markerType"] == "NodeCoordinate" and len(ltg):
            return ltg[[int(data["coordinate"])]]
        return ltg
    body = data.get("bodyNumber", data.get("objectNumber"))
    if body is None:
        raise ModelError(f"linearize: load marker {marker} (Marker{data['markerType']}) has neither a node nor a body")
    return np.array(mbs.systemData.GetObjectLTGODE2(int(body)), dtype=int)


class _Load(NamedTuple):
    number: int
    rows: np.ndarray
    user_function: bool


class Jacobians(NamedTuple):
    """K = -df/dq and D = -df/dq' of the closed loop, with the parts the classical analysis leaves out.

    ``K_open``, ``D_open``: what exumodal's controllers and the state dependence
    of load user functions add (``K - K_open`` is the mechanics only);
    ``K_user``, ``D_user``: the load user functions' part of that alone, for
    the check that it is all there; ``errors``: estimates (2-norm bounds) of
    the errors the differences leave in K and D.
    """

    K: object
    D: object
    K_open: object
    D_open: object
    K_user: object
    D_user: object
    errors: tuple


class SparseAssembly:
    """M, D, K, G and their stiffness terms of an Exudyn system as sparse matrices, at the model's current state.

    Parameters
    ----------
    model : ExudynModel
        The system, entered and set to the operating point (sparse settings).
    table : ObjectTable
        Its objects.
    """

    def __init__(self, model, table):
        self.model, self.mbs = model, model.mbs
        self.table = table
        self.n = self.table.n
        self.controllers = frozenset(int(controller.feedback) for controller in controllers_of(self.mbs))
        self._loads = self._differentiated_loads()

    def constraint_jacobian(self):
        """C_q (m x n) of the algebraic equations."""
        m = self.model.n_constraints
        rows, columns, values = [], [], []
        for index, ltg, _ in (self.table.objects[i] for i in self.table.constraints):
            local = self.table.compute(index, _ITEM.ConstraintJacobian)().reshape(-1, len(ltg))
            ae = np.array(self.mbs.systemData.GetObjectLTGAE(int(index)), dtype=int)
            if local.shape[0] != len(ae):
                raise ModelError(f"linearize: constraint object {int(index)} has {len(ae)} algebraic equations but a Jacobian of {local.shape[0]} rows")
            rows.append(np.repeat(ae, len(ltg)))
            columns.append(np.tile(ltg, len(ae)))
            values.append(local.ravel())
        q = np.asarray(self.mbs.systemData.GetODE2Coordinates(CURRENT))
        for ae, ltg, reference in self.table.euler_parameters:
            rows.append(np.full(len(ltg), ae))
            columns.append(ltg)
            values.append(2.0 * (reference + q[ltg]))
        return _sparse(rows, columns, values, (m, self.n))

    def stiffness_and_damping(self):
        """K = -df/dq, D = -df/dq' (objects, controllers, loads) of the closed loop and its open-loop parts (:class:`Jacobians`)."""
        shape = (self.n, self.n)
        (K, K_controllers), (D, D_controllers) = (
            (self.table.assembled(local), self.table.assembled([entry for entry in local if entry[0] in self.controllers]))
            for local in (self.table.local_matrices(what) for what in (_ITEM.JacobianODE2, _ITEM.JacobianODE2_t))
        )
        # objects without analytic Jacobians: their LHS differentiated here (Exudyn's own system Jacobian does that);
        # one probe of coordinates and velocities together first drops the constant ones (a point mass's zero LHS)
        pairs = ((_ITEM.JacobianODE2, "coordinates"), (_ITEM.JacobianODE2_t, "velocities"))
        lacking = _changing(self.model, self.table.lhs_items(without=[jacobian for jacobian, _ in pairs]), "coordinates", "velocities")
        K_lhs, D_lhs = (
            item_derivatives(self.model, _changing(self.model, [item for item in lacking if not self.table.offers(item.number, jacobian)], by), by, shape)
            for jacobian, by in pairs
        )
        user = [load for load in self._loads if load.user_function]
        with without_load_user_functions(self.mbs, [load.number for load in user]):
            K_passive, D_passive = self._load_jacobians(self._loads, dependencies=False)
        K_loads, D_loads = self._load_jacobians(self._loads, dependencies=True) if user else (K_passive, D_passive)
        numerical_parts = (K_lhs + K_loads, D_lhs + D_loads)
        errors = tuple(DIFFERENCE_ACCURACY * scipy.sparse.linalg.norm(A) for A in numerical_parts)
        K_user, D_user = K_loads - K_passive, D_loads - D_passive
        return Jacobians(K + numerical_parts[0], D + numerical_parts[1], K_controllers + K_user, D_controllers + D_user, K_user, D_user, errors)

    def constraint_stiffness(self, multipliers):
        """d(C_q^T lambda)/dq with lambda fixed: the stiffness of preloaded constraints (Exudyn's Jacobians leave it out)."""
        multipliers = np.asarray(multipliers, dtype=float)
        self.mbs.systemData.SetAECoordinates(multipliers, CURRENT)
        items = self.table.items(_ITEM.ReactionForces)
        ltgs = [ltg for _, ltg, _ in self.table.euler_parameters]
        normalizations = _sparse(ltgs, ltgs, [np.full(len(ltg), 2.0 * multipliers[ae]) for ae, ltg, _ in self.table.euler_parameters], (self.n, self.n))
        return item_derivatives(self.model, items, "coordinates", (self.n, self.n)) + normalizations

    def inertia_stiffness(self, accelerations):
        """d(M(q) a)/dq with the accelerations a fixed, for the objects whose mass matrix changes with q."""
        a = np.asarray(accelerations, dtype=float)
        items = self.table.items(_ITEM.MassMatrix)
        moving = [item._replace(value=lambda item=item: item.value() @ a[item.rows]) for item in _changing(self.model, items, "coordinates")]
        return item_derivatives(self.model, moving, "coordinates", (self.n, self.n))

    # --- loads ------------------------------------------------------------------------------------------

    def _differentiated_loads(self):
        """The loads whose generalized force can change with the state: all but constant LoadCoordinates."""
        mbs = self.mbs
        user = set(user_function_loads(mbs))
        loads = []
        for number in range(mbs.systemData.NumberOfLoads()):
            data = mbs.GetLoad(number)
            if data["loadType"] == "Coordinate" and number not in user:
                continue  # value times a constant coordinate direction
            rows = marker_coordinates(mbs, int(data["markerNumber"]))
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
        objects = self.table.lhs_items(rows=np.concatenate([load.rows for load in loads]))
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
        value = lambda: np.atleast_1d(np.asarray(self.mbs.GetLoadValues(load), dtype=float))  # noqa: E731
        reference = value()
        rng = np.random.default_rng(_SEED + load)
        change = _PROBE * np.maximum(1.0, np.abs(x0)) * rng.uniform(0.5, 1.0, len(x0)) * rng.choice([-1.0, 1.0], len(x0))

        def reads(candidates):
            x = x0.copy()
            x[candidates] += change[candidates]
            state.set(x)
            return not np.array_equal(value(), reference)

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

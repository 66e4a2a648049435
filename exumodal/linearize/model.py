"""The one adapter between the linearization and Exudyn: every call into an Exudyn system goes through here.

:class:`ModelInfo` is what the linearization reads of a system once (sizes,
nodes and their types, index maps, labels, loads, exumodal's controllers);
:class:`ExudynModel` evaluates the system at chosen states through Exudyn's
solvers, whose ``Compute...`` functions work on the system's *current*
configuration: :meth:`ExudynModel.session` initializes one and restores the
system's state afterwards.
"""

import copy
import math
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property

import exudyn as exu
import numpy as np
import scipy.sparse

from ..controllers import controllers_of, saturated_controllers
from ..errors import InputTypeError, ModelError
from .rotations import LIE_GROUP_NODE_TYPES, ROTATION_NODE_TYPES, right_jacobian
from .system import CoordinateLabel

INITIAL = exu.ConfigurationType.Initial
CURRENT = exu.ConfigurationType.Current
REFERENCE = exu.ConfigurationType.Reference
#: the kinds of quantity ``mbs.ComputeItem`` gives per object
ITEM = exu.ComputeItemType

# what each ODE2 coordinate of a node type is (Exudyn's node types without "Node"), for coordinate names
_COORDINATE_KINDS = {
    "1D": ("x",),
    "Point": ("x", "y", "z"),
    "Point2D": ("x", "y"),
    "RigidBody2D": ("x", "y", "angle"),
    "RigidBodyEP": ("x", "y", "z", "ep0", "ep1", "ep2", "ep3"),
    "RigidBodyRxyz": ("x", "y", "z", "rot_x", "rot_y", "rot_z"),
    "RigidBodyRotVecLG": ("x", "y", "z", "rotv_x", "rotv_y", "rotv_z"),
    "RigidBodyRotVec": ("x", "y", "z", "rotv_x", "rotv_y", "rotv_z"),
    "Point2DSlope1": ("x", "y", "slope_x", "slope_y"),
    "Point3DSlope1": ("x", "y", "z", "slope_x", "slope_y", "slope_z"),
}


#: the coordinate kinds of _COORDINATE_KINDS that parameterize a rotation (radians; Euler parameters: unitless)
_ROTATION_KINDS = {"angle", "ep0", "ep1", "ep2", "ep3", "rot_x", "rot_y", "rot_z", "rotv_x", "rotv_y", "rotv_z"}


def rotation_coordinates(mbs):
    """Per global ODE2 coordinate of an assembled system, whether it parameterizes a rotation.

    Those of rigid-body nodes (angles, Euler parameters, rotation vectors)
    and of the revolute joints of kinematic trees; a plot keeps them apart
    from lengths.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        An assembled system.

    Returns
    -------
    tuple of bool
    """
    rotations = [_coordinate_kind(mbs, label) in _ROTATION_KINDS for label in coordinate_labels(mbs)]
    for number in range(mbs.systemData.NumberOfObjects()):
        item = mbs.GetObject(number)
        if item["objectType"] == "KinematicTree":
            for coordinate, joint in zip(mbs.systemData.GetObjectLTGODE2(number), item["jointTypes"]):
                rotations[coordinate] = "Revolute" in str(joint)
    return tuple(rotations)


def assemble(mbs, owner="linearize"):
    """Assemble ``mbs`` if it is not consistent, turning Exudyn's errors into :class:`ModelError`."""
    if not isinstance(mbs, exu.MainSystem):
        raise InputTypeError(f"{owner}: mbs must be an Exudyn system (exudyn.MainSystem, from SystemContainer().AddSystem()), got {type(mbs).__name__}")
    if mbs.systemIsConsistent:
        return
    try:
        mbs.Assemble()
    except Exception as error:  # Exudyn raises its own exception types for inconsistent systems
        raise ModelError(f"{owner}: the Exudyn system cannot be assembled: {error}") from error


def _labels(ltg_of, count):
    """The CoordinateLabel of each global index, in global order, from each node's local-to-global map."""
    labels = [None] * count
    for node, ltg in enumerate(ltg_of):
        for local, index in enumerate(np.asarray(ltg, dtype=int).tolist()):
            labels[index] = CoordinateLabel(node, local)
    return tuple(labels)


def _coordinate_kind(mbs, label):
    """What a coordinate is for its node's type (``x``, ``ep0``, ``angle``), or None where the type does not say."""
    kinds = _COORDINATE_KINDS.get(mbs.GetNode(label.node)["nodeType"], ())
    return kinds[label.coordinate] if label.coordinate < len(kinds) else None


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
    data = mbs.systemData
    return _labels((data.GetNodeLTGODE2(node) for node in range(data.NumberOfNodes())), data.ODE2Size())


def global_index(mbs, node, coordinate):
    """Return the global ODE2 index of a node's local coordinate in an assembled system."""
    return int(mbs.systemData.GetNodeLTGODE2(node)[coordinate])


def _own_name(item, kind, number):
    """The item's name unless it is Exudyn's default ``<kind><number>``."""
    name = item.get("name", "")
    return None if not name or name == f"{kind}{number}" else name


def coordinate_names(mbs):
    """Return a unique name per global ODE2 coordinate of an assembled system, in Exudyn's global order.

    A coordinate is named after a ``MarkerNodeCoordinate`` on it that has a
    name of its own (``azimuth``), else after its node and what the
    coordinate is for the node's type (``node1/x``, ``hub/angle``); Exudyn's
    default names (``marker3``) count as no name of one's own for markers.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system (assembled).

    Returns
    -------
    tuple of str
    """
    marker_names = {}
    for number in range(mbs.systemData.NumberOfMarkers()):
        marker = mbs.GetMarker(number)
        name = _own_name(marker, "marker", number)
        if marker["markerType"] == "NodeCoordinate" and name is not None:
            marker_names.setdefault((int(marker["nodeNumber"]), int(marker["coordinate"])), name)
    labels = coordinate_labels(mbs)
    names = []
    for label in labels:
        name = marker_names.get(tuple(label))
        if name is None:
            name = f"{mbs.GetNode(label.node)['name']}/{_coordinate_kind(mbs, label) or f'q{label.coordinate}'}"
        names.append(name)
    # the same name on two coordinates (two markers named alike): say which is which
    return tuple(f"{name} ({label})" if names.count(name) > 1 else name for name, label in zip(names, labels))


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


def _length_scale(mbs, node_types):
    """The model's size [m]: the largest distance of a node from the origin in the reference configuration (1 if all
    are there); ``node_types``: each node's type."""
    positions, without_position = [], set()
    for node, node_type in enumerate(node_types):
        if node_type in without_position:
            continue
        try:
            positions.append(mbs.GetNodeOutput(node, exu.OutputVariableType.Position, REFERENCE))
        except Exception:  # nodes without a position (generic, data, 1-D nodes) have no size: neither has their type
            without_position.add(node_type)
    size = max((math.hypot(*position) for position in positions), default=0.0)
    return size if size > 0 else 1.0


@dataclass(frozen=True)
class ModelInfo:
    """What the linearization reads of an assembled Exudyn system once.

    Attributes
    ----------
    n, n_first_order, n_constraints : int
        Numbers of ODE2 coordinates, first-order (ODE1) coordinates and algebraic equations.
    node_types : tuple of str
        Each node's Exudyn type (``"RigidBodyEP"``, ...).
    node_coordinates : tuple of numpy.ndarray
        Each node's global ODE2 indices.
    reference : numpy.ndarray
        The ODE2 reference coordinates.
    labels, first_order_labels : tuple of CoordinateLabel
        Every ODE2 and every ODE1 coordinate, in Exudyn's order.
    length : float
        The model's size [m] (:func:`_length_scale`): the scale of the equilibrium test and of the charts' steps.
    user_function_loads : tuple of int
        The loads with a load user function (Python or symbolic).
    controllers : tuple
        exumodal's controllers on the system (:func:`exumodal.controllers_of`).
    """

    n: int
    n_first_order: int
    n_constraints: int
    node_types: tuple
    node_coordinates: tuple
    reference: np.ndarray
    labels: tuple
    first_order_labels: tuple
    length: float
    user_function_loads: tuple
    controllers: tuple

    @classmethod
    def read(cls, mbs):
        """The information of an assembled system."""
        data = mbs.systemData
        nodes = range(data.NumberOfNodes())
        node_types = tuple(mbs.GetNode(node)["nodeType"] for node in nodes)
        node_coordinates = tuple(np.array(data.GetNodeLTGODE2(node), dtype=int) for node in nodes)
        return cls(
            n=data.ODE2Size(),
            n_first_order=data.ODE1Size(),
            n_constraints=data.AEsize(),
            node_types=node_types,
            node_coordinates=node_coordinates,
            reference=np.array(data.GetODE2Coordinates(REFERENCE)),
            labels=_labels(node_coordinates, data.ODE2Size()),
            first_order_labels=_labels((data.GetNodeLTGODE1(node) for node in nodes), data.ODE1Size()),
            length=_length_scale(mbs, node_types),
            user_function_loads=tuple(i for i in range(data.NumberOfLoads()) if mbs.GetLoad(i).get("loadUserFunction", 0) != 0),
            controllers=tuple(controllers_of(mbs)),
        )

    @cached_property
    def rotation_node_types(self):
        """The types of the 3-D rigid-body nodes with rotation parameters (``ROTATION_NODE_TYPES`` keys)."""
        return frozenset(self.node_types) & ROTATION_NODE_TYPES.keys()

    @cached_property
    def lie_group_rotations(self):
        """The global rotation coordinates (3 each) of every Lie-group rotation-vector node, whose velocity coordinates
        are angular velocities, not rates of its coordinates."""
        return tuple(ltg[3:6] for node_type, ltg in zip(self.node_types, self.node_coordinates) if node_type in LIE_GROUP_NODE_TYPES)

    @cached_property
    def rotation_coordinates(self):
        """(node type, global indices of its rotation coordinates) of every 3-D rigid-body node."""
        return tuple(
            (node_type, ltg[3 : 3 + ROTATION_NODE_TYPES[node_type]])
            for node_type, ltg in zip(self.node_types, self.node_coordinates)
            if node_type in ROTATION_NODE_TYPES
        )

    @cached_property
    def parameter_rotations(self):
        """A mask of the global rotation coordinates of the Euler-parameter and Rxyz nodes: rotation parameters whose
        velocity coordinates are their rates (Exudyn's analytic connector Jacobians on them leave out how the marker
        velocities change with them)."""
        mask = np.zeros(self.n, dtype=bool)
        for node_type, rotation in self.rotation_coordinates:
            mask[rotation] = node_type not in LIE_GROUP_NODE_TYPES
        return mask

    def by_coordinates(self, G, coordinates):
        """A constraint Jacobian by the velocity coordinates (Exudyn's) turned into one by the coordinates: at Lie-group
        nodes the velocity coordinates are omega = J_r(nu) nu', so dC/dnu = G J_r(nu); elsewhere they are the rates."""
        if not self.lie_group_rotations:
            return G
        G = G.tolil() if scipy.sparse.issparse(G) else np.array(G, dtype=float)
        for rows in self.lie_group_rotations:
            block = G[:, rows]
            G[:, rows] = (block.toarray() if scipy.sparse.issparse(block) else block) @ right_jacobian(self.reference[rows] + coordinates[rows])
        return G.tocsr() if scipy.sparse.issparse(G) else G

    def position_rate(self, coordinates, velocities):
        """dq/dt of the coordinates for velocity coordinates q' (they differ at Lie-group nodes: J_r(nu) nu' = omega)."""
        rate = np.array(velocities, dtype=float)
        for rows in self.lie_group_rotations:
            rate[rows] = np.linalg.solve(right_jacobian(self.reference[rows] + coordinates[rows]), rate[rows])
        return rate

    @cached_property
    def saturation_loads(self):
        """The loads of exumodal's controllers' saturation: nonlinear, so left out of every Jacobian (the unsaturated slope)."""
        return tuple(int(load) for controller in self.controllers for load in controller.saturation_loads)

    @cached_property
    def feedback_loads(self):
        """The load user functions that are not a controller's saturation: the state-dependent loads linearized."""
        return tuple(load for load in self.user_function_loads if load not in self.saturation_loads)

    @cached_property
    def controller_objects(self):
        """The object numbers of exumodal's controllers' feedback items."""
        return frozenset(int(controller.feedback) for controller in self.controllers)

    def controller_state_mask(self, labels):
        """Per coordinate of ``labels``, whether it is a state of one of exumodal's controllers."""
        nodes = {int(controller.states) for controller in self.controllers if controller.states is not None}
        return np.array([label.node in nodes for label in labels], dtype=bool)

    def block_fraction(self):
        """The nodes' coordinate counts squared, summed, over n^2: how much of the n x n matrices the nodes' blocks fill."""
        sizes = np.array([len(ltg) for ltg in self.node_coordinates], dtype=float)
        return float(np.sum(sizes**2)) / max(self.n, 1) ** 2


@contextmanager
def _quiet_console(active=True):
    """Exudyn's console output off for the block where ``active``, then as it was: its solvers warn at every start
    that first-order (ODE1) equations are untested, which exumodal's evaluations need not repeat."""
    saved = exu.config.printToConsole
    if active:
        exu.config.printToConsole = False
    try:
        yield
    finally:
        exu.config.printToConsole = saved


class ExudynModel:
    """An assembled Exudyn system, evaluated at chosen states: the only place the linearization calls Exudyn.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; assembled here if it is not.
    owner : str
        Who asks (the start of error messages).

    Notes
    -----
    The evaluations (forces, mass matrix, Jacobians, constraints, per-item
    quantities) need an initialized Exudyn solver: use them inside
    :meth:`session`, which restores the system's state when it ends.
    """

    def __init__(self, mbs, owner="linearize"):
        assemble(mbs, owner)
        self.mbs, self.owner = mbs, owner
        self.info = ModelInfo.read(mbs)
        self._solver = None

    # --- the state ------------------------------------------------------------------------------------

    def initial_state(self):
        """(coordinates, velocities, first-order coordinates) of the system's initial state."""
        data = self.mbs.systemData
        first_order = np.array(data.GetODE1Coordinates(INITIAL)) if self.info.n_first_order else np.zeros(0)
        return np.array(data.GetODE2Coordinates(INITIAL)), np.array(data.GetODE2Coordinates_t(INITIAL)), first_order

    def _saved(self):
        """Everything an evaluation changes: coordinates and velocities (initial and current), time, multipliers, ODE1."""
        data = self.mbs.systemData
        saved = {
            "ode2": [(np.array(data.GetODE2Coordinates(c)), np.array(data.GetODE2Coordinates_t(c))) for c in (INITIAL, CURRENT)],
            "time": data.GetTime(CURRENT),
            "multipliers": np.array(data.GetAECoordinates(CURRENT)),
        }
        if self.info.n_first_order:
            saved["ode1"] = [np.array(data.GetODE1Coordinates(c)) for c in (INITIAL, CURRENT)]
        return saved

    def _restore(self, saved):
        data = self.mbs.systemData
        for config, (coordinates, velocities) in zip((INITIAL, CURRENT), saved["ode2"]):
            data.SetODE2Coordinates(coordinates, config)
            data.SetODE2Coordinates_t(velocities, config)
        data.SetTime(saved["time"], CURRENT)
        data.SetAECoordinates(saved["multipliers"], CURRENT)
        for config, coordinates in zip((INITIAL, CURRENT), saved.get("ode1", ())):
            data.SetODE1Coordinates(coordinates, config)

    def _start_from(self, point, velocities=True):
        """Make ``point`` the initial state (its first-order coordinates also the current ones): where solvers start."""
        data = self.mbs.systemData
        data.SetODE2Coordinates(np.asarray(point.coordinates, dtype=float), INITIAL)
        data.SetODE2Coordinates_t(np.asarray(point.velocities if velocities else np.zeros(self.info.n), dtype=float), INITIAL)
        if self.info.n_first_order:
            for config in (INITIAL, CURRENT):
                data.SetODE1Coordinates(np.asarray(point.first_order, dtype=float), config)

    @contextmanager
    def session(self, point, *, numerical_step=None, first_order=False, sparse=False):
        """An initialized Exudyn solver with ``point`` the current state, the system's state restored afterwards.

        ``numerical_step``: the relative step of Exudyn's numerical Jacobians (of loads and of objects
        without analytic ones); ``first_order``: Exudyn's implicit solver, which can evaluate first-order
        right-hand sides (the static solver cannot); ``sparse``: Exudyn's sparse linear solver.
        """
        if self._solver is not None:
            raise RuntimeError("ExudynModel.session: one session at a time")
        settings = quiet_settings(sparse=sparse)
        if numerical_step is not None:
            settings.staticSolver.newton.numericalDifferentiation.relativeEpsilon = numerical_step
        # started without its initial-acceleration solve, which a singular mass matrix fails
        settings.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
        solver = exu.MainSolverImplicitSecondOrder() if first_order else exu.MainSolverStatic()
        saved = self._saved()
        quiet = bool(self.info.n_first_order)
        try:
            self._start_from(point)
            with _quiet_console(quiet):
                solver.InitializeSolver(self.mbs, settings)
            self._solver = solver
            self.set_state(point.coordinates, point.velocities, point.time)
            yield self
        finally:
            if self._solver is not None:
                with _quiet_console(quiet):
                    solver.FinalizeSolver(self.mbs, settings)
            self._solver = None
            self._restore(saved)

    def set_state(self, coordinates, velocities, time):
        """Make (coordinates, velocities, time) the current configuration."""
        data = self.mbs.systemData
        data.SetODE2Coordinates(np.asarray(coordinates, dtype=float), CURRENT)
        data.SetODE2Coordinates_t(np.asarray(velocities, dtype=float), CURRENT)
        data.SetTime(float(time), CURRENT)

    def set_coordinates(self, coordinates):
        """Change only the current coordinates."""
        self.mbs.systemData.SetODE2Coordinates(np.asarray(coordinates, dtype=float), CURRENT)

    def set_velocities(self, velocities):
        """Change only the current velocities."""
        self.mbs.systemData.SetODE2Coordinates_t(np.asarray(velocities, dtype=float), CURRENT)

    def set_first_order(self, coordinates):
        """Change only the current first-order (ODE1) coordinates."""
        self.mbs.systemData.SetODE1Coordinates(np.asarray(coordinates, dtype=float), CURRENT)

    def set_multipliers(self, multipliers):
        """Set the current Lagrange multipliers (what the reaction forces of constraints are computed with)."""
        self.mbs.systemData.SetAECoordinates(np.asarray(multipliers, dtype=float), CURRENT)

    def coordinates(self):
        """The current coordinates."""
        return np.array(self.mbs.systemData.GetODE2Coordinates(CURRENT))

    def velocities(self):
        """The current velocities."""
        return np.array(self.mbs.systemData.GetODE2Coordinates_t(CURRENT))

    # --- system quantities at the current state (inside a session) -------------------------------------

    def mass_matrix(self):
        """M(q), dense."""
        self._solver.ComputeMassMatrix(self.mbs)
        return self._solver.GetSystemMassMatrix()[: self.info.n, : self.info.n].copy()

    def forces(self):
        """The right-hand side f(q, q', t) of M q'' = f - C^T lambda."""
        self._solver.ComputeODE2RHS(self.mbs)
        return self._solver.GetSystemResidual()[: self.info.n].copy()

    def first_order_rates(self):
        """The right-hand side f1 of x' = f1(q, q', x, t) of the first-order coordinates (a ``first_order`` session)."""
        self._solver.ComputeODE1RHS(self.mbs)
        n = self.info.n
        return self._solver.GetSystemResidual()[n : n + self.info.n_first_order].copy()

    def _jacobian(self, factor_ode2, factor_ode2_t, loads_jacobian):
        self._solver.ComputeJacobianODE2RHS(
            self.mbs,
            scalarFactor_ODE2=factor_ode2,
            scalarFactor_ODE2_t=factor_ode2_t,
            scalarFactor_ODE1=0.0,
            computeLoadsJacobian=loads_jacobian,
        )
        n = self.info.n
        return self._solver.GetSystemJacobian()[:n, :n].copy()

    def stiffness_and_damping(self):
        """K = -df/dq and D = -df/dq' (dense), every load's state dependence included.

        At Exudyn's Lie-group nodes (``RigidBodyRotVecLG``) Exudyn's Jacobians mix conventions: the
        analytic Jacobians of objects are by body-frame rotation increments x, the numerical ones of
        loads by the rotation vector nu (checked on exudyn 1.13.6); the objects' part of those columns
        is turned into d/dnu = d/dx J_r(nu) here, so that all of K is by the node's coordinates.
        """
        K, D = (self._jacobian(*factors, loads_jacobian=2) for factors in ((-1.0, 0.0), (0.0, -1.0)))
        rotations = self.info.lie_group_rotations
        if rotations:
            K_objects = self._jacobian(-1.0, 0.0, loads_jacobian=0)
            total = self.info.reference + self.coordinates()
            for columns in rotations:
                K[:, columns] += K_objects[:, columns] @ (right_jacobian(total[columns]) - np.eye(3))
        return K, D


    def constraint_jacobian(self):
        """C_q (m x n, dense) of the algebraic equations."""
        n, m = self.info.n, self.info.n_constraints
        if not m:
            return np.zeros((0, n))
        self._solver.SetSystemJacobian(np.zeros((n + m, n + m)))  # ComputeJacobianAE adds to what is there
        self._solver.ComputeJacobianAE(self.mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0, velocityLevel=False)
        return self._solver.GetSystemJacobian()[n:, :n].copy()

    def constraint_residual(self):
        """The algebraic equations C(q) (position level)."""
        if not self.info.n_constraints:
            return np.zeros(0)
        self._solver.ComputeAlgebraicEquations(self.mbs, velocityLevel=False)
        return self._solver.GetSystemResidual()[self.info.n :].copy()

    # --- items -----------------------------------------------------------------------------------------

    @cached_property
    def object_types(self):
        """Per object, its type (``mbs.GetObject(i)["objectType"]``, e.g. ``"Mass1D"``)."""
        return tuple(self.mbs.GetObject(i)["objectType"] for i in range(self.mbs.systemData.NumberOfObjects()))

    @cached_property
    def object_offers(self):
        """Per object, what ``mbs.ComputeItem`` offers for it, as the item types' integer values (a set of those is
        tested 30 times faster than one of the enumeration's). Exudyn's offers are its object types' (an item offered
        but not analytic for one object raises when computed): asked once per type, which halves the time of reading
        them on a 100 000-object chain."""
        by_type = {}
        for number, kind in enumerate(self.object_types):
            if kind not in by_type:
                by_type[kind] = frozenset(map(int, self.mbs.ComputeItem(exu.ObjectIndex(number))))
        return tuple(by_type[kind] for kind in self.object_types)

    @cached_property
    def _object_coordinates(self):
        data = self.mbs.systemData
        return tuple(np.array(data.GetObjectLTGODE2(number), dtype=int) for number in range(data.NumberOfObjects()))

    @cached_property
    def constraint_objects(self):
        """The objects with reaction forces (constraints); refuses velocity-level (non-holonomic) ones."""
        reaction = int(ITEM.ReactionForces)
        constraints = tuple(i for i, offered in enumerate(self.object_offers) if reaction in offered)
        for item in constraints:
            if self.mbs.GetObject(item).get("velocityLevel", False):
                raise ModelError(f"{self.owner}: constraint object {item} is at velocity level (non-holonomic), which is not supported")
        return constraints

    @cached_property
    def euler_parameter_nodes(self):
        """(algebraic equation, global coordinates of the four Euler parameters, their reference values) of every
        ``RigidBodyEP`` node: its equation p^T p - 1 = 0 is the node's own (its rows of C_q are 2 p^T, its
        constraint stiffness 2 lambda I), which ``ComputeItem`` of the objects does not see."""
        info = self.info
        return tuple(
            (int(self.mbs.systemData.GetNodeLTGAE(number)[0]), ltg[3:], info.reference[ltg[3:]])
            for number, (node_type, ltg) in enumerate(zip(info.node_types, info.node_coordinates))
            if node_type == "RigidBodyEP"
        )

    @cached_property
    def rigid_body_inertias(self):
        """{node: (inertia tensor about the node, centre of mass)}, in the body frame, of each node that carries exactly
        one ``ObjectRigidBody`` (Exudyn stores its inertia about the node as [J_xx, J_yy, J_zz, J_yz, J_xz, J_xy])."""
        bodies = {}
        for number in range(self.mbs.systemData.NumberOfObjects()):
            data = self.mbs.GetObject(number)
            if data["objectType"] == "RigidBody":
                bodies.setdefault(int(data["nodeNumber"]), []).append(data)
        inertias = {}
        for node, found in bodies.items():
            if len(found) == 1:
                xx, yy, zz, yz, xz, xy = np.asarray(found[0]["inertia"], dtype=float)
                inertias[node] = (np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]), np.asarray(found[0]["centerOfMass"], dtype=float))
        return inertias

    def first_order_objects(self):
        """``"number (name)"`` of every object with first-order (ODE1) coordinates."""
        data = self.mbs.systemData
        return [f"{i} ({self.mbs.GetObject(i)['name']})" for i in range(data.NumberOfObjects()) if len(data.GetObjectLTGODE1(i))]

    def object_coordinates(self, number):
        """The object's global ODE2 coordinates (its local-to-global map; may repeat a global one), read once per model."""
        return self._object_coordinates[number]

    def object_equations(self, number):
        """The object's global algebraic equations."""
        return np.array(self.mbs.systemData.GetObjectLTGAE(number), dtype=int)

    def compute_item(self, number, what):
        """``mbs.ComputeItem`` of object ``number`` at the current state (``what`` an :data:`ITEM`), as a float array.

        Raises :class:`ValueError` where the item is offered but not analytic at this state.
        """
        try:
            return np.asarray(self.mbs.ComputeItem(exu.ObjectIndex(number), what), dtype=float)
        except exu.ExudynValueError as error:
            raise ValueError(str(error)) from error

    def compute_items(self, numbers, what):
        """``mbs.ComputeItem`` of each object of ``numbers`` (of one type and size) at the current state, as one float
        array (objects first). Raises :class:`ValueError` where the item is offered but not analytic for one of them."""
        compute, index = self.mbs.ComputeItem, exu.ObjectIndex
        try:
            return np.array([compute(index(number), what) for number in numbers], dtype=float)
        except exu.ExudynValueError as error:
            raise ValueError(str(error)) from error

    def object(self, number):
        """The object's parameters (a dict, as ``mbs.GetObject``)."""
        return self.mbs.GetObject(number)

    def load(self, number):
        """The load's parameters (a dict, as ``mbs.GetLoad``)."""
        return self.mbs.GetLoad(number)

    def marker(self, number):
        """The marker's parameters (a dict, as ``mbs.GetMarker``)."""
        return self.mbs.GetMarker(number)

    @property
    def n_loads(self):
        """The number of loads."""
        return self.mbs.systemData.NumberOfLoads()

    def load_values(self, number):
        """The load's current value (its user function's, where it has one), as a float array."""
        return np.atleast_1d(np.asarray(self.mbs.GetLoadValues(number), dtype=float))

    def controller_matrices(self):
        """(object number, global coordinates, stiffness matrix, damping matrix) of each of exumodal's controllers."""
        for controller in self.info.controllers:
            item = self.mbs.GetObject(controller.feedback)
            number = int(controller.feedback)
            yield (
                number,
                self.object_coordinates(number),
                np.asarray(item["stiffnessMatrix"].Convert2DenseMatrix()),
                np.asarray(item["dampingMatrix"].Convert2DenseMatrix()),
            )

    def saturated_controllers(self, point):
        """exumodal's controllers that saturate at ``point``."""
        return saturated_controllers(self.mbs, point.coordinates, point.velocities, point.time)

    @contextmanager
    def without_load_user_functions(self, loads):
        """Switch off the user functions of ``loads`` for the block (each then applies its constant ``load``); those
        already off stay so."""
        functions = {load: self.mbs.GetLoad(load)["loadUserFunction"] for load in loads}
        saved = {load: function["function"] for load, function in functions.items() if function != 0}
        try:
            for load in saved:
                self.mbs.SetLoadParameter(load, "loadUserFunction", 0)
            yield
        finally:
            for load, function in saved.items():
                self.mbs.SetLoadParameter(load, "loadUserFunction", function)

    # --- Exudyn's own solves ---------------------------------------------------------------------------

    def exudyn_accelerations(self, point, sparse=False):
        """Accelerations and multipliers consistent with ``point`` by Exudyn's dynamic solver (its initial solve of
        [M C^T; C 0][a; lambda] = [f; g]); the system's state is restored."""
        settings = quiet_settings(start_time=point.time, sparse=sparse)
        solver = exu.MainSolverImplicitSecondOrder()
        saved = self._saved()
        try:
            self._start_from(point)
            with _quiet_console(bool(self.info.n_first_order)):
                solver.InitializeSolver(self.mbs, settings)
                try:
                    return np.array(self.mbs.systemData.GetODE2Coordinates_tt()), np.array(self.mbs.systemData.GetAECoordinates())
                finally:
                    solver.FinalizeSolver(self.mbs, settings)
        finally:
            self._restore(saved)

    def static_settings(self, given=None, sparse=False):
        """Settings of Exudyn's static solver: a copy of ``given`` (an ``exudyn.SimulationSettings``) without files, or
        quiet defaults with a Jacobian-only stabilizer; ``sparse``: Exudyn's sparse linear solver."""
        if given is None:
            settings = quiet_settings(sparse=sparse)
            # a mass-proportional term in the Jacobian only (the equilibrium is unchanged) lets Newton
            # start where the stiffness is singular, e.g. a slack spring that stiffens laterally under load
            settings.staticSolver.stabilizerODE2term = 1.0
            return settings
        if not isinstance(given, exu.SimulationSettings):
            raise InputTypeError(f"{self.owner}: static_settings must be an exudyn.SimulationSettings, got {type(given).__name__}")
        settings = copy.deepcopy(given)
        settings.solution.file.write = False
        if sparse:
            settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        return settings

    def solve_static(self, settings, point):
        """The coordinates where Exudyn's static solver (``settings``) converges from ``point`` at rest; the system's
        state is restored. Raises :class:`ModelError` where it finds no equilibrium."""
        saved = self._saved()
        # exumodal's static search goes on where Exudyn's solver fails, and says why where all fails: Exudyn's
        # failure report on the console would be noise (unless the settings ask for the solver's output)
        console = exu.config.printToConsole
        exu.config.printToConsole = console and settings.staticSolver.verboseMode > 0
        try:
            self._start_from(point, velocities=False)
            try:
                converged = self.mbs.SolveStatic(settings)
            except Exception as error:  # Exudyn raises its own types when the Newton iteration fails
                summary = " ".join(str(error).strip().split("\n\n")[0].split())
                raise ModelError(f"{self.owner}: Exudyn's static solver found no equilibrium: {summary}") from error
            if not converged:
                raise ModelError(
                    f"{self.owner}: Exudyn's static solver found no equilibrium (Newton did not converge); "
                    "pass static_settings= (e.g. load steps, staticSolver.newton tolerances)"
                )
            return np.array(self.mbs.systemData.GetODE2Coordinates(CURRENT))
        finally:
            exu.config.printToConsole = console
            self._restore(saved)


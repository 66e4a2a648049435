"""Linearization of an Exudyn system, controllers and state-dependent loads included.

Exudyn's ``mbs.ComputeLinearizedSystem()`` returns the mechanics only: a load
whose value depends on the state (a feedback controller written as a load
user function) is left out. Here the Jacobians come from Exudyn's static
solver with ``computeLoadsJacobian=2``, which differentiates every load by
the coordinates of its marker and those declared with
``mbs.systemData.AddODE2LoadDependencies``, and exumodal's own controllers
are Exudyn objects, so they are in the Jacobian anyway.

Modules: :mod:`.system` (the value object), :mod:`.assembly` (Exudyn
plumbing), :mod:`.sparse` (sparse assembly from per-item quantities),
:mod:`.operating_point` (states, consistent accelerations, equilibria),
:mod:`.rotations` and :mod:`.charts` (independent coordinates: a dense route).
"""

import dataclasses
import warnings

import numpy as np

from ..controllers import saturated_controllers
from ..errors import ModelError, NonEquilibriumWarning, ParameterError, SaturationWarning
from .assembly import ExudynModel, assemble, controller_state_mask, coordinate_labels, first_order_labels, global_index, initial_first_order, user_function_loads
from .charts import NodeCharts, Partition, reduced_matrices, rotation_node_types
from .operating_point import EQUILIBRIUM_TOLERANCE, equilibrium_residuals, evaluate, is_equilibrium, matrix_norm, requested_state, with_first_order
from .rotations import LIE_GROUP_NODE_TYPES
from .system import CoordinateLabel, LinearizedSystem

#: ``linearize(sparse=None)`` assembles sparse matrices above this many coordinates (where the model's
#: coordinates are the linearization's): a dense solve of all modes of 500 coordinates takes seconds,
#: and the dense matrices' cost grows as n^2 in memory and n^3 in time
SPARSE_ABOVE = 500
#: ... unless its nodes' coordinate counts squared, summed, exceed this fraction of n^2: a node's coordinates are
#: one body's (a kinematic tree's joint angles, a reduced flexible body's modes), its mass matrix a dense block
#: (a radar mast of 300 elements, 602 joint angles on one node, took 11 s dense and 7 min sparse)
DENSE_NODES = 0.1


def relative_uncertainty(M, D, K, errors):
    """The error estimates (of D, K) relative to their matrices' scales (D's: max(||D||, sqrt(||M|| ||K||)))."""
    norm_M, norm_D, norm_K = (matrix_norm(A) for A in (M, D, K))
    scales = (max(norm_D, np.sqrt(norm_M * norm_K)), norm_K)
    return float(max((error / scale if scale > 0 else 0.0 for error, scale in zip(errors, scales)), default=0.0))


#: how a NonEquilibriumWarning at rest ends: the advice in linearize's terms (the command line says it in its own)
STATIC_ADVICE = "at='static' linearizes about the static equilibrium under the loads"

__all__ = ["DENSE_NODES", "SPARSE_ABOVE", "CoordinateLabel", "LinearizedSystem", "coordinate_labels", "global_index", "linearize"]


def _first_order_objects(mbs):
    """'number (name)' of every object with first-order (ODE1) coordinates."""
    data = mbs.systemData
    return [f"{i} ({mbs.GetObject(i)['name']})" for i in range(data.NumberOfObjects()) if len(data.GetObjectLTGODE1(i))]


def _dense_nodes(mbs):
    """Whether the nodes' coordinates form blocks that fill more than :data:`DENSE_NODES` of the n x n matrices."""
    data = mbs.systemData
    sizes = np.array([len(data.GetNodeLTGODE2(i)) for i in range(data.NumberOfNodes())], dtype=float)
    return float(np.sum(sizes**2)) > DENSE_NODES * data.ODE2Size() ** 2


def _sparse_route(mbs, sparse, independent, lie_group):
    """Whether to assemble sparse: ``sparse`` as asked (refused where the linearization needs independent
    coordinates, has Lie-group nodes (``lie_group``) or first-order items, dense routes), or by size and the nodes'
    blocks for ``None``."""
    first_order = bool(mbs.systemData.ODE1Size())
    if sparse is None:
        size = mbs.systemData.ODE2Size()
        return size > SPARSE_ABOVE and independent is None and not lie_group and not first_order and not _dense_nodes(mbs)
    if sparse and (independent is not None or lie_group):
        why = (
            "independent= was given" if independent is not None
            else "the model has Lie-group rotation nodes (RigidBodyRotVecLG), whose velocities are angular velocities, "
            "not rates of their coordinates, and which are linearized as body-frame increments"
        )
        raise ParameterError(
            f"linearize: sparse=True linearizes in the model's coordinates, but {why}: a dense route (sparse=False)"
        )
    if sparse and first_order:
        raise ModelError(
            f"linearize: sparse=True does not linearize first-order (ODE1) items (object {', '.join(_first_order_objects(mbs))}): "
            "linearize with sparse=False"
        )
    return bool(sparse)


def linearize(mbs, *, include_controllers=True, at="initial", independent=None, static_settings=None, sparse=None):
    """Linearize an Exudyn system about an operating point.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; it is assembled first if it is not.
    include_controllers : bool, optional
        True (default): the closed loop, with exumodal's controllers and the
        state dependence of every load (a load user function is
        differentiated by the coordinates of its marker and those declared
        with ``mbs.systemData.AddODE2LoadDependencies``). False: the classical
        mechanics-only analysis: exumodal's controllers and the state
        dependence of load user functions are left out, while passive loads
        (gravity, follower forces) keep their stiffness; the controllers'
        states are removed (their rows and columns).
    at : str or tuple, optional
        The operating point: ``"initial"`` (default) the system's initial
        state; ``"static"`` the static equilibrium under the model's loads
        (Exudyn's static solver; its time is the end of the solver's load
        steps, 1 s by default); or ``(coordinates, velocities)`` /
        ``(coordinates, velocities, time)`` in Exudyn's global ODE2 order.
    independent : sequence, optional
        Write the equations in these independent coordinates (coordinate
        partitioning): global ODE2 indices, :class:`CoordinateLabel` or their
        strings such as ``"node1/q2"``; a 3-D rigid body's coordinates are
        its body-frame increments ``"node3/tx"`` ... ``"node3/tz"`` (translation)
        and ``"node3/rx"`` ... ``"node3/rz"`` (rotation). Default:
        chosen by a pivoted factorization of the constraint Jacobian where the
        choice matters (see Notes).
    static_settings : exudyn.SimulationSettings, optional
        Settings of Exudyn's static solver for ``at="static"`` (copied), e.g.
        load steps or Newton tolerances. Default: Exudyn's defaults with a
        Jacobian-only stabilizer; the solver is run again from its result
        while the unbalanced force is above round-off of the model's scale.
        The sparse path runs it with Exudyn's sparse linear solver.
    sparse : bool, optional
        True: assemble M, D, K and the constraint Jacobian as
        ``scipy.sparse.csr_array`` from Exudyn's per-item quantities (no
        n x n dense array; see :mod:`exumodal.linearize.sparse`); False: from
        Exudyn's dense system matrices. Default None: sparse above
        :data:`SPARSE_ABOVE` (500) coordinates where the linearization is in
        the model's coordinates (no Lie-group rotation nodes, ``independent``
        not given, 3-D rigid bodies and nonlinear constraints only at an
        equilibrium; elsewhere dense after all), the model
        has no first-order (ODE1) items and its nodes are small (their
        coordinate counts squared, summed, at most :data:`DENSE_NODES` of
        n^2: a kinematic tree's joint angles on one node make its mass
        matrix dense), dense otherwise.

    Returns
    -------
    LinearizedSystem
        ``M``, ``D``, ``K`` with their coordinates (``labels``), the map of
        those to the model's coordinates (``to_model``), the operating point
        (``coordinates``, ``velocities``, ``accelerations``, ``time`` in the
        model's coordinates) and ``is_equilibrium``; in the model's
        coordinates with constraints also the constraint Jacobian and the
        Lagrange multipliers. ``K`` includes the stiffness of the preloaded
        constraints and, off an equilibrium, the derivative of M(q) q''.

    Raises
    ------
    ModelError
        If the system cannot be assembled, or has no static equilibrium for
        ``at="static"``; with first-order (ODE1) coordinates, for
        ``at="static"``, where independent coordinates are needed and for
        ``sparse=True``.
    ParameterError
        If ``independent`` names coordinates that do not exist or do not
        determine the others; if ``sparse=True`` where the linearization
        needs independent coordinates.

    Warns
    -----
    NonEquilibriumWarning
        If the operating point is not an equilibrium; the message gives the
        residual and the coordinates the frozen modes are written in.
    ClosedLoopWarning
        If a load user function's forces depend on the state in a way
        Exudyn's Jacobian does not see (undeclared dependencies).
    SaturationWarning
        If a controller saturates at the operating point: the linearization
        takes every controller's unsaturated slope (saturation is for
        transients only).

    Notes
    -----
    First-order (ODE1) coordinates x of the model's own items (an
    ``ObjectGenericODE1``, e.g. a hydraulic actuator coupled through user
    functions), x' = f1(q, q', x, t), follow the ODE2 coordinates as massless
    rows of the same problem: M = 0, D = I and -df1/dq', K = -df1/dx and
    -df1/dq, and -df2/dx in the ODE2 rows, all by central differences of
    Exudyn's residuals; their ``velocities`` are the rates f1 (0 at an
    equilibrium) and ``accelerations`` 0. ``at`` then takes the ODE1
    coordinates after the ODE2 ones (else the initial ones).

    At an equilibrium the modes do not depend on the coordinates: the
    equations are written in the model's coordinates, with the constraints
    in ``constraint_jacobian`` (Euler parameters with their node's equation
    p^T p - 1 = 0 among them; a model with Exudyn's Lie-group rotation-vector
    node, whose velocities are angular velocities, as away from it). Away
    from it the frozen modes do, and exumodal uses standard ones: the
    model's coordinates for a model without 3-D rigid bodies whose
    constraints, if any, are linear (their null space is then exact);
    otherwise independent coordinates with every 3-D rigid body in
    increments of its body frame moving with the operating point. The
    system's state is restored afterwards.

    The sparse path differs from the dense one in two documented ways: a
    load user function is differentiated by every coordinate and velocity
    its value changes with (found by evaluating it), where Exudyn's dense
    Jacobian sees only its marker's and the declared ones; and the force
    scale of the equilibrium test uses the norms of the whole matrices, not
    of their restriction to the constraints' null space.
    """
    assemble(mbs)
    rotations = rotation_node_types(mbs)
    lie_group = bool(rotations & LIE_GROUP_NODE_TYPES)
    use_sparse = _sparse_route(mbs, sparse, independent, lie_group)
    coordinates, velocities, time, first_order, static_state = requested_state(mbs, at, static_settings, use_sparse)
    charts = NodeCharts(mbs, coordinates, velocities)
    # the static search's last evaluation is this one, but for its controllers (always in) and its check of load
    # user functions (left out there)
    if static_state is not None and include_controllers and not user_function_loads(mbs):
        state = static_state
    else:
        with initial_first_order(mbs, first_order):
            state = evaluate(mbs, coordinates, velocities, time, include_controllers, sparse=use_sparse, charts=charts)
    labels = coordinate_labels(mbs)
    residuals = equilibrium_residuals(state, charts.length)
    equilibrium = is_equilibrium(residuals)
    if use_sparse and (state.curved_constraints or rotations) and not equilibrium:
        if sparse:
            what = "3-D rigid bodies is linearized in their body-frame increments" if rotations else "nonlinear constraints is linearized in independent coordinates"
            raise ParameterError(
                f"linearize: sparse=True linearizes in the model's coordinates, but off an equilibrium a model with {what}, "
                "a dense route: linearize at an equilibrium (at='static') or with sparse=False"
            )
        use_sparse = False
        state = evaluate(mbs, coordinates, velocities, time, include_controllers, charts=charts)
    common = dict(
        coordinates=coordinates,
        velocities=velocities,
        accelerations=state.accelerations,
        time=time,
        multipliers=state.multipliers,
        is_equilibrium=equilibrium,
    )

    # with linear constraints (a constant Jacobian) the null space is exact away from equilibria too
    # at an equilibrium the model's coordinates serve 3-D rigid bodies too, but for a Lie-group node's
    model_coordinates = independent is None and (not rotations or (equilibrium and not lie_group)) and (equilibrium or not state.curved_constraints)
    if state.first_order is not None:
        if not model_coordinates:
            raise ModelError(
                "linearize: first-order (ODE1) coordinates are linearized in the model's coordinates only: not with "
                "independent=, 3-D rigid bodies, or constraints away from an equilibrium"
            )
        M, D, K, G = with_first_order(state.M, state.D, state.K + state.K_constraints, state.G, state.first_order)
        labels = labels + first_order_labels(mbs)
        common.update(
            coordinates=np.concatenate([coordinates, state.first_order.coordinates]),
            velocities=np.concatenate([velocities, state.first_order.rates]),
            accelerations=np.concatenate([state.accelerations, np.zeros(len(first_order))]),
        )
        lin = LinearizedSystem(M=M, D=D, K=K, labels=labels, constraint_jacobian=G, uncertainty=relative_uncertainty(M, D, K, state.errors), **common)
        written_in = "the model's coordinates"
    elif model_coordinates:
        lin = LinearizedSystem(
            M=state.M,
            D=state.D,
            K=state.K + state.K_constraints,
            labels=labels,
            constraint_jacobian=state.G,
            uncertainty=relative_uncertainty(state.M, state.D, state.K + state.K_constraints, state.errors),
            **common,
        )
        written_in = "the model's coordinates"
    else:
        with ExudynModel(mbs) as model:
            model.set_state(coordinates, velocities, time)
            partition = Partition(model, charts, independent)
            rates = [rate[partition.independent] for rate in charts.operating_rates(state.accelerations)]
            residual = state.M @ state.accelerations - state.forces
            M, D, K, to_model, errors = reduced_matrices(partition, rates, (state.M, state.D, state.K, residual), state.errors)
        lin = LinearizedSystem(
            M=M,
            D=D,
            K=K,
            labels=partition.labels,
            to_model=to_model,
            model_labels=labels,
            uncertainty=relative_uncertainty(M, D, K, errors),
            **common,
        )
        written_in = "the independent coordinates " + ", ".join(str(label) for label in partition.labels)
    for controller in saturated_controllers(mbs, coordinates, velocities, time):
        warnings.warn(
            f"linearize: controller {controller.name!r} saturates at the operating point: the linearization takes its "
            "unsaturated slope, which the saturated system does not have there",
            SaturationWarning,
            stacklevel=2,
        )
    states = controller_state_mask(mbs, labels)
    lin = dataclasses.replace(lin, controller_states=states)
    if not include_controllers and states.any():
        lin = lin.without_coordinates(states)  # with the controllers' matrices taken out, nothing else touches them
    if not equilibrium:
        at_rest = residuals[1] <= EQUILIBRIUM_TOLERANCE
        warnings.warn(
            f"linearize: the operating point is not an equilibrium (unbalanced force {residuals[0]:.1e} and velocity "
            f"forces {residuals[1]:.1e} of the force scale ||K|| L, equilibrium below {EQUILIBRIUM_TOLERANCE:g}): its "
            f"frozen modes depend on the coordinates; they are those of the equations in {written_in}"
            + (f"; {STATIC_ADVICE}" if at_rest else ""),
            NonEquilibriumWarning,
            stacklevel=2,
        )
    return lin

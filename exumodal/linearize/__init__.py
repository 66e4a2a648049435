"""Linearization of an Exudyn system, controllers and state-dependent loads included.

Exudyn's ``mbs.ComputeLinearizedSystem()`` returns the mechanics only: a load
whose value depends on the state (a feedback controller written as a load
user function) is left out. Here the Jacobians come from Exudyn's static
solver with ``computeLoadsJacobian=2``, which differentiates every load by
the coordinates of its marker and those declared with
``mbs.systemData.AddODE2LoadDependencies``, and exumodal's own controllers
are Exudyn objects, so they are in the Jacobian anyway.

:func:`linearize` runs four stages, each a module, data going down the list:

- :mod:`.model`: :class:`~.model.ExudynModel`, the one adapter through which
  every call into Exudyn goes, and the :class:`~.model.ModelInfo` read once;
- :mod:`.operating_point`: which state (initial, static, given) as an
  :class:`OperatingPoint`, and whether it is an equilibrium;
- :mod:`.evaluation`: M, D, K, G, forces, accelerations and multipliers at
  that point, assembled by the :mod:`.dense` or the :mod:`.sparse` backend;
- :mod:`.charts`: the coordinates the equations are written in, the model's
  or independent ones (:mod:`.increments`: rotation increments,
  :mod:`.partition`: coordinate partitioning).

:mod:`.system` holds the value objects, :mod:`.differences` the finite
differences, :mod:`.rotations` the rotation parameters' formulas.
"""

import warnings

import numpy as np

from ..errors import ClosedLoopWarning, DroppedVelocitiesWarning, ModelError, NonEquilibriumWarning, ParameterError, SaturationWarning
from .charts import ModelCoordinates, coordinate_chart
from .dense import DenseBackend
from .evaluation import consistent_initial_state as _consistent_initial_state
from .evaluation import evaluate, first_order_rates, massless_coordinates
from .increments import ROTATION_FRAMES
from .model import ExudynModel, coordinate_labels, coordinate_names, global_index, rotation_coordinates
from .operating_point import EQUILIBRIUM_TOLERANCE, consistent, equilibrium_residuals, is_equilibrium, locate, spinning_velocities
from .sparse import SparseBackend
from .system import CoordinateLabel, LinearizedSystem, OperatingPoint

#: ``linearize(sparse=None)`` assembles sparse matrices above this many coordinates (where the model's
#: coordinates are the linearization's): a dense solve of all modes of 500 coordinates takes seconds,
#: and the dense matrices' cost grows as n^2 in memory and n^3 in time
SPARSE_ABOVE = 500
#: ... unless its nodes' coordinate counts squared, summed, exceed this fraction of n^2: a node's coordinates are
#: one body's (a kinematic tree's joint angles, a reduced flexible body's modes), its mass matrix a dense block
#: (a radar mast of 300 elements, 602 joint angles on one node, took 11 s dense and 7 min sparse)
DENSE_NODES = 0.1
#: how a NonEquilibriumWarning at rest ends: the advice in linearize's terms (the command line says it in its own)
STATIC_ADVICE = "at='static' linearizes about the static equilibrium under the loads"
# a load user function whose forces change with the state by more than this fraction beyond what
# Exudyn's Jacobian of it predicts reads coordinates Exudyn was not told of
_UNSEEN = 1e-3

__all__ = [
    "DENSE_NODES",
    "SPARSE_ABOVE",
    "STATIC_ADVICE",
    "CoordinateLabel",
    "LinearizedSystem",
    "OperatingPoint",
    "consistent_initial_state",
    "coordinate_labels",
    "coordinate_names",
    "rotation_coordinates",
    "find_operating_point",
    "global_index",
    "initial_first_order_rates",
    "linearize",
    "massless_coordinates",
    "spins",
]


def _backend(model, sparse, independent):
    """The backend that assembles the matrices: ``sparse`` as asked (refused where the linearization needs
    independent coordinates, has Lie-group nodes or first-order items, dense routes), or by size and the nodes'
    blocks for ``None``."""
    info = model.info
    if sparse is None:
        sparse = (
            info.n > SPARSE_ABOVE and independent is None and not info.lie_group_rotations and not info.n_first_order
            and info.block_fraction() <= DENSE_NODES
        )
    elif sparse and (independent is not None or info.lie_group_rotations):
        why = (
            "independent= was given" if independent is not None
            else "the model has Lie-group rotation nodes (RigidBodyRotVecLG), whose velocities are angular velocities, "
            "not rates of their coordinates, and which are linearized as rotation increments"
        )
        raise ParameterError(f"{model.owner}: sparse=True linearizes in the model's coordinates, but {why}: a dense route (sparse=False)")
    elif sparse and info.n_first_order:
        raise ModelError(
            f"{model.owner}: sparse=True does not linearize first-order (ODE1) items (object {', '.join(model.first_order_objects())}): "
            "linearize with sparse=False"
        )
    return SparseBackend(model) if sparse else DenseBackend(model)


def _checked_frame(model, rotation_frame):
    if not isinstance(rotation_frame, (str, type(None))) or rotation_frame not in ROTATION_FRAMES:
        raise ParameterError(f"{model.owner}: rotation_frame must be one of {ROTATION_FRAMES}, got {rotation_frame!r}")
    return rotation_frame


def linearize(mbs, *, include_controllers=True, at="initial", independent=None, static_settings=None, sparse=None, rotation_frame=None):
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
    at : str, OperatingPoint or tuple, optional
        The operating point: ``"initial"`` (default) the system's initial
        state; ``"static"`` the static equilibrium under the model's loads
        (Exudyn's static solver; its time is the end of the solver's load
        steps, 1 s by default; the initial velocities are left out, with a
        DroppedVelocitiesWarning where there are any); ``"steady"`` the
        steady state of the spinning 3-D rigid bodies: their spin held (in
        ``rotation_frame``'s increments), every other velocity zero, the
        forces balanced (a rotor's static sag at speed; without spin the
        static equilibrium; see :func:`.operating_point.steady_state`); an :class:`OperatingPoint`
        (e.g. from :func:`find_operating_point`); or ``(coordinates,
        velocities)`` / ``(coordinates, velocities, time)`` in Exudyn's
        global ODE2 order.
    independent : sequence, optional
        Write the equations in these independent coordinates (coordinate
        partitioning): global ODE2 indices, :class:`CoordinateLabel` or their
        strings such as ``"node1/q2"``; a 3-D rigid body's coordinates are
        its increments (``rotation_frame``) ``"node3/tx"`` ... ``"node3/tz"`` (translation)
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
    rotation_frame : str, optional
        The frame of a 3-D rigid body's increments where they are used:
        ``"spatial"`` (R = exp([theta]) R0, translations and rotations along
        the inertial axes) or ``"body"`` (R = R0 exp([theta]), along the body's
        axes moving with it). Default None: spatial for a body spinning about
        an axis of rotational symmetry of its inertia (a rotor: its modes are
        then the inertial forward and backward whirl, time-invariant also on
        anisotropic bearings), body otherwise; ``LinearizedSystem.rotation_frames``
        says which per node.

    Returns
    -------
    LinearizedSystem
        ``M``, ``D``, ``K`` with their coordinates (``labels``), the map of
        those to the model's coordinates (``to_model``), the operating point
        (``coordinates``, ``velocities``, ``accelerations``, ``time`` in the
        model's coordinates, and ``operating_point``: the state in Exudyn's
        coordinates and how it was found) and ``is_equilibrium``; in the model's
        coordinates with constraints also the constraint Jacobian and the
        Lagrange multipliers. ``K`` includes the stiffness of the preloaded
        constraints and, off an equilibrium, the derivative of M(q) q''.

    Raises
    ------
    InputTypeError
        If ``mbs`` is not an Exudyn system, or ``at`` is of no kind above.
    ModelError
        If the system cannot be assembled, or has no static equilibrium for
        ``at="static"``; if the operating point violates a constraint (by
        more than 1e-8 of the model's size: a joint placed off its bodies);
        with first-order (ODE1) coordinates, for ``at="static"``, where
        independent coordinates are needed and for ``sparse=True``.
    ParameterError
        If ``independent`` names coordinates that do not exist or do not
        determine the others; if ``sparse=True`` where the linearization
        needs independent coordinates.

    Warns
    -----
    DroppedVelocitiesWarning
        If ``at="static"`` on a model whose initial velocities are not zero
        (a spinning rotor linearized at rest); the message names the largest.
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
    increments of its motion frozen at the operating point, in space or in
    its body frame (``rotation_frame``: a rotor's whirl in space). The
    system's state is restored afterwards.

    The sparse path differs from the dense one in two documented ways: a
    load user function is differentiated by every coordinate and velocity
    its value changes with (found by evaluating it), where Exudyn's dense
    Jacobian sees only its marker's and the declared ones; and the force
    scale of the equilibrium test uses the norms of the whole matrices, not
    of their restriction to the constraints' null space.

    The stages (see the README's architecture): the model
    (:class:`.model.ExudynModel`), the operating point
    (:mod:`.operating_point`), its evaluation (:mod:`.evaluation`, with the
    :mod:`.dense` or :mod:`.sparse` backend) and the chart the equations are
    written in (:mod:`.charts`).

    Examples
    --------
    The paper's scenario VI: a mass on a spring-damper held by a PD
    controller; its closed loop adds the gains to the spring and damper.

    >>> import exudyn as exu
    >>> import exumodal
    >>> from exumodal.models import one_dof
    >>> container = exu.SystemContainer()
    >>> mbs = container.AddSystem()
    >>> _ = one_dof.build(mbs, k=100.0, c=7.2, kp=44.0, kd=4.8, force=10.0)
    >>> lin = exumodal.linearize(mbs, at="static")
    >>> print(lin.K, lin.D)  # k + kp, c + kd
    [[144.]] [[12.]]
    >>> lin.operating_point.origin, round(float(lin.coordinates[0]), 6)  # F / (k + kp)
    ('static', 0.069444)
    >>> exumodal.linearize(mbs, include_controllers=False, at="static").K  # the mechanics alone
    array([[100.]])
    """
    model = ExudynModel(mbs)
    rotation_frame = _checked_frame(model, rotation_frame)
    backend = _backend(model, sparse, independent)
    point, evaluation = locate(model, at, backend, static_settings, rotation_frame)
    _warn_dropped_velocities(model, at, "linearize")
    # the static search's last evaluation is this one, but for its controllers (always in) and its check of the
    # load user functions (left out there)
    if evaluation is None or not include_controllers or model.info.feedback_loads:
        evaluation = evaluate(model, point, backend, include_controllers=include_controllers)
    consistent(model, evaluation)
    residuals = equilibrium_residuals(evaluation, model.info.length)
    equilibrium = is_equilibrium(residuals)
    chart = coordinate_chart(model, evaluation, equilibrium, independent, rotation_frame)
    if evaluation.is_sparse and not isinstance(chart, ModelCoordinates):  # off an equilibrium: a dense route after all
        if sparse:
            what = "3-D rigid bodies is linearized in their rotation increments" if model.info.rotation_node_types else "nonlinear constraints is linearized in independent coordinates"
            raise ParameterError(
                f"linearize: sparse=True linearizes in the model's coordinates, but off an equilibrium a model with {what}, "
                "a dense route: linearize at an equilibrium (at='static') or with sparse=False"
            )
        evaluation = evaluate(model, point, DenseBackend(model), include_controllers=include_controllers)
    equations = chart.equations(evaluation)
    lin = equations.system(
        time=point.time,
        multipliers=evaluation.multipliers,
        is_equilibrium=equilibrium,
        controller_states=model.info.controller_state_mask(equations.model_labels),
        operating_point=point,
        controllers=tuple(controller.name for controller in model.info.controllers) if include_controllers else (),
    )
    if not include_controllers and lin.controller_states.any():
        lin = lin.without_coordinates(lin.controller_states)  # with the controllers' matrices taken out, nothing else touches them
    _warn(model, point, evaluation, residuals, equations.written_in)
    return lin


def _warn_dropped_velocities(model, at, owner):
    """Warn (in the caller's caller's line) where ``at="static"`` leaves out the initial velocities of the model."""
    if not (isinstance(at, str) and at == "static"):
        return
    velocities = model.initial_state()[1]
    if not velocities.any():
        return
    largest = int(np.argmax(np.abs(velocities)))
    label, name = str(model.info.labels[largest]), coordinate_names(model.mbs)[largest]
    spinning = spinning_velocities(model, velocities).any()
    warnings.warn(
        f"{owner}: at='static' linearizes at rest: the model's initial velocities are left out (the largest: "
        f"{velocities[largest]:.6g} of {label}{'' if name == label else f' ({name})'})"
        + ("; at='steady' keeps the spin of the spinning bodies" if spinning else ""),
        DroppedVelocitiesWarning,
        stacklevel=4,
    )


def _warn(model, point, evaluation, residuals, written_in):
    """The warnings of :func:`linearize`, in its caller's line: unseen feedback, saturation, no equilibrium."""
    if evaluation.unseen_loads > _UNSEEN:
        names = ", ".join(f"{i} ({model.load(i)['name']})" for i in model.info.feedback_loads)
        warnings.warn(
            f"linearize: the forces of load user function(s) {names} change with the state by "
            f"{evaluation.unseen_loads:.0%} more than Exudyn's Jacobian of them says: that part of their feedback is left "
            "out of the closed loop. Declare the coordinates a load reads after Assemble with "
            "mbs.systemData.AddODE2LoadDependencies(load, coordinates)",
            ClosedLoopWarning,
            stacklevel=3,
        )
    for controller in model.saturated_controllers(point):
        warnings.warn(
            f"linearize: controller {controller.name!r} saturates at the operating point: the linearization takes its "
            "unsaturated slope, which the saturated system does not have there",
            SaturationWarning,
            stacklevel=3,
        )
    if point.origin == "steady" and not is_equilibrium(residuals):
        warnings.warn(
            f"linearize: the operating point is a steady spin, not an equilibrium: its modes are those of the equations in "
            f"{written_in}, constant where the spinning bodies are rotationally symmetric in their frames",
            NonEquilibriumWarning,
            stacklevel=3,
        )
    elif not is_equilibrium(residuals):
        at_rest = residuals[1] <= EQUILIBRIUM_TOLERANCE
        warnings.warn(
            f"linearize: the operating point is not an equilibrium (unbalanced force {residuals[0]:.1e}, of the force "
            f"scale ||K|| L or as the displacement it causes against the model's size, and velocity forces "
            f"{residuals[1]:.1e} of ||K|| L; equilibrium below {EQUILIBRIUM_TOLERANCE:g}): its "
            f"frozen modes depend on the coordinates; they are those of the equations in {written_in}"
            + (f"; {STATIC_ADVICE}" if at_rest else ""),
            NonEquilibriumWarning,
            stacklevel=3,
        )


def find_operating_point(mbs, at="static", *, static_settings=None, sparse=None, rotation_frame=None):
    """Find an operating point of an Exudyn system, to linearize about (once or repeatedly).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; it is assembled first if it is not.
    at : str or tuple, optional
        ``"static"`` (default), ``"steady"``, ``"initial"`` or ``(coordinates, velocities[, time])``, as in :func:`linearize`.
    static_settings : exudyn.SimulationSettings, optional
        Settings of Exudyn's static solver for ``at="static"``, as in :func:`linearize`.
    sparse : bool, optional
        Evaluate the system sparse in the static search, as in :func:`linearize`.
    rotation_frame : str, optional
        The frame of the increments in which ``at="steady"`` is solved, as in :func:`linearize`.

    Returns
    -------
    OperatingPoint
        The state in Exudyn's coordinates, its time and how it was found.

    Raises
    ------
    ModelError
        If the system cannot be assembled or has no static equilibrium.
    """
    model = ExudynModel(mbs, owner="find_operating_point")
    located = locate(model, at, _backend(model, sparse, None), static_settings, _checked_frame(model, rotation_frame))
    _warn_dropped_velocities(model, at, "find_operating_point")
    return located.point


def spins(mbs):
    """True if a 3-D rigid body of the system turns in its initial state (its rotation coordinates have velocities)."""
    model = ExudynModel(mbs, owner="spins")
    return bool(spinning_velocities(model, model.initial_state()[1]).any())


def consistent_initial_state(mbs):
    """Initial velocities and accelerations of a system with massless coordinates, consistent with its initial state.

    Returns None for a system whose every coordinate has mass (Exudyn's own
    initial-acceleration solve works there); see
    :func:`.evaluation.consistent_initial_state`.
    """
    model = ExudynModel(mbs, owner="simulate")
    return _consistent_initial_state(model, locate(model, "initial", None).point)


def initial_first_order_rates(mbs):
    """The rates x' = f1 of the first-order (ODE1) coordinates at the system's initial state (None without any)."""
    model = ExudynModel(mbs, owner="simulate")
    return first_order_rates(model, locate(model, "initial", None).point)

"""The operating point of a linearization: which state (initial, static, given), and whether it is an equilibrium."""

from typing import NamedTuple

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.sparse
import scipy.sparse.linalg

from ..checks import real_number
from ..errors import InputTypeError, ModelError, ParameterError
from .evaluation import evaluate, matrix_norm, static_step
from .increments import NodeCharts
from .partition import Partition
from .system import OperatingPoint, frozen_array

# relative size (of the force scale ||K|| L) of unbalanced forces and velocity terms that count as balanced
EQUILIBRIUM_TOLERANCE = 1e-10
_AT = "at must be 'initial', 'static', 'steady', an OperatingPoint or (coordinates, velocities[, time])"
# the steady state's residual (the chart's forces) that counts as balanced, relative to the forces that make it up
_STEADY_TOLERANCE = 1e-9
#: Newton steps of the static search after Exudyn's static solver (quadratic convergence needs two or three)
_NEWTON_ITERATIONS = 20


#: constraint residuals (position level) that count as satisfied, relative to the model's length scale: a transient's
#: states are at its Newton tolerance (1e-13 m was seen on 1 m pendulums), a joint placed off its bodies far above
CONSTRAINT_TOLERANCE = 1e-8


class Located(NamedTuple):
    """An operating point and, where the search for it evaluated the system there, that :class:`.evaluation.Evaluation`."""

    point: OperatingPoint
    evaluation: object = None


def locate(model, at, backend, static_settings=None, rotation_frame=None):
    """The operating point ``at`` of the model (see :func:`exumodal.linearize`), as :class:`Located`.

    ``"initial"``: the system's initial state at time 0; ``"static"``: the
    static equilibrium (:func:`static_equilibrium`, whose last evaluation comes
    along); ``"steady"``: the equilibrium with the spin of the spinning bodies
    held (:func:`steady_state`, its increments in ``rotation_frame``); an
    :class:`OperatingPoint`; or ``(coordinates, velocities[, time])`` in
    Exudyn's global order, the first-order (ODE1) coordinates after the ODE2
    ones in ``coordinates`` (else the initial ones).
    """
    if isinstance(at, str) and at in ("static", "steady"):
        if model.info.n_first_order:
            raise ModelError(
                f"{model.owner}: at={at!r} solves for the ODE2 coordinates only, not for first-order (ODE1) ones: give the "
                "equilibrium as at=(coordinates, velocities[, time]), the ODE1 coordinates after the ODE2 ones"
            )
        if at == "steady":
            return Located(steady_state(model, rotation_frame))
        return static_equilibrium(model, backend, static_settings)
    return Located(_given_point(model, at))


def _given_point(model, at):
    """The :class:`OperatingPoint` of ``at`` (but ``"static"`` and ``"steady"``): the initial state, a point or a tuple."""
    owner, info = model.owner, model.info
    coordinates, velocities, first_order = model.initial_state()
    if isinstance(at, OperatingPoint):
        return at.checked(owner, info)
    if isinstance(at, str):
        if at == "initial":
            return OperatingPoint(coordinates, velocities, 0.0, first_order, origin="initial")
        raise ParameterError(f"{owner}: {_AT}, got {at!r}")
    try:
        coordinates, velocities, *rest = at
    except (TypeError, ValueError) as error:
        raise InputTypeError(f"{owner}: {_AT}, got {at!r}") from error
    time = real_number(owner, "at time", rest[0]) if rest else 0.0
    n, n_first = info.n, info.n_first_order
    if n_first and np.size(coordinates) == n + n_first:
        whole = frozen_array(owner, "at coordinates", coordinates, (n + n_first,))
        coordinates, first_order = whole[:n], whole[n:]
    return OperatingPoint(
        frozen_array(owner, "at coordinates", coordinates, (n,)),
        frozen_array(owner, "at velocities", velocities, (n,)),
        time,
        first_order,
    )


def consistent(model, evaluation):
    """Raise a :class:`ModelError` naming the constraint with the largest residual where the evaluation's point violates
    its constraints (position level, beyond :data:`CONSTRAINT_TOLERANCE` of the model's length scale).

    A violated joint has no linearization: the equations would be projected onto
    a constraint manifold the state is not on.
    """
    residual = np.abs(evaluation.constraint_residual)
    worst = int(np.argmax(residual)) if residual.size else 0
    if not residual.size or residual[worst] <= CONSTRAINT_TOLERANCE * model.info.length:
        return
    owners = {ae: "an Euler-parameter node's unit norm" for ae, _, _ in model.euler_parameter_nodes}
    for number in model.constraint_objects:
        owners.update((int(ae), f"constraint object {number} ({model.object(number)['name']})") for ae in model.object_equations(number))
    raise ModelError(
        f"{model.owner}: the operating point violates {owners.get(worst, f'algebraic equation {worst}')} by {residual[worst]:.3g} "
        f"(the model's size is {model.info.length:.3g} m; satisfied means below {CONSTRAINT_TOLERANCE:g} of it): linearize with "
        "at='static', or place the joint at the bodies' initial configuration (Exudyn's CreateSphericalJoint and similar "
        "place it from the reference configuration, so an initialDisplacement starts the joint violated)"
    )


def static_equilibrium(model, backend, settings=None):
    """The static equilibrium under the model's loads, by Exudyn's static solver and a Newton polish, as :class:`Located`.

    Its time is the end of Exudyn's load steps, ``loadStepStart +
    loadStepDuration`` (1 s with Exudyn's defaults), which matters for loads
    that are functions of time. A system already in equilibrium there (by
    :func:`equilibrium_residuals`) is taken as it is. Otherwise Exudyn's
    static solver runs from the initial state (``settings``: Exudyn's, copied,
    see :meth:`.model.ExudynModel.static_settings`), and from its result, or
    from the initial state where it fails (its Jacobian lacks the preloaded
    constraints' stiffness: singular for a pendulum at its first load step),
    Newton steps with the linearization's tangent (:func:`.evaluation.static_step`)
    continue until :func:`is_equilibrium` holds, at most
    :data:`_NEWTON_ITERATIONS`. The evaluation that comes along is
    :func:`.evaluation.evaluate`'s without its check of load user functions.
    """
    settings = model.static_settings(settings, sparse=backend.sparse)
    time = settings.staticSolver.loadStepStart + settings.staticSolver.loadStepDuration
    coordinates, velocities, first_order = model.initial_state()

    def at(q):
        point = OperatingPoint(q, np.zeros_like(velocities), time, first_order, origin="static")
        evaluation = evaluate(model, point, backend, check_loads=False)
        # balanced, and on the constraints (a Newton step along a curved one leaves it to second order)
        balanced = is_equilibrium(equilibrium_residuals(evaluation, model.info.length))
        on_constraints = np.abs(evaluation.constraint_residual).max(initial=0.0) <= EQUILIBRIUM_TOLERANCE * model.info.length
        return point, evaluation, balanced and on_constraints

    point, evaluation, done = at(coordinates)
    exudyn_failed = None
    if not done:
        try:
            point, evaluation, done = at(model.solve_static(settings, point))
        except ModelError as error:
            exudyn_failed = error
    for _ in range(_NEWTON_ITERATIONS):
        if done:
            return Located(point, evaluation)
        step = static_step(evaluation, model.info.by_coordinates(evaluation.G, point.coordinates))
        point, evaluation, done = at(point.coordinates + step)
    if done:
        return Located(point, evaluation)
    unbalanced = equilibrium_residuals(evaluation, model.info.length)[0]
    raise ModelError(
        f"{model.owner}: no static equilibrium found: "
        + (f"{exudyn_failed}; " if exudyn_failed is not None else "")
        + f"after {_NEWTON_ITERATIONS} Newton steps from {'the initial state' if exudyn_failed is not None else 'its solution'} "
        f"the unbalanced force is {unbalanced:.1e} and the constraints' residual {np.abs(evaluation.constraint_residual).max(initial=0.0):.1e} m (an "
        f"equilibrium has < {EQUILIBRIUM_TOLERANCE:g} of the force scale and of the model's size); pass static_settings= "
        "(load steps, staticSolver.newton tolerances) or start the model nearer its equilibrium"
    )


def spinning_velocities(model, velocities):
    """The velocities with only the 3-D rigid bodies' rotation rates kept (every other one zero)."""
    kept = np.zeros_like(velocities)
    for _, rotation in model.info.rotation_coordinates:
        kept[rotation] = velocities[rotation]
    return kept


def steady_state(model, rotation_frame=None):
    """The steady state of the spinning bodies: the forces balanced with their spin held, every other velocity zero.

    In the rotation increments of :mod:`.increments` (``rotation_frame``) a steady spin is a state at rest:
    the displacements y (translations and tilts, the dependent ones from the constraints) solve
    T(y)^T (M(q) q'' - f(q, q')) = 0 with q, q', q'' those of y at zero rates, by scipy's Levenberg-Marquardt
    (``scipy.optimize.root(method="lm")``; a free spin or translation is a zero direction it leaves alone).
    A rotor on bearings under gravity sags there, as at rest; without spin it is the static equilibrium
    (a sweep over the speed may start at 0). Its time is 0.
    """
    coordinates, velocities, first_order = model.initial_state()
    spin = spinning_velocities(model, velocities)
    start = OperatingPoint(coordinates, spin, 0.0, first_order, origin="steady")
    charts = NodeCharts(model.info, start, rotation_frame, model.rigid_body_inertias)
    with model.session(start):
        partition = Partition(model, charts)
        rest = np.zeros(partition.size)

        def residual(y):
            motion = partition.motion(y, rest, rest)
            model.set_state(motion.q, motion.q_t, start.time)
            return motion.tangent.T @ (model.mass_matrix() @ motion.q_tt - model.forces())

        initial = np.linalg.norm(residual(rest))
        solution = scipy.optimize.root(residual, rest, method="lm", options=dict(xtol=1e-15, ftol=1e-15))
        unbalanced = np.linalg.norm(residual(solution.x))
        motion = partition.motion(solution.x, rest, rest)
        # against the forces that act: the unbalanced load at the start and the centripetal forces of the spin
        scale = max(initial, np.linalg.norm(model.mass_matrix()) * charts.speed**2 * model.info.length)
    if unbalanced > _STEADY_TOLERANCE * scale:
        raise ModelError(
            f"{model.owner}: no steady state found near the initial state (the forces left unbalanced are {unbalanced / scale:.1e} "
            f"of those acting; {solution.message.strip()}): the spin may be unstable there, or no steady state exists"
        )
    return OperatingPoint(motion.q, motion.q_t, start.time, first_order, origin="steady")


def _free_part(G, vector):
    """The part of ``vector`` the constraints cannot carry (its projection on the null space of G), dense or sparse G."""
    if not G.shape[0]:
        return np.asarray(vector, dtype=float)
    if not scipy.sparse.issparse(G):
        basis = scipy.linalg.null_space(G)
        return basis @ (basis.T @ vector)
    carried = scipy.sparse.linalg.lsqr(G.T, vector, atol=1e-15, btol=1e-15, iter_lim=10 * G.shape[0])[0]
    return vector - G.T @ carried


#: a coordinate's stiffness is at least this fraction of the largest one's in the equilibrium test (round-off of a
#: coordinate without stiffness of its own must not count as a displacement)
_STIFFNESS_FLOOR = 1e-6


def unbalanced_displacement(free, K, noise):
    """max_i |r_i| / K_ii: the largest displacement the unbalanced force r (``free``) would cause, coordinate by
    coordinate (dense or sparse K; K_ii at least :data:`_STIFFNESS_FLOOR` of the largest; |r_i| up to ``noise``
    counts as none). A 0.1 N tip load on a beam with an axial stiffness of 2e7 N counts
    here, where ||r|| / ||K|| is dominated by the axial stiffness. Infinite where a force acts on a coordinate that
    nothing holds (a free body pushed)."""
    stiffness = np.abs(np.asarray(K.diagonal(), dtype=float))
    scale = np.maximum(stiffness, _STIFFNESS_FLOOR * stiffness.max(initial=0.0))
    magnitude = np.where(np.abs(free) <= noise, 0.0, np.abs(free))
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.where(magnitude == 0, 0.0, magnitude / scale).max(initial=0.0))


def equilibrium_residuals(evaluation, length):
    """(unbalanced force, velocity term), both relative: zero at an equilibrium.

    The unbalanced force r is the part of f that the constraints cannot
    carry, measured two ways, the larger counts: against the force scale
    ||K|| L of the motions the constraints allow, and as the displacement it
    would cause coordinate by coordinate (:func:`unbalanced_displacement`)
    against the model's length scale L, so that a small load on a stiff
    model counts. The velocity term ||v|| max(||D||, sqrt(||M|| ||K||))
    measures the forces the velocities make, against ||K|| L. Norms of M, D, K are
    those in the null space of the constraints; of sparse matrices, the whole
    matrices' (an upper bound). First-order coordinates add their rates
    x' = f1 to the unbalanced force, relative to the rates that the
    coordinates' scales make.
    """
    e = evaluation
    velocities = e.point.velocities
    matrices = (e.M, e.D, e.K + e.K_constraints)
    if e.is_sparse:
        norms = [matrix_norm(A) for A in matrices]
    else:
        basis = scipy.linalg.null_space(e.G) if e.G.shape[0] else np.eye(len(velocities))
        norms = [np.linalg.norm(A) if A.size else 0.0 for A in (basis.T @ A @ basis for A in matrices)]
    scale = norms[2] * length
    relative = lambda value, scale: value / scale if scale > 0 else (0.0 if value == 0 else np.inf)  # noqa: E731
    free = _free_part(e.G, e.forces)
    # a force below the tolerance of what acts or what the constraints carry is balanced, whatever holds it (the
    # round-off of the null-space projection grows with the model: 2e-15 N on 1.96 N bars, more on 90 of them)
    noise = EQUILIBRIUM_TOLERANCE * max(np.abs(e.forces).max(initial=0.0), np.abs(e.G.T @ e.multipliers).max(initial=0.0))
    unbalanced = max(relative(np.linalg.norm(free), scale), unbalanced_displacement(free, matrices[2], noise) / length)
    velocity_term = relative(np.linalg.norm(velocities) * max(norms[1], np.sqrt(norms[0] * norms[2])), scale)
    first = e.first_order
    if first is not None:  # x' = f1 = 0, against the rates the coordinates' scales make
        scale_first = (np.linalg.norm(first.rates_by_q) * length + np.linalg.norm(first.rates_by_x) * np.linalg.norm(first.coordinates)
                       + np.linalg.norm(first.rates_by_v) * np.linalg.norm(velocities))
        unbalanced = max(unbalanced, relative(np.linalg.norm(first.rates), scale_first))
    return unbalanced, velocity_term


def is_equilibrium(residuals):
    """True if both of :func:`equilibrium_residuals` are below :data:`EQUILIBRIUM_TOLERANCE`."""
    return max(residuals) <= EQUILIBRIUM_TOLERANCE

"""The operating point of a linearization: which state (initial, static, given), and whether it is an equilibrium."""

from typing import NamedTuple

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..checks import real_number
from ..errors import InputTypeError, ModelError, ParameterError
from .evaluation import evaluate, matrix_norm
from .system import OperatingPoint, frozen_array

# relative size (of the force scale ||K|| L) of unbalanced forces and velocity terms that count as balanced
EQUILIBRIUM_TOLERANCE = 1e-10
_AT = "at must be 'initial', 'static', an OperatingPoint or (coordinates, velocities[, time])"


class Located(NamedTuple):
    """An operating point and, where the search for it evaluated the system there, that :class:`.evaluation.Evaluation`."""

    point: OperatingPoint
    evaluation: object = None


def locate(model, at, backend, static_settings=None):
    """The operating point ``at`` of the model (see :func:`exumodal.linearize`), as :class:`Located`.

    ``"initial"``: the system's initial state at time 0; ``"static"``: the
    static equilibrium (:func:`static_equilibrium`, whose last evaluation comes
    along); an :class:`OperatingPoint`; or ``(coordinates, velocities[, time])``
    in Exudyn's global order, the first-order (ODE1) coordinates after the ODE2
    ones in ``coordinates`` (else the initial ones).
    """
    owner, info = model.owner, model.info
    coordinates, velocities, first_order = model.initial_state()
    if isinstance(at, OperatingPoint):
        return Located(at.checked(owner, info))
    if isinstance(at, str):
        if at == "initial":
            return Located(OperatingPoint(coordinates, velocities, 0.0, first_order, origin="initial"))
        if at == "static":
            if info.n_first_order:
                raise ModelError(
                    f"{owner}: at='static' needs Exudyn's static solver, which does not solve first-order (ODE1) "
                    "coordinates: give the equilibrium as at=(coordinates, velocities[, time]), the ODE1 coordinates after the ODE2 ones"
                )
            return static_equilibrium(model, backend, static_settings)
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
    return Located(
        OperatingPoint(
            frozen_array(owner, "at coordinates", coordinates, (n,)),
            frozen_array(owner, "at velocities", velocities, (n,)),
            time,
            first_order,
        )
    )


def static_equilibrium(model, backend, settings=None):
    """The static equilibrium under the model's loads, by Exudyn's static solver, as :class:`Located`.

    Its time is the end of Exudyn's load steps, ``loadStepStart +
    loadStepDuration`` (1 s with Exudyn's defaults), which matters for loads
    that are functions of time. A system already in equilibrium there (by
    its residual forces) is taken as it is: Exudyn's static solver needs a
    regular Jacobian, which a hanging pendulum does not have. Otherwise the
    solver is run (again from its result while the residual is above
    :data:`EQUILIBRIUM_TOLERANCE`, at most twice). The evaluation that comes
    along is :func:`.evaluation.evaluate`'s without its check of load user
    functions. ``settings``: Exudyn's, copied (see
    :meth:`.model.ExudynModel.static_settings`).
    """
    settings = model.static_settings(settings, sparse=backend.sparse)
    time = settings.staticSolver.loadStepStart + settings.staticSolver.loadStepDuration
    coordinates, velocities, first_order = model.initial_state()
    point = OperatingPoint(coordinates, np.zeros_like(velocities), time, first_order, origin="static")
    for attempt in range(3):
        if attempt:
            point = OperatingPoint(model.solve_static(settings, point), point.velocities, time, first_order, origin="static")
        evaluation = evaluate(model, point, backend, check_loads=False)
        residuals = equilibrium_residuals(evaluation, model.info.length)
        if is_equilibrium(residuals):
            return Located(point, evaluation)
    raise ModelError(
        f"{model.owner}: Exudyn's static solver stopped at a state whose unbalanced force is {residuals[0]:.1e} of the "
        f"force scale ||K|| L (an equilibrium has < {EQUILIBRIUM_TOLERANCE:g}); pass static_settings= with tighter "
        "staticSolver.newton tolerances"
    )


def _free_part(G, vector):
    """||N^T vector|| for an orthonormal basis N of the null space of G: the part of ``vector`` the constraints cannot carry."""
    if not G.shape[0]:
        return float(np.linalg.norm(vector))
    if not scipy.sparse.issparse(G):
        return float(np.linalg.norm(scipy.linalg.null_space(G).T @ vector))
    carried = scipy.sparse.linalg.lsqr(G.T, vector, atol=1e-15, btol=1e-15, iter_lim=10 * G.shape[0])[0]
    return float(np.linalg.norm(vector - G.T @ carried))


def equilibrium_residuals(evaluation, length):
    """(unbalanced force, velocity term) relative to the force scale ||K|| L of the motions the constraints allow.

    The unbalanced force is the part of f that the constraints cannot carry;
    the velocity term ||v|| max(||D||, sqrt(||M|| ||K||)) measures the forces
    the velocities make. Both are zero at an equilibrium. Norms of M, D, K are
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
    unbalanced = relative(_free_part(e.G, e.forces), scale)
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

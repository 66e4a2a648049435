"""Linear feedback controllers as native Exudyn items: state-space (MIMO), PID and PD.

exumodal's sign convention, for every controller: with sensed signals ``y``,
their references ``r`` and the error ``e = r - y``,

    x_c' = A x_c + B e,        u = C x_c + D e

where ``x_c`` are the controller's states and ``u`` the generalized forces
it applies (negative feedback: a positive gain pulls ``y`` towards ``r``).

A **sensed signal** is a linear combination of ODE2 coordinates (or of their
velocities) given by coordinate markers and weights: a marker alone is that
coordinate, a pair ``(child, parent)`` the difference child - parent (a
joint angle relative to its parent link), :class:`Sensor` any combination.
An **actuated force** is spread over coordinates the same way
(:class:`Actuator`; a pair is a joint torque, +1 on the child, -1 on the
parent); left out, the actuators are collocated with the sensors.

Exudyn has no native load that depends on the state, and a Python load user
function costs about ten times a native spring-damper per step; no native
item couples a first-order (ODE1) state to ODE2 coordinates either. So a
controller is written as native items that compute the same forces:

- its nz states are the coordinates of a ``NodeGenericODE2`` without mass
  (none for a PD controller);
- one ``ObjectGenericODE2`` over the sensor, actuator and state nodes holds
  the feedback in its stiffness and damping matrices, with mass 0 and a
  jacobian function that adds nothing, so that Exudyn adds the matrices to
  its Jacobian exactly. Its rows for the states read
  ``x_c' - A x_c + B y = B r``, its rows on the actuated coordinates add
  ``-W C x_c + W D y`` to the left-hand side (``W`` the actuators' weights);
- the reference terms ``B r`` and ``W D r`` are the object's constant
  ``forceVector``, or ``LoadCoordinate`` items with user functions of time
  where the reference is a callable (a PD controller keeps its
  ``LoadCoordinate`` at the actuator either way).

Both enter Exudyn's own Jacobians, so the linearization differentiates the
actual system. A saturation (transients only) is a Python load user function
that adds ``W (clip(u) - u)``: the linearization leaves it out and takes the
unsaturated slope.
"""

import warnings
import numpy as np
import exudyn as exu
from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, NodeGenericODE2, ObjectGenericODE2, VObjectGenericODE2

from .checks import nonnegative_number, positive_number, real_number
from .errors import InputTypeError, ModelError, ParameterError, SaturationWarning
from .realization import Realization, low_pass, pid
from .signals import Actuator, Sensor, as_given, combination, signal_list

#: the key under which the controllers of a system are listed in ``mbs.variables``
REGISTRY_KEY = "exumodal.controllers"

_COORDINATES, _VELOCITIES = exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t


def controllers_of(mbs):
    """Return the exumodal controllers added to ``mbs``, in the order they were added.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.

    Returns
    -------
    tuple of LinearController
    """
    return tuple(mbs.variables.get(REGISTRY_KEY, ()))


def _zero_jacobian(size):
    """A GenericODE2 jacobian user function that adds nothing.

    Its presence makes Exudyn add the stiffness and damping matrices to the
    Jacobian exactly; without it Exudyn differentiates the object numerically
    (relative errors up to 1e-7 were seen).
    """
    zeros = np.zeros((size, size))

    def jacobian(mbs, t, item, q, q_t, factor_ode2, factor_ode2_t):
        return zeros

    return jacobian


def _matrix(owner, name, value, shape):
    """``value`` as a float matrix of ``shape`` (None: zeros, for an empty shape) with finite entries."""
    if value is None:
        if 0 not in shape:
            raise ParameterError(f"{owner}: {name} is required (shape {shape})")
        return np.zeros(shape)
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputTypeError(f"{owner}: {name} must be a real matrix of shape {shape}, got {value!r}") from error
    if array.ndim < 2 and array.size == shape[0] * shape[1]:
        array = array.reshape(shape)
    if array.shape != shape:
        raise ParameterError(f"{owner}: {name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{owner}: {name} must be finite, got non-finite entries at {np.argwhere(~np.isfinite(array)).tolist()}")
    return array


class LinearController:
    """What every exumodal controller is: a realization on sensed signals, built as native Exudyn items.

    Attributes
    ----------
    name : str
        The controller's name (time histories, Rerun entity paths).
    realization : Realization
        x' = A x + B_r r - B_y y, u = C x + D_r r - D_y y.
    states : exudyn.NodeIndex or None
        The ``NodeGenericODE2`` of the controller states (None without states).
    feedback : exudyn.ObjectIndex
        The ``ObjectGenericODE2`` carrying the feedback.
    loads : tuple of exudyn.LoadIndex
        The ``LoadCoordinate`` items of the reference terms where the
        reference is a function of time (a constant one is the feedback
        object's ``forceVector``; a PD controller's is always a load).
    saturation_loads : tuple of exudyn.LoadIndex
        The load user functions of the saturation (transients only).
    saturation : numpy.ndarray or None
        The force limits (inf where unlimited), None without saturation.
    """

    _prefix = "controller"
    _reference_loads = False

    def _build(self, mbs, sensors, actuators, realization, reference, saturation, name):
        owner = type(self).__name__
        registry = mbs.variables.setdefault(REGISTRY_KEY, [])
        self.name = f"{self._prefix}{len(registry)}" if name is None else str(name)
        if any(other.name == self.name for other in registry):
            raise ModelError(f"{owner}: name {self.name!r} is already used by another controller of this system")
        self.realization = realization
        self._sensors = [(spec.terms(mbs, owner, role), spec.rate) for spec, role in sensors]
        self._actuators = [spec.terms(mbs, owner, role) for spec, role in actuators]
        self._set_reference(owner, reference, realization.B_r.shape[1])
        self.saturation = self._checked_saturation(owner, saturation, len(self._actuators))

        terms = [term for terms, _ in self._sensors for term in terms] + [term for terms in self._actuators for term in terms]
        nodes = sorted({coordinate[0] for coordinate, _, _ in terms})
        offsets, size = {}, 0
        for node in nodes:
            offsets[node] = size
            size += len(mbs.GetNode(node)["referenceCoordinates"])
        local = lambda coordinate: offsets[coordinate[0]] + coordinate[1]  # noqa: E731
        ns, nu = len(self._sensors), len(self._actuators)
        C_q, C_v, W = np.zeros((ns, size)), np.zeros((ns, size)), np.zeros((size, nu))
        for i, (sensor_terms, rate) in enumerate(self._sensors):
            for coordinate, weight, _ in sensor_terms:
                (C_v if rate else C_q)[i, local(coordinate)] += weight
        markers = {}
        for k, actuator_terms in enumerate(self._actuators):
            for coordinate, weight, marker in actuator_terms:
                W[local(coordinate), k] += weight
                markers.setdefault(local(coordinate), marker)
        self._C_q, self._C_v = C_q, C_v

        nz = realization.n_states
        r = realization
        if nz:
            self.states = mbs.AddNode(
                NodeGenericODE2(name=f"{self.name}_states", referenceCoordinates=[0.0] * nz, initialCoordinates=[0.0] * nz,
                                initialCoordinates_t=[0.0] * nz, numberOfODE2Coordinates=nz)
            )
            for i in range(nz):
                markers[size + i] = mbs.AddMarker(MarkerNodeCoordinate(name=f"{self.name}_state{i}", nodeNumber=self.states, coordinate=i))
        else:
            self.states = None
        self._nodes = nodes + ([int(self.states)] if nz else [])
        n = size + nz
        # the reference terms B r (state rows) and W D r (actuated rows): a constant one in the object's force vector,
        # a function of time as a load per row that has one (a PD controller's always a load, as it ever was)
        gains = np.vstack([W @ r.D_r, r.B_r])
        self._reference_gains = gains
        in_object = not callable(self.reference) and not self._reference_loads
        K, D = np.zeros((n, n)), np.zeros((n, n))
        K[:size, :size], D[:size, :size] = W @ r.D_y @ C_q, W @ r.D_y @ C_v
        K[:size, size:] = -W @ r.C
        K[size:, :size], D[size:, :size] = r.B_y @ C_q, r.B_y @ C_v
        K[size:, size:], D[size:, size:] = -r.A, np.eye(nz)
        self.feedback = mbs.AddObject(
            ObjectGenericODE2(
                name=f"{self.name}_feedback",
                nodeNumbers=self._nodes,
                massMatrix=np.zeros((n, n)),
                stiffnessMatrix=K,
                dampingMatrix=D,
                forceVector=gains @ np.array(self.reference) if in_object else np.zeros(n),
                jacobianUserFunction=_zero_jacobian(n),
                visualization=VObjectGenericODE2(show=False),
            )
        )
        self.loads = tuple(
            mbs.AddLoad(LoadCoordinate(name=f"{self.name}_reference{row}", markerNumber=markers[row], **self._reference_load(gains[row])))
            for row in range(n)
            if np.any(gains[row]) and not in_object
        )
        self.saturation_loads = ()
        if self.saturation is not None:
            self.saturation_loads = tuple(
                mbs.AddLoad(LoadCoordinate(name=f"{self.name}_saturation{row}", markerNumber=markers[row], load=0.0,
                                           loadUserFunction=self._saturation_load(mbs, W[row])))
                for row in range(size)
                if np.any(W[row])
            )
        registry.append(self)

    # ---- references ----------------------------------------------------------------------------
    def _set_reference(self, owner, reference, count):
        self._reference_cache = (None, None)
        if callable(reference):
            try:
                value = np.asarray(reference(0.0), dtype=float)
            except (TypeError, ValueError) as error:
                raise InputTypeError(f"{owner}: reference(t) must return {count} values; at t=0: {error}") from error
            if value.shape != (count,) or not np.all(np.isfinite(value)):
                raise ParameterError(f"{owner}: reference(t) must return {count} finite values, at t=0 it returned {value.tolist()}")
            self.reference = reference
            return
        values = np.zeros(count) if reference is None else np.atleast_1d(np.asarray(reference, dtype=float))
        if values.shape != (count,):
            raise ParameterError(f"{owner}: reference must have one value per signal ({count}), got {values.tolist()}")
        self.reference = tuple(real_number(owner, f"reference[{i}]", v) for i, v in enumerate(values))

    def _reference_vector(self, t):
        """r(t), one value per reference (cached for the last time: every reference load asks)."""
        if not callable(self.reference):
            return np.array(self.reference)
        if self._reference_cache[0] != t:
            self._reference_cache = (t, np.asarray(self.reference(t), dtype=float))
        return self._reference_cache[1]

    def _reference_load(self, gains):
        if not callable(self.reference):
            return dict(load=float(gains @ np.array(self.reference)))
        return dict(load=0.0, loadUserFunction=lambda mbs, t, load: float(gains @ self._reference_vector(t)))

    def references_at(self, times):
        """Return the references r at the given times, shape ``times.shape + (number of references,)``."""
        times, count = np.asarray(times, dtype=float), self.realization.B_r.shape[1]
        if not callable(self.reference):
            return np.broadcast_to(np.array(self.reference), times.shape + (count,)).copy()
        values = np.array([self._reference_vector(t) for t in times.ravel()]).reshape(-1, count)
        return values.reshape(times.shape + (count,))

    # ---- saturation ----------------------------------------------------------------------------
    @staticmethod
    def _checked_saturation(owner, saturation, count):
        if saturation is None:
            return None
        values = [saturation] * count if np.ndim(saturation) == 0 else list(saturation)
        if len(values) != count:
            raise ParameterError(f"{owner}: saturation must be one limit or one per force ({count}), got {len(values)}")
        return np.array([np.inf if v is None else positive_number(owner, f"saturation[{i}]", v) for i, v in enumerate(values)])

    def _saturation_load(self, mbs, weights):
        def load(mbs_, t, load_value):
            values = [np.atleast_1d(mbs_.GetNodeOutput(node, kind)) for kind in (_COORDINATES, _VELOCITIES) for node in self._nodes]
            half = len(self._nodes)
            u = self._commanded(t, np.concatenate(values[:half])[None, :], np.concatenate(values[half:])[None, :])[0]
            return float(weights @ (np.clip(u, -self.saturation, self.saturation) - u))

        return load

    # ---- what a transient records ---------------------------------------------------------------
    def columns(self, mbs):
        """Global ODE2 indices of the controller's local coordinates (sensor and actuator nodes, then its states)."""
        return np.concatenate([np.asarray(mbs.systemData.GetNodeLTGODE2(node), dtype=int) for node in self._nodes])

    def _commanded(self, times, local_coordinates, local_velocities, references=None):
        size = self._C_q.shape[1]
        y = local_coordinates[:, :size] @ self._C_q.T + local_velocities[:, :size] @ self._C_v.T
        r = self.realization
        u = local_coordinates[:, size:] @ r.C.T - y @ r.D_y.T
        if not np.any(r.D_r):
            return u
        return u + np.atleast_2d(self.references_at(times) if references is None else references) @ r.D_r.T

    def signals(self, mbs, coordinates, velocities):
        """The sensed signals y (rows: times) from the global coordinates and velocities of a transient."""
        columns = self.columns(mbs)[: self._C_q.shape[1]]
        return coordinates[:, columns] @ self._C_q.T + velocities[:, columns] @ self._C_v.T

    def forces(self, mbs, times, coordinates, velocities, references=None):
        """The forces u applied (saturated where the controller saturates) and the commanded ones, rows: times.

        ``references``: :meth:`references_at` the times, where the caller has them already."""
        columns = self.columns(mbs)
        commanded = self._commanded(np.asarray(times), coordinates[:, columns], velocities[:, columns], references)
        if self.saturation is None:
            return commanded, commanded
        return np.clip(commanded, -self.saturation, self.saturation), commanded

    @property
    def force_names(self):
        """A name per force: the controller's name, or ``name/u<k>`` for several."""
        return self._names("u", len(self._actuators))

    @property
    def tracked(self):
        """(signal, reference) index pairs plotted as sensed beside reference: every signal with its reference."""
        return tuple((i, i) for i in range(len(self._sensors)))

    @property
    def tracked_names(self):
        """A name per tracked signal: the controller's name, or ``name/y<k>`` for several."""
        return self._names("y", len(self.tracked))

    def _names(self, letter, count):
        return (self.name,) if count == 1 else tuple(f"{self.name}/{letter}{k}" for k in range(count))

    def signal_terms(self, index):
        """((node, coordinate), weight) of sensed signal ``index``, and whether it is a rate."""
        terms, rate = self._sensors[index]
        return [(coordinate, weight) for coordinate, weight, _ in terms], rate

    def reference_inputs(self, lin):
        """Per reference of the controller, its name and the forces (value, rate) it adds to ``lin``'s coordinates.

        A harmonic reference ``r e^{i w t}`` adds ``(value + i w rate) r``
        (the rate is nonzero where the realization takes the reference's
        derivative as a reference of its own). Raises a ModelError where the
        controller's feedback is not in ``lin`` (linearized without the
        controllers)."""
        if self.name not in lin.controllers:
            raise ModelError(f"{type(self).__name__} {self.name!r}: its feedback is not in the linearization (linearized without "
                             "the controllers?): its reference has no loop to enter")
        labels = lin.model_labels
        local = [i for node in self._nodes for i in sorted((i for i, label in enumerate(labels) if label.node == node), key=lambda i: labels[i].coordinate)]
        if len(local) != len(self._reference_gains):
            raise ModelError(f"{type(self).__name__} {self.name!r}: its coordinates are not all in the linearization")
        to_model = lin.to_model
        weights = np.zeros((len(labels), self._reference_gains.shape[1]))
        weights[local] = self._reference_gains
        forces = np.asarray(to_model.T @ weights)
        return [(name, forces[:, k], np.zeros(lin.size)) for k, name in enumerate(self._names("r", forces.shape[1]))]

    def force_terms(self, index):
        """((node, coordinate), weight) of force ``index``: where it acts and with which weight."""
        return [(coordinate, weight) for coordinate, weight, _ in self._actuators[index]]

    @property
    def sensor_coordinate(self):
        """(node, coordinate) of the first tracked signal where it is one coordinate with weight 1, else None."""
        terms, rate = self.signal_terms(self.tracked[0][0])
        return terms[0][0] if len(terms) == 1 and terms[0][1] == 1.0 and not rate else None

    def saturated(self, commanded):
        """Per row of commanded forces, whether any exceeds its limit (all False without saturation)."""
        commanded = np.atleast_2d(commanded)
        return np.zeros(len(commanded), dtype=bool) if self.saturation is None else np.any(np.abs(commanded) > self.saturation, axis=1)

    def warn_if_saturated(self, owner, times, commanded):
        """Warn (SaturationWarning) if the commanded forces exceeded the limits at any of ``times``."""
        if not len(times):
            return
        over = self.saturated(commanded)
        if over.any():
            warnings.warn(
                f"{owner}: controller {self.name!r} saturated during {np.count_nonzero(over)} of {len(times)} steps "
                f"(t = {times[over][0]:.6g} ... {times[over][-1]:.6g} s): the transient is nonlinear there, "
                "while the linearization takes the unsaturated slope",
                SaturationWarning,
                stacklevel=4,
            )


def saturated_controllers(mbs, coordinates, velocities, time):
    """The controllers of ``mbs`` whose commanded forces exceed their saturation at one state (global ODE2 vectors)."""
    saturated = []
    for controller in controllers_of(mbs):
        if controller.saturation is not None:
            _, commanded = controller.forces(mbs, np.array([time]), np.asarray(coordinates)[None, :], np.asarray(velocities)[None, :])
            if controller.saturated(commanded)[0]:
                saturated.append(controller)
    return saturated


class StateSpaceController(LinearController):
    """A linear MIMO controller x_c' = A x_c + B (r - y), u = C x_c + D (r - y) added to an Exudyn system.

    ``y`` are the sensed signals (ns), ``r`` their references, ``x_c`` the
    controller's states (nz) and ``u`` the generalized forces (nu) it applies
    at its actuators. The states are the coordinates of a massless
    ``NodeGenericODE2``; they start at 0.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; the controller's items are added to it (before or after
        ``mbs.Assemble()``; assemble again before solving).
    sensors : sequence
        The ns sensed signals, each a ``MarkerNodeCoordinate`` (that
        coordinate), a pair ``(child, parent)`` of them (the difference) or a
        :class:`Sensor` (any weights; ``rate=True`` for velocities).
    actuators : sequence, optional
        The nu forces, each a marker, a ``(child, parent)`` pair (+u on the
        child, -u on the parent) or an :class:`Actuator`. Default: collocated,
        one force per sensor on the sensor's coordinates.
    A, B, C : array_like, optional
        (nz x nz), (nz x ns), (nu x nz); leave them out for nz = 0 (a static gain).
    D : array_like
        (nu x ns) feedthrough.
    reference : array_like or callable, optional
        Constant references, one per signal (default 0), or a callable
        ``t -> r`` returning ns values (runs in Python at every evaluation).
    saturation : float or sequence, optional
        Limits |u_k| <= saturation[k] of the applied forces (None entries:
        unlimited), in transients only: the linearization takes the
        unsaturated slope, and a transient that saturates warns
        (:class:`exumodal.SaturationWarning`). The states are not limited
        (no anti-windup). A Python load user function: slower transients.
    name : str, optional
        Default ``"controller<i>"`` with ``i`` the controller's number in the system.
    """

    def __init__(self, mbs, *, sensors, actuators=None, A=None, B=None, C=None, D, reference=None, saturation=None, name=None):
        owner = type(self).__name__
        sensor_specs = [(combination(mbs, s, owner, f"sensors[{i}]", Sensor), f"sensors[{i}]") for i, s in enumerate(signal_list(owner, "sensors", sensors))]
        if actuators is None:
            actuator_specs = [(Actuator(markers=spec.markers, weights=spec.weights), role) for spec, role in sensor_specs]
        else:
            actuator_specs = [(combination(mbs, a, owner, f"actuators[{i}]", Actuator), f"actuators[{i}]") for i, a in enumerate(signal_list(owner, "actuators", actuators))]
        ns, nu = len(sensor_specs), len(actuator_specs)
        nz = 0 if A is None else int(np.shape(A)[0]) if np.ndim(A) == 2 else -1
        if nz < 0:
            raise ParameterError(f"{owner}: A must be a square matrix, got shape {np.shape(A)}")
        self.A = _matrix(owner, "A", A, (nz, nz))
        self.B = _matrix(owner, "B", B, (nz, ns))
        self.C = _matrix(owner, "C", C, (nu, nz))
        self.D = _matrix(owner, "D", D, (nu, ns))
        self._build(mbs, sensor_specs, actuator_specs, Realization.on_error(self.A, self.B, self.C, self.D), reference, saturation, name)

    def __repr__(self):
        return f"StateSpaceController(name={self.name!r}, states={self.A.shape[0]}, signals={self.B.shape[1]}, forces={self.C.shape[0]})"


class PIDController(LinearController):
    """A PID controller u = kp e + ki integral(e) + kd s / (1 + derivative_filter s) e on one sensed signal, e = x_ref - x.

    Options in series with it: a first-order low-pass on the measurement
    (the reference is not filtered), a first-order actuator lag, and a
    saturation of the applied force (transients only).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.
    sensor : marker, pair or Sensor
        The sensed signal x: a ``MarkerNodeCoordinate``, a ``(child, parent)``
        pair (a relative joint angle) or a :class:`Sensor` (not a rate).
    actuator : marker, pair or Actuator, optional
        Where the force acts; default collocated (a pair sensor: a joint torque).
    kp, ki, kd : float
        Proportional [N/m], integral [N/(m s)] and derivative [N s/m] gains
        (N m/rad ... on rotations); negative gains are allowed.
    derivative_filter : float, optional
        Time constant of the derivative's filter [s], >= 0; 0 (default): an
        ideal derivative, kd (v_ref - v).
    measurement_filter : float, optional
        Time constant of a low-pass on the measurement [s], >= 0 (0: none).
    actuator_lag : float, optional
        Time constant of the actuator [s], >= 0 (0: none): tau u' + u = u_c.
    saturation : float, optional
        Limit of the applied force |u| (transients only; see :class:`StateSpaceController`).
    reference : float or callable, optional
        x_ref (v_ref = 0), default 0, or ``t -> (x_ref, v_ref)``.
    name : str, optional
        Default ``"pid<i>"``.

    Notes
    -----
    Stiff lags and filters (time constants near the time step) ring under
    the trapezoidal rule, by (1 - h / 2 tau) / (1 + h / 2 tau) per step
    (-0.43 at tau = 1e-4 s, h = 5e-4 s): a spectral radius below 1 in
    :func:`exumodal.simulate` damps that.
    """

    _prefix = "pid"

    def __init__(self, mbs, *, sensor, actuator=None, kp, ki=0.0, kd=0.0, derivative_filter=0.0, measurement_filter=0.0,
                 actuator_lag=0.0, saturation=None, reference=0.0, name=None):
        owner = type(self).__name__
        self.kp, self.ki, self.kd = (real_number(owner, key, value) for key, value in (("kp", kp), ("ki", ki), ("kd", kd)))
        self.derivative_filter = nonnegative_number(owner, "derivative_filter", derivative_filter)
        self.measurement_filter = nonnegative_number(owner, "measurement_filter", measurement_filter)
        self.actuator_lag = nonnegative_number(owner, "actuator_lag", actuator_lag)
        sensed = combination(mbs, sensor, owner, "sensor", Sensor)
        if sensed.rate:
            raise ParameterError(f"{owner}: the sensor must sense coordinates, not velocities (rate=True): the derivative is kd's")
        self.sensor = as_given(sensor)
        self.actuator = self.sensor if actuator is None else as_given(actuator)
        actuated = Actuator(markers=sensed.markers, weights=sensed.weights) if actuator is None else combination(mbs, actuator, owner, "actuator", Actuator)
        ideal_derivative = bool(self.kd) and not self.derivative_filter
        realization = pid(self.kp, self.ki, self.kd, self.derivative_filter)
        sensors = [(sensed, "sensor")]
        if self.measurement_filter:
            realization = realization.after(*low_pass(self.measurement_filter, with_rate=ideal_derivative))
        elif ideal_derivative:
            sensors.append((Sensor(markers=sensed.markers, weights=sensed.weights, rate=True), "sensor"))
        if self.actuator_lag:
            realization = realization.lagged([self.actuator_lag])
        self._reference_rate = realization.B_r.shape[1] == 2
        self._pair_reference = reference
        self._build(mbs, sensors, [(actuated, "actuator")], realization, self._checked_reference(owner, reference), saturation, name)

    def _checked_reference(self, owner, reference):
        """(x_ref, v_ref) as the realization's references: both where the derivative needs the rate, else x_ref."""
        if not callable(reference):
            x_ref = real_number(owner, "reference", reference)
            return (x_ref, 0.0) if self._reference_rate else (x_ref,)
        try:
            x_ref, v_ref = reference(0.0)
        except (TypeError, ValueError) as error:
            raise InputTypeError(f"{owner}: reference(t) must return a pair (x_ref, v_ref); at t=0: {error}") from error
        real_number(owner, "reference(0)[0] (x_ref)", x_ref)
        real_number(owner, "reference(0)[1] (v_ref)", v_ref)
        if self._reference_rate:
            return lambda t: reference(t)
        return lambda t: (reference(t)[0],)

    def reference_inputs(self, lin):
        """x_ref, with v_ref = i w x_ref where the derivative takes the reference's rate (see :meth:`LinearController.reference_inputs`)."""
        references = super().reference_inputs(lin)
        if not self._reference_rate:
            return references
        (_, value, _), (_, rate, _) = references
        return [(self.name, value, rate)]

    @property
    def tracked(self):
        """The sensed signal beside x_ref."""
        return ((0, 0),)

    def reference_at(self, times):
        """Return the reference position and velocity at the given times (arrays of the shape of ``times``)."""
        times = np.asarray(times, dtype=float)
        if not callable(self._pair_reference):
            return np.full(times.shape, float(self._pair_reference)), np.zeros(times.shape)
        pairs = np.array([self._pair_reference(t) for t in times.ravel()], dtype=float).reshape(times.shape + (2,))
        return pairs[..., 0], pairs[..., 1]

    def __repr__(self):
        return (f"{type(self).__name__}(name={self.name!r}, sensor={self.sensor}, actuator={self.actuator}, kp={self.kp}, ki={self.ki}, "
                f"kd={self.kd})")


class PDController(PIDController):
    """A PD controller F = kp (x_ref - x) + kd (v_ref - v) added to an Exudyn system: a PID without states.

    ``x`` and ``v`` are the sensed signal and its rate (a coordinate marker:
    Exudyn's coordinate, i.e. the displacement from the reference
    configuration; a ``(child, parent)`` pair: their difference, e.g. a joint
    angle); ``F`` is a generalized force on the actuator (a pair: a joint
    torque, +F on the child, -F on the parent). Native items only: an
    ``ObjectGenericODE2`` with kp and kd in its stiffness and damping
    matrices, and a ``LoadCoordinate`` per actuated coordinate for
    kp x_ref + kd v_ref.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; the controller's items are added to it (before or after
        ``mbs.Assemble()``; assemble again before solving).
    sensor : exudyn.MarkerIndex, pair or Sensor
        A ``MarkerNodeCoordinate`` on the sensed coordinate, a
        ``(child, parent)`` pair of them, or a :class:`Sensor`.
    actuator : exudyn.MarkerIndex, pair or Actuator, optional
        The actuated coordinate(s); ``None`` (default) means collocated.
    kp : float
        Proportional gain [N/m, or N m/rad]. Negative gains are allowed
        (positive feedback).
    kd : float, optional
        Derivative gain [N s/m, or N m s/rad], default 0.
    reference : float or callable, optional
        Constant reference position ``x_ref`` (``v_ref = 0``), default 0, or a
        callable ``t -> (x_ref, v_ref)``. A callable runs in Python at every
        evaluation of the load; a constant costs nothing.
    saturation : float, optional
        Limit of the applied force |F| (transients only; see :class:`StateSpaceController`).
    name : str, optional
        Name used in time histories and Rerun entity paths; default
        ``"pd<i>"`` with ``i`` the controller's number in the system.

    Attributes
    ----------
    kp, kd : float
        The gains.
    sensor, actuator
        As given (the actuator: the sensor where collocated).
    sensor_coordinate, actuator_coordinate : tuple of int or None
        ``(node, local coordinate)`` of a single sensed or actuated coordinate.
    feedback : exudyn.ObjectIndex
        The ``ObjectGenericODE2`` carrying the feedback gains.
    load : exudyn.LoadIndex
        The ``LoadCoordinate`` carrying ``kp x_ref + kd v_ref`` (the first, for a pair actuator).
    """

    _prefix = "pd"
    _reference_loads = True

    def __init__(self, mbs, *, sensor, actuator=None, kp, kd=0.0, reference=0.0, saturation=None, name=None):
        super().__init__(mbs, sensor=sensor, actuator=actuator, kp=kp, kd=kd, saturation=saturation, reference=reference, name=name)

    @property
    def load(self):
        """The (first) ``LoadCoordinate`` of the reference term (None with kp = kd = 0)."""
        return self.loads[0] if self.loads else None

    @property
    def actuator_coordinate(self):
        """(node, coordinate) of a single actuated coordinate with weight 1, else None."""
        terms = self._actuators[0]
        return terms[0][0] if len(terms) == 1 and terms[0][1] == 1.0 else None

    def force(self, times, x, v):
        """Return the controller force kp (x_ref - x) + kd (v_ref - v) for the sensed signal x and its rate v.

        Parameters
        ----------
        times, x, v : array_like
            Times [s], sensed signal and its rate, of one shape.

        Returns
        -------
        numpy.ndarray
        """
        x_ref, v_ref = self.reference_at(times)
        return self.kp * (x_ref - np.asarray(x)) + self.kd * (v_ref - np.asarray(v))

    def __repr__(self):
        return f"PDController(name={self.name!r}, sensor={self.sensor}, actuator={self.actuator}, kp={self.kp}, kd={self.kd})"

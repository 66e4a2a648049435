"""The value object of a linearization: M, D, K with their coordinates and operating point."""

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
import scipy.sparse

from ..checks import nonnegative_number, real_number
from ..errors import InputTypeError, ParameterError


class CoordinateLabel(NamedTuple):
    """One coordinate of a linearization: an Exudyn node and the node's local coordinate.

    ``coordinate`` is the index of one of the node's ODE2 coordinates
    (``"node3/q2"``), or the name of a rotation increment (in space or in the
    body frame: :attr:`LinearizedSystem.rotation_frames`) of a
    rigid-body node (``"rx"``, ``"ry"``, ``"rz"``: ``"node3/rx"``), which
    replaces the node's rotation parameters where they are linearized as
    rotations (see :func:`exumodal.linearize`).
    """

    node: int | None
    coordinate: int | str

    def __str__(self):
        local = f"q{self.coordinate}" if isinstance(self.coordinate, (int, np.integer)) else str(self.coordinate)
        return local if self.node is None else f"node{self.node}/{local}"


def frozen_array(owner, name, value, shape):
    """``value`` as a read-only float array of the given shape with finite entries, or raise naming ``name``."""
    array = np.array(value, dtype=float)
    if array.shape != shape:
        raise ParameterError(f"{owner}: {name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{owner}: {name} must be finite, got non-finite entries at {np.argwhere(~np.isfinite(array)).tolist()}")
    array.setflags(write=False)
    return array


def frozen_sparse(owner, name, value, shape):
    """``value`` as a read-only ``scipy.sparse.csr_array`` of the given shape with finite entries, or raise naming ``name``."""
    matrix = scipy.sparse.csr_array(value, dtype=float, copy=True)
    if matrix.shape != shape:
        raise ParameterError(f"{owner}: {name} must have shape {shape}, got {matrix.shape}")
    matrix.sum_duplicates()
    if not np.all(np.isfinite(matrix.data)):
        entries = matrix.tocoo()
        bad = ~np.isfinite(entries.data)
        raise ParameterError(f"{owner}: {name} must be finite, got non-finite entries at {np.column_stack([entries.row[bad], entries.col[bad]]).tolist()}")
    for buffer in (matrix.data, matrix.indices, matrix.indptr):
        buffer.setflags(write=False)
    return matrix


def _frozen_dense(owner, name, value, shape):
    return frozen_array(owner, name, value.toarray() if scipy.sparse.issparse(value) else value, shape)


def _labels(owner, name, labels, count, default):
    labels = tuple(labels) if labels else default
    if len(labels) != count:
        raise ParameterError(f"{owner}: {name} must have {count} entries, got {len(labels)}")
    return tuple(label if type(label) is CoordinateLabel else CoordinateLabel(*label) for label in labels)


#: how an operating point was found
ORIGINS = ("initial", "static", "steady", "given")


@dataclass(frozen=True)
class OperatingPoint:
    """A state of an Exudyn system to linearize about, in Exudyn's global coordinates.

    Parameters
    ----------
    coordinates, velocities : array_like
        The ODE2 coordinates (displacements from the reference configuration,
        as Exudyn stores them) and their velocity coordinates, one per global
        ODE2 coordinate.
    time : float, optional
        The time [s] (loads that are functions of time are evaluated at it).
    first_order : array_like, optional
        The first-order (ODE1) coordinates, one per global ODE1 coordinate;
        default none.
    origin : str, optional
        How it was found: ``"initial"`` (the system's initial state),
        ``"static"`` (the static equilibrium under the model's loads),
        ``"steady"`` (the equilibrium of the forces with the spinning bodies'
        spin held) or ``"given"`` (default).
    """

    coordinates: np.ndarray
    velocities: np.ndarray
    time: float = 0.0
    first_order: np.ndarray = None
    origin: str = "given"

    def __post_init__(self):
        owner = "OperatingPoint"
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 (frozen dataclass)
        for name in ("coordinates", "velocities", "first_order"):
            value = np.zeros(0) if getattr(self, name) is None else getattr(self, name)
            put(name, frozen_array(owner, name, value, (np.size(value),)))
        if self.velocities.shape != self.coordinates.shape:
            raise ParameterError(f"{owner}: velocities must have shape {self.coordinates.shape} as the coordinates, got {self.velocities.shape}")
        put("time", real_number(owner, "time", self.time))
        if self.origin not in ORIGINS:
            raise ParameterError(f"{owner}: origin must be one of {ORIGINS}, got {self.origin!r}")

    def checked(self, owner, info):
        """This point, checked to fit a model (``info``: its :class:`.model.ModelInfo`)."""
        for name, size in (("coordinates", info.n), ("velocities", info.n), ("first_order", info.n_first_order)):
            if getattr(self, name).shape != (size,):
                raise ParameterError(f"{owner}: the operating point's {name} must have shape ({size},) for this model, got {getattr(self, name).shape}")
        return self


@dataclass(frozen=True)
class LinearizedSystem:
    """The linearized equations M q'' + D q' + K q = 0 about an operating point.

    The rows and columns of M, D, K are the coordinates named by ``labels``:
    the model's global ODE2 coordinates, or, where :func:`exumodal.linearize`
    wrote the equations in independent coordinates (coordinate partitioning,
    rotations as increments in space or in the body frame), those; ``to_model`` maps them to the
    model's coordinates (``model_labels``), in which mode shapes are reported.

    With constraints, the coordinates are also bound by
    ``constraint_jacobian @ q = 0``; ``K`` then includes the stiffness of the
    constraint reaction forces at the operating point's multipliers.

    M, D, K, ``constraint_jacobian`` and ``to_model`` are all dense (numpy
    arrays) or all sparse (``scipy.sparse.csr_array``, :attr:`is_sparse`):
    sparse if any of M, D, K is given sparse, as :func:`exumodal.linearize`
    returns them for large models. Either kind is read-only.

    Parameters
    ----------
    M, D, K : array_like or scipy.sparse matrix
        Mass, damping and stiffness matrices (n x n); need not be symmetric,
        ``M`` may be singular.
    labels : sequence of CoordinateLabel, optional
        What each row is; default ``q0, q1, ...``.
    coordinates, velocities, accelerations : array_like, optional
        The operating point in the model's coordinates (one value per model
        coordinate each); default zeros.
    time : float, optional
        The operating point's time [s].
    constraint_jacobian : array_like or scipy.sparse matrix, optional
        Jacobian of the algebraic constraints (m x n); default none.
    multipliers : array_like, optional
        The Lagrange multipliers of the model's algebraic equations at the
        operating point (Exudyn's order); default none.
    to_model : array_like or scipy.sparse matrix, optional
        (n_model x n): a small motion ``q`` of these coordinates moves the
        model's coordinates by ``to_model @ q``; default the identity.
    model_labels : sequence of CoordinateLabel, optional
        The model's coordinates, one per row of ``to_model``; default ``labels``.
    is_equilibrium : bool, optional
        Whether the operating point is an equilibrium (at rest, forces
        balanced); default True. Away from an equilibrium the frozen modes
        depend on the coordinates M, D, K are written in.
    uncertainty : float, optional
        Relative accuracy of M, D, K (errors over their norms) where they come
        from numerical derivatives; default 0: exact up to round-off. Error
        bounds of the modes account for it.
    controller_states : array_like of bool, optional
        Per model coordinate, whether it is a controller state (massless, in
        the controller's own units); default none.
    operating_point : OperatingPoint, optional
        The Exudyn state it was linearized about and how that was found, in
        all of Exudyn's coordinates (:func:`exumodal.linearize` sets it; rows
        a linearization leaves out, a classical analysis's controller states,
        are in it); default None: not known.
    rotation_frames : dict, optional
        {node: ``"spatial"`` or ``"body"``}: the frame of the increments
        (``rx``, ``ry``, ``rz``, ``tx``, ``ty``, ``tz``) each 3-D rigid-body node
        is written in, where its coordinates are increments; default none.
    spins : dict, optional
        {node: angular velocity [rad/s] at the operating point along the axes
        of that node's frame}, for the nodes of ``rotation_frames``; default none.
    controllers : tuple of str, optional
        The names of the exumodal controllers whose feedback M, D, K include
        (:func:`exumodal.linearize` with ``include_controllers=True``);
        default none.
    """

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    labels: tuple = ()
    coordinates: np.ndarray = None
    velocities: np.ndarray = None
    time: float = 0.0
    constraint_jacobian: np.ndarray = None
    multipliers: np.ndarray = None
    to_model: np.ndarray = None
    model_labels: tuple = ()
    accelerations: np.ndarray = None
    is_equilibrium: bool = True
    uncertainty: float = 0.0
    controller_states: np.ndarray = None
    operating_point: OperatingPoint = None
    rotation_frames: dict = None
    spins: dict = None
    controllers: tuple = ()

    def __post_init__(self):
        owner = "LinearizedSystem"
        sparse = any(scipy.sparse.issparse(getattr(self, name)) for name in ("M", "D", "K"))
        shape = self.M.shape if scipy.sparse.issparse(self.M) else np.shape(self.M)
        if len(shape) != 2 or shape[0] != shape[1]:
            raise ParameterError(f"{owner}: M must be a square matrix, got shape {tuple(shape)}")
        n = shape[0]
        frozen = frozen_sparse if sparse else _frozen_dense
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 (frozen dataclass)
        for name in ("M", "D", "K"):
            put(name, frozen(owner, name, getattr(self, name), (n, n)))
        put("labels", _labels(owner, "labels", self.labels, n, tuple(CoordinateLabel(None, i) for i in range(n))))
        if self.to_model is None:
            put("to_model", frozen(owner, "to_model", scipy.sparse.eye_array(n) if sparse else np.eye(n), (n, n)))
            put("model_labels", _labels(owner, "model_labels", self.model_labels, n, self.labels))
        else:
            rows = self.to_model.shape[0] if len(np.shape(self.to_model)) == 2 or scipy.sparse.issparse(self.to_model) else -1
            put("to_model", frozen(owner, "to_model", self.to_model, (rows, n)))
            put("model_labels", _labels(owner, "model_labels", self.model_labels, rows, ()))
        n_model = len(self.model_labels)
        for name in ("coordinates", "velocities", "accelerations"):
            value = getattr(self, name)
            put(name, frozen_array(owner, name, np.zeros(n_model) if value is None else value, (n_model,)))
        put("time", real_number(owner, "time", self.time))
        jacobian = self.constraint_jacobian
        if jacobian is None:
            jacobian = scipy.sparse.csr_array((0, n)) if sparse else np.zeros((0, n))
        elif not scipy.sparse.issparse(jacobian):
            jacobian = np.asarray(jacobian, dtype=float)
        m = jacobian.shape[0] if len(jacobian.shape) == 2 else 1
        put("constraint_jacobian", frozen(owner, "constraint_jacobian", jacobian, (m, n)))
        value = np.zeros(m) if self.multipliers is None else np.asarray(self.multipliers, dtype=float)
        put("multipliers", frozen_array(owner, "multipliers", value, (value.size,)))
        put("is_equilibrium", bool(self.is_equilibrium))
        put("uncertainty", nonnegative_number(owner, "uncertainty", self.uncertainty))
        mask = np.zeros(n_model, dtype=bool) if self.controller_states is None else np.array(self.controller_states, dtype=bool)
        if mask.shape != (n_model,):
            raise ParameterError(f"{owner}: controller_states must have one entry per model coordinate ({n_model}), got shape {mask.shape}")
        mask.setflags(write=False)
        put("controller_states", mask)
        if self.operating_point is not None and not isinstance(self.operating_point, OperatingPoint):
            raise InputTypeError(f"{owner}: operating_point must be an OperatingPoint or None, got {type(self.operating_point).__name__}")
        frames = dict(self.rotation_frames or {})
        for node, frame in frames.items():
            if frame not in ("spatial", "body"):
                raise ParameterError(f"{owner}: rotation_frames[{node}] must be 'spatial' or 'body', got {frame!r}")
        put("rotation_frames", frames)
        spins = {node: frozen_array(owner, f"spins[{node}]", spin, (3,)) for node, spin in (self.spins or {}).items()}
        if not spins.keys() <= frames.keys():
            raise ParameterError(f"{owner}: spins has nodes {sorted(spins.keys() - frames.keys())} that rotation_frames does not")
        put("spins", spins)
        put("controllers", tuple(str(name) for name in self.controllers))

    def without_coordinates(self, mask):
        """The system without the model coordinates of ``mask`` (bool per model coordinate), which nothing else may touch.

        Their rows and columns (and those of the coordinates of the
        linearization they map to) must be zero but for M, D, K's own
        diagonal blocks: removing them changes no other mode.
        """
        mask = np.asarray(mask, dtype=bool)
        removed = {label for label, drop in zip(self.model_labels, mask) if drop}
        keep_model = ~mask
        keep = np.array([label not in removed for label in self.labels], dtype=bool)
        pick = lambda A: A[keep][:, keep]  # noqa: E731 (numpy and scipy.sparse alike)
        return LinearizedSystem(
            M=pick(self.M),
            D=pick(self.D),
            K=pick(self.K),
            labels=[label for label, k in zip(self.labels, keep) if k],
            coordinates=self.coordinates[keep_model],
            velocities=self.velocities[keep_model],
            accelerations=self.accelerations[keep_model],
            time=self.time,
            constraint_jacobian=self.constraint_jacobian[:, keep],
            multipliers=self.multipliers,
            to_model=self.to_model[keep_model][:, keep],
            model_labels=[label for label, k in zip(self.model_labels, keep_model) if k],
            is_equilibrium=self.is_equilibrium,
            uncertainty=self.uncertainty,
            controller_states=self.controller_states[keep_model],
            operating_point=self.operating_point,
            rotation_frames=self.rotation_frames,
            spins=self.spins,
        )

    def to_statespace(self, *, inputs, outputs, name=None):
        """This system as a ``control.StateSpace`` from forces to signals: see :func:`exumodal.control.to_statespace`."""
        from ..control import to_statespace

        return to_statespace(self, inputs=inputs, outputs=outputs, name=name)

    @property
    def is_sparse(self):
        """True if M, D, K, ``constraint_jacobian`` and ``to_model`` are ``scipy.sparse.csr_array``."""
        return scipy.sparse.issparse(self.M)

    def to_dense(self):
        """This system with numpy arrays (for a small model: n x n of each is stored)."""
        if not self.is_sparse:
            return self
        names = ("M", "D", "K", "constraint_jacobian", "to_model")
        return replace(self, **{name: getattr(self, name).toarray() for name in names})

    def to_sparse(self):
        """This system with ``scipy.sparse.csr_array`` matrices."""
        if self.is_sparse:
            return self
        names = ("M", "D", "K", "constraint_jacobian", "to_model")
        return replace(self, **{name: scipy.sparse.csr_array(getattr(self, name)) for name in names})

    @property
    def size(self):
        """Number of coordinates n (rows of M)."""
        return self.M.shape[0]

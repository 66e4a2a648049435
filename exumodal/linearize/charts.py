"""The coordinates a linearization is written in: the model's own, or independent ones.

At an equilibrium the modes do not depend on the coordinates; away from it
the frozen modes do, and exumodal uses standard ones (see
:func:`exumodal.linearize`). A chart turns an :class:`.evaluation.Evaluation`
into the equations in its coordinates:

- :class:`ModelCoordinates`: the model's ODE2 coordinates with the
  constraints kept in the constraint Jacobian, first-order (ODE1)
  coordinates as massless rows after them;
- :class:`IndependentCoordinates`: every 3-D rigid body in increments of its
  motion, in space or in its body frame (:mod:`.increments`), the
  constraints eliminated by coordinate partitioning (:mod:`.partition`).

:func:`coordinate_chart` chooses one, once per linearization.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from .evaluation import matrix_norm
from .increments import NodeCharts
from .partition import Partition, reduced_matrices
from .system import LinearizedSystem


def relative_uncertainty(M, D, K, errors):
    """The error estimates (of D, K) relative to their matrices' scales (D's: max(||D||, sqrt(||M|| ||K||)))."""
    norm_M, norm_D, norm_K = (matrix_norm(A) for A in (M, D, K))
    scales = (max(norm_D, np.sqrt(norm_M * norm_K)), norm_K)
    return float(max((error / scale if scale > 0 else 0.0 for error, scale in zip(errors, scales)), default=0.0))


@dataclass(frozen=True)
class Equations:
    """The linearized equations in a chart's coordinates, with the operating point in the model's coordinates.

    ``errors`` estimate (2-norms) the errors of (D, K); ``to_model`` maps the
    chart's coordinates to the model's (None: they are the model's);
    ``written_in`` says which coordinates they are, in words; ``rotation_frames`` and ``spins``
    the frame of each rigid node's increments and its angular velocity along that frame's axes.
    """

    M: object
    D: object
    K: object
    labels: tuple
    errors: tuple
    coordinates: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    written_in: str
    constraint_jacobian: object = None
    to_model: object = None
    model_labels: tuple = ()
    rotation_frames: dict = None
    spins: dict = None

    def system(self, **fields):
        """The :class:`LinearizedSystem` of these equations; ``fields``: the others (time, multipliers, ...)."""
        return LinearizedSystem(
            M=self.M,
            D=self.D,
            K=self.K,
            labels=self.labels,
            constraint_jacobian=self.constraint_jacobian,
            to_model=self.to_model,
            model_labels=self.model_labels,
            coordinates=self.coordinates,
            velocities=self.velocities,
            accelerations=self.accelerations,
            uncertainty=relative_uncertainty(self.M, self.D, self.K, self.errors),
            rotation_frames=self.rotation_frames,
            spins=self.spins,
            **fields,
        )


def with_first_order(M, D, K, G, first):
    """M, D, K, G of the ODE2 coordinates q and first-order ones x (x' = f1) together, x as massless rows.

    Linearized, x' - df1/dq q - df1/dq' q' - df1/dx x = 0 and the ODE2 rows
    gain -df2/dx x: M = diag(M, 0), D = [[D, 0], [-df1/dq', I]],
    K = [[K, -df2/dx], [-df1/dq, -df1/dx]]; the constraints do not act on x.
    """
    n1 = len(first.rates)
    zeros = np.zeros((M.shape[0], n1))
    return (
        np.block([[M, zeros], [zeros.T, np.zeros((n1, n1))]]),
        np.block([[D, zeros], [-first.rates_by_v, np.eye(n1)]]),
        np.block([[K, -first.forces_by_x], [-first.rates_by_q, -first.rates_by_x]]),
        np.hstack([G, np.zeros((G.shape[0], n1))]),
    )


class ModelCoordinates:
    """The model's coordinates: K includes the preloaded constraints' stiffness, G stays as the constraints."""

    def __init__(self, info):
        self.info = info

    def equations(self, evaluation):
        """The :class:`Equations` of ``evaluation`` in the model's coordinates (and first-order rows, where it has them)."""
        e, point = evaluation, evaluation.point
        M, D, K, G = e.M, e.D, e.K + e.K_constraints, e.G
        labels, coordinates, velocities, accelerations = self.info.labels, point.coordinates, point.velocities, e.accelerations
        if e.first_order is not None:
            M, D, K, G = with_first_order(M, D, K, G, e.first_order)
            labels = labels + self.info.first_order_labels
            coordinates = np.concatenate([coordinates, e.first_order.coordinates])
            velocities = np.concatenate([velocities, e.first_order.rates])
            accelerations = np.concatenate([accelerations, np.zeros(len(e.first_order.rates))])
        return Equations(
            M, D, K, labels, e.errors, coordinates, velocities, accelerations, "the model's coordinates", constraint_jacobian=G, model_labels=labels
        )


class IndependentCoordinates:
    """Independent coordinates: 3-D rigid bodies as increments (in space or their body frame), the constraints eliminated
    (dense only).

    ``independent``: the coordinates a user chose (see :func:`exumodal.linearize`), or None (a pivoted
    factorization of the constraint Jacobian chooses); ``rotation_frame``: the frame of the rigid bodies'
    increments (:data:`.increments.ROTATION_FRAMES`).
    """

    def __init__(self, model, independent=None, rotation_frame=None):
        self.model, self.independent, self.rotation_frame = model, independent, rotation_frame

    def equations(self, evaluation):
        """The :class:`Equations` of ``evaluation`` (dense) in the independent coordinates."""
        e, point, model = evaluation, evaluation.point, self.model
        charts = NodeCharts(model.info, point, self.rotation_frame, model.rigid_body_inertias)
        with model.session(point):
            partition = Partition(model, charts, self.independent)
            rates = [rate[partition.independent] for rate in charts.operating_rates(e.accelerations)]
            residual = e.M @ e.accelerations - e.forces
            reduced = reduced_matrices(partition, rates, (e.M, e.D, e.K, residual), e.errors)
        written_in = "the independent coordinates " + ", ".join(str(label) for label in partition.labels)
        if charts.frames:
            where = {"spatial": "in space", "body": "in the body frame"}
            groups = {frame: [str(node) for node, f in charts.frames.items() if f == frame] for frame in where}
            written_in += " (rigid-body increments " + "; ".join(
                f"{where[frame]}: node{'s' if len(nodes) > 1 else ''} " + (", ".join(nodes) if len(nodes) <= 4 else f"{nodes[0]} ... {nodes[-1]} ({len(nodes)})")
                for frame, nodes in groups.items() if nodes
            ) + ")"
        return Equations(
            reduced.M, reduced.D, reduced.K, partition.labels, reduced.errors, point.coordinates, point.velocities, e.accelerations, written_in,
            to_model=reduced.to_model, model_labels=model.info.labels, rotation_frames=charts.frames, spins=charts.spins,
        )


def coordinate_chart(model, evaluation, equilibrium, independent=None, rotation_frame=None):
    """The chart a linearization is written in (:class:`ModelCoordinates` or :class:`IndependentCoordinates`).

    The model's coordinates unless ``independent`` is given, or 3-D rigid bodies are away from an equilibrium
    (or are Exudyn's Lie-group nodes, whose velocities are angular velocities), or constraints are nonlinear
    away from an equilibrium (with linear ones the null space is exact away from equilibria too).
    """
    info = model.info
    rotations = info.rotation_node_types
    own = (
        independent is None
        and (not rotations or (equilibrium and not info.lie_group_rotations))
        and (equilibrium or not evaluation.curved_constraints)
    )
    if own:
        return ModelCoordinates(info)
    if evaluation.first_order is not None:
        raise ModelError(
            f"{model.owner}: first-order (ODE1) coordinates are linearized in the model's coordinates only: not with "
            "independent=, 3-D rigid bodies, or constraints away from an equilibrium"
        )
    return IndependentCoordinates(model, independent, rotation_frame)

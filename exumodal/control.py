"""python-control interop: a linearization as a ``control.StateSpace``, a python-control controller as an Exudyn item.

python-control (the optional extra ``exumodal[control]``) has no descriptor
(E) matrix, so an export eliminates the massless rows (controller states and
other first-order rows): with M = [[M_pp, 0], [0, 0]] and D_zz regular, the
massless coordinates z follow z' = -D_zz^-1 (D_zp q_p' + K_zp q_p + K_zz z - B_z u),
and the states are (q_p, q_p', z).
"""

import re
from dataclasses import dataclass

import numpy as np

from .controllers import StateSpaceController
from .errors import InputTypeError, ModelError, ParameterError
from .linearize import LinearizedSystem, massless_coordinates

# python-control's default names of systems, which say nothing of the controller
_GENERIC_NAME = re.compile(r"^sys\[\d+\]$")


def _control():
    try:
        import control
    except ImportError as error:
        raise ImportError("exumodal's python-control interop needs python-control: pip install 'exumodal[control]'") from error
    return control


@dataclass(frozen=True)
class Velocity:
    """An output of :func:`to_statespace` that is the velocity of a coordinate (or of a combination ``{label: weight}``)."""

    of: object


def coordinate_weights(lin, owner, role, spec):
    """The row of weights over ``lin``'s coordinates of a signal, and its name (None for a combination).

    ``spec`` is a coordinate label (or its text, ``"node1/q0"``), an index
    into the coordinates, or a mapping ``{label: weight}`` (a joint torque:
    ``{child: 1, parent: -1}``); errors name ``owner`` and the ``role``
    ("input", "output").
    """
    items = spec.items() if isinstance(spec, dict) else [(spec, 1.0)]
    names = [str(label) for label in lin.labels]
    row = np.zeros(lin.size)
    for label, weight in items:
        if isinstance(label, (int, np.integer)) and not isinstance(label, bool) and 0 <= label < lin.size:
            index = int(label)
        elif str(label) in names:
            index = names.index(str(label))
        else:
            raise ParameterError(f"{owner}: {role} {label!r} is not a coordinate of the linearization; it has {', '.join(names)}")
        if isinstance(weight, bool) or not isinstance(weight, (int, float, np.integer, np.floating)) or not np.isfinite(weight):
            raise ParameterError(f"{owner}: {role} {spec!r}: a weight must be a finite number, got {weight!r}")
        row[index] += float(weight)
    name = names[int(np.flatnonzero(row)[0])] if not isinstance(spec, dict) else None
    return row, name


def to_statespace(lin, *, inputs, outputs, name=None):
    """The linearized system as a ``control.StateSpace`` from generalized forces to sensed signals.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearization, without constraints (linearize a constrained model
        with ``independent=`` for coordinates that need none); a sparse one
        is made dense, as the state space is.
    inputs : sequence
        The forces u: a coordinate label (``"node1/q0"``, a
        :class:`exumodal.CoordinateLabel`, an index), a unit force on it, or a
        mapping ``{label: weight}`` (a joint torque: ``{child: 1, parent: -1}``).
    outputs : sequence
        The signals y: a label or mapping as for ``inputs`` (coordinates), or
        :class:`Velocity` of one (velocities).
    name : str, optional
        The system's name.

    Returns
    -------
    control.StateSpace
        States (q_p, q_p', z): the coordinates with mass, named after their
        labels, their velocities (``<label>_t``), and the massless
        coordinates (controller states); inputs and outputs named after their
        labels (``u<k>``, ``y<k>`` for combinations). With
        ``include_controllers=False`` the open loop, else the closed loop
        seen from further forces.

    Raises
    ------
    ModelError
        If the linearization has constraints, or a massless coordinate has no
        first-order equation of its own (D_zz singular).
    """
    control = _control()
    owner = "to_statespace"
    if not isinstance(lin, LinearizedSystem):
        raise InputTypeError(f"{owner}: lin must be a LinearizedSystem, got {type(lin).__name__}")
    lin = lin.to_dense()  # python-control's state space is dense
    if lin.constraint_jacobian.shape[0]:
        raise ModelError(f"{owner}: the linearization has {lin.constraint_jacobian.shape[0]} constraints: linearize with independent= coordinates")
    if isinstance(inputs, (str, dict)) or isinstance(outputs, (str, dict)):
        raise InputTypeError(f"{owner}: inputs and outputs must be sequences of signals, e.g. ['node1/q0']")
    B_rows, input_names = zip(*[coordinate_weights(lin, owner, "input", spec) for spec in inputs]) if inputs else ((), ())
    B = np.array(B_rows).reshape(-1, lin.size).T
    output_rows = []
    for spec in outputs:
        rate = isinstance(spec, Velocity)
        row, label = coordinate_weights(lin, owner, "output", spec.of if rate else spec)
        output_rows.append((row, rate, None if label is None else label + ("_t" if rate else "")))

    M, D, K = lin.M, lin.D, lin.K
    z = massless_coordinates(M)
    p = ~z
    D_zz = D[np.ix_(z, z)]
    if z.any() and np.linalg.matrix_rank(D_zz) < z.sum():
        names = ", ".join(str(label) for label, massless in zip(lin.labels, z) if massless)
        raise ModelError(f"{owner}: the massless coordinates {names} have no first-order equation of their own (D_zz is singular)")
    np_, nz = int(p.sum()), int(z.sum())
    # z' = -D_zz^-1 (D_zp v + K_zp q + K_zz z - B_z u)
    Z = -np.linalg.solve(D_zz, np.hstack([K[np.ix_(z, p)], D[np.ix_(z, p)], K[np.ix_(z, z)], -B[z]])) if nz else np.zeros((0, 2 * np_ + B.shape[1]))
    z_q, z_v, z_z, z_u = np.split(Z, [np_, 2 * np_, 2 * np_ + nz], axis=1)
    # M_pp v' = B_p u - K_pp q - D_pp v - K_pz z - D_pz z'
    M_inverse = np.linalg.inv(M[np.ix_(p, p)])
    D_pz = D[np.ix_(p, z)]
    v_q = M_inverse @ (-K[np.ix_(p, p)] - D_pz @ z_q)
    v_v = M_inverse @ (-D[np.ix_(p, p)] - D_pz @ z_v)
    v_z = M_inverse @ (-K[np.ix_(p, z)] - D_pz @ z_z)
    v_u = M_inverse @ (B[p] - D_pz @ z_u)
    A = np.block([[np.zeros((np_, np_)), np.eye(np_), np.zeros((np_, nz))], [v_q, v_v, v_z], [z_q, z_v, z_z]])
    B_state = np.vstack([np.zeros((np_, B.shape[1])), v_u, z_u])
    # outputs: positions read q_p and z; velocities read v and z' (a row of the state equations)
    C, D_out = [], []
    for row, rate, _ in output_rows:
        if rate:
            C.append(np.concatenate([np.zeros(np_), row[p], np.zeros(nz)]) + row[z] @ np.hstack([z_q, z_v, z_z]))
            D_out.append(row[z] @ z_u)
        else:
            C.append(np.concatenate([row[p], np.zeros(np_), row[z]]))
            D_out.append(np.zeros(B.shape[1]))
    labels = [str(label) for label in lin.labels]
    states = [label for label, keep in zip(labels, p) if keep]
    states += [f"{label}_t" for label in states] + [label for label, massless in zip(labels, z) if massless]
    return control.ss(
        A,
        B_state,
        np.array(C).reshape(len(output_rows), -1),
        np.array(D_out).reshape(len(output_rows), B.shape[1]),
        states=states,
        inputs=[label or f"u{k}" for k, label in enumerate(input_names)],
        outputs=[label or f"y{k}" for k, (_, _, label) in enumerate(output_rows)],
        **({} if name is None else dict(name=name)),
    )


def from_controller(mbs, system, *, sensors, actuators=None, reference=None, saturation=None, name=None):
    """Add a controller designed in python-control to an Exudyn system, as a :class:`exumodal.StateSpaceController`.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system.
    system : control.StateSpace or control.TransferFunction
        A continuous-time controller from the error e = r - y (its inputs,
        one per sensor) to the forces u (its outputs, one per actuator);
        a transfer function is realized by python-control (``control.ss``).
    sensors, actuators, reference, saturation
        As for :class:`exumodal.StateSpaceController`.
    name : str, optional
        Default the system's name unless it is python-control's generic ``sys[k]``.

    Returns
    -------
    StateSpaceController
    """
    control = _control()
    owner = "from_controller"
    if not isinstance(system, (control.StateSpace, control.TransferFunction)):
        raise InputTypeError(f"{owner}: system must be a control.StateSpace or control.TransferFunction, got {type(system).__name__}")
    if system.dt not in (0, None):
        raise ParameterError(f"{owner}: system must be continuous-time (dt = 0), got dt = {system.dt}")
    system = control.ss(system)
    if name is None and not _GENERIC_NAME.match(system.name):
        name = system.name
    A, B, C, D = (np.asarray(matrix, dtype=float) for matrix in (system.A, system.B, system.C, system.D))
    nz = A.shape[0]
    return StateSpaceController(
        mbs, sensors=sensors, actuators=actuators, A=A if nz else None, B=B if nz else None, C=C if nz else None, D=D,
        reference=reference, saturation=saturation, name=name,
    )

"""State-space realizations of linear controllers, and the blocks PID controllers are made of.

A realization maps sensed signals ``y`` and their references ``r`` to
generalized forces ``u`` through controller states ``x``::

    x' = A x + B_r r - B_y y,        u = C x + D_r r - D_y y

A controller on the error ``e = r - y`` (exumodal's sign convention, see
:class:`exumodal.StateSpaceController`) has ``B_r = B_y = B`` and
``D_r = D_y = D``; a low-pass on the measurement filters ``y`` but not ``r``,
which is why the two paths are kept apart. The references may be more than
the signals: a derivative acting on a filtered measurement needs the
reference's rate, which has no signal of its own.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Realization:
    """x' = A x + B_r r - B_y y, u = C x + D_r r - D_y y (nz states, ns signals, nr references, nu forces)."""

    A: np.ndarray
    B_y: np.ndarray
    B_r: np.ndarray
    C: np.ndarray
    D_y: np.ndarray
    D_r: np.ndarray

    @classmethod
    def on_error(cls, A, B, C, D):
        """The realization of x' = A x + B e, u = C x + D e with e = r - y."""
        return cls(A=A, B_y=B, B_r=B, C=C, D_y=D, D_r=D)

    @property
    def n_states(self):
        """Number of controller states nz."""
        return self.A.shape[0]

    def lagged(self, time_constants):
        """The forces through a first-order lag each, tau u_a' + u_a = u (one time constant > 0 per force).

        The lagged forces u_a become states, after the controller's own ones.
        """
        lag = 1.0 / np.asarray(time_constants, dtype=float)
        nz, nu = self.n_states, self.C.shape[0]
        return Realization(
            A=np.block([[self.A, np.zeros((nz, nu))], [lag[:, None] * self.C, -np.diag(lag)]]),
            B_y=np.vstack([self.B_y, lag[:, None] * self.D_y]),
            B_r=np.vstack([self.B_r, lag[:, None] * self.D_r]),
            C=np.hstack([np.zeros((nu, nz)), np.eye(nu)]),
            D_y=np.zeros_like(self.D_y),
            D_r=np.zeros_like(self.D_r),
        )

    def after(self, A_f, B_f, C_f, D_f):
        """This controller acting on a prefiltered measurement: y_c = C_f w + D_f y with w' = A_f w + B_f y.

        Its own signals become the filter's outputs (the references are
        unchanged); the filter states w come first.
        """
        nw, nz = A_f.shape[0], self.n_states
        return Realization(
            A=np.block([[A_f, np.zeros((nw, nz))], [-self.B_y @ C_f, self.A]]),
            B_y=np.vstack([-B_f, self.B_y @ D_f]),
            B_r=np.vstack([np.zeros((nw, self.B_r.shape[1])), self.B_r]),
            C=np.hstack([-self.D_y @ C_f, self.C]),
            D_y=self.D_y @ D_f,
            D_r=self.D_r,
        )


def pid(kp, ki, kd, derivative_filter):
    """The realization of u = kp e + ki integral(e) + kd s / (1 + derivative_filter s) e on the error e.

    States: the integral of e (if ki != 0), then the derivative filter's
    state (if kd != 0 and derivative_filter > 0). The inputs are (e, e') for
    an unfiltered derivative (kd != 0, no filter), which needs the rate, else e alone.
    """
    A, B, C = [], [], []
    n_inputs = 2 if kd and not derivative_filter > 0 else 1
    D = np.zeros((1, n_inputs))
    D[0, 0] = kp
    if ki:
        A.append(0.0), B.append(1.0), C.append(ki)
    filtered = kd and derivative_filter > 0
    if filtered:  # kd s / (1 + T s) = (kd / T) (1 - 1 / (1 + T s)): state x_d' = (e - x_d) / T
        A.append(-1.0 / derivative_filter), B.append(1.0 / derivative_filter), C.append(-kd / derivative_filter)
        D[0, 0] += kd / derivative_filter
    elif kd:
        D[0, 1] = kd
    nz = len(A)
    B_matrix = np.zeros((nz, n_inputs))
    B_matrix[:, 0] = B
    return Realization.on_error(np.diag(A).reshape(nz, nz), B_matrix, np.array(C, dtype=float).reshape(1, nz), D)


def low_pass(time_constant, with_rate):
    """A first-order low-pass on one measurement y: w' = (y - w) / T, outputs w (and its rate (y - w) / T).

    Returns (A_f, B_f, C_f, D_f) for :meth:`Realization.after`.
    """
    rate = 1.0 / time_constant
    outputs_C, outputs_D = [[1.0]], [[0.0]]
    if with_rate:
        outputs_C.append([-rate]), outputs_D.append([rate])
    return np.array([[-rate]]), np.array([[rate]]), np.array(outputs_C), np.array(outputs_D)

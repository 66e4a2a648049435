"""How much of each mode is the controllers': the participation of controller states against mechanics.

A controller state has its own units (an integrator's m s, a filter's
m), so no norm of a mode shape compares it with a displacement. The
participation factors of modal analysis (Perez-Arriaga, Verghese and
Schweppe, IEEE Trans. PAS 101(9), 1982) do not depend on units: for the
quadratic problem, with right and left eigenvectors x, y of
P(lambda) = lambda^2 M + lambda D + K,

    p_j = conj(y_j) [P'(lambda) x]_j / (y^H P'(lambda) x),    P'(lambda) = 2 lambda M + D,

sum to 1 over the coordinates (for a first-order system they are the
classical ones, conj(y_j) x_j / y^H x; a coordinate with mass sums its
position and velocity states), and the sum over a group of coordinates does
not change with any change of coordinates within the group: a controller's
realization does not matter. The controllers' share of a mode is
|p_c| / (|p_c| + |1 - p_c|) with p_c the sum over the controller states: 0
for a structural mode that no controller state takes part in, 1 for a mode
of the controller alone (a slow integrator).
"""

import numpy as np


def controller_participation(lin, eigenvalues, right, left):
    """Per mode, the controllers' share of it (see the module); None for a system without controller states.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearization the modes are of (dense or sparse).
    eigenvalues : numpy.ndarray
        lambda per mode.
    right, left : numpy.ndarray
        The right and left eigenvectors x, y per mode (columns) in the
        linearization's coordinates (``lin.labels``): P(lambda) x = 0 and
        y^H P(lambda) = 0 (with constraints, both in their null space).

    Returns
    -------
    numpy.ndarray or None
    """
    states = {label for label, state in zip(lin.model_labels, lin.controller_states) if state}
    if not states:
        return None
    mask = np.array([label in states for label in lin.labels], dtype=bool)
    terms = left.conj() * (2.0 * eigenvalues * (lin.M @ right) + lin.D @ right)
    total, controller = terms.sum(axis=0), terms[mask].sum(axis=0)
    share = np.divide(controller, total, out=np.zeros_like(controller), where=total != 0)
    return np.abs(share) / (np.abs(share) + np.abs(1.0 - share))  # |s| + |1 - s| >= 1

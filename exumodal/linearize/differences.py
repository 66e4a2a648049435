"""Finite differences: the one place the linearization differentiates numerically.

Exudyn's Jacobians leave out some terms (the stiffness of preloaded
constraints, d(M(q) a)/dq, the loads' dependence on coordinates a user
function reads), and the charts' maps are geometry: these are differentiated
here, along a direction of a vector argument, by one of four stencils.
"""

import numpy as np

#: (offsets, weights): f'(0) ~ sum w f(s h) / h
CENTRAL_2 = ((-1.0, 1.0), (-0.5, 0.5))
CENTRAL_4 = ((-2.0, -1.0, 1.0, 2.0), (1.0 / 12.0, -8.0 / 12.0, 8.0 / 12.0, -1.0 / 12.0))
#: sixth-order: steps ten times larger than the fourth-order stencil's at the same truncation, a tenth of its round-off
CENTRAL_6 = ((-3.0, -2.0, -1.0, 1.0, 2.0, 3.0), (-1.0 / 60.0, 3.0 / 20.0, -3.0 / 4.0, 3.0 / 4.0, -3.0 / 20.0, 1.0 / 60.0))
#: one-sided, for a variable that must not go below its value (time at t = 0)
FORWARD_2 = ((0.0, 1.0, 2.0), (-1.5, 2.0, -0.5))


def directional(function, x0, direction, stencil=CENTRAL_2, center=None):
    """The derivative of ``function`` at ``x0`` along ``direction`` times its length: sum w (f(x0 + s d) - c).

    ``direction`` is the step (its length the difference's step size); divide by that length for
    the derivative. ``center`` (f(x0), where known) is subtracted from each value, so that what
    does not change differences to exactly zero. ``function`` may change state (an Exudyn
    system's); the caller restores it.
    """
    offsets, weights = stencil
    x0, direction = np.asarray(x0, dtype=float), np.asarray(direction, dtype=float)
    total = 0.0
    for offset, weight in zip(offsets, weights):
        if weight:
            value = np.asarray(function(x0 + offset * direction))
            total = total + weight * (value if center is None else value - center)
    return total


def columns(function, x0, indices, steps, stencil=CENTRAL_2):
    """d function / d x_j at ``x0`` for j in ``indices`` (steps ``steps[k]`` for the k-th), as the columns of a matrix."""
    derivatives = []
    for index, step in zip(indices, steps):
        direction = np.zeros(len(x0))
        direction[index] = step
        derivatives.append(np.ravel(directional(function, x0, direction, stencil)) / step)
    return np.array(derivatives).T.reshape(-1, len(derivatives))


def relative_steps(x0, indices, relative_step):
    """Steps of ``relative_step`` times max(1, |x0_j|) for each index j."""
    return relative_step * np.maximum(1.0, np.abs(np.asarray(x0, dtype=float)[np.asarray(indices, dtype=int)]))


def columns_with_error(function, x0, indices, steps):
    """:func:`columns` by the fourth-order stencil, with an estimate of each column's error: the change of the
    fourth-order difference at twice the step (which shares the points at +-2 h, so two more per column).

    That change is 15 times the truncation error at the step and carries round-off of the same size as the
    difference's own: an estimate from above of both, measured where they are (round-off grows with the
    size of the quantities differenced, e.g. accelerations of a fast spin).
    """
    derivatives, errors = [], []
    for index, step in zip(indices, steps):
        direction = np.zeros(len(x0))
        direction[index] = step
        values = {offset: np.ravel(function(x0 + offset * direction)) for offset in (-4.0, -2.0, -1.0, 1.0, 2.0, 4.0)}
        fine = (values[-2.0] - 8.0 * values[-1.0] + 8.0 * values[1.0] - values[2.0]) / (12.0 * step)
        coarse = (values[-4.0] - 8.0 * values[-2.0] + 8.0 * values[2.0] - values[4.0]) / (24.0 * step)
        derivatives.append(fine)
        errors.append(np.abs(fine - coarse))
    shape = (-1, len(derivatives))
    return np.array(derivatives).T.reshape(shape), np.array(errors).T.reshape(shape)

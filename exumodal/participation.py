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
import scipy.linalg


def _left_vector(pencil, eigenvalue):
    """y with P(lambda)^H y = 0, by one step of inverse iteration (the singular vector where P(lambda) is exactly singular)."""
    M, D, K = pencil
    P = eigenvalue**2 * M + eigenvalue * D + K
    with np.errstate(all="ignore"):
        try:
            y = scipy.linalg.lu_solve(scipy.linalg.lu_factor(P.conj().T, check_finite=False), np.ones(len(P), dtype=complex))
        except (scipy.linalg.LinAlgError, ValueError):
            y = None
    if y is None or not np.all(np.isfinite(y)) or not np.any(y):
        return scipy.linalg.svd(P)[0][:, -1]
    return y / np.linalg.norm(y)


def controller_participation(lin, eigenvalues, shapes):
    """Per mode, the controllers' share of it (see the module); None for a system without controller states.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearization the modes are of.
    eigenvalues : numpy.ndarray
        lambda per mode.
    shapes : numpy.ndarray
        The right eigenvectors in the model's coordinates (columns).

    Returns
    -------
    numpy.ndarray or None
    """
    states = {label for label, state in zip(lin.model_labels, lin.controller_states) if state}
    if not states:
        return None
    from .eigen import constraint_basis  # eigen imports this module: a local import breaks the cycle

    basis = constraint_basis(lin.constraint_jacobian)
    mask = np.array([label in states for label in lin.labels], dtype=bool)
    # the shapes in the linearization's coordinates, then in the constraints' null space
    right = shapes if lin.to_model.shape[0] == lin.to_model.shape[1] and np.array_equal(lin.to_model, np.eye(lin.size)) else np.linalg.lstsq(lin.to_model, shapes, rcond=None)[0]
    reduced = tuple(basis.T @ A @ basis for A in (lin.M, lin.D, lin.K))
    shares = np.zeros(len(eigenvalues))
    for k, eigenvalue in enumerate(eigenvalues):
        x = basis @ (basis.T @ right[:, k])
        y = basis @ _left_vector(reduced, eigenvalue)
        terms = y.conj() * ((2.0 * eigenvalue * lin.M + lin.D) @ x)
        total = terms.sum()
        controller = terms[mask].sum() / total if total != 0 else 0.0
        shares[k] = abs(controller) / (abs(controller) + abs(1.0 - controller)) if controller != 0 else 0.0
    return shares

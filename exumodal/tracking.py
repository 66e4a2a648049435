"""Mode tracking: the same mode followed from one analysis to the next, where modes cross and veer.

Modes are numbered by natural frequency in each :class:`ModalResult`; along a
parameter sweep or a trajectory two modes that cross swap numbers. Here each
mode of an analysis is matched to a mode of a reference analysis (the
previous point) by a linear assignment (``scipy.optimize.linear_sum_assignment``)
on the cost

    (1 - MAC(phi_i, phi_j)) + |lambda_i - lambda_j| / max(|lambda_i|, |lambda_j|)

the modal assurance criterion of the shapes (1 for parallel shapes, 0 for
orthogonal ones) plus the relative distance of the eigenvalues, which
decides where the shapes cannot (a one-coordinate model, modes of nearly
the same shape). A pair is accepted only with a MAC of at least
:data:`MIN_MAC`; a mode left without a partner (an oscillatory mode that
splits into two overdamped ones, a mode entering the ``n_modes`` window)
starts a new track.

- Crossing modes (uncoupled: their shapes do not change) keep their
  tracks, since their MAC is 1 with themselves and 0 with each other.
- Veering modes (weakly coupled: the eigenvalue curves approach and turn
  away while the shapes rotate into each other) are followed along the
  eigenvalue branches where the points resolve the veering (the shapes
  rotate a little from point to point), and by their shapes where a step
  jumps over it (then they behave as if they crossed).
- At a repeated eigenvalue the shapes are any basis of its eigenspace: the
  reference shape of such a mode is kept from the point before, so that the
  modes are told apart again behind it.
- Where two analyses have different coordinates (a parameter changes the
  mesh), modes are matched by their eigenvalues alone.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .errors import InputTypeError, ParameterError
from .results import ModalResult

#: the least MAC of two shapes matched as the same mode
MIN_MAC = 0.5
#: eigenvalues closer than this (relative) are repeated: their shapes are not a reference
REPEATED = 1e-8


def mac(shapes_a, shapes_b):
    """The modal assurance criterion of every pair of shapes of two sets.

    Parameters
    ----------
    shapes_a, shapes_b : array_like
        Mode shapes, one column each (n x p and n x q), real or complex.

    Returns
    -------
    numpy.ndarray
        (p x q): MAC[i, j] = |a_i^H b_j|^2 / ((a_i^H a_i) (b_j^H b_j)), in
        [0, 1]; 1 for shapes that differ by a (complex) factor, 0 for
        orthogonal ones; 0 where a shape is zero.

    Raises
    ------
    ParameterError
        If the two sets do not have the same number of rows.
    """
    a, b = np.atleast_2d(np.asarray(shapes_a)), np.atleast_2d(np.asarray(shapes_b))
    if a.ndim != 2 or b.ndim != 2 or a.shape[0] != b.shape[0]:
        raise ParameterError(f"mac: the shapes must be two matrices with the same number of rows, got shapes {a.shape} and {b.shape}")
    norms = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    products = np.abs(a.conj().T @ b) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norms > 0, products / np.where(norms > 0, norms, 1.0), 0.0)


def _relative_distances(a, b):
    """|a_i - b_j| / max(|a_i|, |b_j|), 0 where both are 0."""
    scale = np.maximum(np.abs(a)[:, None], np.abs(b)[None, :])
    distance = np.abs(a[:, None] - b[None, :])
    return np.where(scale > 0, distance / np.where(scale > 0, scale, 1.0), 0.0)


def _repeated(eigenvalues):
    """Per mode, whether another mode has (nearly) the same eigenvalue."""
    distances = _relative_distances(eigenvalues, eigenvalues)
    np.fill_diagonal(distances, np.inf)
    return np.any(distances <= REPEATED, axis=1)


@dataclass(frozen=True)
class Tracks:
    """The tracks of the modes of one analysis, the reference for the next.

    Attributes
    ----------
    columns : numpy.ndarray of int
        Per mode of the analysis (in its order), the number of its track.
    eigenvalues : numpy.ndarray of complex
        Per mode, its eigenvalue.
    shapes : numpy.ndarray of complex
        Per mode (column), the shape the next analysis is compared with: its
        own, or at a repeated eigenvalue the one its track had before.
    labels : tuple
        The coordinates of the shapes' rows.
    """

    columns: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    labels: tuple


def follow(reference, result, next_column):
    """Match the modes of ``result`` to the tracks of a reference analysis.

    Parameters
    ----------
    reference : Tracks or None
        The tracks of the reference analysis (the previous point); None: all
        modes start new tracks.
    result : ModalResult
        The modes to match.
    next_column : int
        The number the first new track gets.

    Returns
    -------
    tracks : Tracks
        The tracks of ``result``'s modes.
    next_column : int
        The number of the next new track.
    """
    eigenvalues = np.asarray(result.eigenvalues)
    columns = np.full(len(eigenvalues), -1)
    shapes = result.shapes
    if reference is not None and len(reference.columns) and len(eigenvalues):
        same_coordinates = tuple(reference.labels) == tuple(result.labels)
        if same_coordinates:
            similarity = mac(reference.shapes, shapes)
        else:  # other coordinates (another mesh): the eigenvalues decide
            similarity = np.ones((len(reference.columns), len(eigenvalues)))
        cost = (1.0 - similarity) + _relative_distances(reference.eigenvalues, eigenvalues)
        rows, matched = scipy.optimize.linear_sum_assignment(cost)
        accepted = similarity[rows, matched] >= MIN_MAC
        rows, matched = rows[accepted], matched[accepted]
        columns[matched] = reference.columns[rows]
        # a repeated eigenvalue's shapes are an arbitrary basis of its eigenspace: keep the track's shape
        keep = _repeated(eigenvalues)[matched] if same_coordinates else np.zeros(len(matched), dtype=bool)
        if keep.any():
            shapes = shapes.copy()
            shapes[:, matched[keep]] = reference.shapes[:, rows[keep]]
    new = np.flatnonzero(columns < 0)
    columns[new] = next_column + np.arange(len(new))
    return Tracks(columns=columns, eigenvalues=eigenvalues, shapes=shapes, labels=tuple(result.labels)), next_column + len(new)


def track_modes(results):
    """Follow the modes through a sequence of analyses (a sweep's path, the times along a trajectory).

    Parameters
    ----------
    results : sequence of ModalResult or None
        The analyses in order; None for a point without one (it is skipped:
        the next analysis is matched to the last one before it).

    Returns
    -------
    numpy.ndarray of int
        (points x tracks): entry [i, j] is the index of track j's mode in
        ``results[i]`` (its position in ``results[i].eigenvalues``), -1
        where track j has no mode at point i. Tracks are numbered in the
        order they start; at the first analysis in its order of modes.
    """
    results = list(results)
    for i, result in enumerate(results):
        if result is not None and not isinstance(result, ModalResult):
            raise InputTypeError(f"track_modes: results[{i}] must be a ModalResult or None, got {type(result).__name__}")
    reference, count, per_point = None, 0, []
    for result in results:
        if result is None:
            per_point.append(np.zeros(0, dtype=int))
            continue
        reference, count = follow(reference, result, count)
        per_point.append(reference.columns)
    order = np.full((len(results), count), -1)
    for i, columns in enumerate(per_point):
        order[i, columns] = np.arange(len(columns))
    return order


def permuted(result, modes):
    """A ModalResult with only the given modes of ``result``, in that order."""
    modes = np.asarray(modes, dtype=int)
    return dataclasses.replace(
        result,
        eigenvalues=result.eigenvalues[modes],
        shapes=result.shapes[:, modes],
        backward_errors=result.backward_errors[modes],
        kinds=tuple(result.kinds[i] for i in modes),
        condition_numbers=result.condition_numbers[modes],
        error_bounds=result.error_bounds[modes],
    )


def in_track_order(results):
    """The analyses of a sequence with their modes reordered by track, so that mode k is the same mode throughout.

    Each result keeps all its modes, in the order of their tracks (the order
    in which the tracks start): where a mode can be followed it keeps its
    number; a track that starts later comes after those that started before.

    Parameters
    ----------
    results : sequence of ModalResult

    Returns
    -------
    tuple of ModalResult
    """
    order = track_modes(results)
    return tuple(permuted(result, row[row >= 0]) for result, row in zip(results, order))

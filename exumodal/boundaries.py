"""Stability boundaries of a sweep: the first change of stability along each grid line or path, bisected.

Each bracket (a stable and an unstable point next to each other) is narrowed
by bisection, all open brackets' midpoints at a time on the sweep's
executor, until its ends differ by at most the tolerance (relative) in each
varying parameter; integers are bisected until adjacent. The modes that go
unstable are named by the tracks of the grid point on the bracket's stable
side.
"""

import numbers
from dataclasses import dataclass

import numpy as np

from .executors import SweepFailure
from .results import ModalResult
from .tracking import follow

#: the default relative tolerance of a refined stability boundary
BOUNDARY_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Boundary:
    """Where the loop turns unstable (or stable) along an axis of the grid or along a path of points.

    Attributes
    ----------
    axis : str or None
        The parameter that varies along the grid line; None along a path of
        points (all numeric parameters that differ are interpolated).
    stable, unstable : dict
        The parameters of the bracket's ends: stable and unstable. Refined
        by bisection, they differ by at most the tolerance (relative) in
        each varying parameter.
    modes : tuple of int
        The tracked modes (columns of ``SweepResult.eigenvalues``) that are
        unstable at the bracket's unstable end; -1 for a mode no track leads to.
    eigenvalues : tuple of complex
        Their eigenvalues there [1/s].
    refined : bool
        True if bisected to the tolerance; False if not asked for, not
        possible (a parameter that is not a number) or stopped by a failing
        point (in ``SweepResult.failures``).
    """

    axis: str | None
    stable: dict
    unstable: dict
    modes: tuple
    eigenvalues: tuple
    refined: bool

    @property
    def value(self):
        """The boundary's value of ``axis``: the middle of the bracket (None along a path)."""
        if self.axis is None:
            return None
        return (self.stable[self.axis] + self.unstable[self.axis]) / 2


def _midpoint(lower, upper):
    """The point halfway between two points (numbers interpolated, integers halved down); None if they differ otherwise."""
    if lower.keys() != upper.keys():
        return None
    middle = {}
    for name, a in lower.items():
        b = upper[name]
        if a == b:
            middle[name] = a
        elif all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (a, b)):
            middle[name] = (a + b) // 2
        elif all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in (a, b)):
            middle[name] = (a + b) / 2
        else:
            return None
    return middle


def _narrow(lower, upper, tolerance):
    """True if every parameter in which two points differ is within the tolerance (relative; integers: adjacent)."""
    if lower.keys() != upper.keys():
        return False
    for name, a in lower.items():
        b = upper[name]
        if a == b:
            continue
        if not all(isinstance(v, numbers.Real) for v in (a, b)):
            return False
        if all(isinstance(v, numbers.Integral) for v in (a, b)):
            if abs(a - b) > 1:
                return False
        elif abs(a - b) > tolerance * max(abs(a), abs(b)):
            return False
    return True


@dataclass
class _Bracket:
    """A change of stability between two analysed points, narrowed by bisection."""

    axis: str | None
    stable: dict
    unstable: dict
    reference: int  # the grid point on the stable side, whose tracks name the mode
    unstable_result: ModalResult
    refined: bool = False
    open: bool = True


def brackets_of(points, axes, shape, outcomes, stable):
    """The first change of stability along each axis and grid line (or along a list's path)."""
    found = []
    if axes:
        index = np.arange(len(points)).reshape(shape)
        for axis, name in enumerate(axes):
            lines = np.moveaxis(index, axis, -1).reshape(-1, shape[axis])
            found += [(name, line) for line in lines]
    else:
        found = [(None, np.arange(len(points)))]
    brackets = []
    for name, line in found:
        analysed = [int(i) for i in line if stable[i] is not None]
        for a, b in zip(analysed, analysed[1:]):
            if stable[a] != stable[b]:
                s, u = (a, b) if stable[a] else (b, a)
                brackets.append(_Bracket(name, points[s], points[u], s, outcomes[u].result))
                break
    return brackets


def refine(brackets, runner, tolerance, failures):
    """Bisect the brackets to the tolerance, all open brackets' midpoints at a time."""
    while True:
        for bracket in brackets:
            if bracket.open and _narrow(bracket.stable, bracket.unstable, tolerance):
                bracket.open, bracket.refined = False, True
        middles = [(bracket, _midpoint(bracket.stable, bracket.unstable)) for bracket in brackets if bracket.open]
        for bracket, middle in middles:
            if middle is None or middle in (bracket.stable, bracket.unstable):
                bracket.open = False
        middles = [(bracket, middle) for bracket, middle in middles if bracket.open]
        if not middles:
            return
        for (bracket, middle), outcome in zip(middles, runner.run([middle for _, middle in middles])):
            if outcome.result is None:
                failures.append(SweepFailure(index=None, point=middle, error=outcome.error))
                bracket.open = False
            elif outcome.result.is_stable:
                bracket.stable = middle
            else:
                bracket.unstable, bracket.unstable_result = middle, outcome.result


def boundary_of(bracket, tracks, count):
    """A Boundary of a narrowed bracket, its unstable modes named by the tracks of the grid point on its stable side."""
    result = bracket.unstable_result
    matched, _ = follow(tracks[bracket.reference], result, count)  # modes without a track get numbers from count on
    growing = [k for k, kind in enumerate(result.kinds) if kind == "unstable"]
    modes = tuple(int(matched.columns[k]) if matched.columns[k] < count else -1 for k in growing)
    return Boundary(
        axis=bracket.axis,
        stable=bracket.stable,
        unstable=bracket.unstable,
        modes=modes,
        eigenvalues=tuple(complex(result.eigenvalues[k]) for k in growing),
        refined=bracket.refined,
    )

"""Loop robustness: a controller's loop broken at its output, its sensitivity S, complementary sensitivity T and margins.

A force ``d`` added to the controller's forces ``u = -K_c(s) y`` reaches the
sensed signals through the closed loop, ``y = T_yd(s) d`` (the exact
frequency response of the linearization, every other controller closed).
The loop gain broken at the controller's output is ``L = K_c G`` with ``G``
the plant from ``u`` to ``y``, and

    T = L (I + L)^-1 = K_c(s) T_yd(s),        S = (I + L)^-1 = I - T,

with ``K_c(s) = C (s I - A)^-1 B_y + D_y`` from the controller's
realization. Computing ``T`` from the closed loop needs no open-loop plant,
which is singular where a body is held by the controller alone.
"""

from dataclasses import dataclass
import warnings

import exudyn as exu
import numpy as np
import scipy.optimize

from .controllers import LinearController, controllers_of
from .eigen import solve_modes
from .errors import AccuracyWarning, InputTypeError, ModelError, ParameterError
from .frequency import checked_frequencies, harmonic_matrices, harmonic_solver
from .linearize import linearize
from .progress import checked_progress, tracked

#: ISO 14839-3 (Vibration of rotating machinery equipped with active magnetic bearings, part 3: evaluation of
#: stability margin): the upper limits of the peak of |S| of zones A, B and C (9.5, 12 and 14 dB); above, zone D
ISO_14839_3_LIMITS = ((3.0, "A"), (4.0, "B"), (5.0, "C"))


def sensitivity_zone(peak):
    """The ISO 14839-3 zone of a peak sensitivity max|S|: ``"A"`` below 3, ``"B"`` below 4, ``"C"`` below 5, else ``"D"``.

    Parameters
    ----------
    peak : float
        max |S(i w)| (a ratio, not dB).

    Returns
    -------
    str
    """
    return next((zone for limit, zone in ISO_14839_3_LIMITS if peak < limit), "D")


@dataclass(frozen=True)
class LoopSensitivity:
    """One controller's loop, broken at its output, over the frequencies.

    Attributes
    ----------
    controller : str
        The controller's name.
    frequencies_hz : numpy.ndarray
        The frequencies [Hz].
    S, T, L : numpy.ndarray of complex
        (n_frequencies x nu x nu), nu the controller's forces: the
        sensitivity (I + L)^-1, the complementary sensitivity I - S and the
        loop gain (infinite where the plant is, e.g. at 0 Hz for a body held
        by this controller alone).
    max_abs : float
        The peak of |S| (of its largest singular value for several forces),
        refined between the grid's neighbours of its largest value.
    max_frequency_hz : float
        Where that peak is [Hz].
    peak_at_grid_edge : bool
        True when the largest value is the grid's first or last: the peak may
        lie outside the frequencies, and ``max_abs`` is a lower bound.
    stability_margin : float
        1 / max_abs: the least distance of L's Nyquist curve from -1 (one force).
    gain_margin, phase_margin_deg : float or None
        python-control's conventions: 1 / |L| where L crosses the negative real
        axis (the crossing with the margin nearest 1 in log, inf where none
        is on the grid), and 180 deg + arg L where |L| = 1 (the least in
        magnitude, inf where none); None for several forces.
    phase_crossover_hz, gain_crossover_hz : float or None
        Where those are [Hz] (nan where none; None for several forces).
    zone : str
        The ISO 14839-3 zone of ``max_abs`` (:func:`sensitivity_zone`).
    closed_loop_stable : bool or None
        Whether the linearization's modes are all stable. If not, S is no
        steady-state response, and the call warns (AccuracyWarning). None for
        a sparse linearization, whose modes are not all solved.
    """

    controller: str
    frequencies_hz: np.ndarray
    S: np.ndarray
    T: np.ndarray
    L: np.ndarray
    max_abs: float
    max_frequency_hz: float
    peak_at_grid_edge: bool
    stability_margin: float
    gain_margin: float | None
    phase_margin_deg: float | None
    phase_crossover_hz: float | None
    gain_crossover_hz: float | None
    zone: str
    closed_loop_stable: bool | None

    def summary(self):
        """The peak, its zone, the margins and their crossovers as lines of text.

        Returns
        -------
        str
        """
        decibels = lambda ratio: 20 * np.log10(ratio)  # noqa: E731
        edge = " (at the end of the frequencies: the peak may lie outside them)" if self.peak_at_grid_edge else ""
        limits = ", ".join(f"{zone} below {limit:g} = {decibels(limit):.1f} dB" for limit, zone in ISO_14839_3_LIMITS)
        lines = [
            f"loop of {self.controller}, broken at its output, {len(self.frequencies_hz)} frequencies "
            f"from {self.frequencies_hz.min():.6g} to {self.frequencies_hz.max():.6g} Hz",
            f"max |S| {self.max_abs:.6g} ({decibels(self.max_abs):.2f} dB) at {self.max_frequency_hz:.6g} Hz{edge}",
            f"ISO 14839-3 zone {self.zone} ({limits}, else D)",
            f"stability margin 1 / max|S| = {self.stability_margin:.6g}",
        ]
        if self.gain_margin is None:
            lines.append("gain and phase margins: of one force's loops only (this one has several)")
        else:
            lines += [
                f"gain margin {self.gain_margin:.6g} ({decibels(self.gain_margin):.2f} dB) at {self.phase_crossover_hz:.6g} Hz"
                if np.isfinite(self.phase_crossover_hz) else "gain margin inf: L crosses the negative real axis at none of the frequencies",
                f"phase margin {self.phase_margin_deg:.6g} deg at {self.gain_crossover_hz:.6g} Hz"
                if np.isfinite(self.gain_crossover_hz) else "phase margin inf: |L| = 1 at none of the frequencies",
            ]
        if self.closed_loop_stable is False:
            lines.append("the closed loop is UNSTABLE: S is no steady-state response")
        return "\n".join(lines)


def _controller(mbs, owner, controller):
    found = controllers_of(mbs)
    if isinstance(controller, str):
        named = [other for other in found if other.name == controller]
        if not named:
            raise ParameterError(f"{owner}: controller {controller!r} is not one of this system's controllers: "
                                 f"{', '.join(other.name for other in found) or 'it has none'}")
        return named[0]
    if not isinstance(controller, LinearController):
        raise InputTypeError(f"{owner}: controller must be an exumodal controller or its name, got {type(controller).__name__}")
    if not any(other is controller for other in found):
        raise ParameterError(f"{owner}: controller {controller.name!r} belongs to another system")
    return controller


def _loop_weights(lin, owner, controller):
    """The controller's sensed signals (C_q, C_v: signals x coordinates) and forces (W: coordinates x forces) in lin's
    coordinates, through ``to_model``."""
    index = {(label.node, label.coordinate): i for i, label in enumerate(lin.model_labels)}

    def model_row(terms):
        row = np.zeros(len(index))
        for (node, coordinate), weight in terms:
            if (node, coordinate) not in index:
                raise ModelError(f"{owner}: {controller.name}'s coordinate node{node}/q{coordinate} is not in the linearization")
            row[index[node, coordinate]] += weight
        return row

    n_signals, n_forces = controller.realization.B_y.shape[1], controller.realization.C.shape[0]
    signals = [controller.signal_terms(i) for i in range(n_signals)]
    C_q = np.array([model_row(terms) * (not rate) for terms, rate in signals])
    C_v = np.array([model_row(terms) * rate for terms, rate in signals])
    W = np.array([model_row(controller.force_terms(k)) for k in range(n_forces)]).T
    to_model = lin.to_model
    return C_q @ to_model, C_v @ to_model, np.asarray(to_model.T @ W)


def _loop(lin, owner, controller):
    """A function of omega giving (S, T) of the controller's loop."""
    r = controller.realization
    C_q, C_v, W = _loop_weights(lin, owner, controller)
    solve = harmonic_solver(harmonic_matrices(lin), owner)
    identity = np.eye(W.shape[1])

    def at(omega):
        s = 1j * omega
        T_yd = (C_q + s * C_v) @ solve(omega, W)
        K_c = r.D_y + r.C @ np.linalg.solve(s * np.eye(r.n_states) - r.A, r.B_y) if r.n_states else r.D_y
        T = K_c @ T_yd
        return identity - T, T

    return at


def _refined_peak(magnitude, hz, grid):
    """(max, at [Hz]) of ``magnitude(f)``, refined by Brent's method between the neighbours of the grid's largest."""
    i = int(np.argmax(grid))
    if i in (0, len(hz) - 1):
        return float(grid[i]), float(hz[i])
    found = scipy.optimize.minimize_scalar(lambda f: -magnitude(f), bounds=(hz[i - 1], hz[i + 1]), method="bounded",
                                           options=dict(xatol=1e-13 * hz[i]))
    return (float(-found.fun), float(found.x)) if -found.fun > grid[i] else (float(grid[i]), float(hz[i]))


def _crossings(function, hz, values, keep):
    """Roots of ``function(f)`` refined by brentq between grid points where ``values`` changes sign and ``keep`` holds."""
    changes = np.flatnonzero((np.sign(values[:-1]) * np.sign(values[1:]) < 0) & keep[:-1] & keep[1:])
    roots = [float(hz[i]) for i in np.flatnonzero(values == 0) if keep[i]]
    roots += [scipy.optimize.brentq(function, hz[i], hz[i + 1], xtol=1e-14 * hz[i + 1], rtol=4 * np.finfo(float).eps) for i in changes]
    return np.array(sorted(roots))


def _margins(loop, hz, S, T):
    """python-control's gain and phase margins and their crossovers [Hz] of one force's loop, from S and T.

    L = T / S, infinite where the plant is: |L| = 1 where |T| = |S|, and L lies
    on the negative real axis where Im(T conj S) = 0 with Re(T conj S) < 0."""
    def at(f):
        S_f, T_f = loop(2 * np.pi * f)
        return S_f[0, 0], T_f[0, 0]

    def gain_error(f):
        S_f, T_f = at(f)
        return abs(T_f) - abs(S_f)

    def off_real_axis(f):
        S_f, T_f = at(f)
        return (T_f * np.conj(S_f)).imag

    cross = T[:, 0, 0] * np.conj(S[:, 0, 0])
    gain_crossings = _crossings(gain_error, hz, np.abs(T[:, 0, 0]) - np.abs(S[:, 0, 0]), np.ones(len(hz), dtype=bool))
    phase_crossings = _crossings(off_real_axis, hz, cross.imag, cross.real < 0)
    gain_margin, phase_crossover, phase_margin, gain_crossover = np.inf, np.nan, np.inf, np.nan
    if len(phase_crossings):
        margins = np.array([abs(S_f / T_f) for S_f, T_f in map(at, phase_crossings)])
        best = int(np.argmin(np.abs(np.log(margins))))
        gain_margin, phase_crossover = float(margins[best]), float(phase_crossings[best])
    if len(gain_crossings):
        phases = np.array([np.remainder(np.angle(T_f / S_f, deg=True), 360.0) - 180.0 for S_f, T_f in map(at, gain_crossings)])
        best = int(np.argmin(np.abs(phases)))
        phase_margin, gain_crossover = float(phases[best]), float(gain_crossings[best])
    return gain_margin, phase_margin, phase_crossover, gain_crossover


def sensitivity(system, controller, frequencies, *, at="initial", progress=None):
    """The sensitivity of one controller's loop, broken at its output, with its peak, margins and ISO 14839-3 zone.

    Parameters
    ----------
    system : exudyn.MainSystem
        The model with its controllers; it is linearized closed-loop, as
        :func:`exumodal.linearize` does at ``at``.
    controller : LinearController or str
        One of the model's exumodal controllers, or its name.
    frequencies : array_like
        The frequencies [Hz], >= 0; the peak of |S| and the margins' crossings
        are searched on them and refined between them.
    at : str, OperatingPoint or tuple, optional
        The operating point (see :func:`exumodal.linearize`).
    progress : bool or None, optional
        A progress bar on stderr: None (default) on a terminal once the run
        takes 2 s, True always, False never.

    Returns
    -------
    LoopSensitivity

    Raises
    ------
    InputTypeError, ParameterError
        For a system, controller or frequencies that are not what is
        described here, naming the item and what it must be.
    ModelError
        If the closed loop's P(i w) is singular at one of the frequencies.

    Warns
    -----
    AccuracyWarning
        If the closed loop is unstable: S is then no steady-state response.
    """
    owner = "sensitivity"
    if not isinstance(system, exu.MainSystem):
        raise InputTypeError(f"{owner}: system must be an exudyn.MainSystem (the model with its controllers), got {type(system).__name__}")
    checked_progress(owner, progress)
    controller = _controller(system, owner, controller)
    hz = checked_frequencies(owner, frequencies)
    lin = linearize(system, at=at)
    loop = _loop(lin, owner, controller)
    S, T = (np.array(values) for values in zip(*(loop(omega) for omega in tracked(owner, progress, 2 * np.pi * hz, "frequency"))))
    with np.errstate(divide="ignore", invalid="ignore"):
        L = np.linalg.solve(S, T) if S.shape[1] > 1 else T / S
    largest = lambda f: np.linalg.norm(loop(2 * np.pi * f)[0], 2)  # noqa: E731 (the largest singular value)
    grid = np.linalg.norm(S, 2, axis=(1, 2))
    max_abs, max_hz = _refined_peak(largest, hz, grid)
    margins = _margins(loop, hz, S, T) if S.shape[1] == 1 else (None,) * 4
    stable = None if lin.is_sparse else solve_modes(lin).is_stable
    if stable is False:
        warnings.warn(f"{owner}: the closed loop is unstable (a mode grows): S of {controller.name!r} is no steady-state "
                      "response, and its peak and margins do not say how robust the loop is", AccuracyWarning, stacklevel=2)
    return LoopSensitivity(
        controller=controller.name,
        frequencies_hz=hz,
        S=S,
        T=T,
        L=L,
        max_abs=max_abs,
        max_frequency_hz=max_hz,
        peak_at_grid_edge=int(np.argmax(grid)) in (0, len(hz) - 1),
        stability_margin=1.0 / max_abs,
        gain_margin=margins[0],
        phase_margin_deg=margins[1],
        phase_crossover_hz=margins[2],
        gain_crossover_hz=margins[3],
        zone=sensitivity_zone(max_abs),
        closed_loop_stable=stable,
    )

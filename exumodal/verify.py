"""Modal prediction against the transient of the same model: two independent routes to the modes."""

from dataclasses import dataclass

import numpy as np

from .eigen import modal_analysis
from .errors import ModelError
from .identify import identify_modes, zero_crossing_period
from .transient import simulate

# an identified mode whose amplitude is below this fraction of the largest is not excited (or is round-off)
_EXCITED = 1e-6
# a modal and an identified eigenvalue closer than this (relative) are the same mode
_SAME_MODE = 1e-2
#: Verification.agrees: the largest relative difference of the damped frequencies (of |lambda| for a real
#: mode) of modal and transient; the trapezoidal rule's own error (omega h)^2 / 12 stays below it up to
#: omega h = 0.109, i.e. with 58 steps per period or more
FREQUENCY_TOLERANCE = 1e-3
#: Verification.agrees: the largest difference of the damping ratios of modal and transient
DAMPING_TOLERANCE = 1e-3


@dataclass(frozen=True)
class ModeComparison:
    """One mode of the modal solve beside the transient's.

    ``identified`` is None when the transient did not excite (or resolve) the mode.
    """

    mode: int
    modal: complex
    identified: complex | None

    @property
    def frequency_error(self):
        """(f_d transient - f_d modal) / f_d modal, or None."""
        if self.identified is None or self.modal.imag == 0:
            return None
        return (abs(self.identified.imag) - abs(self.modal.imag)) / abs(self.modal.imag)

    @property
    def damping_error(self):
        """zeta transient - zeta modal, or None."""
        if self.identified is None:
            return None
        return -self.identified.real / abs(self.identified) + self.modal.real / abs(self.modal)


@dataclass(frozen=True)
class Verification:
    """A modal analysis and a transient of one model, side by side.

    Attributes
    ----------
    modal : ModalResult
        The linearized modes.
    identified : IdentifiedModes
        The modes identified from the transient's velocities.
    history : TimeHistory
        The transient.
    comparisons : tuple of ModeComparison
        One per non-rigid modal mode below pi / (2 step).
    period : float or None
        With a single oscillatory mode: its period from the velocity's zero
        crossings (the reference's method) [s].
    """

    modal: object
    identified: object
    history: object
    comparisons: tuple
    period: float | None

    @property
    def max_frequency_error(self):
        """Largest |relative damped-frequency difference| over the compared modes."""
        errors = [abs(c.frequency_error) for c in self.comparisons if c.frequency_error is not None]
        return max(errors, default=None)

    @property
    def max_damping_error(self):
        """Largest |damping-ratio difference| over the compared modes."""
        errors = [abs(c.damping_error) for c in self.comparisons if c.damping_error is not None]
        return max(errors, default=None)

    @property
    def agrees(self):
        """True if the transient confirms every compared mode.

        Each compared mode was identified from the transient, with its damped
        frequency (``|lambda|`` for a real mode) within
        :data:`FREQUENCY_TOLERANCE` (relative) and its damping ratio within
        :data:`DAMPING_TOLERANCE` of the modal one. A mode the transient did
        not excite is not confirmed; with no mode compared, nothing is.
        """

        def confirmed(c):
            if c.identified is None:
                return False
            frequency = c.frequency_error if c.frequency_error is not None else abs(c.identified) / abs(c.modal) - 1.0
            return abs(frequency) <= FREQUENCY_TOLERANCE and abs(c.damping_error) <= DAMPING_TOLERANCE

        return bool(self.comparisons) and all(confirmed(c) for c in self.comparisons)

    def table(self):
        """Return the comparison as a text table."""
        header = f"{'mode':>4}  {'f_d modal [Hz]':>14}  {'f_d transient':>14}  {'rel. diff':>10}  {'zeta modal':>10}  {'zeta transient':>14}  {'diff':>10}"
        rows = [header, "-" * len(header)]
        for c in self.comparisons:
            f_modal, zeta_modal = abs(c.modal.imag) / (2 * np.pi), -c.modal.real / abs(c.modal)
            if c.identified is None:
                rows.append(f"{c.mode:>4}  {f_modal:>14.8g}  {'not excited':>14}  {'':>10}  {zeta_modal:>10.6f}")
                continue
            f_transient, zeta_transient = abs(c.identified.imag) / (2 * np.pi), -c.identified.real / abs(c.identified)
            frequency_error = "" if c.frequency_error is None else f"{c.frequency_error:.2e}"
            rows.append(
                f"{c.mode:>4}  {f_modal:>14.8g}  {f_transient:>14.8g}  {frequency_error:>10}  "
                f"{zeta_modal:>10.6f}  {zeta_transient:>14.6f}  {c.damping_error:>10.2e}"
            )
        if self.period is not None:
            rows.append(f"period from the velocity's zero crossings: {self.period:.8g} s")
        return "\n".join(rows)


def _excited_modes(identified, step):
    """The identified modes above round-off and below the Nyquist frequency (the integrator's own root)."""
    amplitude = identified.amplitudes.max(axis=1) if len(identified) else np.zeros(0)
    keep = (amplitude >= _EXCITED * amplitude.max(initial=0.0)) & (identified.damped_frequencies < np.pi / (2 * step))
    return identified.eigenvalues[keep]


def compare(modal, identified, step):
    """Pair each non-rigid modal mode below half the Nyquist frequency with the nearest excited identified mode.

    Parameters
    ----------
    modal : ModalResult
        The modal solve.
    identified : IdentifiedModes
        Modes identified from the transient.
    step : float
        The transient's time step [s] (modes near its Nyquist frequency are
        the integrator's, not the model's).

    Returns
    -------
    tuple of ModeComparison
        One per compared mode; modes faster than pi / (2 step) are left out:
        the transient does not resolve them.
    """
    candidates = _excited_modes(identified, step)
    comparisons = []
    for mode, (value, kind) in enumerate(zip(modal.eigenvalues, modal.kinds), start=1):
        if kind == "rigid" or abs(value) >= np.pi / (2 * step):
            continue
        match = None
        if len(candidates):
            distance = np.abs(candidates - value) / abs(value)
            if distance.min() <= _SAME_MODE:
                match = complex(candidates[np.argmin(distance)])
        comparisons.append(ModeComparison(mode=mode, modal=complex(value), identified=match))
    return tuple(comparisons)


def verify(mbs, t_end, step=5e-4, *, rrd=None, recording=None, entity="model", at="static", t_start=None, channels=None, **simulate_kwargs):
    """Run a modal analysis and a transient of the same model and compare their modes.

    The transient starts from the model's initial state under its loads; it
    should be a free response from ``t_start`` on (loads constant), of small
    amplitude where the model is nonlinear, and it shows only the modes it
    excites and the step resolves.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The model.
    t_end, step : float
        Duration and time step of the transient [s]; see :func:`exumodal.simulate`.
    rrd, recording, entity
        Rerun output of the transient; see :func:`exumodal.simulate`.
    at : str or tuple, optional
        Operating point of the linearization; see :func:`exumodal.linearize`.
    t_start : float, optional
        Start of the window used for identification [s]; default the start.
    channels : sequence of CoordinateLabel or str, optional
        The coordinates whose velocities are identified; default all. Leave
        out coordinates dominated by modes the step does not resolve (e.g. a
        beam's axial coordinates).
    **simulate_kwargs
        Passed to :func:`exumodal.simulate` (``spectral_radius``, ``settings``).

    Returns
    -------
    Verification

    Raises
    ------
    ModelError
        If the transient does not move.
    """
    modal = modal_analysis(mbs, at=at)
    history = simulate(mbs, t_end, step, rrd=rrd, recording=recording, entity=entity, **simulate_kwargs)
    if not np.any(history.velocities):
        raise ModelError("verify: the transient stays at rest (no load, no initial velocity): it shows no modes")
    columns = slice(None) if channels is None else [history.column(label) for label in channels]
    identified = identify_modes(history.time, history.velocities[:, columns], t_start=t_start)
    period = None
    if len(modal) == 1 and modal.eigenvalues[0].imag != 0:  # one oscillating mode: the reference's method applies
        strongest = np.argmax(np.abs(history.velocities[:, columns]).max(axis=0))
        window = slice(None) if t_start is None else history.time >= t_start
        period = zero_crossing_period(history.time[window], history.velocities[window][:, columns][:, strongest])
    return Verification(modal=modal, identified=identified, history=history, comparisons=compare(modal, identified, step), period=period)

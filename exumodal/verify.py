"""Modal prediction against the transient of the same model: two independent routes to the modes."""

from dataclasses import dataclass
import itertools

import numpy as np
import scipy.optimize

from .eigen import solve_modes
from .eigen.dense import constraint_basis
from .errors import ModelError
from .identify import identify_modes, zero_crossing_period
from .linearize import coordinate_labels, coordinate_names, linearize, spins
from .rerun import streams
from .results import damping_ratio
from .transient import TimeHistory, simulate

# a mode whose amplitude is below this fraction of the largest mode's is not checked: a predicted one is "not excited",
# an identified one is not shown (the identification's last noise poles and a small motion's combination tones reach
# 3e-5 of the largest mode: the two-link arm released at 1e-3 rad/s, its mode 2 with itself at 2 Re lambda_2)
_EXCITED = 1e-4
# a modal and an identified mode further apart than this (relative) are not paired: they are different modes
_PAIRING = 0.1
# an identified pole that moves less than this (|lambda| window < this) over the window is a drift, not a mode
_DRIFT = 0.1
#: Verification.agrees: the largest relative difference of the damped frequencies (of |lambda| for a real
#: mode) of modal and transient; the trapezoidal rule's own error (omega h)^2 / 12 stays below it up to
#: omega h = 0.109, i.e. with 58 steps per period or more
FREQUENCY_TOLERANCE = 1e-3
#: Verification.agrees: the largest difference of the damping ratios of modal and transient
DAMPING_TOLERANCE = 1e-3
# a mode with |lambda| h above this is not resolved by the step: the trapezoidal rule's frequency error (omega h)^2 / 12
# exceeds half of FREQUENCY_TOLERANCE (the other half is the identification's and the motion's; generalized-alpha
# below spectral radius 1 adds to the rule's error: 1.26e-3 at omega h = 0.1 and 0.5, where the rule has 8.3e-4)
_RESOLVED = np.sqrt(6.0 * FREQUENCY_TOLERANCE)
# a mode the transient only shows within this (relative) of a sum of two or three of its modes is their harmonic ...
_HARMONIC = 1e-2
# ... if weaker than this fraction of the weakest of them (the nonlinear terms of a small motion are of its square)
_HARMONIC_AMPLITUDE = 0.1


#: the reason of a predicted mode the transient does not excite (its verdict), see :func:`modal_excitation`
NOT_EXCITED = "not excited"


@dataclass(frozen=True)
class ModeComparison:
    """A mode of the modal solve beside the transient's.

    ``modal`` is None for a mode the transient shows that the modal solve
    does not predict (``mode`` is then None too), ``identified`` None for a
    predicted mode the transient does not show. ``reason`` says why a
    transient cannot check a predicted mode, where it is known: not excited
    by the transient's state at the start of the window, too slow for the
    window, or too fast for the step (the integrator's own frequency error
    above half of :data:`FREQUENCY_TOLERANCE`). ``harmonic_of`` names the modes
    (numbers) whose sum a transient-only mode is: a harmonic, or a
    combination tone, made by the model's nonlinearity.
    """

    mode: int | None
    modal: complex | None
    identified: complex | None
    reason: str | None = None
    harmonic_of: tuple | None = None

    @property
    def frequency_error(self):
        """(f transient - f modal) / f modal, of the damped frequencies (of |lambda| for a real mode), or None."""
        if self.identified is None or self.modal is None:
            return None
        if self.modal.imag == 0:
            return abs(self.identified) / abs(self.modal) - 1.0
        return (abs(self.identified.imag) - abs(self.modal.imag)) / abs(self.modal.imag)

    @property
    def damping_error(self):
        """zeta transient - zeta modal, or None."""
        if self.identified is None or self.modal is None:
            return None
        return float(damping_ratio(self.identified) - damping_ratio(self.modal))

    @property
    def is_excited(self):
        """False for a predicted mode that the transient's start does not excite: this transient cannot show it."""
        return not (self.reason or "").startswith(NOT_EXCITED)

    @property
    def agrees(self):
        """Both present, frequency within :data:`FREQUENCY_TOLERANCE` (relative), zeta within :data:`DAMPING_TOLERANCE`."""
        if self.identified is None or self.modal is None:
            return False
        return abs(self.frequency_error) <= FREQUENCY_TOLERANCE and abs(self.damping_error) <= DAMPING_TOLERANCE

    @property
    def is_failure(self):
        """True where the transient contradicts the modal solve.

        A pair that differs, a predicted mode the transient should show but
        does not, a mode the transient shows that is neither predicted nor a
        harmonic of predicted ones. Not a row with a ``reason`` (a mode this
        transient cannot check) nor a harmonic.
        """
        if self.harmonic_of is not None or self.reason is not None:
            return False
        return not self.agrees

    @property
    def verdict(self):
        """What the comparison says, in words."""
        if self.harmonic_of is not None:
            return f"harmonic of modes {' + '.join(map(str, self.harmonic_of))} (the model's nonlinearity)"
        if self.modal is None:
            return "UNPREDICTED: in the transient only"
        if self.agrees:
            return "agrees"
        if self.reason is not None:
            return self.reason
        return "MISSING: not in the transient" if self.identified is None else "DIFFERS"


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
        Every non-rigid modal mode the step resolves and every mode the
        transient shows, paired where they are the same mode, by frequency.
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
        """Largest |relative frequency difference| over the paired modes."""
        errors = [abs(c.frequency_error) for c in self.comparisons if c.frequency_error is not None]
        return max(errors, default=None)

    @property
    def max_damping_error(self):
        """Largest |damping-ratio difference| over the paired modes."""
        errors = [abs(c.damping_error) for c in self.comparisons if c.damping_error is not None]
        return max(errors, default=None)

    @property
    def agrees(self):
        """True if the transient confirms the modal solve: a pair agrees and no comparison is a failure.

        Every predicted mode the transient can show was identified from it,
        every mode the transient shows was predicted (or is a harmonic of
        predicted ones), and each pair is within :data:`FREQUENCY_TOLERANCE`
        and :data:`DAMPING_TOLERANCE`. With nothing compared, nothing is
        confirmed. The modes this transient cannot check (not excited, too
        slow for the window, too fast for the step) are not failures; they
        are in :attr:`unchecked`.
        """
        return any(c.agrees for c in self.comparisons) and not any(c.is_failure for c in self.comparisons)

    @property
    def unchecked(self):
        """The predicted modes' comparisons this transient cannot check, each with its reason."""
        return tuple(c for c in self.comparisons if c.reason is not None and not c.agrees)

    def table(self):
        """Return the comparison as a text table: one row per pair, predicted-only and transient-only mode.

        A real (overdamped) mode has no damped frequency: its cells show
        lambda [1/s] as ``real -3.51``, and its relative difference is of |lambda|.
        """
        header = (
            f"{'mode':>4}  {'f_d modal [Hz]':>14}  {'f_d transient':>14}  {'rel. diff':>10}  "
            f"{'zeta modal':>10}  {'zeta transient':>14}  {'diff':>10}  verdict"
        )
        rows = [header, "-" * len(header)]
        for c in self.comparisons:
            cells = [f"{'' if c.mode is None else c.mode:>4}"]
            for value in (c.modal, c.identified):
                cells.append(f"{'':>14}" if value is None else f"{_frequency_cell(value):>14}")
            cells.append(f"{'':>10}" if c.frequency_error is None else f"{c.frequency_error:>10.2e}")
            for value, width in ((c.modal, 10), (c.identified, 14)):
                cells.append(f"{'':>{width}}" if value is None else f"{float(damping_ratio(value)):>{width}.6f}")
            cells.append(f"{'':>10}" if c.damping_error is None else f"{c.damping_error:>10.2e}")
            rows.append("  ".join(cells + [c.verdict]))
        if self.period is not None:
            rows.append(f"period from the velocity's zero crossings: {self.period:.8g} s")
        return "\n".join(rows)


def _frequency_cell(value):
    """The damped frequency [Hz] of an oscillatory mode; ``real <lambda>`` [1/s] of a real one."""
    if value.imag == 0:
        return f"real {value.real:.6g}"
    return f"{abs(value.imag) / (2 * np.pi):.8g}"


def _shown_modes(identified, step, window):
    """The identified modes above round-off, below half the Nyquist frequency (not the integrator's own root) and not
    drifts: their eigenvalues and amplitudes (largest over the channels, relative to the largest mode's)."""
    if not len(identified):
        return np.zeros(0, dtype=complex), np.zeros(0)
    amplitude = identified.amplitudes.max(axis=1) / identified.amplitudes.max()
    keep = (
        (amplitude >= _EXCITED)
        & (identified.damped_frequencies < np.pi / (2 * step))
        & (np.abs(identified.eigenvalues) * window >= _DRIFT)
    )
    return identified.eigenvalues[keep], amplitude[keep]


def independent_channels(lin):
    """Weights (model coordinates x channels) of the velocities along the motions the constraints allow.

    The channels are the velocities of the linearization's coordinates
    (``to_model``'s pseudo-inverse of the model's) along an orthonormal basis
    of the null space of the constraint Jacobian. A constrained model's
    other velocities depend on these; at an amplitude a they add the
    constraints' curvature, harmonics of relative size a, to the signals.
    """
    return np.linalg.pinv(np.asarray(lin.to_model)).T @ constraint_basis(np.asarray(lin.constraint_jacobian))


def modal_excitation(modal, deviation, velocities, weights):
    """Per mode, its velocity amplitude in the channels at a state, relative to the largest mode's.

    The state (``deviation`` of the coordinates from the operating point and
    the ``velocities``, in the model's coordinates) is written as a sum of
    the modes' states c_k [phi_k; lambda_k phi_k] (with the conjugates of
    complex modes; least squares); mode k then moves the channels (the
    velocities times ``weights``, model coordinates x channels) with
    amplitude |c_k lambda_k| ||weights^T phi_k|| (twice that for a pair).
    """
    columns, owners = [], []
    for k, (value, shape) in enumerate(zip(modal.eigenvalues, modal.shapes.T)):
        for conjugate in ((False, True) if value.imag != 0 else (False,)):
            v, phi = (np.conj(value), np.conj(shape)) if conjugate else (value, shape)
            columns.append(np.concatenate([phi, v * phi]))
            owners.append(k)
    if not columns:
        return np.zeros(0)
    c = np.linalg.lstsq(np.array(columns).T, np.concatenate([deviation, velocities]).astype(complex), rcond=None)[0]
    amplitude = np.zeros(len(modal))
    for coefficient, k in zip(c, owners):
        amplitude[k] += abs(coefficient * modal.eigenvalues[k]) * np.linalg.norm(weights.T @ modal.shapes[:, k])
    largest = amplitude.max()
    return amplitude / largest if largest > 0 else amplitude


def compare(modal, identified, step, window, excitation=None):
    """Pair the modal modes the step resolves with the modes the transient shows.

    Parameters
    ----------
    modal : ModalResult
        The modal solve.
    identified : IdentifiedModes
        Modes identified from the transient.
    step : float
        The transient's time step [s]: modes faster than pi / (2 step) are the
        integrator's business, not compared; a predicted mode with
        |lambda| step > sqrt(6 FREQUENCY_TOLERANCE) is too fast for the step
        to check (the trapezoidal rule's frequency error (omega h)^2 / 12
        above half the tolerance).
    window : float
        Length of the identification window [s]: a pole that changes by less
        than a tenth over it is a drift (a free body's motion), not a mode.
    excitation : numpy.ndarray, optional
        Per modal mode, its amplitude in the transient relative to the
        largest (:func:`modal_excitation`): a missing mode below 1e-4 is
        reported as not excited.

    Returns
    -------
    tuple of ModeComparison
        Modal and identified modes paired by an assignment: the most pairs
        within 10 % relative distance |lambda_identified - lambda_modal| /
        |lambda_modal|, of least total distance among those; modes further
        apart are reported alone (a spurious mode does not shift the pairing
        of the others). A
        transient-only mode within 1e-2 of the sum of two or three paired
        modes (or their conjugates), and weaker than a tenth of the weakest
        of them, is their harmonic. Sorted by frequency.
    """
    predicted = [(number, complex(value)) for number, (value, kind) in enumerate(zip(modal.eigenvalues, modal.kinds), start=1)
                 if kind != "rigid" and abs(value) < np.pi / (2 * step)]
    shown, amplitudes = _shown_modes(identified, step, window)
    pairs = []
    if predicted and len(shown):
        values = np.array([value for _, value in predicted])
        distance = np.abs(shown[None, :] - values[:, None]) / np.abs(values)[:, None]
        # pairs too far apart cost more than all near ones together: the most near pairs, then the least distance
        cost = np.where(distance <= _PAIRING, distance, 1.0 + _PAIRING * min(distance.shape))
        pairs = [(i, j) for i, j in zip(*scipy.optimize.linear_sum_assignment(cost)) if distance[i, j] <= _PAIRING]
    paired_modal, paired_shown = {i for i, _ in pairs}, {j for _, j in pairs}
    comparisons = [ModeComparison(mode=predicted[i][0], modal=predicted[i][1], identified=complex(shown[j]), reason=_too_fast(predicted[i][1], step)) for i, j in pairs]
    comparisons += [
        ModeComparison(mode=number, modal=value, identified=None, reason=_missing_reason(value, step, window, None if excitation is None else excitation[number - 1]))
        for i, (number, value) in enumerate(predicted)
        if i not in paired_modal
    ]
    fundamentals = [(predicted[i][0], shown[j], amplitudes[j]) for i, j in pairs]
    comparisons += [
        ModeComparison(mode=None, modal=None, identified=complex(value), harmonic_of=_harmonic_of(value, amplitudes[j], fundamentals))
        for j, value in enumerate(shown)
        if j not in paired_shown
    ]
    return tuple(sorted(comparisons, key=lambda c: abs(c.modal if c.modal is not None else c.identified)))


def _harmonic_of(value, amplitude, fundamentals):
    """The mode numbers of two or three ``fundamentals`` (number, identified eigenvalue, amplitude) whose sum is ``value``
    within :data:`_HARMONIC`, each stronger than ``amplitude`` / :data:`_HARMONIC_AMPLITUDE`; None if there are none."""
    terms = [(number, v, a) for number, eigenvalue, a in fundamentals for v in (eigenvalue, np.conj(eigenvalue))]
    for size in (2, 3):
        for combination in itertools.combinations_with_replacement(terms, size):
            total = sum(v for _, v, _ in combination)
            if total.imag < 0:
                total = np.conj(total)
            weakest = min(a for _, _, a in combination)
            if abs(value - total) <= _HARMONIC * abs(total) and amplitude <= _HARMONIC_AMPLITUDE * weakest:
                return tuple(sorted(number for number, _, _ in combination))
    return None


def _too_fast(value, step):
    """Why the step cannot check a mode this fast, or None."""
    if abs(value) * step <= _RESOLVED:
        return None
    error = (abs(value) * step) ** 2 / 12.0
    return f"too fast for the step: the integrator's own frequency error (omega h)^2 / 12 = {error:.1e} exceeds {FREQUENCY_TOLERANCE / 2:g}"


def _missing_reason(value, step, window, excitation):
    """Why a predicted mode may be missing from the transient, where that is known."""
    if excitation is not None and excitation < _EXCITED:
        return f"{NOT_EXCITED}: its amplitude at the window's start is {excitation:.1e} of the largest mode's"
    if abs(value) * window < _DRIFT:
        return f"too slow for the window: |lambda| T = {abs(value) * window:.2g} < {_DRIFT:g} (a longer run shows it)"
    return _too_fast(value, step)


def verify(mbs, t_end, step=5e-4, *, rrd=None, overwrite=False, recording=None, entity="model", at=None, t_start=None, channels=None, rotation_frame=None, **simulate_kwargs):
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
    rrd, overwrite, recording, entity
        Rerun output of the transient; see :func:`exumodal.simulate`.
    at : str or tuple, optional
        Operating point of the linearization; see :func:`exumodal.linearize`.
        Default: ``"steady"`` where a 3-D rigid body spins in the initial
        state (a rotor: its spin held, :func:`exumodal.linearize`), else
        ``"static"``. The rotation coordinates of a spinning body change with
        the spin: give ``channels`` of translations to identify its whirl.
    t_start : float, optional
        Start of the window used for identification [s]; default the start.
    channels : sequence of CoordinateLabel or str, optional
        The coordinates whose velocities are identified. Default: the
        independent velocities, along the motions the constraints allow
        (:func:`independent_channels`; all velocities where the transient
        does not record every coordinate). Leave out coordinates dominated
        by modes the step does not resolve (e.g. a beam's axial coordinates).
    rotation_frame : str, optional
        The frame of 3-D rigid bodies' increments; see :func:`exumodal.linearize`.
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
    if rrd is not None and not streams.disabled():  # before the work, as simulate checks before its run
        streams.check_replaceable("verify", rrd, overwrite)
    if at is None:
        at = "steady" if spins(mbs) else "static"
    lin = linearize(mbs, at=at, sparse=False, rotation_frame=rotation_frame)  # every mode is predicted: a dense problem
    modal = solve_modes(lin)
    if channels is not None:  # before the run: a wrong name is told at once
        column = TimeHistory.columns_of(coordinate_labels(mbs), coordinate_names(mbs))
        for label in channels:
            column(label)
    history = simulate(mbs, t_end, step, rrd=rrd, overwrite=overwrite, recording=recording, entity=entity, **simulate_kwargs)
    if not np.any(history.velocities):
        raise ModelError("verify: the transient stays at rest (no load, no initial velocity): it shows no modes")
    recorded = len(lin.coordinates) == history.coordinates.shape[1]  # first-order controller states are not recorded
    if channels is not None:
        weights = np.eye(len(history.labels))[:, [history.column(label) for label in channels]]
    elif recorded:
        weights = independent_channels(lin)
    else:
        weights = np.eye(len(history.labels))
    signals = history.velocities @ weights
    identified = identify_modes(history.time, signals, t_start=t_start)
    window = slice(None) if t_start is None else history.time >= t_start
    period = None
    if len(modal) == 1 and modal.eigenvalues[0].imag != 0:  # one oscillating mode: the reference's method applies
        strongest = np.argmax(np.abs(signals).max(axis=0))
        period = zero_crossing_period(history.time[window], signals[window][:, strongest])
    length = history.time[-1] - (history.time[0] if t_start is None else t_start)
    start = 0 if t_start is None else int(np.searchsorted(history.time, t_start))
    excitation = None  # unknown where the transient does not record every coordinate (first-order ones)
    if recorded:
        excitation = modal_excitation(modal, history.coordinates[start] - lin.coordinates, history.velocities[start] - lin.velocities, weights)
    comparisons = compare(modal, identified, step, length, excitation)
    return Verification(modal=modal, identified=identified, history=history, comparisons=comparisons, period=period)

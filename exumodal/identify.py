"""Modes identified from a sampled transient, independently of the linearization.

Two methods check the modal prediction against a transient run:

- :func:`zero_crossing_period`, the reference's method: the period of one
  dominant oscillation read from the zero crossings of a velocity ("one period
  is where the velocity is zero for the second time").
- :func:`identify_modes`, the matrix pencil method (Hua and Sarkar, "Matrix
  pencil method for estimating parameters of exponentially damped/undamped
  sinusoids in noise", IEEE Trans. ASSP 38(5), 1990) applied jointly to all
  channels: damped eigenvalues of several modes, with damping ratios.

Both want a free response (constant loads) sampled with a constant step h,
every step stored. Eigenvalues are lambda = log(z) / h of the sampled poles z:
what a measurement sees, so the time integrator's own frequency error is part
of the identified value: about -(omega h)^2 / 12 relative for the trapezoidal
rule, -2.1e-6 for omega = 10 rad/s at h = 5e-4 in Exudyn's default solver.
"""

from dataclasses import dataclass
import numbers
import warnings

import numpy as np

from .checks import positive_integer, positive_number, real_number
from .errors import AccuracyWarning, InputTypeError, ParameterError
from .results import Frequencies

# Hankel matrix of identify_modes: about this many sample positions along the window ...
_POSITIONS = 500
# ... and (at most) this many columns; rows take the rest
_COLUMNS = 100
# the fewest samples identify_modes accepts in its window
_MIN_SAMPLES = 16
# the noise floor lies below the first drop of the singular values by this factor; the model order counts those
# above this factor times the floor
_GAP = 10.0
# a pole is kept where all but one of the next this many model orders of its parity find it again ...
_STABLE_ORDERS = 4
# ... within this much of |log z| (seen: poles of the data move by 1e-10 to 5e-6 between orders, 2e-3 with a window
# of 1.3 periods; poles of noise by 2e-3 to 1e-1, and those that move less stay below the noise floor)
_STABILITY = 1e-2
# a pole is kept where leaving it out leaves more than this times the noise unexplained (seen: the last poles of
# cancelling clusters of noise 1.7 and 2.4, an integrator's Nyquist root 1.5 to 4.9, a weak mode of a spinning CMS
# rotor 2.8, weak harmonics of the data 5.1 and more, the data's strong modes 200 and more)
_NEEDED = 2.0
# a pole that moves between orders is kept where leaving it out leaves more than this times the noise unexplained
# (seen: noise poles up to 4.9, the meshed mast's strongly damped 0.89 Hz mode, which moves by 1.2e-2, 146 and more)
_ESSENTIAL = 50.0
# identify_modes warns where the modes it keeps leave more than this of the signals unexplained (the residual)
_EXPLAINED = 1e-2
#: how identify_modes' AccuracyWarning on an undetermined model order ends: the advice in terms of its own
#: arguments; a caller that does not offer them (verify, the command line) can replace it with its own
ORDER_ADVICE = "identify_modes takes t_start= (a later start), order= (the number of poles), decimation= or a larger rtol"


@dataclass(frozen=True)
class IdentifiedModes(Frequencies):
    """Modes identified from a transient, sorted by |lambda|.

    One mode is reported per complex-conjugate pair of poles (the one with
    Im lambda > 0) and one per real pole.

    Attributes
    ----------
    eigenvalues : numpy.ndarray of complex
        lambda = log(z) / h [1/s] per mode, z the sampled pole. A pole z < 0,
        the spurious root of a dissipative time integrator (generalized-alpha:
        z about -rho_infinity), has Im lambda = pi / h, the Nyquist frequency.
    amplitudes : numpy.ndarray
        (n_modes x n_channels) amplitude of each mode in each channel at the
        start of the window: a mode contributes
        ``amplitude * exp(Re lambda (t - t_start)) * cos(Im lambda (t - t_start) + phase)``.
        A mode far below the others is noise, or the integrator's root.
    singular_values : numpy.ndarray
        Singular values of the Hankel matrix, divided by the largest: the
        model order is where they drop to round-off.
    residual : float
        ||signals - model|| / ||signals - offsets|| over the window (Frobenius
        norms): near round-off the modes (and constant offsets) explain the
        data; a large value means a mode or a load change is missing.
    order : int
        The model order: the number of poles of the pencil, given or chosen
        from the singular values, before poles that are not stable across
        orders or below the noise floor are left out.
    """

    eigenvalues: np.ndarray
    amplitudes: np.ndarray
    singular_values: np.ndarray
    residual: float
    order: int = 0


def _real_array(owner, name, value, ndims):
    """``value`` as a float array with ndim in ``ndims``, all finite, or raise naming ``name``."""
    array = np.asarray(value)
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InputTypeError(f"{owner}: {name} must be an array of real numbers, got dtype {array.dtype}")
    if array.ndim not in ndims:
        expected = " or ".join(f"{n}-D" for n in ndims)
        raise ParameterError(f"{owner}: {name} must be a {expected} array, got shape {array.shape}")
    array = array.astype(float)
    bad = np.argwhere(~np.isfinite(array))
    if len(bad):
        index = tuple(int(i) for i in bad[0])
        raise ParameterError(f"{owner}: {name} must be finite, got {array[index]} at index {index}")
    return array


def _time_series(owner, time, signals, name, ndims):
    """Validated (time, signals): time strictly increasing, one row of ``signals`` (called ``name``) per time."""
    time = _real_array(owner, "time", time, (1,))
    signals = _real_array(owner, name, signals, ndims)
    if len(signals) != len(time):
        raise ParameterError(f"{owner}: {name} must have one row per time sample ({len(time)}), got shape {signals.shape}")
    decreasing = np.flatnonzero(np.diff(time) <= 0.0)
    if len(decreasing):
        i = decreasing[0]
        raise ParameterError(f"{owner}: time must be strictly increasing, got t[{i + 1}] = {time[i + 1]} <= t[{i}] = {time[i]}")
    return time, signals


def zero_crossings(time, signal, *, threshold=1e-6):
    """Return the times at which a sampled signal changes sign.

    Each crossing between two samples of opposite sign is located on the cubic
    through the four samples around it (error O(h^4); linear interpolation
    would be O(h^2) where the signal is curved, e.g. a damped oscillation).
    A run of exact zeros between samples of opposite sign is one crossing, at
    its middle; a zero without sign change (a touch, or a signal starting
    from rest) is none.

    Parameters
    ----------
    time : array_like
        Sample times [s], strictly increasing (at least 4 samples).
    signal : array_like
        Sample values, one per time.
    threshold : float, optional
        Crossings before the first and after the last sample with
        ``|signal| >= threshold * max|signal|`` are ignored: there the signal
        has decayed to round-off and its crossings are timed by noise.
        The default 1e-6 keeps the error of a crossing at about
        noise / slope < 1e-9 / omega for round-off noise of 1e-15 max|signal|.

    Returns
    -------
    numpy.ndarray
        Crossing times [s], increasing.
    """
    return _crossings("zero_crossings", time, signal, threshold)


def _crossings(owner, time, signal, threshold):
    """:func:`zero_crossings`, with errors naming ``owner``."""
    t, y = _time_series(owner, time, signal, "signal", (1,))
    threshold = positive_number(owner, "threshold", threshold)
    if len(t) < 4:
        raise ParameterError(f"{owner}: time must have at least 4 samples, got {len(t)}")
    peak = np.max(np.abs(y))
    if peak == 0.0:
        return np.zeros(0)
    significant = np.flatnonzero(np.abs(y) >= threshold * peak)
    first, last = significant[0], significant[-1]
    nonzero = first + np.flatnonzero(y[first : last + 1] != 0.0)
    a, b = nonzero[:-1], nonzero[1:]
    change = np.sign(y[a]) != np.sign(y[b])
    a, b = a[change], b[change]
    crossings = 0.5 * (t[a + 1] + t[b - 1])  # the middle of a run of exact zeros
    between = b == a + 1
    crossings[between] = _cubic_roots(t, y, a[between])
    return crossings


def _cubic_roots(t, y, a):
    """Roots in [t[a], t[a+1]] (y changes sign there) of the cubics through 4 samples around each."""
    start = np.clip(a - 1, 0, len(t) - 4)
    x = t[start[:, None] + np.arange(4)] - t[a][:, None]
    c = y[start[:, None] + np.arange(4)].copy()
    for order in range(1, 4):  # Newton's divided differences, in place
        c[:, order:] = (c[:, order:] - c[:, order - 1 : -1]) / (x[:, order:] - x[:, : 4 - order])
    width = t[a + 1] - t[a]
    root = -y[a] * width / (y[a + 1] - y[a])  # the linear interpolation: start of Newton's method
    for _ in range(3):  # the linear root is O(h^2) accurate; each step squares the error
        value, slope = c[:, 3], np.zeros(len(a))
        for k in (2, 1, 0):
            slope = slope * (root - x[:, k]) + value
            value = value * (root - x[:, k]) + c[:, k]
        root = np.clip(root - value / slope, 0.0, width)
    return t[a] + root


def zero_crossing_period(time, signal, *, skip=0, count=None, threshold=1e-6):
    """Return the mean period of an oscillation from the zero crossings of a signal.

    The reference's method: "one period is where the velocity is zero for the
    second time". All crossings are used (two per period): the period is
    (t_last - t_first) / (number of whole periods between them), from an odd
    number of crossings, so that an offset, which makes alternate half periods
    unequal, cancels. Meant for a signal with one dominant mode (the velocity
    of a 1-DOF system); see :func:`identify_modes` for several.

    Parameters
    ----------
    time, signal : array_like
        Sample times [s] (strictly increasing) and values; see :func:`zero_crossings`.
    skip : int, optional
        Crossings to ignore at the start (an initial transient), default 0.
    count : int, optional
        Crossings to use at most, default all; >= 3.
    threshold : float, optional
        Relative amplitude below which the signal counts as decayed; see
        :func:`zero_crossings`.

    Returns
    -------
    float
        Period [s].

    Raises
    ------
    ParameterError
        If fewer than 3 crossings (one period) remain: the signal does not
        oscillate (overdamped, or decayed).
    """
    owner = "zero_crossing_period"
    if isinstance(skip, bool) or not isinstance(skip, numbers.Integral):
        raise InputTypeError(f"{owner}: skip must be an integer, got {skip!r} ({type(skip).__name__})")
    if skip < 0:
        raise ParameterError(f"{owner}: skip must be >= 0, got {skip}")
    if count is not None and positive_integer(owner, "count", count) < 3:
        raise ParameterError(f"{owner}: count must be >= 3 (one period), got {count}")
    crossings = _crossings(owner, time, signal, threshold)[skip:][:count]
    if len(crossings) < 3:
        raise ParameterError(
            f"{owner}: signal must cross zero at least 3 times (one period), got {len(crossings)} "
            f"crossings after skip={skip}: it does not oscillate (overdamped?) or has decayed"
        )
    crossings = crossings[: len(crossings) - (len(crossings) + 1) % 2]  # odd: whole periods
    return float(crossings[-1] - crossings[0]) / ((len(crossings) - 1) // 2)


def identify_modes(time, signals, *, order=None, t_start=None, t_end=None, rtol=1e-10, decimation=None):
    """Identify damped eigenvalues from a free response by the matrix pencil method.

    All channels are modelled as constant offsets plus sums of the same
    poles, y_n = c + sum_i a_i z_i^n. A Hankel matrix P[i, j] = y[r_i + s_j]
    of all channels stacked, and Q of the samples one step later, share the
    poles: the eigenvalues of the pencil Q - z P, reduced by the truncated
    singular value decomposition of P, are the z_i. Removing the mean of
    every row of P and Q first removes the offsets exactly (a static
    deflection; their pole z = 1 is never reported). The lags r, s are pairs
    of neighbouring samples every ``decimation`` samples, which keeps the
    matrix small on oversampled data; because Q is one sample (not one
    decimated sample) later, the poles are not aliased by the decimation,
    and the pairs keep two poles with equal z^decimation apart.

    Without a given ``order`` the poles of the data are told from those of
    its noise (the transient's Newton tolerance, the integrator's own
    roots, the part of a nonlinear motion no set of modes explains):

    1. the model order counts the singular values above ``rtol`` and above
       10 times the noise floor: the median of those below their first drop
       by a factor of 10 or more; or that count plus one where it halves the
       misfit (an order of the wrong parity forces a real pole into
       oscillatory data);
    2. a pole is kept where 3 of the next 4 model orders of the same parity
       find it again, within 1e-2 of |log z| (a pole of the noise moves as
       the pencil takes in more of the noise), or where leaving it out of
       all poles leaves more than 50 times the noise unexplained (a strongly
       damped mode beside another moves between orders too);
    3. and where leaving it out (with its conjugate, fitting the rest again)
       leaves more than twice the noise unexplained: the misfit of all poles
       of step 1 (cancelling clusters of noise poles go one by one).

    A mode the signals hold below the noise floor is then not reported; nor
    is one the step hardly resolves where its singular values are noise.

    Parameters
    ----------
    time : array_like
        Sample times [s], strictly increasing with a constant step h.
    signals : array_like
        (n_samples,) or (n_samples x n_channels) sample values. Channels are
        stacked as given: give them comparable magnitudes (e.g. all
        velocities, in one unit).
    order : int, optional
        Number of poles (2 per oscillatory mode, 1 per real mode), all of
        them reported. Default: chosen from the data, the poles of the noise
        left out (see above).
    t_start, t_end : float, optional
        The window [s]; it must be a free response (loads constant in it).
        Default: the part of the record where the change of the signals per
        step reaches ``rtol`` times its maximum, i.e. without a tail that has
        decayed to round-off.
    rtol : float, optional
        Relative level of round-off, default 1e-10: exact double-precision
        data and Exudyn transients give singular values of about 1e-15 (the
        largest is 1) in their noise subspace; fast, strongly damped modes
        of a transient lie around 1e-2 to 1e-4, the spurious root of
        Exudyn's integrator around 1e-9 in velocities (it is then reported,
        with an amplitude near 1e-8) and 1e-12 in positions.
    decimation : int, optional
        Samples between the lag pairs; default: the window length / 500, so
        that P has about 900 rows per channel and 100 columns (50 ms for 20k
        samples of 6 channels, accuracy as with twice the rows).

    Returns
    -------
    IdentifiedModes

    Warns
    -----
    AccuracyWarning
        Where the singular values never drop by 10 (noise-like data: the
        order is not determined) and where the modes kept leave more than
        1e-2 of the signals unexplained (a load change in the window, a
        motion too large for one set of modes, or modes faster than the
        decimation resolves beside slow ones).

    Notes
    -----
    The poles z are close to 1 (|lambda| h << 1): an error dz of a pole is
    an error dz / h of lambda. On exact data (round-off only) lambda comes
    out to 1e-13 to 1e-11 relative; on data with noise of relative size e it
    is off by roughly e / (|lambda| h sqrt(n_samples / decimation)).
    """
    owner = "identify_modes"
    t, y = _time_series(owner, time, signals, "signals", (1, 2))
    y = y.reshape(len(t), -1)
    rtol = positive_number(owner, "rtol", rtol)
    if len(t) < _MIN_SAMPLES:
        raise ParameterError(f"{owner}: time must have at least {_MIN_SAMPLES} samples, got {len(t)}")
    h = (t[-1] - t[0]) / (len(t) - 1)
    steps = np.diff(t)
    if np.max(np.abs(steps - h)) > 1e-6 * h:
        raise ParameterError(
            f"{owner}: time must be strictly increasing with a constant step, "
            f"got steps from {steps.min()} to {steps.max()}"
        )
    change = np.abs(np.diff(y, axis=0))
    if not np.any(change):
        raise ParameterError(f"{owner}: signals must vary in time, got constant signals")
    significant = np.flatnonzero(np.any(change >= rtol * np.max(change), axis=1))
    first, last = significant[0], significant[-1] + 1  # y[last] - y[last - 1] is the last significant change
    if t_start is not None:
        first = int(np.searchsorted(t, real_number(owner, "t_start", t_start) - 1e-6 * h))
    if t_end is not None:
        last = int(np.searchsorted(t, real_number(owner, "t_end", t_end) + 1e-6 * h)) - 1
    y = y[first : last + 1]
    if len(y) < _MIN_SAMPLES:
        raise ParameterError(f"{owner}: the window must hold at least {_MIN_SAMPLES} samples, got {len(y)}")

    if decimation is None:
        step = max(1, (len(y) - 4) // _POSITIONS)
    else:
        step = positive_integer(owner, "decimation", decimation)
    positions = (len(y) - 4) // step + 1  # lag pairs at k * step, k < positions: with Q one sample later, inside y
    if positions < 4:
        raise ParameterError(f"{owner}: decimation={step} leaves {positions} lag pairs in the window, need at least 4")
    pairs = [0, 1] if step > 1 else [0]  # with step 1, neighbours are the next position already
    columns = min(_COLUMNS // len(pairs), positions // 2)
    col_lags = (step * np.arange(columns)[:, None] + pairs).ravel()
    row_lags = (step * np.arange(positions - columns + 1)[:, None] + pairs).ravel()
    lags = row_lags[:, None] + col_lags
    P, Q = (y[lags + shift].transpose(2, 0, 1).reshape(-1, len(col_lags)) for shift in (0, 1))  # channels stacked
    P, Q = P - P.mean(axis=1, keepdims=True), Q - Q.mean(axis=1, keepdims=True)  # no offsets

    U, s, Vh = np.linalg.svd(P, full_matrices=False)
    grid = (step * np.arange((len(y) - 2) // step + 1)[:, None] + pairs).ravel()  # the lag pairs: where the fit is made
    if order is None:
        order = _order_above_noise(owner, s, rtol)
        poles = _poles(U, s, Vh, Q, order)
        noise = _fit(grid, y, poles)[3]  # what all poles of the order leave: the noise
        # an order of the wrong parity forces a real pole into oscillatory data (or a pair into a real pole's):
        # the next order, where it halves the misfit
        if (next_noise := _fit(grid, y, next_poles := _poles(U, s, Vh, Q, order + 1))[3]) < 0.5 * noise:
            order, poles, noise = order + 1, next_poles, next_noise
        # the poles of the data: they stay when the pencil takes in more of the noise, and explain more than the noise
        stable = _is_stable(U, s, Vh, Q, order, poles, floor=1.0 / (len(y) - 1))
        poles = _needed(grid, y, poles[stable | _is_essential(grid, y, poles, noise)], noise)
        coefficients, residual, _, _ = _fit(grid, y, poles)
        if residual > _EXPLAINED:
            warnings.warn(
                f"{owner}: the {np.sum(poles.imag >= 0)} modes identified explain the signals to {residual:.1e} only "
                "(residual): a load change inside the window, a motion too large for one set of modes, or modes "
                f"faster than the decimation ({step} samples) resolves beside slow ones; {ORDER_ADVICE}",
                AccuracyWarning,
                stacklevel=2,
            )
    elif positive_integer(owner, "order", order) >= len(s):
        raise ParameterError(f"{owner}: order must be < {len(s)} (columns of the Hankel matrix), got {order}")
    else:
        poles = _poles(U, s, Vh, Q, order)
        coefficients, residual, _, _ = _fit(grid, y, poles)

    keep = poles.imag >= 0.0  # one per conjugate pair; real poles have imag exactly 0 (real pencil)
    eigenvalues = np.log(poles[keep].astype(complex)) / h
    amplitudes = np.abs(coefficients[keep]) * np.where(poles[keep].imag > 0.0, 2.0, 1.0)[:, None]
    index = np.argsort(np.abs(eigenvalues), kind="stable")
    return IdentifiedModes(
        eigenvalues=eigenvalues[index],
        amplitudes=amplitudes[index],
        singular_values=s / s[0],
        residual=float(residual),
        order=int(order),
    )


def _poles(U, s, Vh, Q, order):
    """The sampled poles z of the pencil reduced to the first ``order`` singular vectors."""
    return np.linalg.eigvals(U[:, :order].T @ Q @ Vh[:order].T / s[:order])


def _order_above_noise(owner, s, rtol):
    """The model order: the number of singular values above ``rtol`` and above :data:`_GAP` times the noise floor.

    The noise floor is the median of the singular values below their first
    drop by :data:`_GAP` or more (above it the strongest modes; below it
    weaker ones, then noise, which most of them are: a transient's Newton
    tolerance leaves noise of 1e-9 to 1e-5 of the signal, more than rtol's
    round-off, and often a further drop deep in the noise). Weak content
    above the floor (a nonlinear harmonic, a mode's amplitude-dependent
    satellite) stays in the model: leaving it out would bias the strong
    poles. Without such a drop (noise-like data all the way down, or no
    free response) the floor is the median of all, with an AccuracyWarning.
    The order leaves room for the stability test's higher orders.
    """
    meaningful = len(s) - 1  # centring the rows makes the last singular value round-off
    drops = np.flatnonzero(s[: meaningful - 1] >= _GAP * s[1:meaningful])
    below = int(drops[0]) + 1 if len(drops) else 0
    if not len(drops):
        warnings.warn(
            f"{owner}: none of the {meaningful} nonzero singular values drops by {_GAP:g} below the one before: the "
            "data are noise-like all the way, change their load inside the window or hold more poles than the Hankel "
            f"matrix resolves (modes the step hardly resolves); {ORDER_ADVICE}",
            AccuracyWarning,
            stacklevel=3,
        )
    floor = np.median(s[below:meaningful])
    count = int(np.sum(s[:meaningful] > max(rtol * s[0], _GAP * floor)))
    return max(1, min(count, meaningful - 2 * _STABLE_ORDERS - 1))


def _is_stable(U, s, Vh, Q, order, poles, floor):
    """Per pole of ``order``: whether all but one of the next :data:`_STABLE_ORDERS` orders of its parity (where the
    matrix has them) find it again.

    A pole of the data stays where it is when the pencil takes in more
    singular vectors (noise); a pole of the noise moves. "Again" is within
    :data:`_STABILITY` of max(|log z|, ``floor``) in log z = lambda h;
    ``floor`` (h / the window) keeps near-zero poles from needing a
    tighter match than the window resolves. Orders of the other parity
    force a real pole into oscillatory data, which moves the others (seen:
    the radar mast's 3 Hz mode gone at every odd order in a window of 2 s);
    one order may miss a pole all the same.
    """
    logs = np.log(poles.astype(complex))
    tolerance = _STABILITY * np.maximum(np.abs(logs), floor)
    others = range(order + 2, min(order + 2 * _STABLE_ORDERS, len(s) - 2) + 1, 2)
    found = np.zeros(len(poles), dtype=int)
    for other in others:
        again = np.log(_poles(U, s, Vh, Q, other).astype(complex))
        found += np.min(np.abs(logs[:, None] - again[None, :]), axis=1) <= tolerance
    return found >= len(others) - 1 if len(others) > 1 else found == len(others)


def _is_essential(grid, y, poles, noise):
    """Per pole: whether leaving it out of all poles (with its conjugate), the rest fitted again, leaves more than
    :data:`_ESSENTIAL` times the ``noise`` unexplained: a pole of the data however it moves between orders."""
    misfit = _fit(grid, y, poles)[3]
    essential = np.zeros(len(poles), dtype=bool)
    for k, pole in enumerate(poles):
        rest = poles[(poles != pole) & (poles != np.conj(pole))]
        essential[k] = _fit(grid, y, rest)[3] ** 2 - misfit**2 > (_ESSENTIAL * noise) ** 2
    return essential


def _needed(grid, y, poles, noise):
    """The poles without those the signals do not need: leaving one out (with its conjugate) and fitting the rest
    again adds less than (:data:`_NEEDED` times the ``noise``)^2 to the squared misfit.

    Tried from the weakest share on, each against the poles kept so far: a
    cluster of noise poles whose large terms cancel each other goes one by
    one, where a pole of the data (a weak harmonic too) explains more than
    the noise and stays. The noise is the misfit of all poles of the model
    order: a pole of the data the stability test left out does not raise it.
    """
    shares, misfit = _fit(grid, y, poles)[2:]
    for pole in poles[np.argsort(shares)]:
        if pole.imag < 0.0:  # a conjugate goes with its upper pole
            continue
        rest = poles[(poles != pole) & (poles != np.conj(pole))]
        without = _fit(grid, y, rest)[3]
        if without**2 - misfit**2 < (_NEEDED * noise) ** 2:
            poles, misfit = rest, without
    return poles


def _fit(grid, y, poles):
    """Least squares of the signals at ``grid`` on constant offsets and the poles.

    Returns the poles' coefficients (one row per pole, at the window's
    start), the residual ||misfit|| / ||signals - offsets||, each pole's
    share of the signals (the Frobenius norm of its term over the grid) and
    the misfit's Frobenius norm (with all poles of the model order in, the
    noise). A growing pole's column is scaled to 1 at its largest, so that a
    spurious one cannot overflow.
    """
    exponents = np.outer(grid, np.log(poles.astype(complex)))
    growth = np.maximum(exponents.real.max(axis=0), 0.0)
    basis = np.column_stack([np.ones(len(grid)), np.exp(exponents - growth)])
    coefficients = np.linalg.lstsq(basis, y[grid], rcond=None)[0]
    misfit = np.linalg.norm(basis @ coefficients - y[grid])
    residual = misfit / np.linalg.norm(y[grid] - coefficients[0].real)
    shares = np.linalg.norm(basis[:, 1:], axis=0) * np.linalg.norm(coefficients[1:], axis=1)
    return coefficients[1:] * np.exp(-growth)[:, None], residual, shares, misfit

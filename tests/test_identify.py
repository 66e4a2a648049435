"""Modes identified from sampled transients: zero-crossing periods and the matrix pencil method.

Expected values are closed forms: zeros of e^(-a t) sin(wd t) at t = k pi / wd,
the step response of the reference's 1-DOF system (Table 1), eigenvalues that
synthetic signals are made of, and the eigenvalues of a hand-assembled 3-mass
chain by numpy's dense eigen-solve (its response by scipy's matrix exponential).
All data are exact to round-off, so tolerances are about 100 times the errors
observed (stated per test), far below what time integration errors would be.
"""

import math

import re

import numpy as np
import pytest
import scipy.linalg
from helpers import chain_matrices, companion_eigenvalues, upper_half
from hypothesis import given, settings, strategies as st
from numpy.testing import assert_allclose

from exumodal.errors import AccuracyWarning, InputTypeError, ParameterError
from exumodal.identify import IdentifiedModes, identify_modes, zero_crossing_period, zero_crossings

#: the reference's time step [s]
H = 0.0005

#: Table 1 of the reference as m = 1, k + Kp, c + Kd (scenarios I-VI)
TABLE1 = {"I": (100.0, 0.0), "II": (44.0, 0.0), "III": (144.0, 0.0), "IV": (144.0, 7.2), "V": (144.0, 4.8), "VI": (144.0, 12.0)}


def samples(duration, step=H):
    """Sample times 0, h, 2h, ... up to ``duration`` [s]."""
    return step * np.arange(int(round(duration / step)) + 1)


def damped(zeta, omega):
    """lambda = -zeta omega + i omega sqrt(1 - zeta^2)."""
    return complex(-zeta * omega, omega * math.sqrt(1.0 - zeta**2))


def step_velocity(t, k, c, m=1.0, force=10.0):
    """Velocity of m x'' + c x' + k x = F from rest: (F/k) (w / sqrt(1 - zeta^2)) e^(-zeta w t) sin(wd t)."""
    omega = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    omega_d = omega * math.sqrt(1.0 - zeta**2)
    return force / k * omega / math.sqrt(1.0 - zeta**2) * np.exp(-zeta * omega * t) * np.sin(omega_d * t), omega_d


def linear_crossings(t, y):
    """The paper-style estimate: linear interpolation between samples of opposite sign."""
    i = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


# --- zero crossings -------------------------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.3, 0.5], ids=["undamped", "zeta0.05", "zeta0.3", "zeta0.5"])
def test_crossings_of_damped_sine_are_k_pi_over_wd(zeta):
    """e^(-zeta w t) sin(wd t) is zero at t = k pi / wd; the start (a zero without sign change) is no crossing.

    The cubic locates them to 1e-10 s (observed <= 3e-12 s at h = 5e-4, w = 12 rad/s);
    for damped signals linear interpolation is off by about h^2 zeta w / 4 (observed up to 4e-7 s).
    """
    t = samples(10.0)
    y, omega_d = step_velocity(t, k=144.0, c=2.0 * zeta * 12.0)
    crossings = zero_crossings(t, y)
    expected = np.arange(1, len(crossings) + 1) * np.pi / omega_d
    assert len(crossings) >= 7
    assert_allclose(crossings, expected, rtol=0, atol=1e-10)
    if zeta > 0:
        assert np.max(np.abs(linear_crossings(t, y)[: len(crossings)] - expected)) > 1e-8


@pytest.mark.parametrize("scenario", TABLE1, ids=list(TABLE1))
def test_zero_crossing_period_of_table1_step_response_is_2pi_over_wd(scenario):
    """Reference, Table 1 and Fig. 8-9: the period of v(t) sampled at h = 5e-4 is 2 pi / wd.

    Closed form v(t) = (F/k) (w / sqrt(1 - zeta^2)) e^(-zeta w t) sin(wd t); asserted to
    1e-10 relative (observed <= 5e-13; the brief asks for 1e-7).
    """
    k, c = TABLE1[scenario]
    t = samples(10.0)
    v, omega_d = step_velocity(t, k, c)
    assert_allclose(zero_crossing_period(t, v), 2.0 * np.pi / omega_d, rtol=1e-10)


def test_zero_crossing_period_uses_whole_periods_so_an_offset_cancels():
    """0.3 + sin(w t): alternate half periods are unequal; whole periods are still 2 pi / w (1e-10 relative)."""
    t = samples(3.0)
    omega = 2.0 * np.pi * 1.9
    y = 0.3 + np.sin(omega * t + 0.4)
    for count in (None, 6, 7):  # 6 crossings: the 6th is dropped (2.5 periods -> 2)
        assert_allclose(zero_crossing_period(t, y, count=count), 2.0 * np.pi / omega, rtol=1e-10)


def test_skip_and_count_select_crossings():
    """A signal whose frequency changes at t = 1 s: skip the crossings before it, count limits those after."""
    t = samples(4.0)
    y = np.where(t < 1.0, np.sin(2.0 * np.pi * 3.0 * t), np.sin(2.0 * np.pi * 5.0 * (t - 1.0)))
    assert np.sum(zero_crossings(t, y) <= 1.0) == 6  # t = 1/6, ..., 5/6 and 1 (an exact zero at the switch)
    assert_allclose(zero_crossing_period(t, y, skip=6), 0.2, rtol=1e-10)
    assert_allclose(zero_crossing_period(t, y, skip=6, count=3), 0.2, rtol=1e-10)


def test_exact_zeros_at_samples_are_counted_once():
    """A triangle wave with exact zeros at samples: crossings are exactly those samples; touches are none."""
    t = samples(1.0, step=0.01)
    triangle = 1.0 - 2.0 * np.abs((np.arange(len(t)) % 20) - 10) / 10.0  # period 20 samples, zeros at 5 and 15
    assert np.all(triangle[5::10] == 0.0)
    assert_allclose(zero_crossings(t, triangle), t[5::10], rtol=0, atol=1e-15)
    assert_allclose(zero_crossing_period(t, triangle), 0.2, rtol=1e-12)
    plateau = np.sin(2.0 * np.pi * t)
    plateau[(t > 0.45) & (t < 0.55)] = 0.0  # a run of zeros at the crossing t = 0.5
    assert_allclose(zero_crossings(t, plateau)[0], 0.5, rtol=0, atol=1e-12)
    touching = np.abs(np.sin(2.0 * np.pi * t))  # zero at t = 0, 0.5, 1 without sign change
    assert len(zero_crossings(t, touching)) == 0


def test_crossings_after_the_signal_decayed_to_round_off_are_ignored():
    """A strongly damped sine plus round-off noise (1e-15): only the crossings of the sine (t = k pi / wd) count."""
    t = samples(10.0)
    y, omega_d = step_velocity(t, k=144.0, c=12.0)
    noisy = y + 1e-15 * np.random.default_rng(1).standard_normal(len(t))
    crossings = zero_crossings(t, noisy)
    assert_allclose(crossings, np.arange(1, len(crossings) + 1) * np.pi / omega_d, rtol=0, atol=1e-9)
    assert crossings[-1] < 3.0  # e^(-6 t) reaches 1e-6 at t = 2.3 s
    assert len(zero_crossings(t, noisy, threshold=1e-14)) > 2 * len(crossings)  # noise crossings


@settings(max_examples=40, deadline=None)
@given(
    omega=st.floats(2.0 * np.pi, 40.0 * np.pi),
    zeta=st.floats(0.0, 0.5),
    phase=st.floats(0.0, 2.0 * np.pi),
)
def test_zero_crossing_period_of_any_damped_sine(omega, zeta, phase):
    """e^(-zeta w t) sin(wd t + phase), 1-20 Hz, h = 5e-4: period 2 pi / wd to 5e-8 relative.

    The cubic's error grows like (w h)^3 and, with damping, fewer crossings average it:
    observed up to 1.4e-8 at 20 Hz, zeta = 0.4, 1e-12 at 2 Hz.
    """
    t = samples(4.0)
    omega_d = omega * math.sqrt(1.0 - zeta**2)
    y = np.exp(-zeta * omega * t) * np.sin(omega_d * t + phase)
    assert_allclose(zero_crossing_period(t, y), 2.0 * np.pi / omega_d, rtol=5e-8)


def test_overdamped_signal_has_too_few_crossings():
    """zeta = 2: the velocity of the step response never changes sign."""
    t = samples(5.0)
    s1, s2 = -2.0 * 12.0 + 12.0 * math.sqrt(3.0), -2.0 * 12.0 - 12.0 * math.sqrt(3.0)
    v = np.exp(s1 * t) - np.exp(s2 * t)
    with pytest.raises(ParameterError, match="zero_crossing_period: signal must cross zero at least 3 times"):
        zero_crossing_period(t, v)
    with pytest.raises(ParameterError, match="got 2 crossings after skip=7"):
        zero_crossing_period(t, np.sin(2.0 * np.pi * t), skip=7)  # crossings at 0.5, 1, ..., 4.5


@pytest.mark.parametrize(
    "time, signal, kwargs, error, match",
    [
        (samples(1.0), np.zeros(3), {}, ParameterError, "signal must have one row per time sample"),
        (samples(1.0)[::-1], np.zeros(2001), {}, ParameterError, "time must be strictly increasing"),
        (samples(1.0), np.full(2001, np.nan), {}, ParameterError, r"signal must be finite, got nan at index \(0,\)"),
        (samples(1.0), np.zeros((2001, 2)), {}, ParameterError, "signal must be a 1-D array"),
        (samples(1.0), ["a"] * 2001, {}, InputTypeError, "signal must be an array of real numbers"),
        (samples(1.0), np.zeros(2001), {"threshold": 0.0}, ParameterError, "threshold must be > 0"),
        (samples(1.0), np.zeros(2001), {"skip": -1}, ParameterError, "skip must be >= 0"),
        (samples(1.0), np.zeros(2001), {"skip": 1.0}, InputTypeError, "skip must be an integer"),
        (samples(1.0), np.zeros(2001), {"count": 2}, ParameterError, "count must be >= 3"),
        (samples(1.0), np.zeros(2001), {"count": 2.5}, InputTypeError, "count must be an integer"),
        ([0.0, 1.0, 2.0], [1.0, -1.0, 1.0], {}, ParameterError, "at least 4 samples"),
    ],
    ids=[
        "shape", "decreasing", "nan", "2d", "strings", "threshold", "skip", "skip-float", "count", "count-float",
        "too-short",
    ],
)
def test_zero_crossing_period_rejects_bad_input(time, signal, kwargs, error, match):
    with pytest.raises(error, match="zero_crossing_period: "):
        zero_crossing_period(time, signal, **kwargs)
    with pytest.raises(error, match=match):
        zero_crossing_period(time, signal, **kwargs)


# --- matrix pencil --------------------------------------------------------------------------


def damped_sines(t, eigenvalues, amplitudes, phases, offsets):
    """Channels c: offsets[c] + sum_i amplitudes[i, c] e^(Re lambda_i t) cos(Im lambda_i t + phases[i, c])."""
    terms = amplitudes[None] * np.exp(np.asarray(eigenvalues)[None, :, None] * t[:, None, None] + 1j * phases[None])
    return offsets + terms.real.sum(axis=1)


def random_channels(eigenvalues, n_channels, seed=0):
    """Amplitudes in [0.5, 2], phases in [0, 2 pi), offsets in [-1, 1] per mode and channel."""
    rng = np.random.default_rng(seed)
    shape = (len(eigenvalues), n_channels)
    return rng.uniform(0.5, 2.0, shape), rng.uniform(0.0, 2.0 * np.pi, shape), rng.uniform(-1.0, 1.0, n_channels)


SYNTHETIC = {
    "undamped": [damped(0.0, 2.0 * np.pi * 1.3)],
    "zeta0.05": [damped(0.05, 2.0 * np.pi * 4.0)],
    "zeta0.3": [damped(0.3, 2.0 * np.pi * 2.5)],
    "zeta0.5": [damped(0.5, 2.0 * np.pi * 1.0)],
    "four-modes": [
        damped(0.0, 2.0 * np.pi * 1.0),
        damped(0.05, 2.0 * np.pi * 3.7),
        damped(0.3, 2.0 * np.pi * 8.2),
        damped(0.5, 2.0 * np.pi * 17.0),
    ],
    "close-pair": [damped(0.01, 2.0 * np.pi * 1.0), damped(0.01, 2.0 * np.pi * 1.05), damped(0.02, 2.0 * np.pi * 5.0)],
    "real-pole": [-3.0 + 0j, damped(0.02, 2.0 * np.pi * 2.0)],
}


@pytest.mark.parametrize("n_channels", [1, 6], ids=["1-channel", "6-channels"])
@pytest.mark.parametrize("case", SYNTHETIC, ids=list(SYNTHETIC))
def test_identify_modes_of_synthetic_damped_sines(case, n_channels):
    """Sums of e^(lambda t) with known lambda, random amplitudes, phases and offsets, 10 s at h = 5e-4.

    lambda to 1e-9 relative and zeta to 1e-9 absolute (observed <= 2e-12, the close pair;
    about 1e-13 otherwise); amplitudes to 1e-7 relative (observed 2e-10: the fit inherits the
    eigenvalue error times t);
    no pole for the offsets. The cases are listed by |lambda|, the order of the result.
    """
    eigenvalues = np.array(SYNTHETIC[case])
    amplitudes, phases, offsets = random_channels(eigenvalues, n_channels)
    if case == "real-pole":
        phases[0] = 0.0  # a real mode is a real exponential: amplitude * e^(lambda t)
    t = samples(10.0)
    result = identify_modes(t, damped_sines(t, eigenvalues, amplitudes, phases, offsets))
    assert isinstance(result, IdentifiedModes)
    assert len(result) == len(eigenvalues)
    assert_allclose(result.eigenvalues, eigenvalues, rtol=1e-9)
    assert_allclose(result.damping_ratios, -eigenvalues.real / np.abs(eigenvalues), rtol=0, atol=1e-9)
    assert_allclose(result.damped_frequencies_hz, np.abs(eigenvalues.imag) / (2.0 * np.pi), rtol=1e-9, atol=1e-12)
    assert_allclose(result.natural_frequencies, np.abs(eigenvalues), rtol=1e-9)
    assert_allclose(result.amplitudes, amplitudes, rtol=1e-7)
    assert result.residual < 1e-8


def three_mass_chain():
    """M, D, K of masses 1, 2, 0.5 kg on springs 100, 60, 80 N/m and dampers 0.5, 0.2, 0.3 Ns/m."""
    return chain_matrices([1.0, 2.0, 0.5], [100.0, 60.0, 80.0], [0.5, 0.2, 0.3])


def step_response(M, D, K, force, t):
    """Exact response from rest to a constant force: s(t) = (e^(A t) - I) A^-1 b, s = [x, v], by scipy.linalg.expm."""
    n = len(M)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    b = np.concatenate([np.zeros(n), Minv @ force])
    states = (scipy.linalg.expm(A[None] * t[:, None, None]) - np.eye(2 * n)) @ np.linalg.solve(A, b)
    return states[:, :n], states[:, n:]


@pytest.mark.parametrize("channels", ["velocities", "positions"], ids=["velocities", "positions"])
def test_identify_modes_of_three_mass_chain_step_response(channels):
    """3-mass chain, 10 N on the last mass from rest, 10 s at h = 5e-4: the 3 eigenvalues of numpy's
    dense solve of the companion form, frequencies to 1e-9 relative and zeta to 1e-9 absolute
    (observed <= 3e-13). Positions settle to a static deflection: no pole for it.
    """
    M, D, K = three_mass_chain()
    t = samples(10.0)
    positions, velocities = step_response(M, D, K, np.array([0.0, 0.0, 10.0]), t)
    expected = upper_half(companion_eigenvalues(M, D, K))
    expected = expected[np.argsort(np.abs(expected))]
    result = identify_modes(t, velocities if channels == "velocities" else positions)
    assert len(result) == 3
    assert_allclose(result.damped_frequencies, expected.imag, rtol=1e-9)
    assert_allclose(result.damping_ratios, -expected.real / np.abs(expected), rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "eigenvalue, rtol",
    [
        (complex(-0.2, 2.0 * np.pi * 19.3), 1e-10),
        (complex(-0.3, 2.0 * np.pi * 10.0), 1e-8),
        (complex(-0.05, 2.0 * np.pi * 11.0), 1e-6),
    ],
    ids=["19.3Hz-aliased", "10Hz-equals-its-conjugate", "11Hz-equals-1Hz"],
)
def test_modes_above_the_decimated_nyquist_frequency_are_not_aliased(eigenvalue, rtol):
    """decimation=200 at h = 5e-4 is a 10 Hz grid: 19.3 Hz would alias to 0.7 Hz; at 10 Hz z^200 is
    real, equal to its conjugate's; 11 Hz with the 1 Hz mode's decay has the same z^200 as that mode.
    All are found at their true lambda, one channel, 100 s.

    Tolerances (relative, all three modes): 1e-10 with the aliased mode (observed 5e-13); the colliding
    ones are told apart only by neighbouring samples (observed 5e-11 and 4e-8).
    """
    eigenvalues = np.array([complex(-0.05, 2.0 * np.pi), complex(-0.3, 2.0 * np.pi * 7.0), eigenvalue])
    amplitudes, phases, offsets = random_channels(eigenvalues, 1, seed=3)
    t = samples(100.0)
    result = identify_modes(t, damped_sines(t, eigenvalues, amplitudes, phases, offsets), decimation=200)
    assert_allclose(result.eigenvalues, eigenvalues, rtol=rtol)


@pytest.mark.parametrize("weak_amplitude", [1e-6, 2e-6], ids=["weak-1e-6", "weak-2e-6"])
def test_a_weak_mode_above_round_off_is_identified(weak_amplitude):
    """A lightly damped 1.6 Hz mode (zeta 0.02, amplitude 1) and a fast, strongly damped 10 Hz one (zeta 0.3,
    amplitude 1e-6 or 2e-6, decayed after about 0.3 s of the 5 s window): exact data (closed form), so the weak
    mode is signal, its singular values of the Hankel matrix about 2e-8 .. 6e-8 of the largest, round-off at 1e-15.
    With the documented default rtol = 1e-10 (the level of round-off) it is found: lambda to 1e-6 relative
    (observed 1.3e-8: the round-off relative to the weak mode is 1e-10), its amplitude to 1e-5 (observed 3e-7), the
    strong mode's lambda to 1e-11 (observed 5e-14). A cutoff 1000 times higher, rtol = 1e-7, reads it as noise:
    one mode only (which is what makes this case tell the two cutoffs apart), the strong one to 1e-6."""
    strong, weak = damped(0.02, 2.0 * np.pi * 1.6), damped(0.3, 2.0 * np.pi * 10.0)
    t = samples(5.0)
    y = np.exp(strong * t).real + weak_amplitude * np.exp(weak * t + 0.7j).real
    result = identify_modes(t, y)
    assert len(result) == 2
    assert_allclose(result.eigenvalues[0], strong, rtol=1e-11)
    assert_allclose(result.eigenvalues[1], weak, rtol=1e-6)
    assert_allclose(result.damping_ratios[1], 0.3, rtol=0, atol=1e-6)
    assert_allclose(result.amplitudes[:, 0], [1.0, weak_amplitude], rtol=1e-5)
    (coarse,) = identify_modes(t, y, rtol=1e-7).eigenvalues
    assert_allclose(coarse, strong, rtol=1e-6)  # perturbed by the weak mode it leaves out (observed 3e-9)


def test_mode_decayed_to_round_off_gives_no_garbage():
    """zeta = 0.5 at 5 Hz decays to round-off in about 1.2 s of a 20 s record with 1e-16 noise:
    one mode, by default (the window ends where the data reach rtol) and with the full window,
    to 1e-10 relative (observed 8e-14).
    """
    eigenvalue = damped(0.5, 2.0 * np.pi * 5.0)
    t = samples(20.0)
    y = damped_sines(t, [eigenvalue], np.ones((1, 2)), np.array([[0.3, 1.2]]), np.array([0.1, -0.2]))
    y += 1e-16 * np.random.default_rng(2).standard_normal(y.shape)
    for window in ({}, {"t_start": 0.0, "t_end": 20.0}):
        result = identify_modes(t, y, **window)
        assert len(result) == 1
        assert_allclose(result.eigenvalues, [eigenvalue], rtol=1e-10)


def test_window_and_order_arguments():
    """A load change at t = 2 s: the window after it is a free response; order=2 is one oscillatory mode."""
    t = samples(6.0)
    eigenvalue = damped(0.1, 2.0 * np.pi * 2.0)
    after = np.exp(eigenvalue * np.clip(t - 2.0, 0.0, None)).imag  # starts at t = 2 from rest
    y = np.where(t < 2.0, np.sin(2.0 * np.pi * 0.7 * t), after)
    result = identify_modes(t, y, t_start=2.0, order=2)
    assert len(result) == 1
    assert_allclose(result.eigenvalues, [eigenvalue], rtol=1e-9)
    assert_allclose(result.amplitudes, [[1.0]], rtol=1e-7)
    with pytest.warns(AccuracyWarning, match="modes identified explain the signals to .* only"):
        mixed = identify_modes(t, y, t_end=4.0)  # the load change inside the window: no free response
    assert mixed.residual > 1e-2


def test_noisy_data_give_the_order_above_the_noise_floor():
    """White noise of 1e-6 on a 1 Hz sine, rtol = 1e-10: every singular value is above rtol, but they drop by 1e5 after
    the sine's two: the order is 2, one mode, no noise poles; its frequency off by about noise / (w h sqrt(n /
    decimation)) = 1e-5 (identify_modes, Notes), asserted 1e-4. Pure noise: no mode explains it, and that is told."""
    t = samples(2.0)
    noise = 1e-6 * np.random.default_rng(4).standard_normal(len(t))
    result = identify_modes(t, np.sin(2.0 * np.pi * t) + noise)
    assert result.order == 2 and len(result) == 1
    assert_allclose(result.damped_frequencies_hz, [1.0], rtol=1e-4)
    with pytest.warns(AccuracyWarning) as record:
        identify_modes(t, noise)
    messages = [str(warning.message) for warning in record]
    assert messages[0].startswith("identify_modes: none of the 99 nonzero singular values drops by 10 below the one before")
    assert re.match(r"identify_modes: the \d+ modes identified explain the signals to (9.\de-01|1.0e\+00) only", messages[1])


@pytest.mark.parametrize("noise", [1e-9, 1e-7, 1e-5])
@pytest.mark.parametrize("n_channels", [1, 6], ids=["1-channel", "6-channels"])
def test_noise_gives_no_spurious_modes(noise, n_channels):
    """The four-mode case of the synthetic tests with white noise of 1e-9 to 1e-5 (of amplitudes 0.5 to 1.5): exactly
    its four modes, no pole fitted to the noise (before the order was chosen above the noise floor and the poles
    tested across orders, a noise of 1e-9 gave dozens of them), eigenvalues within 1e3 times the noise (seen: 20 to
    300 times, the strongly damped 17 Hz mode the least accurate)."""
    eigenvalues = np.array(SYNTHETIC["four-modes"])
    amplitudes, phases, offsets = random_channels(eigenvalues, n_channels)
    t = samples(10.0)
    y = damped_sines(t, eigenvalues, amplitudes, phases, offsets)
    y += noise * np.random.default_rng(7).standard_normal(y.shape)
    result = identify_modes(t, y)
    assert len(result) == 4, result.eigenvalues
    assert_allclose(result.eigenvalues, eigenvalues, rtol=1e3 * noise)


def test_a_nonlinear_harmonic_below_the_noise_is_no_mode():
    """A 1 Hz sine with a third harmonic of 1e-7 and white noise of 1e-6: the harmonic's share of the signals is below
    the noise's, so it is not reported (the noise floor test); at 1e-3 it stands out and is: 3 Hz to noise / (its
    amplitude w h sqrt(n / decimation)) = 5e-3 (identify_modes, Notes; seen 7.7e-3), asserted 2e-2; the sine to 1e-6."""
    t = samples(5.0)
    noise = 1e-6 * np.random.default_rng(8).standard_normal(len(t))
    for harmonic, found in ((1e-7, [1.0]), (1e-3, [1.0, 3.0])):
        y = np.sin(2.0 * np.pi * t) + harmonic * np.sin(6.0 * np.pi * t) + noise
        frequencies = identify_modes(t, y).damped_frequencies_hz
        assert len(frequencies) == len(found)
        assert_allclose(frequencies[0], 1.0, rtol=1e-6)
        assert_allclose(frequencies[1:], found[1:], rtol=2e-2)


@pytest.mark.parametrize(
    "time, signals, kwargs, error, match",
    [
        (samples(1.0), np.zeros((2000, 2)), {}, ParameterError, r"signals must have one row per time sample \(2001\)"),
        (samples(1.0), np.zeros((2001, 2, 2)), {}, ParameterError, "signals must be a 1-D or 2-D array"),
        (samples(1.0) ** 1.01, np.zeros(2001), {}, ParameterError, "time must be strictly increasing with a constant step"),
        (samples(1.0)[::-1], np.zeros(2001), {}, ParameterError, "time must be strictly increasing"),
        (samples(10 * H), np.sin(samples(10 * H)), {}, ParameterError, "time must have at least 16 samples, got 11"),
        (samples(1.0), np.where(samples(1.0) > 0.5, np.nan, 1.0), {}, ParameterError, r"finite, got nan at index \(1001,\)"),
        (samples(1.0), np.c_[np.zeros(2001), np.full(2001, np.inf)], {}, ParameterError, r"got inf at index \(0, 1\)"),
        (samples(1.0), np.ones(2001), {}, ParameterError, "signals must vary in time"),
        ("abc", np.ones(3), {}, InputTypeError, "time must be an array of real numbers"),
        (samples(1.0), np.sin(samples(1.0)), {"t_start": 0.995}, ParameterError, "window must hold at least 16 samples, got 11"),
        (samples(1.0), np.sin(samples(1.0)), {"t_start": "0"}, InputTypeError, "t_start must be a real number"),
        (samples(1.0), np.sin(samples(1.0)), {"order": 0}, ParameterError, "order must be >= 1"),
        (samples(1.0), np.sin(samples(1.0)), {"order": 101}, ParameterError, r"order must be < 100 \(columns"),
        (samples(1.0), np.sin(samples(1.0)), {"rtol": -1.0}, ParameterError, "rtol must be > 0"),
        (samples(1.0), np.sin(samples(1.0)), {"decimation": 1000}, ParameterError, "decimation=1000 leaves 2 lag pairs"),
    ],
    ids=[
        "rows", "3d", "variable-step", "decreasing", "too-few", "nan", "inf", "constant", "strings", "window",
        "t_start-type", "order-0", "order-big", "rtol", "decimation",
    ],
)
def test_identify_modes_rejects_bad_input(time, signals, kwargs, error, match):
    with pytest.raises(error, match="identify_modes: "):
        identify_modes(time, signals, **kwargs)
    with pytest.raises(error, match=match):
        identify_modes(time, signals, **kwargs)

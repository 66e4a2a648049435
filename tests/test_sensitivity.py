"""exumodal.sensitivity (issue 23, item 2): each loop broken at its controller's output, S = (I + L)^-1, T = I - S.

References, independent of exumodal:
- the reference's 1-DOF PD loop, plant m x'' + c x' + k x = u, u = -(kp + kd s) x:
  S = (m s^2 + c s + k) / (m s^2 + (c + kd) s + k + kp)  (the issue's closed form, 1e-12);
- its peak with c = 0, from d|S|^2 / d(w^2) = 0 by hand: with a = k - m w^2,
  a = 2 (m kp^2 + kd^2 k) / (kd^2 - 2 m kp) and max|S|^2 = a^2 / ((a + kp)^2 + kd^2 w^2)
  (m = 1, k = 100, kp = 44, kd = 4.8: w = 15.18 rad/s, max|S| = 1.154; 1e-9);
- a PID with a filtered derivative on the same mass: S = 1 / (1 + C(s) G(s)) with C = kp + ki / s + kd s / (1 + T_f s)
  and G = 1 / (m s^2 + c s + k), written out here;
- python-control's stability_margins of L = C(s) G(s), G from python-control on the *open-loop* linearization
  (include_controllers=False) and C the PD's transfer function: the non-collocated two-mass loop of
  examples/two_mass_noncollocated.py (gain and phase margins, their crossover frequencies, the stability margin);
- a MIMO loop (two sensed masses, two forces, a 2 x 2 static gain): S = (I + K G)^-1 by numpy from python-control's
  open-loop frequency response, and its largest singular value.
"""

import re
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof
from loops import filtered_pid_loop, open_loop_response, two_forces_two_sensors

ROOT = Path(__file__).resolve().parents[1]
HZ = np.linspace(0.05, 10.0, 400)


def one_dof_loop(**parameters):
    mbs = exu.SystemContainer().AddSystem()
    one_dof.build(mbs, **{**dict(m=1.0, k=100.0, c=7.2, kp=44.0, kd=4.8, force=0.0), **parameters})
    (controller,) = exumodal.controllers_of(mbs)
    return mbs, controller


def test_the_one_dof_pd_loop_is_the_closed_form():
    mbs, controller = one_dof_loop()
    loop = exumodal.sensitivity(mbs, controller, HZ)
    s = 2j * np.pi * HZ
    S = (s**2 + 7.2 * s + 100.0) / (s**2 + 12.0 * s + 144.0)
    assert loop.S.shape == loop.T.shape == loop.L.shape == (len(HZ), 1, 1)
    assert_allclose(loop.S[:, 0, 0], S, rtol=1e-12)
    assert_allclose(loop.T[:, 0, 0], 1.0 - S, rtol=1e-12)
    assert_allclose(loop.L[:, 0, 0], (44.0 + 4.8 * s) / (s**2 + 7.2 * s + 100.0), rtol=1e-12)
    assert loop.controller == controller.name and loop.closed_loop_stable


def test_the_peak_of_s_is_refined_to_the_closed_form():
    """c = 0: max|S| and its frequency by hand (see the module docstring), not the grid's largest value."""
    m, k, kp, kd = 1.0, 100.0, 44.0, 4.8
    mbs, controller = one_dof_loop(c=0.0)
    loop = exumodal.sensitivity(mbs, controller, np.linspace(0.1, 10.0, 50))
    a = 2 * (m * kp**2 + kd**2 * k) / (kd**2 - 2 * m * kp)
    w2 = (k - a) / m
    assert_allclose(loop.max_abs, np.sqrt(a**2 / ((a + kp) ** 2 + kd**2 * w2)), rtol=1e-9)
    assert_allclose(loop.max_abs, 1.15379, rtol=1e-5)
    assert_allclose(loop.max_frequency_hz, np.sqrt(w2) / (2 * np.pi), rtol=1e-5)
    assert not loop.peak_at_grid_edge
    assert loop.zone == "A"
    assert_allclose(loop.stability_margin, 1.0 / loop.max_abs, rtol=1e-15)


def test_a_peak_at_the_end_of_the_grid_is_said():
    """A grid from S's zero (the plant's 1.59 Hz) to below its peak (2.42 Hz): the largest value is the grid's last, and
    the result says so."""
    mbs, controller = one_dof_loop(c=0.0)
    loop = exumodal.sensitivity(mbs, controller, np.linspace(1.7, 2.2, 20))
    assert loop.peak_at_grid_edge and loop.max_frequency_hz == 2.2


def test_a_filtered_pid_loop_with_controller_states():
    mbs, controller, L = filtered_pid_loop(2j * np.pi * HZ)
    loop = exumodal.sensitivity(mbs, "pid", HZ)
    assert_allclose(loop.S[:, 0, 0], 1.0 / (1.0 + L), rtol=1e-11)
    assert_allclose(loop.L[:, 0, 0], L, rtol=1e-10)
    assert loop.controller == controller.name == "pid"


def test_margins_of_the_non_collocated_loop_equal_python_control():
    control = pytest.importorskip("control")
    mbs = exu.SystemContainer().AddSystem()
    model = exumodal.load_model(ROOT / "examples" / "two_mass_noncollocated.py").build(mbs)
    m1, m2 = (f"node{mbs.GetMarker(marker)['nodeNumber']}/q0" for marker in model["markers"])
    plant = exumodal.linearize(mbs, include_controllers=False, at="static").to_statespace(inputs=[m2], outputs=[m1])
    L = control.tf(plant) * control.tf([0.5, 40.0], [1.0])  # the example's kd, kp
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    loop = exumodal.sensitivity(mbs, model["controller"], np.linspace(0.01, 6.0, 600), at="static")
    assert np.isfinite([gm, pm, wpc, wgc]).all()
    assert_allclose(loop.gain_margin, gm, rtol=1e-8)
    assert_allclose(loop.phase_margin_deg, pm, rtol=1e-8)
    assert_allclose(loop.phase_crossover_hz, wpc / (2 * np.pi), rtol=1e-8)
    assert_allclose(loop.gain_crossover_hz, wgc / (2 * np.pi), rtol=1e-8)
    assert_allclose(loop.stability_margin, sm, rtol=1e-6)
    assert_allclose(loop.max_frequency_hz, wms / (2 * np.pi), rtol=1e-4)
    text = loop.summary()  # the printed numbers are python-control's to their 6 digits
    number = r"([-+0-9.e]+)"
    assert_allclose([float(v) for v in re.search(rf"gain margin {number} \(.* dB\) at {number} Hz", text).groups()], [gm, wpc / (2 * np.pi)], rtol=1e-5)
    assert_allclose([float(v) for v in re.search(rf"phase margin {number} deg at {number} Hz", text).groups()], [pm, wgc / (2 * np.pi)], rtol=1e-5)
    assert_allclose(float(re.search(rf"max \|S\| {number} ", text)[1]), 1 / sm, rtol=1e-5)
    assert "ISO 14839-3 zone D (A below 3 = 9.5 dB, B below 4 = 12.0 dB, C below 5 = 14.0 dB, else D)" in text


def test_an_unstable_loop_is_said():
    """kd = 2 makes the non-collocated loop unstable (the example's docstring): S is no steady-state response then."""
    mbs = exu.SystemContainer().AddSystem()
    model = exumodal.load_model(ROOT / "examples" / "two_mass_noncollocated.py").build(mbs, kd=2.0)
    with pytest.warns(exumodal.AccuracyWarning, match="the closed loop is unstable"):
        loop = exumodal.sensitivity(mbs, model["controller"], HZ, at="static")
    assert not loop.closed_loop_stable


def test_a_mimo_loop_is_inverse_of_i_plus_kg():
    pytest.importorskip("control")
    mbs, controller, gain, markers = two_forces_two_sensors()
    G, _ = open_loop_response(mbs, markers, HZ)
    S = np.linalg.inv(np.eye(2) + gain @ G)
    loop = exumodal.sensitivity(mbs, controller, HZ)
    assert_allclose(loop.S, S, rtol=1e-10, atol=1e-12)
    assert_allclose(loop.T, np.eye(2) - S, rtol=1e-10, atol=1e-12)
    grid_peak = np.linalg.svd(S, compute_uv=False)[:, 0].max()
    assert grid_peak <= loop.max_abs < grid_peak * 1.01
    assert loop.gain_margin is None and loop.phase_margin_deg is None  # margins are SISO (python-control's too)


@pytest.mark.parametrize(
    "controller, frequencies, error, message",
    [
        ("pd9", HZ, exumodal.ParameterError, "controller 'pd9' is not one of this system's controllers: pd0"),
        (3.0, HZ, exumodal.InputTypeError, "controller must be an exumodal controller or its name, got float"),
        ("pd0", [-1.0], exumodal.ParameterError, r"frequencies must be a non-empty 1-D sequence of finite values >= 0 \[Hz\]"),
    ],
    ids=["unknown-name", "not-a-controller", "negative-frequency"],
)
def test_bad_input_names_the_item(controller, frequencies, error, message):
    mbs, _ = one_dof_loop()
    with pytest.raises(error, match=message):
        exumodal.sensitivity(mbs, controller, frequencies)


def test_a_linearization_is_refused_with_the_reason():
    mbs, controller = one_dof_loop()
    with pytest.raises(exumodal.InputTypeError, match="system must be an exudyn.MainSystem .* got LinearizedSystem"):
        exumodal.sensitivity(exumodal.linearize(mbs), controller, HZ)


def test_a_sparse_model_is_numpys_dense_loop():
    """A 600-mass chain (above SPARSE_ABOVE: linearized sparse, one SuperLU per frequency) with a PD at its middle:
    S = 1 / (1 + c g), g from numpy's dense solve of the plant (the PD taken out of K and D), to 1e-10; the closed
    loop's stability is not known (its modes are not all solved): None."""
    from exumodal.models import chain

    mbs = exu.SystemContainer().AddSystem()
    handles = chain.build(mbs, n=600, stiffness=1e4, damping=0.5, force=0.0, controllers=[dict(sensor=300, kp=200.0, kd=5.0)])
    lin = exumodal.linearize(mbs)
    assert lin.is_sparse
    loop = exumodal.sensitivity(mbs, handles.controllers[0], np.linspace(0.1, 2.0, 7))
    assert loop.closed_loop_stable is None
    M, D, K = (matrix.toarray() for matrix in (lin.M, lin.D, lin.K))
    j = [str(label) for label in lin.labels].index(f"node{mbs.GetMarker(handles.markers[300])['nodeNumber']}/q0")
    for S, f in zip(loop.S[:, 0, 0], loop.frequencies_hz):
        s = 2j * np.pi * f
        c = 200.0 + 5.0 * s
        P = K + s * D + s**2 * M
        P[j, j] -= c  # the collocated PD's stiffness and damping out: the plant
        g = np.linalg.solve(P, np.eye(len(P))[:, j])[j]
        assert_allclose(S, 1 / (1 + c * g), rtol=1e-10)


def test_a_loop_without_crossings_says_so():
    """The 1-DOF PD loop: L = (kp + kd s) / (m s^2 + c s + k) lags by less than 180 deg at every frequency (at most
    180 deg from the mass-spring, less the PD's lead), so it never crosses the negative real axis: gain margin inf,
    said in words."""
    mbs, controller = one_dof_loop()
    loop = exumodal.sensitivity(mbs, controller, HZ)
    assert loop.gain_margin == np.inf and np.isnan(loop.phase_crossover_hz)
    assert "gain margin inf: L crosses the negative real axis at none of the frequencies" in loop.summary()


def test_progress_bars_of_both_frequency_runs(capsys):
    """progress=True shows tqdm's bar of the frequencies on stderr; None shows none when stderr is not a terminal."""
    mbs, controller = one_dof_loop()
    exumodal.sensitivity(mbs, controller, HZ, progress=True)
    exumodal.frequency_response(mbs, [controller], ["node0/q0"], HZ[:50], progress=True)
    err = capsys.readouterr().err
    assert "sensitivity: 100%" in err and "400/400" in err
    assert "frequency_response: 100%" in err and "50/50" in err
    exumodal.sensitivity(mbs, controller, HZ)
    exumodal.frequency_response(mbs, [controller], ["node0/q0"], HZ, progress=False)
    assert capsys.readouterr().err == ""
    with pytest.raises(exumodal.InputTypeError, match="sensitivity: progress must be True, False or None"):
        exumodal.sensitivity(mbs, controller, HZ, progress="yes")


@pytest.mark.parametrize(
    "peak, zone", [(2.99, "A"), (3.0, "B"), (3.99, "B"), (4.0, "C"), (4.99, "C"), (5.0, "D"), (12.0, "D")]
)
def test_iso_14839_3_zones(peak, zone):
    """The zone limits of ISO 14839-3 on the peak of S: 3 (9.5 dB), 4 (12 dB), 5 (14 dB)."""
    assert exumodal.sensitivity_zone(peak) == zone

"""exumodal.frequency_response (issue 23, item 1): the closed loop's exact steady-state response to harmonic forces.

References, independent of exumodal:
- the reference's 1-DOF PD loop, m x'' + (c + kd) x' + (k + kp) x = F: X / F = 1 / (k + kp - m w^2 + i w (c + kd));
- the cart-pendulum (models/cart_pendulum.py, a distance constraint: the bordered solve), a force F on the cart:
  (M + m) x'' + m L th'' = F, m L x'' + m L^2 th'' + m g L th = 0, so X / F = -(g - L w^2) / (w^2 ((M + m) g - M L w^2))
  and the bob's X_b = X g / (g - L w^2);
- python-control's frequency_response of the same linearization's state space (to_statespace): the non-collocated
  two-mass loop of examples/two_mass_noncollocated.py, whose controller has a state of its own, and the radar
  slewing (a torque on its azimuth axis to its azimuth and elevation angles);
- a 40-digit solve (mpmath) of the same P(i w) x = b: the tip-sensed flexible arm, whose beam makes P(i w) as
  ill-conditioned as 1e10 (cond), so that no double-precision route, python-control's included (1.1e-7 off at
  0.5 Hz), is within 1e-10 of the exact response.
"""

import contextlib
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import cart_pendulum, one_dof
from loops import filtered_pid_loop, open_loop_response, two_forces_two_sensors

ROOT = Path(__file__).resolve().parents[1]
HZ = np.linspace(0.05, 5.0, 100)


def one_dof_system(**parameters):
    mbs = exu.SystemContainer().AddSystem()
    one_dof.build(mbs, **{**dict(m=1.0, k=100.0, c=7.2, kp=44.0, kd=4.8, force=0.0), **parameters})
    return mbs


@pytest.mark.parametrize("kind", ["serial", "spawn", "dask"])
def test_frequencies_in_parallel_are_the_same(kind, request):
    """An executor gets the frequencies in blocks (M, D, K and G pickled with each): worker processes and a Dask
    cluster give the serial response (1e-14) in order; a singular P(i w) in a worker raises its ModelError here."""
    import concurrent.futures
    import multiprocessing

    mbs = exu.SystemContainer().AddSystem()
    exumodal.load_model(ROOT / "examples" / "two_mass_noncollocated.py").build(mbs)
    lin = exumodal.linearize(mbs, at="static").to_sparse()
    masses = [str(label) for label, state in zip(lin.labels, lin.controller_states) if not state]
    serial = exumodal.frequency_response(lin, masses, masses, HZ)
    free = exumodal.linearize(one_dof_system(k=0.0, c=0.0, kp=0.0, kd=0.0), include_controllers=False)  # a free mass
    with contextlib.ExitStack() as stack:
        if kind == "serial":
            executor = exumodal.SerialExecutor()
        elif kind == "spawn":
            executor = stack.enter_context(concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")))
        else:
            executor = request.getfixturevalue("dask_executor")
        parallel = exumodal.frequency_response(lin, masses, masses, HZ, executor=executor)
        assert_allclose(parallel.values, serial.values, rtol=1e-14)
        assert parallel.peaks == serial.peaks
        with pytest.raises(exumodal.ModelError, match="singular"):
            exumodal.frequency_response(free, ["node0/q0"], ["node0/q0"], [1.0, 0.0, 2.0], executor=executor)


@pytest.mark.parametrize("quantity, power", [("displacement", 0), ("velocity", 1), ("acceleration", 2)])
def test_the_one_dof_loop_is_the_closed_form(quantity, power):
    """Scenario VI of Table 1: the PD's stiffness and damping are in the response (1e-12), as displacement, velocity
    (times i w) and acceleration (times -w^2)."""
    response = exumodal.frequency_response(one_dof_system(), ["node0/q0"], ["node0/q0"], HZ, quantity=quantity)
    w = 2 * np.pi * HZ
    expected = (1j * w) ** power / (100.0 + 44.0 - w**2 + 1j * w * (7.2 + 4.8))
    assert response.values.shape == (len(HZ), 1, 1)
    assert_allclose(response.values[:, 0, 0], expected, rtol=1e-12)
    assert_allclose(response.magnitude[:, 0, 0], np.abs(expected), rtol=1e-12)
    assert_allclose(response.phase_deg[:, 0, 0], np.degrees(np.angle(expected)), rtol=0, atol=1e-9)
    assert response.outputs == response.inputs == ("node0/q0",) and response.quantity == quantity


def test_without_the_controller_it_is_the_mechanics():
    """include_controllers=False: the spring and damper only, 1 / (k - m w^2 + i w c)."""
    response = exumodal.frequency_response(one_dof_system(), ["node0/q0"], ["node0/q0"], HZ, include_controllers=False)
    w = 2 * np.pi * HZ
    assert_allclose(response.values[:, 0, 0], 1.0 / (100.0 - w**2 + 1j * w * 7.2), rtol=1e-12)


def test_a_resonance_peak_is_found_with_its_mode():
    """A lightly damped loop (c + kd = 0.5, k + kp = 144): the grid's peak is the grid point nearest the resonance
    sqrt(w_n^2 - 2 zeta^2 w_n^2) / 2 pi, |X / F| there, mode 1; no other peak."""
    grid = np.linspace(1.0, 3.0, 2001)
    response = exumodal.frequency_response(one_dof_system(c=0.5, kd=0.0), ["node0/q0"], ["node0/q0"], grid)
    omega_n, zeta = 12.0, 0.5 / 24.0
    resonance = omega_n * np.sqrt(1 - 2 * zeta**2) / (2 * np.pi)
    (peak,) = response.peaks
    assert peak.frequency_hz == grid[np.argmin(np.abs(grid - resonance))]
    w = 2 * np.pi * peak.frequency_hz
    assert_allclose(peak.magnitude, 1.0 / abs(144.0 - w**2 + 0.5j * w), rtol=1e-12)
    assert peak.mode == 1 and peak.output == peak.input == "node0/q0"
    assert_allclose(peak.eigenvalue, complex(-0.25, np.sqrt(144.0 - 0.0625)), rtol=1e-12)
    assert_allclose([peak.natural_frequency_hz, peak.damping_ratio], [omega_n / (2 * np.pi), zeta], rtol=1e-12)
    (row,) = [line for line in response.table().splitlines() if line.startswith("node0/q0 <- node0/q0")]
    assert_allclose([float(v) for v in row.split()[3:]], [peak.frequency_hz, peak.magnitude, 20 * np.log10(peak.magnitude), 1, omega_n / (2 * np.pi), zeta], rtol=5e-4)  # 4 digits of zeta


def test_a_pair_without_a_peak_says_where_its_largest_value_is():
    """Above the resonance (3-5 Hz, w_n = 12 rad/s = 1.91 Hz) |X / F| falls: no peak, the largest at 3 Hz, 1 / |144 - w^2 + 0.5 i w|."""
    response = exumodal.frequency_response(one_dof_system(c=0.5, kd=0.0), ["node0/q0"], ["node0/q0"], np.linspace(3.0, 5.0, 21))
    w = 2 * np.pi * 3.0
    assert response.peaks == ()
    assert f"no peak inside the frequencies; the largest |value| {1 / abs(144.0 - w**2 + 0.5j * w):.5g} is at 3 Hz" in response.table()


def test_the_cart_pendulum_through_its_constraint():
    """The bob on its distance constraint (bordered solve) at the static equilibrium: the cart's and the bob's x under
    a force on the cart are the closed form (1e-9), the antiresonance of the cart at the pendulum's own sqrt(g / L)."""
    mbs = exu.SystemContainer().AddSystem()
    cart, bob = cart_pendulum.build(mbs, push=0.0)
    grid = np.linspace(0.1, 2.0, 60)
    response = exumodal.frequency_response(mbs, [f"node{cart}/q0"], [f"node{cart}/q0", f"node{bob}/q0"], grid, at="static")
    g, L, M, m, w = cart_pendulum.GRAVITY, 0.8, 4.0, 1.0, 2 * np.pi * grid
    cart_x = -(g - L * w**2) / (w**2 * ((M + m) * g - M * L * w**2))
    assert_allclose(response.values[:, 0, 0], cart_x, rtol=1e-9)
    assert_allclose(response.values[:, 1, 0], cart_x * g / (g - L * w**2), rtol=1e-9)


def test_the_non_collocated_loop_equals_python_control():
    """The two-mass loop with a controller state: python-control's frequency response of to_statespace (1e-10), for
    both masses' positions under forces on both."""
    control = pytest.importorskip("control")
    mbs = exu.SystemContainer().AddSystem()
    exumodal.load_model(ROOT / "examples" / "two_mass_noncollocated.py").build(mbs)
    lin = exumodal.linearize(mbs, at="static")
    masses = [str(label) for label, state in zip(lin.labels, lin.controller_states) if not state]
    response = exumodal.frequency_response(lin, masses, masses, HZ)
    expected = control.frequency_response(lin.to_statespace(inputs=masses, outputs=masses), 2 * np.pi * HZ).complex
    assert_allclose(response.values, np.moveaxis(expected, -1, 0), rtol=1e-10)


def test_the_tracking_radar_equals_python_control():
    """The radar slewing (azimuth 0.3 rad/s, elevation 0.1 rad/s; the frozen linearization of that state, not an
    equilibrium): a disturbance torque on its azimuth axis moves the azimuth and, through the Coriolis coupling of the
    motion, the elevation; both equal python-control's response of to_statespace (1e-10). At rest the elevation is
    decoupled (zero to round-off): the coupling is the motion's."""
    control = pytest.importorskip("control")
    from exumodal.models import radar

    def linearized(**rates):
        mbs = exu.SystemContainer().AddSystem()
        handles = radar.build(mbs, azimuth_reference=0.3, elevation_reference=0.7, **rates)
        if not rates:
            return handles, exumodal.linearize(mbs, at="static")
        with pytest.warns(exumodal.NonEquilibriumWarning, match="not an equilibrium"):
            return handles, exumodal.linearize(mbs)

    hz = np.geomspace(0.05, 30.0, 300)
    handles, lin = linearized(azimuth_rate=0.3, elevation_rate=0.1)
    azimuth, elevation = str(handles.label("azimuth")), str(handles.label("elevation"))
    response = exumodal.frequency_response(lin, [azimuth], [azimuth, elevation], hz)
    expected = control.frequency_response(lin.to_statespace(inputs=[azimuth], outputs=[azimuth, elevation]), 2 * np.pi * hz).complex
    assert_allclose(response.values, np.moveaxis(expected, -1, 0), rtol=1e-10)
    assert np.abs(response.values[:, 1, 0]).max() > 1e-2 * np.abs(response.values[:, 0, 0]).max()
    _, at_rest = linearized()
    still = exumodal.frequency_response(at_rest, [azimuth], [azimuth, elevation], hz)
    assert np.abs(still.values[:, 1, 0]).max() < 1e-10 * np.abs(still.values[:, 0, 0]).max()


def test_sparse_and_dense_agree():
    """The same linearization as scipy.sparse matrices: one SuperLU solve per frequency, equal to LAPACK's (1e-12)."""
    mbs = exu.SystemContainer().AddSystem()
    cart, bob = cart_pendulum.build(mbs, push=0.0)
    lin = exumodal.linearize(mbs, at="static")
    grid = np.linspace(0.1, 2.0, 20)
    dense = exumodal.frequency_response(lin, [f"node{cart}/q0"], [f"node{bob}/q0"], grid)
    sparse = exumodal.frequency_response(lin.to_sparse(), [f"node{cart}/q0"], [f"node{bob}/q0"], grid)
    assert_allclose(sparse.values, dense.values, rtol=1e-12)
    assert [p.frequency_hz for p in sparse.peaks] == [p.frequency_hz for p in dense.peaks] != []
    assert_allclose([p.eigenvalue for p in sparse.peaks], [p.eigenvalue for p in dense.peaks], rtol=1e-9)
    assert [p.mode for p in sparse.peaks] == [None] and [p.mode for p in dense.peaks] != [None]
    assert sparse.peaks[0].mode_label == "nearest" and dense.peaks[0].mode_label == str(dense.peaks[0].mode)
    alone = exumodal.frequency_response(lin.to_sparse(), [f"node{cart}/q0"], [f"node{bob}/q0"], grid, peak_modes=False)
    assert [(p.frequency_hz, p.magnitude) for p in alone.peaks] == [(p.frequency_hz, p.magnitude) for p in sparse.peaks]
    assert alone.peaks[0].mode is None and np.isnan(alone.peaks[0].eigenvalue) and alone.peaks[0].mode_label == "-"


@pytest.mark.parametrize(
    "arguments, error, message",
    [
        (dict(system="mbs"), exumodal.InputTypeError, "system must be an exudyn.MainSystem or a LinearizedSystem, got str"),
        (dict(inputs="node0/q0"), exumodal.InputTypeError, "inputs must be a non-empty list of coordinate labels"),
        (dict(outputs=["node7/q0"]), exumodal.ParameterError, "output 'node7/q0' is not a coordinate of the linearization; it has node0/q0"),
        (dict(inputs=[{"node0/q0": "one"}]), exumodal.ParameterError, "a weight must be a finite number, got 'one'"),
        (dict(frequencies=[1.0, -2.0]), exumodal.ParameterError, r"frequencies must be a non-empty 1-D sequence of finite values >= 0 \[Hz\]"),
        (dict(frequencies="1:10"), exumodal.ParameterError, r"frequencies must be a non-empty 1-D sequence .* got '1:10'"),
        (dict(quantity="force"), exumodal.ParameterError, "quantity must be one of 'displacement', 'velocity', 'acceleration', got 'force'"),
        (dict(peak_modes=1), exumodal.InputTypeError, "peak_modes must be True or False, got 1"),
        (dict(executor=2), exumodal.InputTypeError, "executor must be a concurrent.futures.Executor or None, got int"),
    ],
    ids=["system", "inputs-string", "unknown-output", "weight", "negative-frequency", "text-frequencies", "quantity", "peak-modes", "executor"],
)
def test_bad_input_names_the_item(arguments, error, message):
    call = dict(system=one_dof_system(), inputs=["node0/q0"], outputs=["node0/q0"], frequencies=HZ, **{})
    call.update(arguments)
    with pytest.raises(error, match=message):
        exumodal.frequency_response(call.pop("system"), call.pop("inputs"), call.pop("outputs"), call.pop("frequencies"), **call)


def test_a_free_body_at_zero_frequency_is_said():
    """The cart is free along x: P(0) is singular, and the error says why instead of returning infinities."""
    mbs = exu.SystemContainer().AddSystem()
    cart, _ = cart_pendulum.build(mbs, push=0.0)
    with pytest.raises(exumodal.ModelError, match=r"P\(i w\) is singular at 0 Hz \(an undamped mode there, or a free body at 0 Hz\)"):
        exumodal.frequency_response(mbs, [f"node{cart}/q0"], [f"node{cart}/q0"], [0.0, 1.0], at="static")


def test_the_flexible_arm_against_a_40_digit_solve():
    """The tip-sensed arm (tip force to hub angle and tip deflection, its hub constraint bordered): within 1e-6 of a
    40-digit solve of the same equations (seen 2.6e-8 at 0.5 Hz, 6e-9 at 14 Hz; cond P(i w) = 5e9 to 1e10)."""
    mpmath = pytest.importorskip("mpmath")
    from exumodal.models import flexible_arm

    mbs = exu.SystemContainer().AddSystem()
    arm = flexible_arm.build(mbs, kp=8.0, kd=0.5, sensor="tip", tip_mass=0.05)
    lin = exumodal.linearize(mbs)
    names = [str(label) for label in lin.labels]
    tip, hub = str(exumodal.CoordinateLabel(arm.tip_node, 1)), str(exumodal.CoordinateLabel(arm.hub_node, 2))
    hz = np.array([0.5, 14.0])
    response = exumodal.frequency_response(lin, [tip], [hub, tip], hz)
    mpmath.mp.dps = 40
    M, D, K, G = (mpmath.matrix(np.asarray(A).tolist()) for A in (lin.M, lin.D, lin.K, lin.constraint_jacobian))
    n, m = lin.size, lin.constraint_jacobian.shape[0]
    for i, f in enumerate(hz):
        w = 2 * mpmath.pi * f
        P = K + 1j * w * D - w**2 * M
        bordered = mpmath.matrix(n + m, n + m)
        for r in range(n):
            for c in range(n):
                bordered[r, c] = P[r, c]
            for c in range(m):
                bordered[r, n + c], bordered[n + c, r] = G[c, r], G[c, r]
        rhs = mpmath.matrix(n + m, 1)
        rhs[names.index(tip)] = 1
        x = mpmath.lu_solve(bordered, rhs)
        exact = np.array([complex(x[names.index(hub)]), complex(x[names.index(tip)])])
        assert_allclose(response.values[i, :, 0], exact, rtol=1e-6)


def test_a_pd_reference_as_the_input_is_the_closed_form():
    """The PD's reference x_ref (with v_ref = i w x_ref) to the mass: (kp + i w kd) / (k + kp - m w^2 + i w (c + kd))."""
    mbs = one_dof_system()
    (controller,) = exumodal.controllers_of(mbs)
    response = exumodal.frequency_response(mbs, [controller], ["node0/q0"], HZ)
    w = 2 * np.pi * HZ
    assert_allclose(response.values[:, 0, 0], (44.0 + 4.8j * w) / (144.0 - w**2 + 12.0j * w), rtol=1e-12)
    assert response.inputs == (controller.name,)


def test_a_filtered_pid_reference_is_one_minus_its_sensitivity():
    """A PID with a filtered derivative on the error: X / R = L / (1 + L), L = C(s) / (m s^2 + c s + k) written out."""
    mbs, controller, L = filtered_pid_loop(2j * np.pi * HZ)
    response = exumodal.frequency_response(mbs, [controller], [f"node{controller.signal_terms(0)[0][0][0][0]}/q0"], HZ)
    assert_allclose(response.values[:, 0, 0], L / (1.0 + L), rtol=1e-11)


def test_a_mimo_controller_has_one_input_per_reference():
    """Two references of a 2 x 2 static gain K: y = (I + G K)^-1 G K r, G python-control's open loop (1e-10)."""
    pytest.importorskip("control")
    mbs, controller, gain, markers = two_forces_two_sensors()
    G, names = open_loop_response(mbs, markers, HZ)
    expected = np.linalg.solve(np.eye(2) + G @ gain, G @ gain)
    response = exumodal.frequency_response(mbs, [controller], names, HZ)
    assert response.inputs == (f"{controller.name}/r0", f"{controller.name}/r1")
    assert_allclose(response.values, expected, rtol=1e-10, atol=1e-13)


def test_a_controller_input_needs_the_controllers_in():
    mbs = one_dof_system()
    (controller,) = exumodal.controllers_of(mbs)
    with pytest.raises(exumodal.ModelError, match=r"its feedback is not in the linearization .linearized without the controllers\?\): its reference has no loop"):
        exumodal.frequency_response(mbs, [controller], ["node0/q0"], HZ, include_controllers=False)

"""Every example runs, and its key number agrees with an independent value."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import chain_matrices, companion_eigenvalues, upper_half
from numpy.testing import assert_allclose

import exumodal

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_has_a_test():
    # flexible_arm and radar are tested in test_flexible_arm.py and test_radar.py, the sweeps in test_sweep_examples.py,
    # amb_rotor in test_amb_rotor.py
    sweeps = {"one_dof_root_locus", "flexible_arm_sweep", "radar_pass_sweep", "rotor_campbell"}
    expected = {"active_mass", "two_mass_noncollocated", "flexible_arm", "radar", "radar_pid_tuning", "amb_rotor", *sweeps}
    assert {path.stem for path in EXAMPLES.glob("*.py")} == expected


def test_active_mass(capsys):
    """Reference, scenario II: lambda = i sqrt(Kp / m), sqrt(44) / 2 pi = 1.0557 Hz, undamped (Eq. 26-28, 1e-12: a
    1x1 problem); classically a free mass: the mechanics-only table has the double zero (two rigid modes)."""
    result = load_example("active_mass").main()
    assert_allclose(result.eigenvalues, [1j * math.sqrt(44.0)], rtol=1e-12)
    assert_allclose(result.damped_frequencies_hz, [math.sqrt(44.0) / (2 * math.pi)], rtol=1e-12)
    classical = capsys.readouterr().out.split("mechanics only")[1]
    assert classical.count("rigid") == 2 and "oscillatory" not in classical


def test_two_mass_noncollocated(mbs):
    """Default parameters: eigenvalues of the hand-assembled matrices, PD terms in row 2, column 1."""
    module = exumodal.load_model(EXAMPLES / "two_mass_noncollocated.py")
    module.build(mbs)
    M, D, K = chain_matrices([1.0, 0.5], [100.0, 50.0], [0.4, 0.4])
    K[1, 0] += 40.0
    D[1, 0] += 0.5
    result = exumodal.modal_analysis(mbs, at="static")
    assert_allclose(result.eigenvalues, upper_half(companion_eigenvalues(M, D, K)), rtol=1e-10)
    assert result.is_stable and np.all(result.eigenvalues.real < 0)


def radar_defaults_are_the_tests():
    """radar.build's defaults are test_radar.RADAR, the parameters test_radar's hand-assembled matrices use."""
    import inspect

    from test_radar import RADAR

    from exumodal.models import radar

    defaults = {name: p.default for name, p in inspect.signature(radar.build).parameters.items() if name in RADAR}
    assert defaults == RADAR
    return inspect.signature(radar.build).parameters["elevation_reference"].default


def pid_closed_loop(M, D, K, axes, servos):
    """Eigenvalues (one per conjugate pair, sorted) of M q'' + D q' + K q = B u with PIDs on the coordinates ``axes``.

    Per axis u = kp e + ki z + (kd / T)(e - w), e = -q_axis, z' = e, w' = (e - w) / T: the derivative
    kd s / (1 + T s) e. The state (q, q', z, w), its matrix assembled here and solved by numpy.
    """
    n, m = len(M), len(axes)
    B = np.zeros((n, m))
    B[axes, range(m)] = 1.0
    C = -B.T  # e = C q
    kp, ki, kd, T = (np.array([servo[key] for servo in servos]) for key in ("kp", "ki", "kd", "derivative_filter"))
    Minv = np.linalg.inv(M)
    gain_e = np.diag(kp + kd / T)
    A = np.zeros((2 * n + 2 * m, 2 * n + 2 * m))
    q, v, z, w = (slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + m), slice(2 * n + m, 2 * n + 2 * m))
    A[q, v] = np.eye(n)
    A[v, q] = -Minv @ (K - B @ gain_e @ C)
    A[v, v] = -Minv @ D
    A[v, z] = Minv @ B @ np.diag(ki)
    A[v, w] = -Minv @ B @ np.diag(kd / T)
    A[z, q] = C
    A[w, q] = C / T[:, None]
    A[w, w] = -np.diag(1.0 / T)
    values = np.linalg.eigvals(A)
    return np.sort_complex(values[values.imag >= 0])


def test_radar_pid_tuning(capsys):
    """The radar's PID servos (python-control's design) in the Exudyn model against the closed loop assembled here.

    Independent reference: test_radar's hand-assembled M, D, K of the mechanics (rigid-body kinematics by
    hand, the mast's foot springs less gravity; radar.build's defaults are those parameters) at the example's
    pointing (azimuth 0, elevation pi/4), closed by both PIDs with filtered derivatives written as first-order
    states here (:func:`pid_closed_loop`): exumodal's 8 closed-loop modes to 1e-9, as test_radar compares
    its modes with the hand matrices (the gravity terms of K are Exudyn's numerical derivatives; measured
    1.6e-13). The elevation design places the rigid axis's poles of J s^3 + kd s^2 + kp s + ki at -a and
    1.25 Hz, zeta 0.6 (np.roots). The example's own comparison with control.feedback of exumodal's exported
    open loop agrees too (1e-10), and the design's integrator pole (a = 2 1/s) moves little in the coupled model.
    """
    pytest.importorskip("control")
    from test_radar import hand_damping_stiffness, hand_mass_matrix

    example = load_example("radar_pid_tuning")
    closed_loop, expected, mismatch = example.main()
    elevation = radar_defaults_are_the_tests()

    gains = example.tune(example.J_ELEVATION, example.OMEGA, example.ZETA, example.INTEGRATOR)
    design = np.roots([example.J_ELEVATION, gains["kd"], gains["kp"], gains["ki"]])
    omega, zeta = example.OMEGA, example.ZETA
    wanted = [-example.INTEGRATOR, omega * complex(-zeta, math.sqrt(1 - zeta**2)), omega * complex(-zeta, -math.sqrt(1 - zeta**2))]
    assert_allclose(np.sort_complex(design), np.sort_complex(wanted), rtol=1e-12)
    assert_allclose(gains["derivative_filter"], 1.0 / (10.0 * omega), rtol=1e-15)

    M = hand_mass_matrix(0.0, elevation, torsion=False)
    D, K = hand_damping_stiffness(torsion=False, include_controllers=False)
    azimuth_servo = dict(kp=2.4e4, ki=0.5 * 2.4e4, kd=3.8e3, derivative_filter=gains["derivative_filter"])  # the example's
    reference = pid_closed_loop(M, D, K, [2, 3], [azimuth_servo, gains])  # coordinates: bend_x, bend_y, azimuth, elevation
    assert len(closed_loop) == len(reference) == 8  # 4 mechanical coordinates, 2 states per servo, none lost
    assert_allclose(np.sort_complex(closed_loop.eigenvalues), reference, rtol=1e-9)
    assert mismatch <= 1e-10
    assert np.min(np.abs(closed_loop.eigenvalues + 2.0)) < 0.05
    assert closed_loop.is_stable and "controller" in capsys.readouterr().out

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
    # flexible_arm and radar are tested in test_flexible_arm.py and test_radar.py, the sweeps in test_sweep_examples.py
    sweeps = {"one_dof_root_locus", "flexible_arm_sweep", "radar_pass_sweep"}
    assert {path.stem for path in EXAMPLES.glob("*.py")} == {"active_mass", "two_mass_noncollocated", "flexible_arm", "radar", "radar_pid_tuning", *sweeps}


def test_active_mass(capsys):
    """Reference, scenario II: sqrt(Kp / m) / 2 pi = sqrt(44) / 2 pi = 1.0557 Hz; classically a free mass."""
    result = load_example("active_mass").main()
    assert_allclose(result.damped_frequencies_hz, [math.sqrt(44.0) / (2 * math.pi)], rtol=1e-12)
    assert "rigid" in capsys.readouterr().out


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


def test_radar_pid_tuning(capsys):
    """The radar's PID servos (python-control's design) in the Exudyn model: its closed-loop modes are the poles of
    control.feedback of its exported open loop and the two PIDs as python-control realizes them (1e-10); the design's
    integrator pole (rigid axis, a = 2 1/s) moves little in the coupled model."""
    pytest.importorskip("control")
    closed_loop, expected, mismatch = load_example("radar_pid_tuning").main()
    assert mismatch <= 1e-10
    assert len(closed_loop) == len(expected) == 8  # 4 mechanical coordinates, 2 states per servo, none lost
    assert np.min(np.abs(closed_loop.eigenvalues + 2.0)) < 0.05
    assert closed_loop.is_stable and "controller" in capsys.readouterr().out

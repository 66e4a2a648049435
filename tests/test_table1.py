"""Reproduction of Table 1 of the reference paper.

M. Bratland, T. Rolvag, "Modal analysis of lumped flexible active systems
(Part 1)", NTNU (../shared/reference/): six 1-DOF scenarios, m = 1 kg,
F = 10 N, x_ref = 0. The expected values are the paper's own: its Table 1
(printed eigenfrequencies and damping ratios), its Eq. (26)-(28) (the closed
form) and the FEDEM periods of its Fig. 8 and 9.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof

# Table 1 as printed: scenario, k [N/m], Kp [N/m], c [Ns/m], Kd [Ns/m], zeta, eigenfrequency [Hz];
# and the FEDEM period [s] of Fig. 8 / 9
PAPER_TABLE1 = [
    ("I", 100, 0, 0.0, 0.0, 0.0, 1.59, 0.6285),
    ("II", 0, 44, 0.0, 0.0, 0.0, 1.06, 0.9475),
    ("III", 100, 44, 0.0, 0.0, 0.0, 1.91, 0.5240),
    ("IV", 100, 44, 7.2, 0.0, 0.3, 1.82, 0.5490),
    ("V", 100, 44, 0.0, 4.8, 0.2, 1.87, 0.5345),
    ("VI", 100, 44, 7.2, 4.8, 0.5, 1.65, 0.6045),
]
MASS = 1.0
IDS = [row[0] for row in PAPER_TABLE1]


def closed_form(k, kp, c, kd, m=MASS):
    """Eq. (26)-(28): damped eigenfrequency [Hz] and damping ratio of the coupled system."""
    omega = math.sqrt((k + kp) / m)
    zeta = (c + kd) / (2.0 * math.sqrt((k + kp) * m))
    return omega * math.sqrt(1.0 - zeta**2) / (2.0 * math.pi), zeta


def build_scenario(mbs, name, include_controllers=True):
    scenario = {s.name: s for s in one_dof.TABLE1}[name]
    one_dof.build(mbs, **scenario.parameters())
    return exumodal.modal_analysis(mbs, include_controllers=include_controllers, at="static")  # under F


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_scenario_data_match_the_paper(row):
    name, k, kp, c, kd, zeta, f_hz, period = row
    scenario = {s.name: s for s in one_dof.TABLE1}[name]
    assert (scenario.k, scenario.kp, scenario.c, scenario.kd) == (k, kp, c, kd)
    assert (scenario.zeta_paper, scenario.f_paper_hz, scenario.period_paper_s) == (zeta, f_hz, period)
    assert scenario.parameters()["m"] == MASS and scenario.parameters()["force"] == 10.0


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_modal_frequency_and_damping_equal_the_closed_form(mbs, row):
    name, k, kp, c, kd, _, _, _ = row
    result = build_scenario(mbs, name)
    f_expected, zeta_expected = closed_form(k, kp, c, kd)
    assert result.kinds == ("oscillatory",)
    assert_allclose(result.damped_frequencies_hz[0], f_expected, rtol=1e-9)
    assert_allclose(result.damping_ratios[0], zeta_expected, rtol=0, atol=1e-9)
    assert_allclose(result.natural_frequencies[0], math.sqrt((k + kp) / MASS), rtol=1e-9)


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_modal_results_round_to_the_printed_table(mbs, row):
    name, _, _, _, _, zeta, f_hz, _ = row
    result = build_scenario(mbs, name)
    assert round(result.damped_frequencies_hz[0], 2) == f_hz
    assert round(result.damping_ratios[0], 1) == zeta


def test_classical_analysis_misses_the_controller(mbs):
    """Mechanics only: scenario II (mass on a P-controller) has no stiffness at all: lambda = 0 twice."""
    result = build_scenario(mbs, "II", include_controllers=False)
    assert result.kinds == ("rigid", "rigid")
    assert_allclose(result.damped_frequencies_hz, 0.0, atol=1e-12)
    assert not np.any(np.isnan(result.damping_ratios))


def test_classical_analysis_sees_the_spring_alone(mbs):
    """Scenario III without its P-controller is scenario I: sqrt(100/1) rad/s = 1.59 Hz."""
    result = build_scenario(mbs, "III", include_controllers=False)
    assert_allclose(result.damped_frequencies_hz[0], 10.0 / (2 * math.pi), rtol=1e-12)
    assert round(result.damped_frequencies_hz[0], 2) == 1.59


def test_exudyn_own_analysis_agrees_with_classical(mbs):
    """Exudyn's own undamped analysis of scenario I (no controller): omega^2 = k/m = 100."""
    build_scenario(mbs, "I")
    eigenvalues, _ = mbs.ComputeODE2Eigenvalues()
    assert_allclose(eigenvalues, [100.0], rtol=1e-12)


@pytest.mark.parametrize(
    "parameters, error, message",
    [
        (dict(m=0.0), exumodal.ParameterError, "one_dof.build: m must be > 0, got 0.0"),
        (dict(m=-1.0), exumodal.ParameterError, "one_dof.build: m must be > 0, got -1.0"),
        (dict(k=-100.0), exumodal.ParameterError, "one_dof.build: k must be >= 0, got -100.0"),
        (dict(c=-0.1), exumodal.ParameterError, "one_dof.build: c must be >= 0, got -0.1"),
        (dict(force=float("inf")), exumodal.ParameterError, "one_dof.build: force must be finite, got inf"),
        (dict(kp="44"), exumodal.InputTypeError, "one_dof.build: kp must be a real number"),
    ],
    ids=["zero-mass", "negative-mass", "negative-spring", "negative-damper", "infinite-force", "string-gain"],
)
def test_impossible_parameters(mbs, parameters, error, message):
    """Passive elements and masses must be physical; gains may be negative (tested in test_spectra)."""
    with pytest.raises(error, match=message):
        one_dof.build(mbs, **parameters)


def test_model_script_without_builder(tmp_path):
    script = tmp_path / "no_builder.py"
    script.write_text("def make(mbs):\n    pass\n")
    with pytest.raises(exumodal.ModelError, match="does not define its builder build"):
        exumodal.load_model(script)
    with pytest.raises(exumodal.ModelError, match="does not exist"):
        exumodal.load_model(tmp_path / "missing.py")

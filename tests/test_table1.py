"""Reproduction of Table 1 of the reference paper.

M. Bratland, T. Rolvag, "Modal analysis of lumped flexible active systems
(Part 1)", NTNU (../shared/reference/): six 1-DOF scenarios, m = 1 kg,
F = 10 N, x_ref = 0. The expected values are the paper's own: its Table 1
(printed eigenfrequencies and damping ratios), its Eq. (26)-(28) (the closed
form) and the FEDEM periods of its Fig. 8 and 9.
"""

import math

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal import table1
from exumodal.models import one_dof

# Table 1 as printed: scenario, k [N/m], Kp [N/m], c [Ns/m], Kd [Ns/m], zeta, eigenfrequency [Hz];
# and the FEDEM period [s] of Fig. 8 / 9 (copied from the paper, ../shared/reference/, Tab. 1 and the
# t = ... sec of Fig. 8, 9; checked against it again on 2026-12-19). Kept here, not read from
# exumodal.models.one_dof.TABLE1, so that the tests compare exumodal's results with the paper itself.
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


@pytest.fixture(scope="module")
def reproduced():
    """exumodal's Table 1 (:func:`exumodal.table1.reproduce`: modal solve, classical solve and transient of the
    models of ``exumodal.models.one_dof``), one dict per scenario, keyed by its name."""
    return {row["scenario"]: row for row in table1.reproduce()}


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_reproduced_table_rounds_to_the_printed_table(reproduced, row):
    """exumodal's computed rows, rounded as the paper prints them, are Table 1 (frequency to 0.01 Hz, zeta to 0.1)."""
    name, k, kp, c, kd, zeta, f_hz, period = row
    computed = reproduced[name]
    assert (computed["k"], computed["kp"], computed["c"], computed["kd"]) == (k, kp, c, kd)
    assert round(computed["f_modal_hz"], 2) == f_hz
    assert round(computed["zeta_modal"], 1) == zeta
    assert round(1.0 / computed["period_transient_s"], 2) == f_hz
    assert computed["agree"]


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_reproduced_table_equals_the_closed_form(reproduced, row):
    """Columns (a), (b) and (c) of exumodal's Table 1 against Eq. (26)-(28) evaluated here.

    (a) the formula column and (b) the modal solve: 1e-9, the round-off of a 1x1 quadratic eigenproblem with
    the coefficients of Eq. (25); (c) the classical solve is Eq. (27)-(28) with Kp = Kd = 0 (the mechanics),
    0 for scenario II (a free mass).
    """
    name, k, kp, c, kd, _, _, _ = row
    computed = reproduced[name]
    f_expected, zeta_expected = closed_form(k, kp, c, kd)
    assert_allclose(computed["f_formula_hz"], f_expected, rtol=1e-12)
    assert_allclose(computed["zeta"], zeta_expected, rtol=0, atol=1e-12)
    assert_allclose(computed["f_modal_hz"], f_expected, rtol=1e-9)
    assert_allclose(computed["zeta_modal"], zeta_expected, rtol=0, atol=1e-9)
    f_classical = closed_form(k, 0.0, c, 0.0)[0] if k > 0 else 0.0
    assert_allclose(computed["f_classical_hz"], f_classical, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_reproduced_transient_equals_the_closed_form_and_fedem(reproduced, row):
    """Column (e): the transient's period and damping ratio against Eq. (27)-(28) and FEDEM's period (Fig. 8, 9).

    The trapezoidal rule (Exudyn's generalized-alpha at rho_inf = 1) lengthens the period by (omega_e h)^2 / 12,
    at most 3.0e-6 for omega_e <= 12 rad/s and h = 0.0005 s (measured 0.9e-6 to 3.0e-6): rtol 4e-6. Its damping
    error is of the same order times zeta (measured <= 2.3e-6): atol 1e-5. FEDEM's printed period is read off
    a response stored every 0.0005 s and printed to 0.1 ms: atol 0.0005 s (measured <= 0.0004 s, scenario III).
    """
    name, k, kp, c, kd, _, _, period_fedem = row
    computed = reproduced[name]
    f_expected, zeta_expected = closed_form(k, kp, c, kd)
    assert_allclose(computed["period_transient_s"], 1.0 / f_expected, rtol=4e-6)
    assert_allclose(computed["zeta_transient"], zeta_expected, rtol=0, atol=1e-5)
    assert_allclose(computed["period_transient_s"], period_fedem, rtol=0, atol=5e-4)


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


@pytest.mark.parametrize("row", PAPER_TABLE1, ids=IDS)
def test_exudyn_own_analysis_agrees_with_classical(row):
    """Exudyn's own analysis of the mechanics (the scenario's spring and damper, no controller) is exumodal's
    classical analysis of the whole scenario (controller in the model, ``include_controllers=False``).

    Exudyn: ``ComputeLinearizedSystem`` (its M, K, D), ``ComputeODE2Eigenvalues`` (undamped, omega^2 = k/m, which
    for one coordinate is |lambda|^2 of the damped pair too) and its complex (damped) eigenvalues. Agreement to
    1e-12 relative to |lambda| <= 10 1/s: both are round-off of a 1x1 problem; scenario II (a free mass) has the
    double eigenvalue 0, within 1e-12 1/s in both.
    """
    name, k, kp, c, kd, _, _, _ = row
    container = exu.SystemContainer()
    whole, mechanics = container.AddSystem(), container.AddSystem()
    one_dof.build(whole, **{s.name: s for s in one_dof.TABLE1}[name].parameters())
    classical = exumodal.modal_analysis(whole, include_controllers=False, at="static")
    classical_lin = exumodal.linearize(whole, include_controllers=False, at="static")

    one_dof.build(mechanics, m=MASS, k=k, c=c, kp=0.0, kd=0.0, force=0.0)
    mechanics.Assemble()
    M, K, D = mechanics.ComputeLinearizedSystem()
    assert_allclose([M[0, 0], D[0, 0], K[0, 0]], [MASS, c, k], rtol=1e-14)
    assert_allclose(classical_lin.M, M, rtol=1e-12, atol=1e-12)
    assert_allclose(classical_lin.D, D, rtol=1e-12, atol=1e-12)
    assert_allclose(classical_lin.K, K, rtol=1e-12, atol=1e-12)

    omega_squared, _ = mechanics.ComputeODE2Eigenvalues()
    damped, _ = mechanics.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    damped = np.asarray(damped, dtype=complex)
    if k > 0:
        assert classical.kinds == ("oscillatory",)
        assert_allclose(classical.natural_frequencies**2, omega_squared, rtol=1e-12)
        upper = damped[damped.imag > 0]
        assert_allclose(classical.eigenvalues, upper, rtol=1e-12)
    else:
        assert classical.kinds == ("rigid", "rigid")
        assert_allclose(omega_squared, [0.0], atol=1e-12)
        assert_allclose(damped, [0.0, 0.0], atol=1e-12)
        assert_allclose(classical.eigenvalues, [0.0, 0.0], atol=1e-12)


def test_exudyn_own_analysis_sees_the_native_controller(mbs):
    """exumodal's PDController is a native Exudyn item (an ObjectGenericODE2 with Kp in K, Kd in D), so Exudyn's
    own linearization of scenario VI has K = k + Kp = 144, D = c + Kd = 12 (Eq. (25)): its damped eigenvalues
    are exumodal's closed-loop ones, -6 +- 6 sqrt(3) i (zeta = 0.5 of 12 rad/s), to round-off (1e-12)."""
    build_scenario(mbs, "VI")
    M, K, D = mbs.ComputeLinearizedSystem()
    assert_allclose([M[0, 0], D[0, 0], K[0, 0]], [1.0, 12.0, 144.0], rtol=1e-14)
    closed_loop = exumodal.modal_analysis(mbs, at="static")
    damped, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    damped = np.asarray(damped, dtype=complex)
    assert_allclose(closed_loop.eigenvalues, [-6.0 + 6.0 * math.sqrt(3.0) * 1j], rtol=1e-12)
    assert_allclose(damped[damped.imag > 0], closed_loop.eigenvalues, rtol=1e-12)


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


def test_the_printed_table_shows_no_signed_zeros_or_round_off(reproduced):
    """Issue 22: the (e) zeta column of the undamped scenarios read -0.000000 (an identified zeta of -1e-8); the modal
    table's zeta read 5.436e-25 (round-off within the eigenvalue's error bound). Both print as 0 now, and the damped
    scenarios keep their values."""
    text = table1.format_rows(list(reproduced.values()))
    assert "-0.000000" not in text and "e-" not in text
    damped = [row for row in reproduced.values() if row["zeta"] > 0]
    for row in damped:
        assert f"{row['zeta_transient']:.6f}" in text


def test_the_modal_table_shows_zeta_zero_within_the_error_bound(mbs):
    """An undamped mass on a spring: Re lambda is round-off within its error bound, and zeta prints as 0."""
    one_dof.build(mbs, k=100.0, force=0.0)
    mbs.Assemble()
    result = exumodal.modal_analysis(mbs)
    assert abs(result.eigenvalues[0].real) <= result.error_bounds[0]
    (row,) = [line for line in result.table().splitlines() if line.strip().startswith("1 ")]
    assert row.split()[4] == "0"

"""Transient against modal: the two independent routes to the modes must agree.

The reference read its periods off FEDEM velocity plots (step 0.0005 s,
F = 10 N, x_ref = 0): 0.6285, 0.9475, 0.5240, 0.5490, 0.5345, 0.6045 s, off
the exact values by 2.9e-4 to 7.7e-4. Exudyn's trapezoidal rule at the same
step has a period error of (omega h)^2 / 12 <= 3e-6, so the acceptance here
is 1e-5 relative (damping ratio 1e-3 absolute).
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.identify import IdentifiedModes
from exumodal.models import chain, one_dof
from exumodal.verify import DAMPING_TOLERANCE, FREQUENCY_TOLERANCE, ModeComparison, Verification, compare, verify

SCENARIOS = {s.name: s for s in one_dof.TABLE1}
FEDEM_PERIODS = {"I": 0.6285, "II": 0.9475, "III": 0.5240, "IV": 0.5490, "V": 0.5345, "VI": 0.6045}


def exact_period(scenario):
    """2 pi / omega_d with Eq. (26)-(28) of the reference (m = 1 kg)."""
    omega = math.sqrt(scenario.k + scenario.kp)
    zeta = (scenario.c + scenario.kd) / (2 * omega)
    return 2 * math.pi / (omega * math.sqrt(1 - zeta**2)), zeta


@pytest.mark.parametrize("name", list(SCENARIOS), ids=list(SCENARIOS))
def test_table1_transient_confirms_the_modes(mbs, name):
    scenario = SCENARIOS[name]
    one_dof.build(mbs, **scenario.parameters())
    run = verify(mbs, 5.0, one_dof.PAPER_STEP)
    period, zeta = exact_period(scenario)
    modal_period = 2 * math.pi / run.modal.damped_frequencies[0]
    assert_allclose(modal_period, period, rtol=1e-12)
    assert_allclose(run.period, modal_period, rtol=1e-5)
    (comparison,) = run.comparisons
    assert abs(comparison.frequency_error) <= 1e-5
    assert abs(comparison.damping_error) <= 1e-3
    assert_allclose(-comparison.identified.real / abs(comparison.identified), zeta, atol=1e-3)
    # closer to the exact period than the paper's FEDEM reading
    assert abs(run.period - period) < abs(FEDEM_PERIODS[name] - period)


def with_damped_frequency(omega_d, zeta):
    """lambda with damped frequency omega_d and damping ratio zeta: omega_d (-zeta / sqrt(1 - zeta^2) + i)."""
    return complex(-omega_d * zeta / math.sqrt(1.0 - zeta**2), omega_d)


@pytest.mark.parametrize(
    "difference, agrees",
    [(0.5 * DAMPING_TOLERANCE, True), (0.9 * DAMPING_TOLERANCE, True), (1.1 * DAMPING_TOLERANCE, False), (-1.1 * DAMPING_TOLERANCE, False), (0.02, False)],
    ids=["half-tolerance", "just-within", "just-beyond", "just-beyond-less-damped", "twenty-times"],
)
def test_a_damping_ratio_difference_alone_decides_the_comparison(difference, agrees):
    """Equal damped frequencies (omega_d = 10 rad/s, frequency error exactly 0) and damping ratios 0.05 and
    0.05 + difference: the pair agrees only within DAMPING_TOLERANCE (1e-3, documented); zeta recovered from lambda
    to round-off (1e-15), far from the 10 % margins around the tolerance used here."""
    modal = with_damped_frequency(10.0, 0.05)
    identified = with_damped_frequency(10.0, 0.05 + difference)
    comparison = ModeComparison(mode=1, modal=modal, identified=identified)
    assert comparison.frequency_error == 0.0
    assert_allclose(comparison.damping_error, difference, rtol=1e-12)
    assert comparison.agrees is agrees
    assert comparison.verdict == ("agrees" if agrees else "DIFFERS")
    run = Verification(modal=None, identified=None, history=None, comparisons=(comparison,), period=None)
    assert run.agrees is agrees
    assert_allclose(run.max_damping_error, abs(difference), rtol=1e-12)
    assert run.table().splitlines()[2].endswith("agrees" if agrees else "DIFFERS")


@pytest.mark.parametrize(
    "relative, agrees",
    [(0.9 * FREQUENCY_TOLERANCE, True), (1.1 * FREQUENCY_TOLERANCE, False)],
    ids=["frequency-just-within", "frequency-just-beyond"],
)
def test_a_frequency_difference_alone_decides_the_comparison(relative, agrees):
    """The same damping ratio (0.05) and damped frequencies 10 and 10 (1 + relative) rad/s: agrees within
    FREQUENCY_TOLERANCE (1e-3 relative) only; the damping error is 0 to round-off (1e-15)."""
    comparison = ModeComparison(mode=1, modal=with_damped_frequency(10.0, 0.05), identified=with_damped_frequency(10.0 * (1 + relative), 0.05))
    assert_allclose(comparison.frequency_error, relative, rtol=1e-12)
    assert abs(comparison.damping_error) < 1e-15
    assert comparison.agrees is agrees and comparison.verdict == ("agrees" if agrees else "DIFFERS")


#: two unit masses on ground springs k, joined by a spring KC and a damper C written as load user functions
K_GROUND, K_COUPLING, C_HIDDEN = 100.0, 50.0, 0.2


def masses_with_a_hidden_relative_damper(mbs):
    """The damper force -C (v_i - v_j) on each mass, a load user function reading both velocities: Exudyn
    differentiates a load by its own marker's coordinates only, so the linearization sees a damper C from each mass
    to ground (D = C I) where the transient has one between the masses (D = C [[1, -1], [-1, 1]]). 1 N on mass 1."""
    import exudyn as exu
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    nodes, markers = [], []
    for _ in range(2):
        nodes.append(mbs.AddNode(Node1D(referenceCoordinates=[0.0])))
        mbs.AddObject(ObjectMass1D(nodeNumber=nodes[-1], mass=1.0))
        markers.append(mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[-1], coordinate=0)))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, markers[-1]], stiffness=K_GROUND))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=markers, stiffness=K_COUPLING))
    mbs.AddLoad(LoadCoordinate(markerNumber=markers[0], load=1.0))

    def damper(i):
        def force(mbs_, t, load):
            v = [mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates_t) for node in nodes]
            return -C_HIDDEN * (v[i] - v[1 - i])

        return force

    for i in range(2):
        mbs.AddLoad(LoadCoordinate(markerNumber=markers[i], load=0.0, loadUserFunction=damper(i)))


def test_damping_the_linearization_does_not_see_is_a_disagreement(mbs):
    """The symmetric pair's modes are [1, 1] at omega_1 = sqrt(k) = 10 rad/s and [1, -1] at
    omega_2 = sqrt(k + 2 kc) = sqrt(200) rad/s (closed form, unit masses). The relative damper leaves mode 1
    undamped and gives mode 2 lambda = -C + i sqrt(omega_2^2 - C^2) (zeta = C / omega_2); the linearization's dampers
    to ground give each mode zeta = C / (2 omega_k). The damped frequencies then differ by at most ~zeta^2 / 2
    (< 1e-4, within FREQUENCY_TOLERANCE), the damping ratios by -C / (2 omega_1) = -0.01 and C / (2 omega_2) = 0.0071,
    beyond DAMPING_TOLERANCE: both rows DIFFER, on damping alone, and verify disagrees. The transient shows the
    trapezoidal rule's image of the true eigenvalues, lambda_h = (2 / h) atanh(lambda h / 2): its damping ratios to
    1e-9 (observed 7e-11; the image moves mode 2's zeta by 1.2e-7)."""
    masses_with_a_hidden_relative_damper(mbs)
    with pytest.warns(exumodal.ClosedLoopWarning, match="left out of the closed loop"):
        run = verify(mbs, 10.0)
    omega = np.array([math.sqrt(K_GROUND), math.sqrt(K_GROUND + 2 * K_COUPLING)])
    zeta_linearized = C_HIDDEN / (2 * omega)
    true_eigenvalues = np.array([1j * omega[0], complex(-C_HIDDEN, math.sqrt(omega[1] ** 2 - C_HIDDEN**2))])
    image = 2.0 / 5e-4 * np.arctanh(true_eigenvalues * 5e-4 / 2.0)  # verify's default step
    zeta_transient = -image.real / np.abs(image)
    assert_allclose(run.modal.damping_ratios, zeta_linearized, rtol=1e-9)
    assert [c.mode for c in run.comparisons] == [1, 2], run.table()
    for comparison, expected in zip(run.comparisons, zeta_transient - zeta_linearized):
        assert abs(comparison.frequency_error) < 1e-4 < FREQUENCY_TOLERANCE, run.table()
        assert_allclose(comparison.damping_error, expected, rtol=0, atol=1e-9)
        assert abs(comparison.damping_error) > 5 * DAMPING_TOLERANCE
        assert not comparison.agrees and comparison.verdict == "DIFFERS", run.table()
    assert not run.agrees
    assert_allclose(run.max_damping_error, C_HIDDEN / (2 * omega[0]), rtol=1e-7)


def test_controller_is_in_the_transient(mbs):
    """Scenario II has no spring: if the controller vanished from the transient (as a symbolic load reading a
    sensor does, DESIGN.md), the mass would drift under F = 10 N instead of swinging at sqrt(Kp/m)."""
    one_dof.build(mbs, **SCENARIOS["II"].parameters())
    history = exumodal.simulate(mbs, 3.0)
    x = history.coordinates[:, 0]
    assert_allclose(x.max(), 2 * 10.0 / 44.0, rtol=1e-4)  # static deflection F / Kp, overshoot to twice that
    run = verify(mbs, 3.0)
    assert_allclose(run.period, 2 * math.pi / math.sqrt(44.0), rtol=1e-5)


def test_three_mass_chain_with_two_controllers(mbs):
    """All three modes identified from the transient match solve_modes (frequency 1e-4, damping ratio 1e-3)."""
    chain.build(
        mbs,
        n=3,
        mass=[1.0, 2.0, 0.5],
        stiffness=[100.0, 60.0, 80.0],
        damping=[0.5, 0.2, 0.3],
        force=5.0,
        controllers=[dict(sensor=0, actuator=2, kp=30.0, kd=1.5), dict(sensor=2, kp=20.0, kd=0.8)],
    )
    run = verify(mbs, 20.0)
    assert len(run.comparisons) == 3
    for comparison in run.comparisons:
        assert comparison.identified is not None, f"mode {comparison.mode} not found in the transient"
        assert abs(comparison.frequency_error) <= 1e-4
        assert abs(comparison.damping_error) <= 1e-3
    assert run.period is None  # three modes: zero crossings of one velocity are no period
    assert run.max_frequency_error <= 1e-4 and run.max_damping_error <= 1e-3
    assert "not excited" not in run.table()


def test_model_at_rest_cannot_be_verified(mbs):
    one_dof.build(mbs, k=100.0, force=0.0)
    with pytest.raises(exumodal.ModelError, match="verify: the transient stays at rest"):
        verify(mbs, 1.0)


TWO_MASS = dict(masses=[1.0, 0.5], springs=[100.0, 50.0], dampers=[0.4, 0.4], kp=40.0, kd=0.5, force=1.0)


def two_mass_with_a_load_controller(mbs):
    """The README's two-mass model, its PD (sensed at mass 1, pushing mass 2) written as a load user function
    whose dependency on mass 1 is not declared: Exudyn's Jacobian cannot see it."""
    import exudyn as exu
    from exudyn.itemInterface import LoadCoordinate

    from helpers import add_chain

    p = TWO_MASS
    markers = add_chain(mbs, p["masses"], p["springs"], p["dampers"])
    sensed = mbs.GetMarker(markers[0])["nodeNumber"]

    def pd(mbs_, t, load):
        x = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates)
        v = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates_t)
        return p["force"] - p["kp"] * x - p["kd"] * v

    mbs.AddLoad(LoadCoordinate(markerNumber=markers[1], load=0.0, loadUserFunction=pd))


def test_a_controller_the_linearization_cannot_see_is_caught(mbs):
    """linearize warns that the load is left out; the transient shows the closed loop's modes, which verify lists
    as unpredicted or differing, and it disagrees (the hand-assembled closed loop: 1.46 and 2.05 Hz)."""
    from helpers import chain_matrices, companion_eigenvalues, upper_half

    two_mass_with_a_load_controller(mbs)
    with pytest.warns(exumodal.ClosedLoopWarning, match="left out of the closed loop"):
        run = verify(mbs, 20.0)
    M, D, K = chain_matrices(TWO_MASS["masses"], TWO_MASS["springs"], TWO_MASS["dampers"])
    open_loop = upper_half(companion_eigenvalues(M, D, K))
    K[1, 0] += TWO_MASS["kp"]
    D[1, 0] += TWO_MASS["kd"]
    closed_loop = upper_half(companion_eigenvalues(M, D, K))  # 1.46 and 2.05 Hz
    assert_allclose(np.sort_complex(run.modal.eigenvalues), open_loop, rtol=1e-8)  # what the linearization saw: 1.13, 2.25 Hz
    assert not run.agrees
    seen = [c.identified for c in run.comparisons if c.identified is not None]
    assert_allclose(np.sort_complex(seen), closed_loop, rtol=1e-4)  # the transient's modes, every one listed
    assert {c.verdict for c in run.comparisons} <= {"DIFFERS", "MISSING: not in the transient", "UNPREDICTED: in the transient only"}
    assert "UNPREDICTED" in run.table() and "agrees" not in run.table()


def test_verify_lists_pairs_in_the_table(mbs):
    """The chain with two controllers: every modal mode paired with the transient's, each row saying so."""
    chain.build(mbs, n=3, damping=0.3, controllers=[dict(sensor=0, actuator=2, kp=30.0, kd=2.0), dict(sensor=1, kp=10.0)])
    run = verify(mbs, 30.0)
    assert run.agrees
    assert [c.verdict for c in run.comparisons] == ["agrees"] * 3
    assert [c.mode for c in run.comparisons] == [1, 2, 3]
    rows = [row.split() for row in run.table().splitlines()[2:]]
    assert [(row[0], row[-1]) for row in rows] == [("1", "agrees"), ("2", "agrees"), ("3", "agrees")]


def test_a_failure_in_the_first_step_is_a_simulation_error(mbs):
    """A load user function that raises at once: SimulationError at t = 0 with the user's error as its cause."""
    from exudyn.itemInterface import LoadCoordinate

    handles = one_dof.build(mbs, force=0.0)

    def broken(mbs_, t, load):
        raise ValueError("the sensor is not connected")

    mbs.AddLoad(LoadCoordinate(markerNumber=handles.marker, loadUserFunction=broken))
    with pytest.raises(exumodal.SimulationError, match="the sensor is not connected") as failure:
        exumodal.simulate(mbs, 1.0)
    assert failure.value.time == pytest.approx(0.0, abs=1e-3)


def pi_controlled_mass(mbs, force, kp=44.0, ki=50.0, kd=4.8):
    """The issue's PI(D) example, a mass on a spring (k = 100) held by a PID (its integrator mode at -0.351 1/s)."""
    handles = one_dof.build(mbs, k=100.0, force=force)
    return exumodal.PIDController(mbs, sensor=handles.marker, kp=kp, ki=ki, kd=kd)


def test_integrator_mode_is_identified(mbs):
    """The step response of the PI(D) example shows the slow integrator mode and the oscillation: both agree."""
    pi_controlled_mass(mbs, force=10.0)
    run = verify(mbs, 10.0)
    assert run.agrees and len(run.comparisons) == 2
    integrator = run.comparisons[0]
    assert integrator.modal.imag == 0 and abs(integrator.frequency_error) <= 1e-6
    assert run.modal.controller_participation[0] > 0.9  # the controller's mode
    # its row shows lambda [1/s] of both, not a damped frequency of 0 beside a relative difference (issue 22)
    row = run.table().splitlines()[2].split()
    assert row[1:5] == ["real", f"{integrator.modal.real:.6g}", "real", f"{integrator.identified.real:.6g}"]


def test_a_mode_the_start_does_not_excite_is_reported_with_its_reason(mbs):
    """Two PI-held masses, only the first loaded: the second starts at its equilibrium and stays there, so its
    integrator and oscillation are not excited (amplitude 0 at the start): reported so, and no failure (issue 21): the
    first mass's modes agree, so the run agrees, with the second's in `unchecked`."""
    pi_controlled_mass(mbs, force=10.0)
    pi_controlled_mass(mbs, force=0.0, kp=20.0, ki=15.0, kd=2.0)
    run = verify(mbs, 10.0)
    unexcited = [c for c in run.comparisons if not c.is_excited]
    assert len(unexcited) == 2 and all(c.identified is None for c in unexcited)
    assert all(c.verdict.startswith("not excited: its amplitude at the window's start is") for c in unexcited)
    assert all(c.agrees for c in run.comparisons if c.is_excited) and run.agrees
    assert run.unchecked == tuple(unexcited) and not any(c.is_failure for c in unexcited)
    assert "not excited" in run.table()


def test_an_integrator_too_slow_for_the_window_is_missing_with_its_reason(mbs):
    """A quarter second shows the oscillation but not the integrator (|lambda| T = 0.088): unchecked, and why."""
    pi_controlled_mass(mbs, force=10.0)
    run = verify(mbs, 0.25)
    (slow,) = [c for c in run.comparisons if c.identified is None]
    assert slow.verdict == "too slow for the window: |lambda| T = 0.088 < 0.1 (a longer run shows it)"
    assert run.agrees and run.unchecked == (slow,)


def test_a_spurious_mode_does_not_shift_the_pairing_of_the_others(mbs):
    """The transient shows modes 2 and 3 of a 3-mass chain exactly, misses mode 1 and shows a spurious mode at 30 rad/s.
    Pairing each modal mode with its nearest is right: 2 and 3 agree, 1 is missing, 30 rad/s is unpredicted. Before
    issue 21 the assignment minimized the summed distance over all pairs, far ones included: shifting the three by one
    (1 with 2, 2 with 3, 3 with the spurious one; 1.80 + 0.45 + 0.66) cost less than pairing 1 with the spurious
    one (5.7), and every pair was then too far apart: three modes "MISSING", three "UNPREDICTED" (the meshed mast in a
    2 s window)."""
    chain.build(mbs, n=3, force=0.0)
    modal = exumodal.modal_analysis(mbs)
    spurious = complex(-0.1, 30.0)
    shown = np.array([*modal.eigenvalues[1:], spurious])
    identified = IdentifiedModes(eigenvalues=shown, amplitudes=np.ones((3, 1)), singular_values=np.ones(8), residual=1e-12)
    comparisons = compare(modal, identified, step=1e-3, window=10.0)
    verdicts = {c.mode: c.verdict for c in comparisons if c.mode is not None}
    assert verdicts[2] == verdicts[3] == "agrees"
    assert verdicts[1].startswith("MISSING")
    (unpredicted,) = [c for c in comparisons if c.mode is None]
    assert unpredicted.identified == spurious

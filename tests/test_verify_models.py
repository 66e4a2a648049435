"""verify as a pass/fail gate on the ordinary models users bring (issue 21, item 3 and its acceptance).

Each model is verified with the default channels (the independent velocities, along the motions the constraints
allow) and must agree: every predicted mode the transient can show is seen, within 1e-3 in frequency and damping
ratio, and nothing else is seen but harmonics of predicted modes. Before issue 21 each of these either listed
spurious modes (UNPREDICTED) or missed a predicted one (MISSING): the box 1 to 25 spurious rows, the cart-pendulum 4
to 38, the arm MISSING and DIFFERS.

References written here, independent of exumodal:
- the hinged box (models/hinged_box.py): I_pivot theta'' + kd d^2 theta' + (m g d + kp d^2) theta = 0, its
  omega and zeta (models/hinged_box.closed_form) against the modal solve to 1e-9 and, through the transient, to the
  trapezoidal rule's error (omega h)^2 / 12 = 1.2e-6 plus the swing's nonlinearity at 0.01 rad (seen 7.7e-6);
- the cart-pendulum (models/cart_pendulum.py): omega^2 = g (M + m) / (M L), the cart's drift a double zero;
- the two-link arm (tests/two_link_arm.py): its joint-space Jacobian from Exudyn's own accelerations
  (test_controllers.py checks the arm's modes against it); here the transient near its equilibrium;
- a large motion of the same arm disagrees, and its harmonics are named;
- the loaded ANCF cantilever (tests/test_static_search.py): Euler-Bernoulli's clamped-free roots beta_i L = 1.8751,
  4.6941, 7.8548, omega_i = (beta_i L)^2 sqrt(EI / (mu L^4)) (Meirovitch, Elements of Vibration Analysis, 1986).

Where the prediction is wrong, verify disagrees: test_cli.py's test_verify_exposes_a_controller_the_linearization_
cannot_see (a PD written as a load user function with an undeclared dependency: exit 1).
"""

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
import two_link_arm
from test_static_search import CANTILEVER, cantilever
from exumodal.models import cart_pendulum, hinged_box

#: the trapezoidal rule's period error at the default step and the nonlinearity of a 0.01 rad swing (seen 7.7e-6)
SMALL_SWING = 2e-5


@pytest.mark.parametrize("node_type", list(hinged_box.NODE_TYPES), ids=list(hinged_box.NODE_TYPES))
def test_a_hinged_box_with_a_pd_released_at_a_small_angle(mbs, node_type):
    """The box on its revolute joint, every rotation parameterization, released at 0.01 rad: the modal solve is the
    closed form (1e-9), the transient agrees with it (its one mode, no other row), and the reference's zero-crossing
    period is the damped period."""
    box = hinged_box.build(mbs, node_type=node_type)
    omega, zeta = hinged_box.closed_form(box)
    run = exumodal.verify(mbs, 5.0)
    assert_allclose(run.modal.natural_frequencies, [omega], rtol=1e-9)
    assert_allclose(run.modal.damping_ratios, [zeta], rtol=1e-9)
    assert run.agrees, run.table()
    (comparison,) = run.comparisons
    assert abs(comparison.frequency_error) < SMALL_SWING and abs(comparison.damping_error) < SMALL_SWING, run.table()
    assert_allclose(run.period, 2 * np.pi / (omega * np.sqrt(1 - zeta**2)), rtol=SMALL_SWING)


def test_the_hinged_box_from_the_command_line(capsys):
    """`exumodal verify models/hinged_box.py --param node_type=rxyz`: exit 0, the closed form in its JSON."""
    import json
    from pathlib import Path

    from exumodal.cli import main

    script = Path(hinged_box.__file__)
    assert main(["verify", str(script), "--param", "node_type=rxyz", "--t-end", "5", "--json"]) == 0
    (mode,) = json.loads(capsys.readouterr().out)["modes"]
    mbs = exu.SystemContainer().AddSystem()
    omega, zeta = hinged_box.closed_form(hinged_box.build(mbs, node_type="rxyz"))
    assert_allclose(complex(*mode["modal"]), complex(-zeta * omega, omega * np.sqrt(1 - zeta**2)), rtol=1e-9)
    assert mode["verdict"] == "agrees"


def test_a_cart_pendulum_pushed_by_a_small_cart_velocity(mbs):
    """The cart pushed at 1e-4 m/s: the swing agrees (the drift is the rigid mode's, not compared), no other row."""
    cart_pendulum.build(mbs)
    with pytest.warns(exumodal.DroppedVelocitiesWarning, match="initial velocities are left out"):
        run = exumodal.verify(mbs, 10.0)
    assert run.modal.kinds.count("rigid") == 2
    assert run.agrees, run.table()
    (comparison,) = run.comparisons
    assert_allclose(abs(comparison.modal), cart_pendulum.swing_frequency(), rtol=1e-9)
    assert abs(comparison.frequency_error) < 1e-6, run.table()


def _arm_near_equilibrium(mbs, rate):
    """The arm at its static equilibrium (both links' angles from the static search), the first link given ``rate``."""
    angle_markers = two_link_arm.build(mbs, **two_link_arm.ARM)
    mbs.Assemble()
    q = exumodal.linearize(mbs, at="static").coordinates
    nodes = [mbs.GetMarker(marker)["nodeNumber"] for marker in angle_markers]
    angles = [q[mbs.systemData.GetNodeLTGODE2(node)[2]] for node in nodes]
    coordinates, velocities = two_link_arm.state(angles, (rate, 0.0), two_link_arm.ARM["lengths"])
    for i, node in enumerate(nodes):
        mbs.SetNodeParameter(node, "initialCoordinates", list(coordinates[3 * i : 3 * i + 3]))
        mbs.SetNodeParameter(node, "initialVelocities", list(velocities[3 * i : 3 * i + 3]))
    mbs.Assemble()


def test_the_two_link_arm_released_near_its_equilibrium(mbs):
    """The arm under gravity held by its two PDs, its first link pushed at 1e-3 rad/s from the static equilibrium
    (the six redundant coordinates, two independent ones): both modes agree, nothing else is listed."""
    _arm_near_equilibrium(mbs, 1e-3)
    with pytest.warns(exumodal.DroppedVelocitiesWarning):
        run = exumodal.verify(mbs, 5.0)
    assert run.agrees, run.table()
    assert [comparison.mode for comparison in run.comparisons] == [1, 2]
    assert run.max_frequency_error < 1e-4 and run.max_damping_error < 1e-4, run.table()


def test_a_large_motion_of_the_arm_disagrees_and_names_its_harmonics(mbs):
    """Released horizontal, the arm sags by about 0.1 rad into its equilibrium: not the small motion the linearization
    at that equilibrium describes. The strongly damped mode 2 (decayed while the motion is large) differs by more
    than 1e-3, and the transient's third harmonic of mode 1 (three times its identified eigenvalue, within 1e-2) is
    named so, not counted as a failure."""
    two_link_arm.build(mbs, **two_link_arm.ARM)
    mbs.Assemble()
    run = exumodal.verify(mbs, 5.0)
    assert not run.agrees
    rows = {comparison.mode: comparison for comparison in run.comparisons if comparison.mode is not None}
    assert rows[1].agrees and rows[2].verdict == "DIFFERS", run.table()
    harmonics = [comparison for comparison in run.comparisons if comparison.harmonic_of is not None]
    assert harmonics and not any(comparison.is_failure for comparison in harmonics), run.table()
    third = [comparison for comparison in harmonics if comparison.harmonic_of == (1, 1, 1)]
    assert len(third) == 1, run.table()
    assert abs(third[0].identified - 3 * rows[1].identified) <= 1e-2 * abs(3 * rows[1].identified)
    assert third[0].verdict == "harmonic of modes 1 + 1 + 1 (the model's nonlinearity)"


def test_the_loaded_cantilever_with_the_flexible_body_settings(mbs):
    """8 ANCF elements under a 0.1 N tip load, 2 s at 1e-4 s, the modes the step does not resolve damped (spectral
    radius 0.8), Newton on increments with full Newton (README): its first three modes are Euler-Bernoulli's (the
    8 elements' discretization error 1e-3), and the transient agrees with every mode the step resolves (1 to 7, up
    to 160 Hz). Before issue 21 the flexible-body settings had modified Newton, whose transient was 1e-2 off (4 of
    8 runs failed)."""
    cantilever(mbs, **CANTILEVER)
    settings = exu.SimulationSettings()
    settings.timeIntegration.newton.residualMode = 1
    settings.timeIntegration.newton.useModifiedNewton = False
    run = exumodal.verify(mbs, 2.0, 1e-4, spectral_radius=0.8, settings=settings)
    c = CANTILEVER
    beam = np.sqrt(c["bending_stiffness"] / (c["mass_per_length"] * c["length"] ** 4))
    assert_allclose(run.modal.natural_frequencies[:3], np.array([1.8751, 4.6941, 7.8548]) ** 2 * beam, rtol=1e-3)
    assert run.agrees, run.table()
    assert [c.mode for c in run.comparisons if c.agrees] == list(range(1, 8)), run.table()

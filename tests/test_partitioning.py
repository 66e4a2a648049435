"""Constrained systems away from equilibrium: the equations written in independent coordinates (issue 8, item 4).

A planar two-link arm (tests/two_link_arm.py: Exudyn's redundant x, y, phi per
link, revolute joints, L1 = 1 m, L2 = 0.8 m, m1 = 2 kg, m2 = 1 kg, slender
bars, gravity 9.81, a PD on each link's absolute angle: kp 200, 80 N m/rad,
kd 10, 4 N m s/rad). In the link angles theta its own equations are
M(theta) theta'' + h(theta, theta') + g(theta) = tau(theta, theta') with
M11 = m1 L1^2 / 4 + I1 + m2 L1^2, M12 = m2 L1 (L2 / 2) cos(theta1 - theta2),
M22 = m2 L2^2 / 4 + I2, h = m2 L1 (L2 / 2) sin(theta1 - theta2) (theta2'^2, -theta1'^2),
g = ((m1 / 2 + m2) L1 g cos theta1, m2 (L2 / 2) g cos theta2) (Lagrange's
equations of the double compound pendulum). Its state matrix at a state, by
central differences of these, is the reference; at rest the central
differences of Exudyn's own consistent accelerations give the same (in motion
they differ by 2e-4: Exudyn's initial accelerations leave out part of the
joints' velocity terms).
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
import two_link_arm as arm

ANGLES = ("node0/q2", "node1/q2")


def lagrange_accelerations(angles, rates, *, lengths, masses, kp, kd, gravity):
    """theta'' of the arm's joint-space equations (module docstring)."""
    (l1, l2), (m1, m2), (t1, t2) = lengths, masses, angles
    i1, i2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    coupling = m2 * l1 * l2 / 2
    M = np.array([[m1 * l1**2 / 4 + i1 + m2 * l1**2, coupling * np.cos(t1 - t2)], [coupling * np.cos(t1 - t2), m2 * l2**2 / 4 + i2]])
    h = coupling * np.sin(t1 - t2) * np.array([rates[1] ** 2, -rates[0] ** 2])
    g = gravity * np.array([(m1 / 2 + m2) * l1 * np.cos(t1), m2 * l2 / 2 * np.cos(t2)])
    tau = -np.asarray(kp) * angles - np.asarray(kd) * rates
    return np.linalg.solve(M, tau - h - g)


def lagrange_eigenvalues(angles, rates, step=1e-6):
    columns = []
    for j in range(4):
        e = np.zeros(4)
        e[j] = step
        plus = lagrange_accelerations(np.add(angles, e[:2]), np.add(rates, e[2:]), **arm.ARM)
        minus = lagrange_accelerations(np.subtract(angles, e[:2]), np.subtract(rates, e[2:]), **arm.ARM)
        columns.append((plus - minus) / (2 * step))
    values = np.linalg.eigvals(np.block([[np.zeros((2, 2)), np.eye(2)], [np.array(columns).T]]))
    return np.sort_complex(values[values.imag >= 0])


@pytest.mark.parametrize("rates", [(0.0, 0.0), (1.5, -2.0)], ids=["at-rest", "moving"])
def test_arm_away_from_equilibrium_in_its_link_angles(mbs, rates):
    arm.build(mbs, **arm.ARM)
    angles = (0.3, -0.2)
    state = arm.state(angles, rates, arm.ARM["lengths"])
    with pytest.warns(exumodal.NonEquilibriumWarning, match="independent coordinates node0/q2, node1/q2"):
        lin = exumodal.linearize(mbs, at=state, independent=ANGLES)
    assert [str(label) for label in lin.labels] == list(ANGLES) and not lin.is_equilibrium
    result = exumodal.solve_modes(lin)
    assert_allclose(np.sort_complex(result.eigenvalues), lagrange_eigenvalues(angles, rates), rtol=1e-7)
    if rates == (0.0, 0.0):  # Exudyn's consistent accelerations agree at rest
        exudyn = np.linalg.eigvals(arm.joint_space_jacobian(mbs, angles, rates, arm.ARM["lengths"]))
        assert_allclose(np.sort_complex(result.eigenvalues), np.sort_complex(exudyn[exudyn.imag >= 0]), rtol=1e-7)
    # the shapes are in the model's coordinates: the links' centres move with the angles
    assert lin.to_model.shape == (6, 2)
    assert_allclose(lin.to_model[[2, 5]], np.eye(2), atol=1e-12)


def test_arm_picks_its_link_angles_itself(mbs):
    """The pivoted constraint Jacobian picks the angles (the positions follow from them) when nothing is said."""
    arm.build(mbs, **arm.ARM)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        lin = exumodal.linearize(mbs, at=arm.state((0.3, -0.2), (0.0, 0.0), arm.ARM["lengths"]))
    assert [str(label) for label in lin.labels] == list(ANGLES)


def test_arm_at_its_static_equilibrium_in_any_coordinates(mbs):
    """At the equilibrium the modes do not depend on the coordinates: the model's own (constraint null space) = the angles'."""
    arm.build(mbs, **arm.ARM)
    model = exumodal.linearize(mbs, at="static")
    assert model.is_equilibrium and model.constraint_jacobian.shape == (4, 6)
    angles = exumodal.linearize(mbs, at="static", independent=ANGLES)
    assert_allclose(exumodal.solve_modes(angles).eigenvalues, exumodal.solve_modes(model).eigenvalues, rtol=1e-8)
    theta = model.coordinates[[2, 5]]
    assert_allclose(np.sort_complex(exumodal.solve_modes(model).eigenvalues), lagrange_eigenvalues(theta, (0.0, 0.0)), rtol=1e-7)


@pytest.mark.parametrize(
    "independent, error, message",
    [
        (["node0/q2"], exumodal.ParameterError, r"the constraints leave 2 independent coordinates, got 1"),
        (["node0/q2", "node0/q2"], exumodal.ParameterError, "name a coordinate twice"),
        (["node0/q5", "node1/q2"], exumodal.ParameterError, "'node0/q5' is not one of the linearization's coordinates"),
        ([99, 5], exumodal.ParameterError, "99 is not a global ODE2 index 0 ... 5"),
        ([2.0, 5], exumodal.InputTypeError, "must be global ODE2 indices, CoordinateLabels or strings"),
        (["node0/q0", "node0/q1"], exumodal.ParameterError, "do not determine the others"),
    ],
    ids=["too-few", "twice", "unknown", "index", "float", "singular"],
)
def test_bad_independent_coordinates(mbs, independent, error, message):
    arm.build(mbs, **arm.ARM)
    with pytest.raises(error, match=message):
        exumodal.linearize(mbs, independent=independent)

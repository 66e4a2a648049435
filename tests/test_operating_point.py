"""The operating point of ``linearize``: its time, and the inertia stiffness d(M(q) a0)/dq off an equilibrium.

Two quantities that ``linearize``'s docstring promises and that only showed
indirectly elsewhere (a JSON field, a spinning box's modes):

- ``at="static"`` linearizes at "the end of the solver's load steps, 1 s by
  default", ``loadStepStart + loadStepDuration``. A mass m on a spring k with
  a constant force F0 and a load user function F(t, x) = -k1 t x (a stiffness
  growing with time) has its equilibrium at x = F0 / (k + k1 t) and the
  frequency omega = sqrt((k + k1 t) / m) there (closed form): both tell the
  time the linearization used.
- Off an equilibrium K = d/dq [M(q) a0 + c(q, v0) + g(q) - tau(q, v0)], whose
  d(M(q) a0)/dq is not in Exudyn's Jacobians (those of the right-hand side).
  A planar double pendulum on joint angles (an ``ObjectKinematicTree``)
  released from an angle, its joint-space equations of motion written here in
  closed form (Spong, Hutchinson, Vidyasagar, "Robot Modeling and Control",
  2006, Sec. 7.4, the two-link planar manipulator), gives the reference
  M, D, K by central differences of those closed-form functions.
"""

import math

import exudyn as exu
import numpy as np
import pytest
import scipy.optimize
from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerNodeCoordinate,
    Node1D,
    NodeGenericODE2,
    NodePointGround,
    ObjectConnectorCoordinateSpringDamper,
    ObjectKinematicTree,
    ObjectMass1D,
)
from helpers import companion_eigenvalues, upper_half
from numpy.testing import assert_allclose

import exumodal


def dense(A):
    """A numpy array of a dense or scipy.sparse matrix."""
    return A.toarray() if hasattr(A, "toarray") else np.asarray(A)


# --- 1: the time of the operating point ------------------------------------------------------------------------------

SPRING = {"m": 2.0, "k": 100.0, "k1": 40.0, "force": 10.0}


def stiffening_spring(mbs, *, m, k, k1, force):
    """A mass on a spring k with a constant force and a load user function F(t, x) = -k1 t x, declared to Exudyn."""
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=m))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=k))
    mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=force))

    def stiffening(mbs_, t, load):
        return -k1 * t * mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates)  # a float for a Node1D

    load = mbs.AddLoad(LoadCoordinate(markerNumber=marker, loadUserFunction=stiffening))
    mbs.Assemble()
    # the load reads the node's coordinate: declared after Assemble, so that Exudyn's Jacobian sees -k1 t (README)
    mbs.systemData.AddODE2LoadDependencies(load, [mbs.systemData.GetNodeLTGODE2(node)[0]])


def spring_at(t, *, m, k, k1, force):
    """(equilibrium x, stiffness, omega) at time t, closed form: (k + k1 t) x = F0, omega^2 = (k + k1 t) / m."""
    stiffness = k + k1 * t
    return force / stiffness, stiffness, math.sqrt(stiffness / m)


def static_settings(start, duration, steps):
    settings = exu.SimulationSettings()
    settings.staticSolver.loadStepStart = start
    settings.staticSolver.loadStepDuration = duration
    settings.staticSolver.numberOfLoadSteps = steps
    settings.staticSolver.verboseMode = 0
    return settings


SPARSE = pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])


@SPARSE
@pytest.mark.parametrize("force", [SPRING["force"], 0.0], ids=["preloaded", "unloaded"])
@pytest.mark.parametrize(
    "settings, end",
    [(None, 1.0), ((0.0, 2.5, 1), 2.5), ((1.0, 2.5, 4), 3.5)],
    ids=["default-1s", "duration-2.5", "start-1-duration-2.5-4-steps"],
)
def test_static_operating_point_is_at_the_end_of_the_load_steps(mbs, sparse, force, settings, end):
    """lin.time = loadStepStart + loadStepDuration (Exudyn's defaults 0 + 1 s), and the equilibrium and frequency are
    those of the stiffness k + k1 t there, closed form.

    Preloaded (F0 = 10 N), Exudyn's static solver moves the mass to x = F0 / (k + k1 t_end); unloaded (F0 = 0), x = 0
    is an equilibrium at every time, so only lin.time and the stiffness there tell which time was used.

    Tolerances: x and omega are exact functions of Exudyn's Newton result (refined to round-off, 1e-10 of the force
    scale) and of K, which Exudyn differentiates numerically from a load linear in x (dense: exact; sparse: central
    differences, 3e-13 seen): 1e-9.
    """
    defaults = exu.SimulationSettings().staticSolver
    assert defaults.loadStepStart + defaults.loadStepDuration == 1.0  # the docstring's "1 s by default"
    spring = dict(SPRING, force=force)
    stiffening_spring(mbs, **spring)
    options = {} if settings is None else {"static_settings": static_settings(*settings)}
    lin = exumodal.linearize(mbs, at="static", sparse=sparse, **options)
    x, stiffness, omega = spring_at(end, **spring)
    assert lin.time == end
    assert lin.is_equilibrium
    assert_allclose(lin.coordinates, [x], rtol=1e-9, atol=1e-15)
    assert_allclose(lin.velocities, [0.0], atol=0)
    assert_allclose(dense(lin.K), [[stiffness]], rtol=1e-9)
    result = exumodal.solve_modes(lin, solver="dense")
    assert_allclose(result.natural_frequencies, [omega], rtol=1e-9)
    # the time changes the answer: the frequency at t = 0 is sqrt(k / m), well apart
    assert abs(result.natural_frequencies[0] - spring_at(0.0, **SPRING)[2]) > 0.1 * omega


@SPARSE
@pytest.mark.parametrize("case", ["given-time", "given-no-time", "initial"])
def test_given_and_initial_operating_points_take_their_time(mbs, sparse, case):
    """at=(q, v, t) linearizes at t, at=(q, v) and "initial" at t = 0 (linearize's docstring): the stiffness k + k1 t
    and omega = sqrt((k + k1 t) / m), closed form, tell which t. At the given time, x = F0 / (k + k1 t) is an
    equilibrium (only at that time: the equilibrium test sees the time too); the initial x = 0 is not.

    Tolerance 1e-9 as in test_static_operating_point_is_at_the_end_of_the_load_steps.
    """
    stiffening_spring(mbs, **SPRING)
    if case == "initial":
        time = 0.0
        with pytest.warns(exumodal.NonEquilibriumWarning, match="not an equilibrium"):
            lin = exumodal.linearize(mbs, sparse=sparse)
        assert not lin.is_equilibrium
    else:
        time = 0.7 if case == "given-time" else 0.0
        x = spring_at(time, **SPRING)[0]
        at = ([x], [0.0], time) if case == "given-time" else ([x], [0.0])
        lin = exumodal.linearize(mbs, at=at, sparse=sparse)
        assert lin.is_equilibrium
        assert_allclose(lin.coordinates, [x], rtol=0)
    _, stiffness, omega = spring_at(time, **SPRING)
    assert lin.time == time
    assert_allclose(dense(lin.K), [[stiffness]], rtol=1e-9)
    assert_allclose(exumodal.solve_modes(lin, solver="dense").natural_frequencies, [omega], rtol=1e-9)


# --- 2: the inertia stiffness off an equilibrium ---------------------------------------------------------------------

#: link lengths and centres of mass [m], masses [kg], moments of inertia about the centres of mass [kg m^2], gravity,
#: a PD servo on joint 1 (kp, kd, reference angle) and a spring-damper on joint 2
PENDULUM = {
    "l1": 1.0, "a1": 0.45, "a2": 0.35, "m1": 2.0, "m2": 1.2, "J1": 0.15, "J2": 0.05, "g": 9.81,
    "kp": 60.0, "kd": 3.0, "reference": 0.2, "k2": 25.0, "d2": 0.8,
}


def double_pendulum(mbs, angles, rates, *, l1, a1, a2, m1, m2, J1, J2, g, kp, kd, reference, k2, d2):
    """A planar double pendulum (relative joint angles about z, gravity along -y, angles from the x axis) as one
    ObjectKinematicTree on a NodeGenericODE2 of the joint angles, released at ``angles``, ``rates``; returns the node."""
    node = mbs.AddNode(
        NodeGenericODE2(
            referenceCoordinates=[0.0, 0.0], initialCoordinates=list(angles), initialCoordinates_t=list(rates), numberOfODE2Coordinates=2
        )
    )
    mbs.AddObject(
        ObjectKinematicTree(
            nodeNumber=node,
            jointTypes=[exu.JointType.RevoluteZ] * 2,
            linkParents=[-1, 0],
            jointTransformations=exu.Matrix3DList([np.eye(3)] * 2),
            jointOffsets=exu.Vector3DList([[0.0, 0.0, 0.0], [l1, 0.0, 0.0]]),
            linkMasses=[m1, m2],
            linkCOMs=exu.Vector3DList([[a1, 0.0, 0.0], [a2, 0.0, 0.0]]),
            # planar motion about z: the moments about x and y take no part
            linkInertiasCOM=exu.Matrix3DList([np.diag([0.01, 0.01, J1]), np.diag([0.01, 0.01, J2])]),
            gravity=[0.0, -g, 0.0],
        )
    )
    joint1, joint2 = (mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i)) for i in range(2))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    exumodal.PDController(mbs, sensor=joint1, kp=kp, kd=kd, reference=reference)
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, joint2], stiffness=k2, damping=d2))
    mbs.Assemble()
    return int(node)


def mass_matrix(q, *, l1, a1, a2, m1, m2, J1, J2, **_):
    """M(q) of the two-link planar arm (Spong et al. 2006, Sec. 7.4: d11, d12, d22)."""
    c2 = math.cos(q[1])
    d11 = m1 * a1**2 + m2 * (l1**2 + a2**2 + 2 * l1 * a2 * c2) + J1 + J2
    d12 = m2 * (a2**2 + l1 * a2 * c2) + J2
    return np.array([[d11, d12], [d12, m2 * a2**2 + J2]])


def velocity_forces(q, v, *, l1, a2, m2, **_):
    """c(q, q'): Coriolis and centrifugal terms, h = m2 l1 a2 sin q2 (Spong's -h)."""
    h = m2 * l1 * a2 * math.sin(q[1])
    return np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])


def gravity_forces(q, *, l1, a1, a2, m1, m2, g, **_):
    """g(q) = dV/dq, V = g (m1 a1 sin q1 + m2 (l1 sin q1 + a2 sin(q1 + q2)))."""
    outer = m2 * a2 * g * math.cos(q[0] + q[1])
    return np.array([(m1 * a1 + m2 * l1) * g * math.cos(q[0]) + outer, outer])


def joint_torques(q, v, *, kp, kd, reference, k2, d2, **_):
    """tau(q, q'): the PD servo kp (reference - q1) - kd q1' and the spring-damper -k2 q2 - d2 q2'."""
    return np.array([kp * (reference - q[0]) - kd * v[0], -k2 * q[1] - d2 * v[1]])


def joint_space_accelerations(q, v, p):
    """a0 = M^-1 (tau - c - g)."""
    return np.linalg.solve(mass_matrix(q, **p), joint_torques(q, v, **p) - velocity_forces(q, v, **p) - gravity_forces(q, **p))


def joint_space_residual(q, v, a, p):
    """M(q) a + c(q, q') + g(q) - tau(q, q'): zero on a motion of the pendulum."""
    return mass_matrix(q, **p) @ a + velocity_forces(q, v, **p) + gravity_forces(q, **p) - joint_torques(q, v, **p)


def central_differences(f, x, step=1e-6):
    """df/dx by central differences (truncation ~ step^2 ~ 1e-12, round-off ~ eps / step ~ 1e-10 of f's scale)."""
    return np.column_stack([(f(x + step * e) - f(x - step * e)) / (2 * step) for e in np.eye(len(x))])


def reference_linearization(q0, v0, p):
    """(M, D, K, a0) of the joint-space equations about (q0, v0, a0): M(q0), d(residual)/dq', d(residual)/dq at a0."""
    a0 = joint_space_accelerations(q0, v0, p)
    K = central_differences(lambda q: joint_space_residual(q, v0, a0, p), q0)
    D = central_differences(lambda v: joint_space_residual(q0, v, a0, p), v0)
    return mass_matrix(q0, **p), D, K, a0


def inertia_stiffness_by_hand(q, a, *, l1, a1, a2, m2, **_):
    """d(M(q) a)/dq by hand: only d11 and d12 depend on q2, d(d11)/dq2 = -2 h, d(d12)/dq2 = -h, h = m2 l1 a2 sin q2."""
    h = m2 * l1 * a2 * math.sin(q[1])
    return np.array([[0.0, -h * (2 * a[0] + a[1])], [0.0, -h * a[0]]])


#: released from an angle at rest (v0 = 0: the velocity terms vanish; gravity, the joint springs and d(M a0)/dq remain), and
#: moving (Coriolis and centrifugal terms in D and K)
STATES = pytest.mark.parametrize(
    "angles, rates", [((0.3, -0.5), (0.0, 0.0)), ((0.3, -0.5), (1.2, -0.7))], ids=["released-at-rest", "moving"]
)

#: Exudyn's Jacobians are numerical (central differences extrapolated, step ~1e-6: round-off ~1e-10 of the matrices'
#: scale; 1e-10 seen), M is Exudyn's composite-rigid-body algorithm (round-off): tolerance 1e-7 of each matrix's scale
MATRIX_TOLERANCE = 1e-7


def scales(M, D, K):
    """Absolute tolerances for M, D, K: MATRIX_TOLERANCE of ||M||, max(||D||, sqrt(||M|| ||K||)), ||K||."""
    norm_M, norm_D, norm_K = (np.linalg.norm(A) for A in (M, D, K))
    return [MATRIX_TOLERANCE * s for s in (norm_M, max(norm_D, math.sqrt(norm_M * norm_K)), norm_K)]


@STATES
@pytest.mark.parametrize("sparse", [None, True], ids=["dense-default", "sparse"])
def test_kinematic_tree_off_equilibrium_matches_its_joint_space_equations(mbs, angles, rates, sparse):
    """A double pendulum released off its equilibrium, linearized in its joint angles (the model's own coordinates:
    a NodeGenericODE2, no 3-D rigid-body nodes, no constraints, so linearize writes them there, docstring Notes),
    against the closed-form joint-space equations M(q) q'' + c(q, q') + g(q) = tau (Spong et al. 2006, Sec. 7.4):
    the accelerations a0 = M^-1 (tau - c - g), M = M(q0), D = d/dq' [c - tau], K = d/dq [M(q) a0 + c + g - tau] by
    central differences of those functions, and the frozen eigenvalues of that reference by numpy.

    The default route of 2 coordinates is dense; sparse=True is accepted for it (no Lie-group nodes, ODE1 items or
    independent coordinates) and must agree. Tolerances: see MATRIX_TOLERANCE; the eigenvalues, well separated
    (|lambda| 5-13 1/s), follow the matrices to the same relative order.
    """
    q0, v0 = np.array(angles), np.array(rates)
    node = double_pendulum(mbs, q0, v0, **PENDULUM)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="equations in the model's coordinates"):
        lin = exumodal.linearize(mbs, sparse=sparse)
    M_ref, D_ref, K_ref, a0 = reference_linearization(q0, v0, PENDULUM)
    # the model-coordinate route: the joint angles themselves (no partition into independent coordinates)
    assert lin.labels == (exumodal.CoordinateLabel(node, 0), exumodal.CoordinateLabel(node, 1))
    assert_allclose(dense(lin.to_model), np.eye(2), rtol=0, atol=0)
    assert not lin.is_equilibrium and lin.time == 0.0
    assert_allclose(lin.coordinates, q0, rtol=0, atol=0)
    assert_allclose(lin.velocities, v0, rtol=0, atol=0)
    assert_allclose(lin.accelerations, a0, rtol=1e-10)  # a linear solve of the closed-form M, forces
    assert np.linalg.norm(a0) > 10.0  # far from an equilibrium (|a0| ~ 200 rad/s^2)
    tol_M, tol_D, tol_K = scales(M_ref, D_ref, K_ref)
    assert_allclose(dense(lin.M), M_ref, rtol=0, atol=tol_M)
    assert_allclose(dense(lin.D), D_ref, rtol=0, atol=tol_D)
    assert_allclose(dense(lin.K), K_ref, rtol=0, atol=tol_K)
    expected = upper_half(companion_eigenvalues(M_ref, D_ref, K_ref))
    actual = np.sort_complex(exumodal.solve_modes(lin, solver="dense").eigenvalues)
    assert len(expected) == 2
    assert_allclose(actual, expected, rtol=1e-7)


@pytest.mark.parametrize("sparse", [None, True], ids=["dense-default", "sparse"])
def test_at_rest_off_equilibrium_the_inertia_stiffness_makes_the_match(mbs, sparse):
    """Released at rest from an angle (v0 = 0), K = d/dq [g - tau] + d(M(q) a0)/dq: the second term, here by hand
    (inertia_stiffness_by_hand, checked against the central differences of the closed-form M(q) a0), is what
    makes linearize's K and frozen modes match; the reference without it misses by 30 % of ||K|| (3e6 times the
    tolerance) and its modes by 45 % (the faster mode's frequency 17.9 instead of 11.9 rad/s).
    """
    q0, v0 = np.array([0.3, -0.5]), np.zeros(2)
    double_pendulum(mbs, q0, v0, **PENDULUM)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="linearizes about the static equilibrium"):  # at rest: the advice
        lin = exumodal.linearize(mbs, sparse=sparse)
    M_ref, D_ref, K_ref, a0 = reference_linearization(q0, v0, PENDULUM)
    inertia = inertia_stiffness_by_hand(q0, a0, **PENDULUM)
    # the reference's own check: the hand derivative is that of the closed-form M(q) a0
    assert_allclose(central_differences(lambda q: mass_matrix(q, **PENDULUM) @ a0, q0), inertia, rtol=1e-8)
    assert_allclose(D_ref, np.diag([PENDULUM["kd"], PENDULUM["d2"]]), rtol=1e-8)  # at rest c(q, 0) = 0 and dc/dq' = 0
    tol_K = scales(M_ref, D_ref, K_ref)[2]
    K = dense(lin.K)
    assert_allclose(K, K_ref, rtol=0, atol=tol_K)
    without = K_ref - inertia
    assert np.abs(K - without).max() > 1e4 * tol_K  # the comparison fails without the term
    assert np.abs(K - without).max() > 0.2 * np.linalg.norm(K_ref)
    modes = np.sort_complex(exumodal.solve_modes(lin, solver="dense").eigenvalues)
    assert_allclose(modes, upper_half(companion_eigenvalues(M_ref, D_ref, K_ref)), rtol=1e-7)
    missing = upper_half(companion_eigenvalues(M_ref, D_ref, without))
    assert np.abs(modes - missing).max() > 0.2 * np.abs(modes).max()


@pytest.mark.parametrize("sparse", [None, True], ids=["dense-default", "sparse"])
def test_the_inertia_stiffness_counts_down_to_round_off_accelerations(mbs, sparse):
    """3e-8 rad off its equilibrium (found here from the closed-form statics, g(q) = tau(q)) the pendulum's
    accelerations are 2e-5 rad/s^2, 1e-6 of the model's acceleration scale ||K|| / ||M|| (24 1/s^2 times 1 rad): only
    round-off of that scale is negligible, so d(M a0)/dq (8e-9 of ||K||) is in K, which matches the reference to
    1e-9 of ||K|| (Exudyn's numerical Jacobians of the tree: 4e-11 seen)."""
    equilibrium = scipy.optimize.fsolve(lambda q: gravity_forces(q, **PENDULUM) - joint_torques(q, np.zeros(2), **PENDULUM), [0.2, 0.0], xtol=1e-14)
    q0, v0 = equilibrium + np.array([3e-8, -3e-8]), np.zeros(2)
    double_pendulum(mbs, q0, v0, **PENDULUM)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        lin = exumodal.linearize(mbs, sparse=sparse)
    M_ref, D_ref, K_ref, a0 = reference_linearization(q0, v0, PENDULUM)
    scale = np.linalg.norm(K_ref) / np.linalg.norm(M_ref)
    assert 1e-8 * scale < np.abs(a0).max() < 1e-5 * scale
    inertia = inertia_stiffness_by_hand(q0, a0, **PENDULUM)
    tolerance = 1e-9 * np.linalg.norm(K_ref)
    assert np.abs(inertia).max() > 5 * tolerance
    assert_allclose(dense(lin.K), K_ref, rtol=0, atol=tolerance)

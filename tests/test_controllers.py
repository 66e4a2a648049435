"""Controllers with states (PID, filters, actuator lag, MIMO state space) and relative sensing, in the eigenproblem and in transients.

Independent references: the roots of the closed loop's characteristic
polynomial, assembled from the plant's and the controller's transfer
functions by numpy's polynomial products (the issue's PI example: roots of
s^3 + 4.8 s^2 + 144 s + 50); python-control's ``feedback`` of a hand-built
plant and the controller; ``scipy.integrate.solve_ivp`` of the same linear
ODE written out by hand; the four-PD construction of a joint PD.
"""

import exudyn as exu
import numpy as np
import pytest
import scipy.integrate
from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, ObjectMass1D
from helpers import add_chain, chain_matrices, companion_eigenvalues, upper_half
from numpy.testing import assert_allclose

import exumodal
import two_link_arm as arm
from exumodal.models import one_dof

M_, K_, KP, KD, KI = 1.0, 100.0, 44.0, 4.8, 50.0
#: the issue's PI(D) example: roots of s^3 + 4.8 s^2 + 144 s + 50, to the 10 digits printed there
CUBIC_ROOTS = (-0.3510292287, -2.2244853856 + 11.7256106873j)


def closed_loop_roots(plant_numerator, plant_denominator, controller_numerator, controller_denominator):
    """Roots of den_P den_K + num_P num_K: the poles of the loop u = K (r - y), y = P u."""
    characteristic = np.polyadd(np.polymul(plant_denominator, controller_denominator), np.polymul(plant_numerator, controller_numerator))
    return np.roots(characteristic)


def one_mode_per_pair(roots):
    """Real roots and one of each conjugate pair (Im > 0), sorted like exumodal's modes are compared here."""
    roots = np.asarray(roots)
    return np.sort_complex(roots[roots.imag >= -1e-12 * np.abs(roots)])


def assert_modes(result, roots, rtol):
    expected = one_mode_per_pair(roots)
    assert len(result) == len(expected)
    assert_allclose(np.sort_complex(result.eigenvalues), expected, rtol=rtol)


def test_pi_d_example_against_the_cubic(mbs):
    """m = 1, k = 100, kp = 44, kd = 4.8, ki = 50: s^3 + 4.8 s^2 + 144 s + 50 (the issue's numbers), to 1e-10."""
    handles = one_dof.build(mbs, k=K_, force=10.0)
    exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, ki=KI, kd=KD)
    lin = exumodal.linearize(mbs, at="static")
    result = exumodal.solve_modes(lin)
    assert_modes(result, np.roots([1.0, 4.8, 144.0, 50.0]), rtol=1e-12)
    assert_allclose(np.sort_complex(result.eigenvalues), np.sort_complex(CUBIC_ROOTS), rtol=0, atol=1e-10)
    assert result.kinds == ("overdamped", "oscillatory")
    # the equilibrium: the integrator makes x = x_ref = 0 and carries the force, ki z = -F
    assert_allclose(lin.coordinates, [0.0, -10.0 / KI], atol=1e-12)
    assert lin.controller_states.tolist() == [False, True]


@pytest.mark.parametrize(
    "options, controller",
    [
        (dict(ki=KI, kd=KD, derivative_filter=0.02), ([KD + 0.02 * KP, KP + 0.02 * KI, KI], [0.02, 1.0, 0.0])),
        (dict(ki=KI, measurement_filter=0.01), ([KP, KI], [1.0, 0.0])),
        (dict(ki=KI, kd=KD, actuator_lag=0.005), ([KD, KP, KI], [1.0, 0.0])),
        (dict(kd=KD, measurement_filter=0.01, actuator_lag=0.005), ([KD, KP], [1.0])),
    ],
    ids=["filtered-derivative", "measurement-filter", "actuator-lag", "pd-filter-lag"],
)
def test_pid_options_against_their_transfer_functions(mbs, options, controller):
    """Plant 1 / (m s^2 + k); controller kp + ki / s + kd s / (1 + Tf s), times 1 / (1 + T s) for a measurement
    filter (in the loop) and 1 / (1 + tau s) for a lag: the closed loop's poles from the polynomials."""
    handles = one_dof.build(mbs, k=K_, force=10.0)
    exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, **options)
    numerator, denominator = controller
    for time_constant in (options.get("measurement_filter"), options.get("actuator_lag")):
        if time_constant:
            denominator = np.polymul(denominator, [time_constant, 1.0])
    roots = closed_loop_roots([1.0], [M_, 0.0, K_], numerator, denominator)
    assert_modes(exumodal.modal_analysis(mbs, at="static"), roots, rtol=1e-10)


# a MIMO controller: 3 states, sensing x1 and v2, pushing both masses of a two-mass chain
MASSES, SPRINGS, DAMPERS = (1.0, 0.5), (100.0, 50.0), (0.4, 0.2)
A_C = np.array([[-2.0, 1.0, 0.0], [0.0, -3.0, 1.0], [0.5, 0.0, -5.0]])
B_C = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, -1.0]])
C_C = np.array([[10.0, 0.0, 5.0], [0.0, 8.0, -4.0]])
D_C = np.array([[30.0, 1.0], [5.0, 2.0]])


def mimo(mbs, reference=None):
    markers = add_chain(mbs, MASSES, SPRINGS, DAMPERS)
    sensors = [markers[0], exumodal.Sensor(markers[1], rate=True)]
    return markers, exumodal.StateSpaceController(mbs, sensors=sensors, actuators=markers, A=A_C, B=B_C, C=C_C, D=D_C, reference=reference, name="mimo")


def plant_statespace(control):
    """The two-mass chain by hand as a python-control system (``control`` the module): states (x1, x2, v1, v2),
    forces on both masses, outputs x1 and v2."""
    M, D, K = chain_matrices(MASSES, SPRINGS, DAMPERS)
    M_inverse = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-M_inverse @ K, -M_inverse @ D]])
    B = np.vstack([np.zeros((2, 2)), M_inverse])
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return control.ss(A, B, C, np.zeros((2, 2)))


def test_mimo_controller_against_control_feedback(mbs, control):
    """Closed-loop modes of the Exudyn model = poles of control.feedback(plant, controller), to 1e-12."""
    mimo(mbs)
    result = exumodal.modal_analysis(mbs)  # no load: the initial state is the equilibrium
    poles = control.feedback(plant_statespace(control), control.ss(A_C, B_C, C_C, D_C), sign=-1).poles()
    assert_modes(result, poles, rtol=1e-12)  # 4 + 3 = 7 poles, none lost or spurious: it compares the counts too


def test_classical_analysis_removes_the_controller_states(mbs):
    """include_controllers=False: the chain alone, without the three state rows (no empty coordinates)."""
    mimo(mbs)
    lin = exumodal.linearize(mbs, include_controllers=False)
    assert lin.size == 2 and not lin.controller_states.any()
    M, D, K = chain_matrices(MASSES, SPRINGS, DAMPERS)
    assert_allclose(lin.K, K, rtol=1e-12)
    assert_allclose(lin.D, D, rtol=1e-12)
    assert_allclose(np.sort_complex(exumodal.solve_modes(lin).eigenvalues), upper_half(companion_eigenvalues(M, D, K)), rtol=1e-12)


def test_pi_d_transient_against_solve_ivp(mbs):
    """x_ref = 0.05 and F = 10 from rest: the integrator and the mass start moving at once (x'' = (F + kp x_ref) / m,
    z' = x_ref): Exudyn's run from exumodal's consistent start against the same ODE by solve_ivp (1e-6, step 5e-4)."""
    x_ref, force = 0.05, 10.0
    handles = one_dof.build(mbs, k=K_, force=force)
    pid = exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, ki=KI, kd=KD, reference=x_ref)
    history = exumodal.simulate(mbs, 3.0, step=5e-4)

    def rhs(t, state):
        x, v, z = state
        u = KP * (x_ref - x) + KD * (0.0 - v) + KI * z
        return [v, (force - K_ * x + u) / M_, x_ref - x]

    solution = scipy.integrate.solve_ivp(rhs, (0.0, 3.0), [0.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    columns = [0, int(mbs.systemData.GetNodeLTGODE2(pid.states)[0])]
    error = np.abs(history.coordinates[:, columns] - solution.sol(history.time)[[0, 2]].T).max(axis=0)
    assert np.all(error <= 1e-6)  # [m], [m s]
    expected = KP * (x_ref - history.coordinates[:, 0]) - KD * history.velocities[:, 0] + KI * history.coordinates[:, columns[1]]
    assert_allclose(history.controller_forces[:, 0], expected, rtol=1e-12, atol=1e-12)
    assert_allclose(history.controller_references[:, 0], x_ref)


def test_mimo_transient_against_solve_ivp(mbs):
    """References r = (0.01, 0.02) from rest: the chain and the controller states against solve_ivp of the hand-built loop."""
    r = np.array([0.01, 0.02])
    markers, controller = mimo(mbs, reference=r)
    history = exumodal.simulate(mbs, 2.0, step=5e-4)
    M, D, K = chain_matrices(MASSES, SPRINGS, DAMPERS)
    M_inverse = np.linalg.inv(M)

    def rhs(t, state):
        q, v, x = state[:2], state[2:4], state[4:]
        e = r - np.array([q[0], v[1]])
        u = C_C @ x + D_C @ e
        return np.concatenate([v, M_inverse @ (u - D @ v - K @ q), A_C @ x + B_C @ e])

    solution = scipy.integrate.solve_ivp(rhs, (0.0, 2.0), np.zeros(7), method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    exact = solution.sol(history.time).T
    states = controller.columns(mbs)[-3:]
    for columns, exact_columns in (([0, 1], slice(0, 2)), (states, slice(4, 7))):
        assert np.abs(history.coordinates[:, columns] - exact[:, exact_columns]).max() <= 1e-6
    assert history.controller_names == ("mimo/u0", "mimo/u1") and history.signal_names == ("mimo/y0", "mimo/y1")
    assert_allclose(history.controller_signals, np.column_stack([history.coordinates[:, 0], history.velocities[:, 1]]), rtol=0, atol=0)


def joint_pd_arm(mbs, relative):
    """The two-link arm with a PD on link 1's angle and a joint PD on link 2 relative to link 1: one controller on
    the angle pair, or the same torque from four single-coordinate PDs (+/- kp on each of phi1, phi2)."""
    angles = arm.build(mbs, **arm.ARM, absolute_pd=False)
    (kp1, kp2), (kd1, kd2) = arm.ARM["kp"], arm.ARM["kd"]
    exumodal.PDController(mbs, sensor=angles[0], kp=kp1, kd=kd1)
    if relative:
        exumodal.PDController(mbs, sensor=(angles[1], angles[0]), kp=kp2, kd=kd2, reference=0.3)
    else:
        for sensor, actuator, sign in ((1, 1, 1.0), (0, 1, -1.0), (1, 0, -1.0), (0, 0, 1.0)):
            reference = 0.3 if sensor == 1 else 0.0
            exumodal.PDController(mbs, sensor=angles[sensor], actuator=angles[actuator], kp=sign * kp2, kd=sign * kd2, reference=reference)


def test_joint_pd_equals_four_pds():
    """One PD on (phi2, phi1) with x_ref = 0.3: the same static equilibrium, matrices, modes and transient as four PDs."""
    results = []
    for relative in (True, False):
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        joint_pd_arm(mbs, relative)
        lin = exumodal.linearize(mbs, at="static")
        history = exumodal.simulate(mbs, 1.0, step=5e-4)
        results.append((lin, exumodal.solve_modes(lin), history))
    (lin, modes, history), (lin4, modes4, history4) = results
    assert_allclose(lin.coordinates, lin4.coordinates, rtol=1e-10, atol=1e-12)
    assert lin.coordinates[5] - lin.coordinates[2] != 0.0
    for name in ("M", "D", "K"):
        assert_allclose(getattr(lin, name), getattr(lin4, name), rtol=1e-9, atol=1e-9 * np.abs(getattr(lin4, name)).max())
    assert_allclose(modes.eigenvalues, modes4.eigenvalues, rtol=1e-9)
    assert_allclose(history.coordinates, history4.coordinates, rtol=0, atol=1e-12)
    angle = history.coordinates[:, 5] - history.coordinates[:, 2]
    assert_allclose(history.controller_signals[:, 1], angle, rtol=0, atol=1e-15)
    assert history.signal_names == ("pd0", "pd1")


def test_saturation_in_transients_only(mbs):
    """A limit below the force the step needs: the transient saturates (and says so), the applied force never exceeds
    it, and the linearization is the unsaturated PID's."""
    handles = one_dof.build(mbs, k=K_, force=30.0)  # at x_ref = 0.3 the spring carries F: u = 0 at the equilibrium
    exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, ki=KI, kd=KD, reference=0.3, saturation=8.0)
    with pytest.warns(exumodal.SaturationWarning, match=r"controller 'pid0' saturated during \d+ of 4001 steps .* unsaturated slope"):
        history = exumodal.simulate(mbs, 2.0, step=5e-4)
    assert np.abs(history.controller_forces).max() == pytest.approx(8.0, rel=1e-12)
    assert_modes(exumodal.modal_analysis(mbs, at="static"), np.roots([1.0, 4.8, 144.0, 50.0]), rtol=1e-12)
    with pytest.warns(exumodal.NonEquilibriumWarning), pytest.warns(exumodal.SaturationWarning, match="controller 'pid0' saturates at the operating point"):
        lin = exumodal.linearize(mbs, at=([0.0, 0.0], [0.0, 0.0]))  # at rest away from x_ref: kp x_ref = 13.2 > 8
    assert_modes(exumodal.solve_modes(lin), np.roots([1.0, 4.8, 144.0, 50.0]), rtol=1e-12)


def test_saturation_that_is_not_reached_changes_nothing():
    """A limit above every force of the run: the same run as without it, and no warning."""
    runs = []
    for saturation in (None, 1e3):
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        handles = one_dof.build(mbs, k=K_, force=10.0)
        exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, ki=KI, kd=KD, saturation=saturation)
        runs.append(exumodal.simulate(mbs, 1.0, step=5e-4))
    assert_allclose(runs[1].coordinates, runs[0].coordinates, rtol=0, atol=1e-14)


def massless_state_node(mbs):
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
    return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(sensors=[0], D=[[1.0]], A=[[1.0, 0.0]]), exumodal.ParameterError, r"A must have shape \(1, 1\), got \(1, 2\)"),
        (dict(sensors=[0], D=[[1.0]], A=[[-1.0]], B=[[1.0]]), exumodal.ParameterError, r"C is required \(shape \(1, 1\)\)"),
        (dict(sensors=[0], D=[[1.0, 2.0]]), exumodal.ParameterError, r"D must have shape \(1, 1\), got \(1, 2\)"),
        (dict(sensors=[0], D=[[np.nan]]), exumodal.ParameterError, r"D must be finite"),
        (dict(sensors=0, D=[[1.0]]), exumodal.InputTypeError, "sensors must be a list of signals"),
        (dict(sensors=[0], actuators=[exumodal.Sensor(0)], D=[[1.0]]), exumodal.InputTypeError, "actuators\\[0\\] must be .* an Actuator, got a Sensor"),
        (dict(sensors=[exumodal.Sensor((0, 0, 0))], D=[[1.0]]), exumodal.ParameterError, r"sensors\[0\] has 3 markers: give their weights"),
        (dict(sensors=[0], D=[[1.0]], reference=[1.0, 2.0]), exumodal.ParameterError, r"reference must have one value per signal \(1\)"),
        (dict(sensors=[0], D=[[1.0]], saturation=-1.0), exumodal.ParameterError, r"saturation\[0\] must be > 0"),
    ],
    ids=["A-not-square", "C-missing", "D-shape", "D-nan", "sensors-not-a-list", "sensor-as-actuator", "weights-missing", "reference-count", "negative-saturation"],
)
def test_bad_state_space_input(mbs, kwargs, error, match):
    massless_state_node(mbs)
    with pytest.raises(error, match=f"StateSpaceController: {match}"):
        exumodal.StateSpaceController(mbs, **kwargs)


def test_bad_pid_input(mbs):
    marker = massless_state_node(mbs)
    with pytest.raises(exumodal.ParameterError, match="PIDController: derivative_filter must be >= 0, got -1.0"):
        exumodal.PIDController(mbs, sensor=marker, kp=1.0, kd=1.0, derivative_filter=-1.0)
    with pytest.raises(exumodal.ParameterError, match="PIDController: the sensor must sense coordinates, not velocities"):
        exumodal.PIDController(mbs, sensor=exumodal.Sensor(marker, rate=True), kp=1.0)


def test_a_sensed_coordinate_is_the_displacement_from_the_reference_coordinates(mbs):
    """README, the tour: a Node1D at referenceCoordinates=[0.5] held by a PD with reference=0.5 settles at position 1.0
    (displacement 0.5): the sensed coordinate and its reference are displacements, as Exudyn stores the coordinate."""
    node = mbs.AddNode(Node1D(referenceCoordinates=[0.5]))
    mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
    exumodal.PDController(mbs, sensor=mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0)), kp=100.0, kd=20.0, reference=0.5)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, at="static")
    assert_allclose(mbs.GetNode(node)["referenceCoordinates"][0] + lin.coordinates[0], 1.0, rtol=1e-12)

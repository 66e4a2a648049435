"""Bodies that move (issue 20): spinning rotors in the frame rotor engineers read, connectors on moving rotations,
tops, and states that are no equilibrium or violate their joints.

Rotor references (tests/rigid_bodies.py): the textbook rigid rotor in inertial coordinates (Genta, Dynamics of
Rotating Systems, ch. 4; :func:`rigid_bodies.rotor_model`), M q'' + (D + G) q' + K q = 0 with the gyroscopic
G = I_p Omega, eigenvalues by numpy; undamped and isotropic, its closed form: cylindrical omega = sqrt(2 k / m)
(twice), conical I_t w^2 -+ I_p Omega w - 2 k a^2 = 0 (forward root of "-", backward of "+"), axial
sqrt(2 k_axial / m). Log decrements delta = -2 pi Re lambda / Im lambda of those eigenvalues.

Reference for K: central differences of Exudyn's own forces f(q, q') (``ComputeODE2RHS`` of an Exudyn solver
set up here), K = -df/dq at a moving state, against the linearization's K = -df/dq of each backend. A
connector's damping force c v_marker(q, q') changes with the rotation parameters through the marker
velocity: at rest that derivative is zero, at speed it is c Omega s (Exudyn's analytic ``JacobianODE2``
leaves it out on Euler-parameter and Rxyz nodes).
"""

import warnings

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (
    MarkerBodyPosition,
    MarkerBodyRigid,
    MarkerNodeCoordinate,
    ObjectConnectorCartesianSpringDamper,
    ObjectConnectorRigidBodySpringDamper,
    ObjectConnectorSpringDamper,
)
from exudyn.rigidBodyUtilities import (
    AngularVelocity2EulerParameters_t,
    AngularVelocity2RotXYZ_t,
    InertiaCylinder,
    RigidBodyInertia,
    RotationMatrix2EulerParameters,
    RotationMatrix2RotXYZ,
)
import scipy.linalg
from numpy.testing import assert_allclose

import exumodal
from exumodal.linearize import OperatingPoint
from exumodal.linearize.dense import DenseBackend
from exumodal.linearize.model import ExudynModel
from exumodal.linearize.sparse import SparseBackend
from rigid_bodies import GRAVITY, NODE_TYPES, ROTOR, TURNS, initial_rates, rotor_model, spinning_rotor, turned_inertia, upper_eigenvalues


def _connector(kind, body_marker, ground_marker):
    """A spring-damper of ``kind`` between two markers (position markers; rigid ones for the rigid-body connector)."""
    if kind == "cartesian":
        return ObjectConnectorCartesianSpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=[2e4, 3e4, 1e4], damping=[20.0, 30.0, 15.0])
    if kind == "spring-damper":
        return ObjectConnectorSpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=2e4, damping=25.0, referenceLength=0.2)
    stiffness = np.diag([2e4, 3e4, 1e4, 400.0, 500.0, 300.0])
    return ObjectConnectorRigidBodySpringDamper(markerNumbers=[body_marker, ground_marker], stiffness=stiffness.tolist(), damping=(1e-3 * stiffness).tolist())


def moving_body(mbs, node_type, kind):
    """A body turned by TURNS['skew'], moving at 0.3 m/s and spinning at (40, -25, 60) rad/s in its body frame, on two
    connectors of ``kind`` from points off its node to ground (the rotation rates set at the initial rotation)."""
    turn = TURNS["skew"]
    inertia = RigidBodyInertia(mass=2.0, inertiaTensor=np.diag([0.05, 0.08, 0.11]), com=np.zeros(3))
    body = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.1, 0.2, -0.1], referenceRotationMatrix=turn, nodeType=node_type, show=False)
    node = mbs.GetObject(body)["nodeNumber"]
    omega = np.array([40.0, -25.0, 60.0])
    if node_type == exu.NodeType.RotationEulerParameters:
        rates = AngularVelocity2EulerParameters_t(turn @ omega, RotationMatrix2EulerParameters(turn))  # takes the global omega
    elif node_type == exu.NodeType.RotationRxyz:
        rates = AngularVelocity2RotXYZ_t(turn @ omega, RotationMatrix2RotXYZ(turn))
    else:
        rates = omega  # the Lie-group node's velocities are the body-frame angular velocity
    mbs.SetNodeParameter(node, "initialVelocities", [0.3, -0.1, 0.2] + list(rates))
    ground = mbs.CreateGround(show=False)
    marker = MarkerBodyRigid if kind == "rigid-body" else MarkerBodyPosition
    for local in ([0.3, 0.1, 0.0], [-0.1, 0.25, 0.2]):
        on_body = mbs.AddMarker(marker(bodyNumber=body, localPosition=local))
        on_ground = mbs.AddMarker(marker(bodyNumber=ground, localPosition=list(np.array([0.1, 0.2, -0.1]) + turn @ local + 0.05)))
        mbs.AddObject(_connector(kind, on_body, on_ground))
    mbs.Assemble()


def exudyn_stiffness(mbs, coordinates, velocities, relative_step=1e-6):
    """-df/dq by central differences of the forces an Exudyn solver computes (ComputeODE2RHS), velocities held."""
    settings = exu.SimulationSettings()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, settings)
    data = mbs.systemData

    def forces(q):
        data.SetODE2Coordinates(list(q), exu.ConfigurationType.Current)
        data.SetODE2Coordinates_t(list(velocities), exu.ConfigurationType.Current)
        solver.ComputeODE2RHS(mbs)
        return np.array(solver.GetSystemResidual())[: len(q)]

    K = np.zeros((len(coordinates), len(coordinates)))
    for j in range(len(coordinates)):
        step = relative_step * max(1.0, abs(coordinates[j]))
        plus, minus = coordinates.copy(), coordinates.copy()
        plus[j] += step
        minus[j] -= step
        K[:, j] = -(forces(plus) - forces(minus)) / (2 * step)
    solver.FinalizeSolver(mbs, settings)
    return K


@pytest.mark.parametrize("kind", ["cartesian", "spring-damper", "rigid-body"])
@pytest.mark.parametrize("node_type", [NODE_TYPES["euler-parameters"], NODE_TYPES["rxyz"]], ids=["euler-parameters", "rxyz"])
@pytest.mark.parametrize("backend", [DenseBackend, SparseBackend], ids=["dense", "sparse"])
def test_the_stiffness_of_connectors_on_a_moving_body_is_that_of_exudyns_forces(mbs, node_type, kind, backend):
    """K = -df/dq at a moving state, per connector type and rotation parameterization, both backends: to 1e-7 of
    ||K|| (the reference's own central differences: 1e-9). Without the velocity-dependent part the rotation columns
    are off by c |omega| s, about 1e-2 of ||K|| here."""
    moving_body(mbs, node_type, kind)
    data = mbs.systemData
    coordinates = np.array(data.GetODE2Coordinates(exu.ConfigurationType.Initial))
    velocities = np.array(data.GetODE2Coordinates_t(exu.ConfigurationType.Initial))
    expected = exudyn_stiffness(mbs, coordinates, velocities)
    model = ExudynModel(mbs)
    K = backend(model).jacobians(OperatingPoint(coordinates, velocities)).K
    K = K.toarray() if hasattr(K, "toarray") else K
    scale = np.linalg.norm(expected)
    assert_allclose(K, expected, rtol=0, atol=1e-7 * scale)
    # the damping's velocity-dependent part is there to be seen: zero velocities change K by more than the tolerance
    at_rest = exudyn_stiffness(mbs, coordinates, np.zeros_like(velocities))
    assert np.abs(at_rest - expected).max() > 1e-4 * scale


# --- a state that violates its constraints ---------------------------------------------------------------------


def test_a_pendulum_placed_off_its_joint_is_refused(mbs):
    """The issue's case: a bob 0.29 m off its DistanceConstraint. Linearizing it (either route) would project the
    equations onto a manifold the state is not on; the error names the constraint and its residual. At rest on the
    constraint, and at a transient's states, it linearizes."""
    from exudyn.itemInterface import MarkerNodePosition, NodePoint, ObjectConnectorDistance, ObjectMassPoint

    ground = mbs.CreateGround(show=False)
    node = mbs.AddNode(NodePoint(referenceCoordinates=[1.0, 0.0, 0.0], initialCoordinates=[0.0, 0.29, 0.0]))
    mbs.AddObject(ObjectMassPoint(mass=2.0, nodeNumber=node))
    bob = mbs.AddMarker(MarkerNodePosition(nodeNumber=node))
    pivot = mbs.AddMarker(exu.itemInterface.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(ObjectConnectorDistance(markerNumbers=[pivot, bob], distance=1.0, name="rod"))
    mbs.Assemble()
    residual = np.hypot(1.0, 0.29) - 1.0  # the rod's length error
    for independent in (None, ["node0/q1"]):
        with pytest.raises(exumodal.ModelError, match=rf"violates constraint object 2 \(rod\) by {residual:.3g}.*at='static'"):
            exumodal.linearize(mbs, at="initial", independent=independent)
    # on the constraint, swinging: accepted
    angle = 0.3
    mbs.SetNodeParameter(node, "initialCoordinates", [np.cos(angle) - 1.0, np.sin(angle), 0.0])
    mbs.SetNodeParameter(node, "initialVelocities", [-np.sin(angle) * 0.5, np.cos(angle) * 0.5, 0.0])
    mbs.Assemble()
    with pytest.warns(exumodal.NonEquilibriumWarning):
        exumodal.linearize(mbs, at="initial")


# --- rigid rotors -------------------------------------------------------------------------------------------------

ROTOR_DAMPING = 2e3
SPINS = pytest.mark.parametrize("spin", [100.0, 300.0, 1000.0])
STORED = pytest.mark.parametrize("stored", ["reference", "initial"])
ALL_NODES = pytest.mark.parametrize("node_type", list(NODE_TYPES.values()), ids=list(NODE_TYPES))


def _elastic(result):
    """The modes but the free torsion's double zero, ordered by Im lambda (with Re lambda for ties)."""
    moving = np.array([value for value, kind in zip(result.eigenvalues, result.kinds) if kind != "rigid"])
    whirl = [w for w, kind in zip(result.whirl, result.kinds) if kind != "rigid"]
    order = np.lexsort((moving.real, moving.imag))
    return moving[order], [whirl[i] for i in order]


def _ordered(values):
    values = np.asarray(values)
    return values[np.lexsort((values.real, values.imag))]


def reference_whirl(M, D, K, values):
    """The whirl of each eigenvalue of the inertial rotor model from its own eigenvectors: the sense of the orbital
    angular momentum m Im(x_a conj x_b) + I_t Im(theta_a conj theta_b) (the axis moves by theta x e = (theta_b, -theta_a))."""
    senses = []
    for value in values:
        _, _, vh = np.linalg.svd(value**2 * M + value * D + K)
        x = vh[-1].conj()
        h = M[0, 0] * np.imag(x[0] * np.conj(x[1])) + M[2, 2] * np.imag(x[2] * np.conj(x[3]))
        senses.append("" if abs(h) < 1e-8 * np.vdot(x, np.diag(M) * x).real else ("forward" if h > 0 else "backward"))
    return senses


@ALL_NODES
@STORED
@SPINS
def test_a_spinning_rotor_on_damped_bearings_is_its_inertial_gyroscopic_model(mbs, node_type, stored, spin):
    """The rotor spinning about x (turned body frame, rotation in the reference or the initial coordinates):
    eigenvalues to 1e-8 of the largest (the tilt modes as an Exudyn transient gives them: before issue 20 the
    Euler-parameter and Rxyz rotors came out with Re lambda off by 25 %, and in body-frame frequencies), stable,
    the tilt modes' whirl as the inertial model's eigenvectors say, log decrements from the reference's lambda."""
    _, mass, transverse, polar = spinning_rotor(mbs, node_type=node_type, axis=0, spin=spin, damping=ROTOR_DAMPING, turn=TURNS["skew"], stored=stored)
    with pytest.warns(exumodal.NonEquilibriumWarning):  # spinning: its rotation coordinates change
        result = exumodal.modal_analysis(mbs)
    M, D, K = rotor_model(mass, transverse, polar, bearings=(ROTOR["k"], ROTOR["k"], ROTOR_DAMPING, ROTOR_DAMPING), spin=spin)
    lateral = upper_eigenvalues(M, D, K)
    expected = _ordered(np.concatenate([lateral, np.roots([mass, 2 * ROTOR_DAMPING, 2 * ROTOR["k_axial"]])[:1]]))
    assert result.kinds.count("rigid") == 2 and result.is_stable
    moving, whirl = _elastic(result)
    assert_allclose(moving, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    assert_allclose(-2 * np.pi * expected.real / expected.imag, result.log_decrements[[kind != "rigid" for kind in result.kinds]][np.lexsort((moving.real, moving.imag))], rtol=1e-6)
    tilts = [value for value in lateral if not np.isclose(value.imag, np.sqrt(2 * ROTOR["k"] / mass), rtol=0.05)]
    assert len(tilts) == 2
    for value, sense in zip(tilts, reference_whirl(M, D, K, tilts)):
        assert sense in ("forward", "backward")
        assert whirl[int(np.argmin(np.abs(moving - value)))] == sense
    assert {whirl[int(np.argmin(np.abs(moving - value)))] for value in tilts} == {"forward", "backward"}


@ALL_NODES
@pytest.mark.parametrize("axis", [0, 1, 2], ids=list("xyz"))
def test_an_undamped_rotor_against_the_closed_form(mbs, node_type, axis):
    """Undamped, isotropic: cylindrical sqrt(2k/m) twice (one forward, one backward circular whirl), conical roots of
    I_t w^2 -+ I_p Omega w - 2 k a^2 = 0 with their whirl (the forward one rises with the spin), axial sqrt(2 k_axial / m);
    all undamped."""
    spin = 600.0
    _, mass, transverse, polar = spinning_rotor(mbs, node_type=node_type, axis=axis, spin=spin)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs)
    a, k = ROTOR["offset"], ROTOR["k"]
    forward = max(np.roots([transverse, -polar * spin, -2 * k * a**2]).real)
    backward = max(np.roots([transverse, polar * spin, -2 * k * a**2]).real)
    cylindrical, axial = np.sqrt(2 * k / mass), np.sqrt(2 * ROTOR["k_axial"] / mass)
    moving, whirl = _elastic(result)
    assert_allclose(moving.imag, np.sort([axial, cylindrical, cylindrical, backward, forward]), rtol=1e-9)
    assert_allclose(moving.real, 0.0, atol=1e-9 * forward)
    assert whirl[np.argmin(np.abs(moving.imag - forward))] == "forward"
    assert whirl[np.argmin(np.abs(moving.imag - backward))] == "backward"
    # the repeated cylindrical pair: its shapes chosen as the forward and the backward circular whirl
    assert sorted(w for w, value in zip(whirl, moving) if np.isclose(value.imag, cylindrical, rtol=1e-9)) == ["backward", "forward"]
    assert result.is_stable


@ALL_NODES
def test_the_body_frame_gives_the_frequencies_seen_from_the_rotor(mbs, node_type):
    """rotation_frame='body': the same rotor in increments of its spinning body frame, whose equations are the inertial
    ones turned by R(Omega t) (isotropic bearings: constant): q = R q_b, R' = Omega R J, so
    M q_b'' + (D + G + 2 Omega M J) q_b' + (K + Omega^2 M J^2 + Omega (D + G) J) q_b = 0: the inertial eigenvalues
    shifted by -+ i Omega. No whirl is read in the spinning frame."""
    spin = 300.0
    node, mass, transverse, polar = spinning_rotor(mbs, node_type=node_type, axis=2, spin=spin, damping=ROTOR_DAMPING)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        lin = exumodal.linearize(mbs, rotation_frame="body")
    assert lin.rotation_frames == {int(node): "body"}
    assert_allclose(lin.spins[int(node)], [0.0, 0.0, spin], atol=1e-12 * spin)
    result = exumodal.solve_modes(lin)
    M, D, K = rotor_model(mass, transverse, polar, bearings=(ROTOR["k"], ROTOR["k"], ROTOR_DAMPING, ROTOR_DAMPING), spin=spin)
    quarter = np.array([[0.0, -1.0], [1.0, 0.0]])
    J = scipy.linalg.block_diag(quarter, quarter)
    body = upper_eigenvalues(M, D + 2 * spin * M @ J, K + spin**2 * M @ J @ J + spin * D @ J)
    expected = _ordered(np.concatenate([body, np.roots([mass, 2 * ROTOR_DAMPING, 2 * ROTOR["k_axial"]])[:1]]))
    moving, whirl = _elastic(result)
    assert_allclose(moving, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    assert not any(whirl)


def test_log_decrement_conventions():
    """-2 pi Re lambda / |Im lambda|: 2 pi zeta / sqrt(1 - zeta^2) for a damped pair; a real eigenvalue has no period:
    +inf decaying, -inf growing, 0 at lambda = 0, NaN for NaN."""
    from exumodal.results import log_decrement

    zeta, omega = 0.05, 30.0
    damped = omega * (-zeta + 1j * np.sqrt(1 - zeta**2))
    assert_allclose(log_decrement([damped, damped.conjugate()]), 2 * np.pi * zeta / np.sqrt(1 - zeta**2), rtol=1e-14)
    assert_allclose(log_decrement([0.5 + 2j]), -np.pi / 2, rtol=1e-14)
    assert np.array_equal(log_decrement([-3.0, 2.0, 0.0, np.nan]), [np.inf, -np.inf, 0.0, np.nan], equal_nan=True)


def test_rotation_frames_are_checked(mbs):
    mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=1.0, inertiaTensor=np.eye(3), com=np.zeros(3)), referencePosition=[0.0, 0.0, 0.0], show=False)
    with pytest.raises(exumodal.ParameterError, match=r"rotation_frame must be one of \(None, 'spatial', 'body'\), got 'inertial'"):
        exumodal.linearize(mbs, rotation_frame="inertial")
    with pytest.raises(exumodal.ParameterError, match=r"find_operating_point: rotation_frame must be one of .*, got \['body'\]"):
        exumodal.find_operating_point(mbs, at="steady", rotation_frame=["body"])
    with pytest.raises(exumodal.ParameterError, match=r"rotation_frames\[3\] must be 'spatial' or 'body', got 'world'"):
        exumodal.LinearizedSystem(M=np.eye(1), D=np.zeros((1, 1)), K=np.eye(1), rotation_frames={3: "world"})



def _anisotropic_rotor(mbs, node_type, spin, controlled=True):
    """The rotor spinning about x on bearings stiffer and more damped along y than z, and (``controlled``) a PD
    controller acting along y only on its centre (an active magnetic bearing on one axis): time-invariant in space,
    periodic in the body frame. Returns the node, the inertial model's M, D, K (lateral axes y, z) and the axial mode's
    eigenvalue."""
    k_y, k_z, c_y, c_z, kp, kd = 1.0e7, 6.0e6, 2.0e3, 1.0e3, 4.0e6, 1.5e3
    stiffness = [ROTOR["k_axial"], k_y, k_z]
    node, mass, transverse, polar = spinning_rotor(
        mbs, node_type=node_type, axis=0, spin=spin, stiffness=stiffness, damping=[ROTOR_DAMPING, c_y, c_z], turn=TURNS["tilted"]
    )
    extra_stiffness, extra_damping = np.zeros((4, 4)), np.zeros((4, 4))
    if controlled:
        sensor = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=1))
        exumodal.PDController(mbs, sensor=sensor, kp=kp, kd=kd, name="amb_y")
        extra_stiffness[0, 0], extra_damping[0, 0] = kp, kd
    model = rotor_model(mass, transverse, polar, bearings=(k_y, k_z, c_y, c_z), spin=spin, extra_stiffness=extra_stiffness, extra_damping=extra_damping)
    axial = np.roots([mass, 2 * ROTOR_DAMPING, 2 * ROTOR["k_axial"]])
    return node, model, axial[axial.imag > 0][0]


@ALL_NODES
@pytest.mark.parametrize("controlled", [False, True], ids=["anisotropic", "one-axis-PD"])
def test_a_rotor_on_anisotropic_bearings_is_time_invariant_in_space(mbs, node_type, controlled):
    """Anisotropic bearings, and a PD bearing on one axis: in spatial increments the inertial model's eigenvalues (to
    1e-8) and stability. In the body frame these equations are periodic (before issue 20: 'unstable', Re lambda
    +7.87 where the truth is -0.002)."""
    spin = 300.0
    _, (M, D, K), axial = _anisotropic_rotor(mbs, node_type, spin, controlled)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs)
    expected = upper_eigenvalues(M, D, K)
    moving, _ = _elastic(result)
    assert np.abs(moving - axial).min() <= 1e-8 * abs(axial)
    lateral = moving[np.abs(moving - axial) > 1e-8 * abs(axial)]
    assert_allclose(_ordered(lateral), _ordered(expected), rtol=0, atol=1e-8 * np.abs(expected).max())
    assert result.is_stable and all(expected.real < 0)


def test_the_transient_of_the_one_axis_pd_rotor_has_the_predicted_poles(mbs):
    """The Euler-parameter rotor with its one-axis PD bearing, released with a small lateral velocity and tilt rate:
    the poles the matrix pencil identifies from the centre's lateral displacement and the axis direction's
    (R(p) e, spin-independent) are the modal analysis's, to 1e-4 (the integrator's period error (omega h)^2 / 12:
    4e-6 at h = 1e-5 s)."""
    from exudyn.rigidBodyUtilities import EulerParameters2RotationMatrix

    from exumodal.identify import identify_modes

    spin, node_type = 300.0, NODE_TYPES["euler-parameters"]
    node, (M, D, K), axial = _anisotropic_rotor(mbs, node_type, spin)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs)
    predicted = [value for value in result.eigenvalues if value.imag > 0 and abs(value - axial) > 1e-6 * abs(axial)]  # the lateral ones
    assert len(predicted) == 4
    turn = TURNS["tilted"]
    rates = initial_rates(node_type, np.array([spin, 0.3, -0.2]), turn)
    mbs.SetNodeParameter(node, "initialVelocities", [0.0, 1e-3, -2e-3] + list(rates))
    mbs.Assemble()
    history = exumodal.simulate(mbs, 0.1, step=1e-5)
    translation = history.coordinates[:, [history.column(f"node{node}/q{i}") for i in (1, 2)]]
    columns = [history.column(f"node{node}/q{i}") for i in range(3, 7)]
    reference = np.array(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Reference))[columns]
    axis = np.array([EulerParameters2RotationMatrix(reference + p) @ (turn.T @ [1.0, 0.0, 0.0]) for p in history.coordinates[:, columns]])
    signals = np.hstack([translation, ROTOR["offset"] * axis[:, 1:]])
    identified = identify_modes(history.time, signals, order=8)
    found = identified.eigenvalues[identified.eigenvalues.imag > 0]
    assert_allclose(_ordered(found), _ordered(predicted), rtol=1e-4)
    assert_allclose(_ordered(predicted), _ordered(upper_eigenvalues(M, D, K)), rtol=1e-8)


# --- a sleeping top ---------------------------------------------------------------------------------------------

TOP = dict(density=7800.0, radius=0.05, thickness=0.02, height=0.1)


def sleeping_top(mbs, node_type, spin, turn=TURNS["skew"]):
    """A disk (radius 0.05 m, 0.02 m thick, steel) at height 0.1 m above a spherical joint at the origin, spinning
    upright about the vertical z at ``spin`` under gravity -z; its body frame turned by ``turn``, the node at the
    centre of mass. Returns the inertial model of small tilts: M = I_1 (about the pivot), G = I_3 Omega, K = -m g l."""
    disk = InertiaCylinder(density=TOP["density"], length=TOP["thickness"], outerRadius=TOP["radius"], axis=2)
    body = mbs.CreateRigidBody(
        inertia=turned_inertia(disk, turn), referencePosition=[0.0, 0.0, TOP["height"]], referenceRotationMatrix=turn,
        gravity=[0.0, 0.0, -GRAVITY], nodeType=node_type, show=False,
    )
    node = mbs.GetObject(body)["nodeNumber"]
    mbs.SetNodeParameter(node, "initialVelocities", [0.0, 0.0, 0.0] + list(initial_rates(node_type, [0.0, 0.0, spin], turn)))
    ground = mbs.CreateGround(show=False)
    mbs.CreateSphericalJoint(itemNumbers=[ground, body], position=[0.0, 0.0, 0.0], show=False)
    moments, mass, height = disk.Inertia(), disk.Mass(), TOP["height"]
    pivot, polar = moments[0, 0] + mass * height**2, moments[2, 2]
    M = np.diag([pivot, pivot])
    G = np.array([[0.0, polar * spin], [-polar * spin, 0.0]])
    return M, G, -mass * GRAVITY * height * np.eye(2)


def critical_spin():
    """I_3 Omega_c = 2 sqrt(I_1 m g l): the slowest spin at which the top sleeps."""
    disk = InertiaCylinder(density=TOP["density"], length=TOP["thickness"], outerRadius=TOP["radius"], axis=2)
    moments, mass, height = disk.Inertia(), disk.Mass(), TOP["height"]
    return 2.0 * np.sqrt((moments[0, 0] + mass * height**2) * mass * GRAVITY * height) / moments[2, 2]


@ALL_NODES
@pytest.mark.parametrize("frame", [None, "body"], ids=["default", "body"])
@pytest.mark.parametrize("spin", [50.0, 300.0, 1000.0])
def test_a_sleeping_top_is_stable_above_its_critical_spin(mbs, node_type, frame, spin):
    """Above Omega_c (164 rad/s) the tilts are undamped nutation and precession, I_1 s^2 -+ i I_3 Omega s - m g l = 0,
    both forward; below it one grows. A conservative system is never called unstable (before issue 20 the Rxyz top in
    body-frame increments came out with Re lambda +1.04e-5 against an error bound of 6.4e-6 at Omega = 400)."""
    assert_allclose(critical_spin(), 163.606, rtol=1e-5)
    M, G, K = sleeping_top(mbs, node_type, spin)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs, rotation_frame=frame)
    moving = result.eigenvalues[[kind != "rigid" for kind in result.kinds]]
    expected = upper_eigenvalues(M, G, K)
    if spin > critical_spin():
        assert result.is_stable
        assert len(moving) == 2
        if frame is None:  # in space: the inertial frequencies and their whirl
            assert_allclose(_ordered(moving), _ordered(expected), rtol=0, atol=1e-8 * np.abs(expected).max())
            assert [sense for sense, kind in zip(result.whirl, result.kinds) if kind != "rigid"] == ["forward", "forward"]
        else:  # seen from the spinning body: the same growth rates (none)
            assert_allclose(moving.real, 0.0, atol=1e-8 * np.abs(expected).max())
    else:
        assert not result.is_stable
        assert "unstable" in result.kinds
        assert_allclose(max(moving.real), max(expected.real), rtol=1e-8)


# --- at rest, steady, or as given -------------------------------------------------------------------------------


def _rotor_under_gravity(mbs, node_type=NODE_TYPES["euler-parameters"], spin=300.0):
    node, mass, transverse, polar = spinning_rotor(mbs, node_type=node_type, axis=0, spin=spin, damping=ROTOR_DAMPING, turn=TURNS["skew"])
    marker = mbs.AddMarker(exu.itemInterface.MarkerBodyMass(bodyNumber=0))
    mbs.AddLoad(exu.itemInterface.LoadMassProportional(markerNumber=marker, loadVector=[0.0, -GRAVITY, 0.0]))
    mbs.Assemble()
    return node, mass, transverse, polar


def test_at_static_on_a_spinning_rotor_names_the_velocities_it_drops(mbs):
    """A spinning rotor linearized at='static' is linearized at rest: said, with the largest velocity left out."""
    node, *_ = _rotor_under_gravity(mbs)
    velocities = np.array(mbs.GetNode(node)["initialVelocities"])
    largest = int(np.argmax(np.abs(velocities)))
    with pytest.warns(exumodal.DroppedVelocitiesWarning, match=rf"left out \(the largest: {velocities[largest]:.6g} of node{node}/q{largest} .*at='steady' keeps the spin"):
        lin = exumodal.linearize(mbs, at="static")
    assert not np.any(lin.operating_point.velocities)
    with pytest.warns(exumodal.DroppedVelocitiesWarning):
        exumodal.find_operating_point(mbs, at="static")


@ALL_NODES
def test_the_steady_state_of_a_rotor_under_gravity_is_its_sag_at_speed(mbs, node_type):
    """at='steady': the spin held, the rotor sagged by m g / (2 k) along gravity (isotropic linear bearings), every
    other velocity zero, and its modes those of the inertial model (the bearings are linear: the sag changes nothing)."""
    spin = 300.0
    node, mass, transverse, polar = _rotor_under_gravity(mbs, node_type, spin)
    initial = np.array(mbs.GetNode(node)["initialVelocities"])
    with pytest.warns(exumodal.NonEquilibriumWarning):  # the rotation coordinates still change
        result = exumodal.modal_analysis(mbs, at="steady")
    point = result.operating_point
    assert point.origin == "steady"
    ltg = np.array(mbs.systemData.GetNodeLTGODE2(node))
    assert_allclose(point.coordinates[ltg[:3]], [0.0, -mass * GRAVITY / (2 * ROTOR["k"]), 0.0], rtol=1e-9, atol=1e-14)
    assert_allclose(point.velocities[ltg[:3]], 0.0, atol=0)
    # the spin is held: the body's angular velocity is the initial one (its rates at the sagged, unturned rotation)
    assert_allclose(point.velocities[ltg[3:]], initial[3:], rtol=1e-9, atol=1e-9 * spin)
    M, D, K = rotor_model(mass, transverse, polar, bearings=(ROTOR["k"], ROTOR["k"], ROTOR_DAMPING, ROTOR_DAMPING), spin=spin)
    moving, _ = _elastic(result)
    expected = _ordered(np.concatenate([upper_eigenvalues(M, D, K), np.roots([mass, 2 * ROTOR_DAMPING, 2 * ROTOR["k_axial"]])[:1]]))
    assert_allclose(moving, expected, rtol=0, atol=1e-8 * np.abs(expected).max())


def test_at_steady_without_spin_is_the_static_equilibrium(mbs):
    """A sweep over the speed starts at 0: there at='steady' is at='static' (the sag m g / (2 k), no velocity)."""
    node, mass, *_ = _rotor_under_gravity(mbs, spin=0.0)
    steady, static = (exumodal.find_operating_point(mbs, at=at) for at in ("steady", "static"))
    ltg = np.array(mbs.systemData.GetNodeLTGODE2(node))
    for point in (steady, static):
        assert_allclose(point.coordinates[ltg[:3]], [0.0, -mass * GRAVITY / (2 * ROTOR["k"]), 0.0], rtol=1e-9, atol=1e-14)
        assert not point.velocities.any()
    assert steady.origin == "steady"


def test_verify_linearizes_a_spinning_rotor_at_its_steady_state(mbs):
    """verify's default operating point of a spinning model is the steady state; the rotor with its one-axis PD
    bearing, released with a small lateral velocity, shows its two translational whirl modes in the centre's
    displacement (the tilt modes and the axial one, not excited, are reported as such), to 1e-5."""
    node, _, _ = _anisotropic_rotor(mbs, NODE_TYPES["euler-parameters"], 300.0)
    velocities = np.array(mbs.GetNode(node)["initialVelocities"])
    velocities[1:3] = [1e-3, -2e-3]
    mbs.SetNodeParameter(node, "initialVelocities", list(velocities))
    mbs.Assemble()
    with pytest.warns(exumodal.NonEquilibriumWarning):
        run = exumodal.verify(mbs, 0.1, 1e-5, channels=[f"node{node}/q1", f"node{node}/q2"])
    assert run.modal.operating_point.origin == "steady"
    verdicts = [comparison.verdict for comparison in run.comparisons]
    assert verdicts.count("agrees") == 2, run.table()
    assert all(v == "agrees" or v.startswith("not excited") for v in verdicts), run.table()
    assert run.agrees  # the modes it cannot excite are no failure


def rotor_builder(mbs, spin=300.0):
    """A sweep's builder: the undamped Euler-parameter rotor spinning about x at ``spin``."""
    spinning_rotor(mbs, node_type=NODE_TYPES["euler-parameters"], axis=0, spin=spin)


def test_a_sweep_over_speed_tells_forward_from_backward_whirl(tmp_path):
    """A Campbell diagram over the spin: each tracked tilt mode keeps its whirl, its frequency the closed form's root
    (forward rising, backward falling with the speed), and the Campbell series are named with it."""
    from exumodal.rerun import log_sweep
    from helpers import rrd_components

    spins = [100.0, 400.0, 800.0]
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.sweep(rotor_builder, {"spin": spins}, executor=exumodal.SerialExecutor())
    inertia = InertiaCylinder(density=ROTOR["density"], length=ROTOR["length"], outerRadius=ROTOR["radius"], axis=0).Inertia()
    transverse, polar, a, k = inertia[1, 1], inertia[0, 0], ROTOR["offset"], ROTOR["k"]
    whirl, frequencies = result.whirl, result.damped_frequencies
    tilting = np.ptp(frequencies, axis=0) > 0.01 * frequencies.max(axis=0)  # the cylindrical and axial modes do not move
    for sense, sign in (("forward", -1.0), ("backward", 1.0)):
        tracked = [j for j in range(whirl.shape[1]) if set(whirl[:, j]) == {sense} and tilting[j]]
        assert len(tracked) == 1, whirl
        expected = [max(np.roots([transverse, sign * polar * spin, -2 * k * a**2]).real) for spin in spins]
        assert_allclose(frequencies[:, tracked[0]], expected, rtol=1e-8)
    # and the cylindrical pair: one forward, one backward circular whirl at sqrt(2 k / m) at every speed
    cylindrical = [j for j in np.flatnonzero(~tilting) if whirl[0, j]]
    assert sorted(whirl[0, j] for j in cylindrical) == ["backward", "forward"]
    assert all(len(set(whirl[:, j])) == 1 for j in cylindrical)
    path = tmp_path / "campbell.rrd"
    log_sweep(result, path)
    (names,) = rrd_components(path, "/sweep/campbell/frequency", "SeriesLines:names").values()
    assert sum(name.endswith(" forward") for name in names) == 2 and sum(name.endswith(" backward") for name in names) == 2, names


# --- the rotor model, its command line and its example ------------------------------------------------------------


def test_the_rotor_model_is_the_inertial_model_at_its_steady_state(mbs):
    """models/rotor.py at 500 rad/s, about its steady state: the sag m g / (2 k_y + kp) (the AMB on y is a spring kp on
    the centre), and the inertial model's eigenvalues (anisotropic bearings, PD on the centre's y) to 1e-8."""
    from exumodal.models import rotor

    spin = 500.0
    built = rotor.build(mbs, spin=spin)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="steady spin"):
        result = exumodal.modal_analysis(mbs, at="steady")
    (k_y, k_z), (c_y, c_z), kp, kd = (1.0e7, 6.0e6), (2.0e3, 1.0e3), 4.0e6, 1.5e3
    assert_allclose(result.operating_point.coordinates[1], -built.mass * rotor.GRAVITY / (2 * k_y + kp), rtol=1e-9)
    extra_K, extra_D = np.diag([kp, 0.0, 0.0, 0.0]), np.diag([kd, 0.0, 0.0, 0.0])
    M, D, K = rotor_model(built.mass, built.transverse, built.polar, bearings=(k_y, k_z, c_y, c_z), spin=spin, extra_stiffness=extra_K, extra_damping=extra_D)
    axial = np.roots([built.mass, 2 * c_y, 2 * 5.0e6])
    expected = _ordered(np.concatenate([upper_eigenvalues(M, D, K), axial[axial.imag > 0]]))
    moving, whirl = _elastic(result)
    assert_allclose(moving, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    assert result.is_stable
    with pytest.raises(exumodal.ParameterError, match=r"node_type must be one of \['euler-parameters', 'rxyz', 'rotation-vector'\], got 'quaternion'"):
        rotor.build(mbs, node_type="quaternion")


def test_modes_json_has_the_whirl_and_log_decrements(tmp_path, capsys):
    """``exumodal modes models/rotor.py --at steady --json``: per mode its whirl and log decrement (null for a real
    eigenvalue's infinite one), as the Python result has them."""
    import json
    from pathlib import Path

    from exumodal.cli import main

    script = Path(__file__).resolve().parents[1] / "models" / "rotor.py"
    with warnings.catch_warnings():
        warnings.simplefilter("default", exumodal.NonEquilibriumWarning)  # the command line prints it on stderr
        assert main(["modes", str(script), "--at", "steady", "--param", "spin=800", "--json"]) == 0
    captured = capsys.readouterr()
    assert "NonEquilibriumWarning: linearize: the operating point is a steady spin" in captured.err
    document = json.loads(captured.out)
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    from exumodal.models import rotor

    rotor.build(mbs, spin=800.0)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs, at="steady")
    assert [mode["whirl"] for mode in document["modes"]] == list(result.whirl)
    assert {"forward", "backward"} <= set(result.whirl)
    assert_allclose([mode["log_decrement"] for mode in document["modes"]], result.log_decrements, rtol=1e-12)
    assert document["operating_point"]["at"] == "steady"


def test_create_rigid_body_converts_the_spin_with_the_reference_rotation(mbs):
    """The README's Exudyn pitfall, measured: CreateRigidBody(initialRotationMatrix=R, initialAngularVelocity=w)
    gives a body turned by Rz(0.5) Rx(0.3) the global angular velocity (7.66, 1.96, -0.30) instead of (8, 0, 0);
    rates from the spin at the initial rotation (exumodal.models.rotor.spin_rates) give w."""
    from exudyn.rigidBodyUtilities import EulerParameters2GLocal, EulerParameters2RotationMatrix, InertiaCuboid, RotationMatrixX, RotationMatrixZ

    from exumodal.models.rotor import spin_rates

    turn, meant = RotationMatrixZ(0.5) @ RotationMatrixX(0.3), np.array([8.0, 0.0, 0.0])
    node_type = exu.NodeType.RotationEulerParameters
    body = mbs.CreateRigidBody(inertia=InertiaCuboid(1000.0, [0.1, 0.2, 0.3]), referencePosition=[0.0, 0.0, 0.0], initialRotationMatrix=turn,
                               initialAngularVelocity=list(meant), nodeType=node_type, show=False)
    node = mbs.GetObject(body)["nodeNumber"]
    data = mbs.GetNode(node)

    def spin(rates):
        p = np.asarray(data["referenceCoordinates"][3:]) + np.asarray(data["initialCoordinates"][3:])
        return EulerParameters2RotationMatrix(p) @ EulerParameters2GLocal(p) @ rates

    given = spin(np.asarray(data["initialVelocities"][3:]))
    # what Exudyn does: the rates of w at the reference rotation (the identity here), applied at the turned one
    assert_allclose(given, spin(spin_rates(node_type, np.eye(3), meant)), rtol=1e-12)
    assert_allclose(given, [7.66, 1.96, -0.30], atol=5e-3)  # the README's numbers
    assert_allclose(spin(spin_rates(node_type, turn, meant)), meant, atol=1e-12)


@ALL_NODES
def test_the_issues_rotor_is_stable_with_its_triple_eigenvalue_told_apart(mbs, node_type):
    """The issue's rotor (m = 5 kg, I_t = 0.1, I_p = 0.02 kg m^2, spinning at 1000 rad/s about z on two Cartesian
    spring-dampers k = 1e5 N/m, c = 20 N s/m at +-0.5 m): before issue 20 'unstable' with Euler parameters
    (Re lambda +3.88) and Rxyz (+24.2). Its translations across and along the axis share lambda = -c/m +- i
    sqrt(2k/m - (c/m)^2) (a triple eigenvalue): one forward and one backward circular whirl and the axial mode;
    the tilts are the inertial model's (to 1e-8)."""
    mass, transverse, polar, k, c, offset, spin = 5.0, 0.1, 0.02, 1e5, 20.0, 0.5, 1000.0
    inertia = RigidBodyInertia(mass=mass, inertiaTensor=np.diag([transverse, transverse, polar]), com=np.zeros(3))
    body = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.0, 0.0, 0.0], nodeType=node_type, show=False)
    node = mbs.GetObject(body)["nodeNumber"]
    mbs.SetNodeParameter(node, "initialVelocities", [0.0, 0.0, 0.0] + list(initial_rates(node_type, np.array([0.0, 0.0, spin]), np.eye(3))))
    ground = mbs.CreateGround(show=False)
    for s in (-offset, offset):
        journal = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, s]))
        seat = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, s]))
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(markerNumbers=[journal, seat], stiffness=[k] * 3, damping=[c] * 3))
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs)
    assert result.is_stable
    moving, whirl = _elastic(result)
    translation = -c / mass + 1j * np.sqrt(2 * k / mass - (c / mass) ** 2)
    M, D, K = rotor_model(mass, transverse, polar, bearings=(k, k, c, c), spin=spin, offset=offset)
    tilts = [value for value in upper_eigenvalues(M, D, K) if abs(value - translation) > 1e-6 * abs(translation)]
    expected = _ordered(np.concatenate([[translation] * 3, tilts]))
    assert_allclose(moving, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    triple = [w for w, value in zip(whirl, moving) if abs(value - translation) <= 1e-6 * abs(translation)]
    assert sorted(triple) == ["", "backward", "forward"]
    assert [w for w, value in zip(whirl, moving) if abs(value - translation) > 1e-6 * abs(translation)] == ["backward", "forward"]

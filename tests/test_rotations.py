"""3-D rigid bodies: the modes do not depend on the rotation parameters or on the body frame (issue 8, items 1, 2, 5); spinning rotors in test_moving_bodies.py.

Each model is built with Euler parameters, Tait-Bryan angles (Rxyz) and
Exudyn's Lie-group rotation vector, and with its body frame turned three ways
relative to the principal axes (tests/rigid_bodies.py). References:

- physical pendulum (a bar 1 m x 20 mm x 20 mm, density 1000, hinged at its end,
  gravity 9.81): omega = sqrt(m g d / I_pivot), I_pivot = m (L^2 + b^2) / 12 + m d^2,
  d = L / 2: 3.83582177 rad/s;
- compound double pendulum (bars 1 m and 0.7 m hinged end to end): the roots of
  det(K - omega^2 M) with M = [[I1 + m2 L1^2, m2 L1 d2], [m2 L1 d2, I2]],
  K = diag(g (m1 d1 + m2 L1), g m2 d2) (I about the pivot of bar 1, about the
  centre of mass plus m2 d2^2 for bar 2): 2.911903 and 7.575315 rad/s;
- a free hinge (the bar on a revolute joint, no load) at any angle: a free
  rotation, a double zero, rigid and stable;
- the torque-free box (principal inertias 0.025, 0.05, 0.065 kg m^2) spinning at
  Omega = 10 rad/s about a principal axis a: Euler's equations linearized give
  lambda^2 = -Omega^2 (I_a - I_b)(I_a - I_c) / (I_b I_c): nutation +-6.928203i
  (major axis) and +-5.547002i (minor), a growing pair +-4.803845 (intermediate);
  in the body frame's increments also the kinematic +-i Omega
  (I (x'' + S x') + S I (x' + S x) - [I Omega]x (x' + S x) = 0, S = [Omega]x),
  and the free translation, seen from the spinning frame, +-i Omega twice.
"""

import exudyn as exu
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose
from exudyn.itemInterface import MarkerBodyPosition, ObjectConnectorCartesianSpringDamper, VObjectConnectorCartesianSpringDamper
from exudyn.rigidBodyUtilities import InertiaCuboid, RigidBodyInertia, RotationMatrixZ

import exumodal
from exumodal.identify import identify_modes
from rigid_bodies import GRAVITY, NODE_TYPES, TURNS, physical_pendulum, spinning_box, turned_inertia

PARAMETERIZATIONS = pytest.mark.parametrize("node_type", list(NODE_TYPES.values()), ids=list(NODE_TYPES))
BODY_FRAMES = pytest.mark.parametrize("turn", list(TURNS.values()), ids=list(TURNS))


@PARAMETERIZATIONS
@BODY_FRAMES
@pytest.mark.parametrize("include_controllers", [True, False], ids=["closed-loop", "classical"])
def test_physical_pendulum(mbs, node_type, turn, include_controllers):
    """Gravity on a centre of mass off the node keeps its stiffness, also in the classical (mechanics-only) analysis."""
    _, omega = physical_pendulum(mbs, node_type=node_type, turn=turn)
    assert_allclose(omega, 3.83582177, rtol=1e-8)
    result = exumodal.modal_analysis(mbs, include_controllers=include_controllers)
    assert result.kinds == ("oscillatory",) and result.is_equilibrium
    assert_allclose(result.eigenvalues, [1j * omega], rtol=1e-8)


def compound_pendulum_frequencies(lengths, side=0.02, density=1000.0, gravity=GRAVITY):
    """omega of bars hanging end to end from hinges (module docstring), by scipy's symmetric eigen-solver.

    In the bars' absolute angles phi (small): bar i's centre of mass moves by a_i . phi, a_i = (l_1 ...
    l_(i-1), l_i / 2, 0 ...), so M = sum m_i a_i a_i^T + diag(I_i) (I_i about its centre of mass), and
    gravity lowers it by sum_(k<i) l_k phi_k^2 / 2 + l_i phi_i^2 / 4: K = diag(g (m_k l_k / 2 + l_k
    sum_(i>k) m_i)). Two bars: the issue's matrices."""
    lengths = np.asarray(lengths, dtype=float)
    masses = density * lengths * side**2
    moments = masses * (lengths**2 + side**2) / 12
    M = np.diag(moments)
    for i, (mass, length) in enumerate(zip(masses, lengths)):
        a = np.concatenate([lengths[:i], [length / 2], np.zeros(len(lengths) - i - 1)])
        M += mass * np.outer(a, a)
    below = masses[::-1].cumsum()[::-1] - masses
    K = np.diag(gravity * (masses * lengths / 2 + lengths * below))
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))


def double_pendulum(mbs, node_type, turn, lengths=(1.0, 0.7), side=0.02, density=1000.0):
    """Two bars hanging end to end from revolute joints about z (the first at the origin), gravity -y."""
    hang = RotationMatrixZ(-np.pi / 2)  # the bars' x axes point down
    ground = mbs.CreateGround(show=False)
    previous, top = ground, 0.0
    for length in lengths:
        bar = InertiaCuboid(density, [length, side, side])  # centre of mass at the node
        body = mbs.CreateRigidBody(
            inertia=turned_inertia(bar, turn),
            referencePosition=[0.0, top - length / 2, 0.0],
            referenceRotationMatrix=hang @ turn,
            gravity=[0.0, -GRAVITY, 0.0],
            nodeType=node_type,
            show=False,
        )
        mbs.CreateRevoluteJoint(itemNumbers=[previous, body], position=[0.0, top, 0.0], axis=[0.0, 0.0, 1.0], show=False)
        previous, top = body, top - length


@PARAMETERIZATIONS
@BODY_FRAMES
@pytest.mark.parametrize("include_controllers", [True, False], ids=["closed-loop", "classical"])
def test_compound_double_pendulum(mbs, node_type, turn, include_controllers):
    expected = compound_pendulum_frequencies((1.0, 0.7))
    assert_allclose(expected, [2.911903, 7.575315], rtol=1e-6)  # the values
    double_pendulum(mbs, node_type, turn)
    result = exumodal.modal_analysis(mbs, include_controllers=include_controllers)
    assert result.kinds == ("oscillatory",) * 2
    assert_allclose(result.natural_frequencies, expected, rtol=1e-8)


@PARAMETERIZATIONS
def test_a_chain_of_bars_in_the_models_coordinates_at_an_equilibrium(mbs, node_type):
    """Bars hinged end to end: every mode (dense) against the compound pendulum's closed form. At an equilibrium
    Euler parameters and Tait-Bryan angles are the model's coordinates (an Euler-parameter node's p^T p - 1 = 0 among
    the constraints): 30 bars to 1e-9 (seen 3e-11, 0.1 s). Exudyn's Lie-group node keeps its body-frame increments
    of independent coordinates (its velocities are angular velocities), whose numerical charts are slower and less
    accurate: 12 bars to 2e-7 (seen 2e-8, where the error bounds are 1e-5 to 1e-3 1/s: they hold, and are no
    tolerance; 30 bars took 19 s and were 8.5e-7 off)."""
    lie_group = node_type == exu.NodeType.RotationRotationVector
    lengths = np.linspace(1.0, 0.5, 12 if lie_group else 30)
    double_pendulum(mbs, node_type, TURNS["tilted"], lengths=lengths)
    lin = exumodal.linearize(mbs)
    rotation_labels = {str(label).split("/")[1] for label in lin.labels} & {"rx", "ry", "rz"}
    assert bool(rotation_labels) == lie_group
    if not lie_group:
        euler_parameters = node_type == exu.NodeType.RotationEulerParameters
        assert lin.size == 30 * (7 if euler_parameters else 6) and lin.constraint_jacobian.shape[0] == 30 * (6 if euler_parameters else 5)
    result = exumodal.solve_modes(lin)
    expected = compound_pendulum_frequencies(lengths)
    if lie_group:
        # the charts' numerical derivatives (lin.uncertainty 1.7e-8 here) limit the accuracy: seen 2.0e-8 relative
        assert_allclose(result.natural_frequencies, expected, rtol=2e-7)
        assert np.all(np.abs(result.natural_frequencies - expected) <= result.error_bounds)  # the bounds hold
    else:
        assert_allclose(result.natural_frequencies, expected, rtol=1e-9)


@PARAMETERIZATIONS
@BODY_FRAMES
@pytest.mark.parametrize("angle", [0.0, -np.pi / 2, 1.0], ids=["0", "-pi/2", "1rad"])
def test_free_hinge_is_a_rigid_double_zero(mbs, node_type, turn, angle):
    """No load: the hinge's free rotation, at any angle, is lambda = 0 twice, rigid and stable (not 'unstable')."""
    physical_pendulum(mbs, node_type=node_type, turn=turn, gravity=0.0, hang=RotationMatrixZ(angle))
    result = exumodal.modal_analysis(mbs)
    assert result.kinds == ("rigid", "rigid")
    assert result.is_stable
    assert_allclose(result.eigenvalues, [0.0, 0.0], atol=0)


@PARAMETERIZATIONS
@BODY_FRAMES
@pytest.mark.parametrize("axis", [2, 0, 1], ids=["major", "minor", "intermediate"])
def test_torque_free_spin(mbs, node_type, turn, axis):
    """Euler's nutation of a spinning box, from any rotation parameters and body frame."""
    spin = 10.0
    _, nutation = spinning_box(mbs, node_type=node_type, turn=turn, axis=axis, spin=spin)
    assert_allclose(abs(nutation), {2: 6.928203, 0: 5.547002, 1: 4.803845}[axis], rtol=1e-6)  # the values
    with pytest.warns(exumodal.NonEquilibriumWarning):
        result = exumodal.modal_analysis(mbs)
    assert not result.is_equilibrium
    moving = result.eigenvalues[[kind != "rigid" for kind in result.kinds]]
    # the free rotation about the spin axis and the free translation along it: two double zeros
    assert result.kinds.count("rigid") == 4
    # the rotation's, and the two translations across the spin axis: these two are a defective (double)
    # eigenvalue, split by the numerical derivatives' errors to about the square root of them
    kinematic = np.isclose(moving, 1j * spin, rtol=1e-5)
    assert kinematic.sum() == 3
    euler = moving[~kinematic]
    if axis == 1:  # intermediate: a growing and a decaying real root
        assert_allclose(np.sort(euler.real), [-nutation.real, nutation.real], rtol=1e-8)
        assert not result.is_stable
    else:
        assert_allclose(euler, [nutation], rtol=1e-8)
        assert result.is_stable


def test_nutation_against_the_transient(mbs):
    """The nutation frequency (major axis) is the frequency of the body-frame angular velocity in a transient.

    A small transverse angular velocity (5e-4 of the spin: the nutation's own
    nonlinear frequency shift, of that squared, stays below 1e-6) starts the nutation; the body-frame
    components of omega then oscillate at omega_n = 6.928203 rad/s (Euler's
    equations), identified by the matrix pencil method from the recorded
    Euler parameters and their rates (omega = G(p) p'), which stay
    undamped: the transient confirms nutation and stability.
    """
    from exudyn.rigidBodyUtilities import EulerParameters2GLocal

    node_type, spin = NODE_TYPES["euler-parameters"], 10.0
    body, nutation = spinning_box(mbs, node_type=node_type, turn=TURNS["tilted"], axis=2, spin=spin)
    node = mbs.GetObject(body)["nodeNumber"]
    velocities = np.array(mbs.GetNode(node)["initialVelocities"], dtype=float)
    p0 = np.array(mbs.GetNode(node)["referenceCoordinates"][3:])
    velocities[3:] += 0.25 * EulerParameters2GLocal(p0).T @ (TURNS["tilted"].T @ [0.005, 0.0, 0.0])
    mbs.SetNodeParameter(node, "initialVelocities", list(velocities))
    step = 2e-4  # the integrator's period error of the spin and its combinations with the nutation, (17 h)^2 / 12: 1e-7
    history = exumodal.simulate(mbs, 2.0, step=step)
    columns = [history.column(exumodal.CoordinateLabel(node, i)) for i in range(3, 7)]
    reference = np.array(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Reference))[columns]
    omega = np.array([EulerParameters2GLocal(reference + p) @ p_t for p, p_t in zip(history.coordinates[:, columns], history.velocities[:, columns])])
    identified = identify_modes(history.time, omega[:, :2], order=2)  # the transverse components: one pair
    assert_allclose(identified.eigenvalues, [nutation], rtol=1e-6)


#: a body (m = 3 kg, principal inertias 0.5, 0.8, 1.1 kg m^2 in its body frame) on three isotropic spring-dampers
#: (k [N/m], c [N s/m]) from ground to body points b [m] (body frame), unstretched: at rest it is an equilibrium
SPRUNG_BODY = dict(
    mass=3.0,
    inertia=(0.5, 0.8, 1.1),
    points=((0.3, 0.0, 0.0), (0.0, 0.4, 0.1), (-0.2, -0.1, 0.35)),
    stiffness=(1.0e3, 2.0e3, 1.5e3),
    damping=(2.0, 1.0, 3.0),
)


def sprung_body_eigenvalues(turn, mass, inertia, points, stiffness, damping):
    """The six modes (Im >= 0) of the sprung body turned by ``turn``, in closed form: a spring at world offset
    r = R b stretches by dx - [r]x dtheta (dtheta the world rotation), so K = sum k B^T B and D = sum c B^T B with
    B = [I, -[r]x], and M = diag(m I, R J R^T); the eigenvalues of that pencil by numpy's state matrix."""
    skew = lambda v: np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])  # noqa: E731
    K, D = np.zeros((6, 6)), np.zeros((6, 6))
    for b, k, c in zip(points, stiffness, damping):
        B = np.hstack([np.eye(3), -skew(turn @ np.asarray(b))])
        K, D = K + k * B.T @ B, D + c * B.T @ B
    M = scipy.linalg.block_diag(mass * np.eye(3), turn @ np.diag(inertia) @ turn.T)
    state = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    values = np.linalg.eigvals(state)
    return np.sort_complex(values[values.imag > 0])


@PARAMETERIZATIONS
@BODY_FRAMES
def test_a_turned_body_on_springs_against_the_closed_form(mbs, node_type, turn):
    """Springs on points off the node give a stiffness by the rotation coordinates, which at a turned reference
    (a rotation vector nu != 0) Exudyn's Lie-group node gives by body-frame increments for its objects and by nu for
    its loads: exumodal converts the former (J_r(nu)); every parameterization must give the closed form's modes."""
    body_inertia = RigidBodyInertia(mass=SPRUNG_BODY["mass"], inertiaTensor=np.diag(SPRUNG_BODY["inertia"]), com=np.zeros(3))
    position = np.array([0.2, -0.1, 0.4])
    body = mbs.CreateRigidBody(inertia=body_inertia, referencePosition=position, referenceRotationMatrix=turn, nodeType=node_type, show=False)
    ground = mbs.CreateGround(show=False)
    for b, k, c in zip(SPRUNG_BODY["points"], SPRUNG_BODY["stiffness"], SPRUNG_BODY["damping"]):
        on_ground = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=(position + turn @ np.asarray(b)).tolist()))
        on_body = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=list(b)))
        hidden = VObjectConnectorCartesianSpringDamper(show=False)
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(markerNumbers=[on_ground, on_body], stiffness=[k] * 3, damping=[c] * 3, visualization=hidden))
    result = exumodal.modal_analysis(mbs)
    assert result.is_equilibrium and result.kinds == ("oscillatory",) * 6
    # the closed form and exumodal agree to round-off of the pencil (condition numbers below 10: 1e-12)
    assert_allclose(np.sort_complex(result.eigenvalues), sprung_body_eigenvalues(turn, **SPRUNG_BODY), rtol=1e-10)

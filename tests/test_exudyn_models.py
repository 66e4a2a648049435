"""Regression references from a suite no one here wrote: Exudyn's own test models (issue 8).

The models are scripts in ``main/pythonDev/TestModels/`` of
https://github.com/jgerstmayr/EXUDYN (read at commit e44aca1b), rebuilt in
tests/exudyn_models.py. Each test names its script and the values stored or
printed there, and, where it applies, also compares with Exudyn's own
``mbs.ComputeODE2Eigenvalues`` on the same system (a second, independent
solve of the same matrices) and with a closed form or the model's own transient.
All meshes are the scripts' own (32 cable elements, 4 x 4 plate elements).
"""

import dataclasses

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.identify import identify_modes

from exudyn_models import (
    ancf_cable,
    ancf_thin_plate,
    bar_pivot_inertia,
    cms_rotor,
    constrained_mass_spring_damper,
    gravity_loaded_mechanism,
    hinged_bar,
    rotor_disc_fem,
)

ROTATION_PARAMETERS = [
    pytest.param(exu.NodeType.RotationEulerParameters, id="euler-parameters"),
    pytest.param(exu.NodeType.RotationRxyz, id="rxyz"),
    pytest.param(exu.NodeType.RotationRotationVector, id="rotation-vector"),
]


def elastic(result):
    """The eigenvalues of the modes that are not rigid-body modes."""
    return result.eigenvalues[[kind != "rigid" for kind in result.kinds]]


def exudyn_undamped_frequencies(mbs):
    """omega [rad/s] from Exudyn's own ComputeODE2Eigenvalues (undamped; constraints projected by Exudyn's SVD)."""
    squares, _ = mbs.ComputeODE2Eigenvalues()
    return np.sqrt(np.abs(squares))


def exudyn_damped_eigenvalues(mbs):
    """Exudyn's own complex eigenvalues, one per conjugate pair (Im >= 0), sorted by |lambda|."""
    eigenvalues, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    upper = eigenvalues[eigenvalues.imag >= 0]
    return upper[np.argsort(np.abs(upper))]


def trapezoidal_image(eigenvalues, step):
    """The eigenvalue a transient by the trapezoidal rule shows for a linear mode lambda: log(z) / h.

    Exudyn's generalized-alpha solver with spectral radius 1 (exumodal.simulate's
    default) is the trapezoidal rule, z = (1 + lambda h / 2) / (1 - lambda h / 2);
    this removes the integrator's period error (omega h)^2 / 12 from the comparison.
    """
    eigenvalues = np.asarray(eigenvalues)
    return np.log((1 + eigenvalues * step / 2) / (1 - eigenvalues * step / 2)) / step


# --- computeODE2EigenvaluesTest.py -------------------------------------------------------------


def test_free_free_ancf_cable(mbs):
    """computeODE2EigenvaluesTest.py: free-free ANCF cable, L = 2 m, 32 elements, 10 mm square steel.

    Stored there: omega = 83.17966459, 229.28844645, 449.50021798 rad/s (the
    lowest three bending modes after the 3 rigid-body modes), and
    omega_1(closed form) - omega_1 = -2.7613614363986017e-05 rad/s, with the
    Euler-Bernoulli free-free root beta_1 L = 4.730040744862704 of
    cos(beta L) cosh(beta L) = 1, omega = beta^2 sqrt(EI / rho A). Exudyn 1.13
    and exumodal both give omega_1 = 83.17966446 today (1.5e-9 from the stored
    value, the mesh error -2.7489e-05, 1.2e-7 from the stored one). Also all
    129 elastic modes against Exudyn's ComputeODE2Eigenvalues (7e-11).
    """
    model = ancf_cable(mbs)
    mbs.Assemble()
    result = exumodal.solve_modes(exumodal.linearize(mbs))
    modes = elastic(result)
    assert len(modes) == mbs.systemData.ODE2Size() - 3  # every mode but the 3 rigid-body modes of a free plane body
    assert result.is_stable
    assert_allclose(modes.real, 0.0, atol=1e-9 * np.abs(modes).max())  # no damping in the model
    assert_allclose(np.abs(modes[:3]), [83.17966459, 229.28844645, 449.50021798], rtol=1e-8)
    assert_allclose(np.abs(modes), exudyn_undamped_frequencies(mbs)[3:], rtol=1e-9)
    closed_form = (4.730040744862704 / 2.0) ** 2 * np.sqrt(model["bending_stiffness"] / model["mass_per_length"])
    assert_allclose(closed_form - np.abs(modes[0]), -2.7613614363986017e-05, atol=2e-7)  # the stored mesh error


# --- complexEigenvaluesTest.py -------------------------------------------------------------------


def test_constrained_mass_spring_damper(mbs):
    """complexEigenvaluesTest.py, first model: m = 1.6 kg, k = 4000 N/m, c = 8 Ns/m, y and z constrained.

    Closed form: lambda = omega_0 (-zeta +- i sqrt(1 - zeta^2)), omega_0 = sqrt(k / m) = 50 rad/s,
    zeta = c / (2 sqrt(k m)) = 0.05: -2.5 +- 49.937461i; the single mode
    (the constraints leave one coordinate). Linearized at the static
    equilibrium under the script's 80 N (the model is linear); the script's initial velocity (1 m/s) is left out
    there, and linearize says so.
    """
    constrained_mass_spring_damper(mbs)
    mbs.Assemble()
    with pytest.warns(exumodal.DroppedVelocitiesWarning, match=r"the largest: 1 of node0/q0 \(node0/x\)"):
        result = exumodal.solve_modes(exumodal.linearize(mbs, at="static"))
    closed_form = 50.0 * (-0.05 + 1j * np.sqrt(1 - 0.05**2))
    assert result.kinds == ("oscillatory",)
    assert_allclose(result.eigenvalues, [closed_form], rtol=1e-12)
    assert_allclose(result.eigenvalues, [-2.5 + 49.937461j], atol=5e-7)  # the value of issue 8
    assert_allclose(exudyn_damped_eigenvalues(mbs), [closed_form], rtol=1e-12)


@pytest.mark.parametrize("node_type", ROTATION_PARAMETERS)
def test_preloaded_hinged_bar_at_its_static_equilibrium(mbs, node_type):
    """complexEigenvaluesTest.py, second model: the hinged bar with a damped tip spring, stretched at rest.

    The spring's y force k (L sin(phi) + a - s) (a = 0.02 m anchor depth,
    s = 0.018 m offset, L = 0.1 m) turns the bar to sin(phi) = -(a - s) / L
    at rest; there the torque's stiffness and damping are k L^2 cos^2(phi) and
    d L^2 cos^2(phi) (the second term of the stiffness, the force times
    d(L cos)/dphi, vanishes with the force), so
    I lambda^2 + d L^2 cos^2(phi) lambda + k L^2 cos^2(phi) = 0. The script
    evaluates its reference configuration instead, which is not an
    equilibrium (zeta = 0.0599985 printed there).
    """
    length, stiffness, inertia = 0.1, 10.0, bar_pivot_inertia()
    damping = 1e-4 * 2 * np.sqrt(stiffness * length**2 / inertia)  # the script's choice of the damper
    hinged_bar(mbs, stiffness=stiffness, damping=damping, anchor_depth=0.02, spring_offset=0.018, node_type=node_type)
    mbs.Assemble()
    result = exumodal.solve_modes(exumodal.linearize(mbs, at="static"))
    cos_squared = 1 - ((0.02 - 0.018) / length) ** 2
    closed_form = np.roots([inertia, damping * length**2 * cos_squared, stiffness * length**2 * cos_squared])
    assert result.kinds == ("oscillatory",)
    assert_allclose(result.eigenvalues, closed_form[closed_form.imag > 0], rtol=1e-8)


# --- computeODE2AEeigenvaluesTest.py -------------------------------------------------------------


@pytest.mark.parametrize("node_type", ROTATION_PARAMETERS)
def test_hinged_bar_with_tip_spring(mbs, node_type):
    """computeODE2AEeigenvaluesTest.py, first model: bar 0.1 x 0.01 x 0.001 m, 5000 kg/m^3, hinged, tip spring 10 N/m.

    Closed form (the script's): omega = sqrt(k L^2 / I_pivot) = 77.458699 rad/s.
    The spring is unstretched: the reference is an equilibrium.
    """
    model = hinged_bar(mbs, node_type=node_type)
    mbs.Assemble()
    result = exumodal.solve_modes(exumodal.linearize(mbs))
    closed_form = np.sqrt(10.0 * 0.1**2 / model["pivot_inertia"])
    assert result.kinds == ("oscillatory",)
    assert_allclose(result.eigenvalues, [1j * closed_form], rtol=1e-8)
    assert_allclose(closed_form, 77.458699, rtol=1e-8)
    assert_allclose(exudyn_undamped_frequencies(mbs), [closed_form], rtol=1e-8)


def _mechanism_transient_check(mbs):
    """Modes of the mechanism at its static equilibrium beside those identified from its transient."""
    step = 1e-4
    result = exumodal.solve_modes(exumodal.linearize(mbs, at="static"))
    # from the reference configuration, gravity swings the mechanism about its equilibrium
    history = exumodal.simulate(mbs, 0.5, step)
    identified = identify_modes(history.time, history.velocities, rtol=1e-7)
    # the swing excites two modes (amplitudes 1 and 0.2); the rest, below 0.01, are the transient's
    # nonlinear harmonics (2 omega_1) and a weak satellite of the first mode
    amplitude = identified.amplitudes.max(axis=1)
    strong = identified.eigenvalues[amplitude >= 0.05 * amplitude.max()]
    expected = trapezoidal_image(result.eigenvalues, step)
    nearest = expected[[np.argmin(np.abs(expected - value)) for value in strong]]
    return result, strong, nearest


@pytest.mark.parametrize(
    "node_type, transient_tolerance",
    [
        (exu.NodeType.RotationEulerParameters, 1e-5),
        (exu.NodeType.RotationRxyz, 1e-5),
        # Exudyn integrates its Lie-group node with a Lie-group update, whose period error is not the
        # trapezoidal rule's that trapezoidal_image() maps: 1.4e-5 was seen
        (exu.NodeType.RotationRotationVector, 3e-5),
    ],
    ids=["euler-parameters", "rxyz", "rotation-vector"],
)
def test_gravity_loaded_mechanism_against_its_transient(mbs, node_type, transient_tolerance):
    """computeODE2AEeigenvaluesTest.py, second model: two hinged bars under gravity held by a spring.

    Stored there: 0.38811732950413347 = Exudyn's first frequency in Hz / 100
    (plus the first model's relative error, 0 here), i.e. 38.81173295 Hz, at the
    reference configuration, which gravity moves; the script reads
    "0.521/20" s (38.4 Hz) off a plot of its transient. Here exumodal
    linearizes at the static equilibrium, and the same model's transient
    from the reference configuration (a free swing about that equilibrium;
    0.5 s, h = 1e-4 s) is identified by the matrix pencil method: its two
    excited modes (38.56 and 128.41 Hz) match the modal prediction mapped
    through the trapezoidal rule to 2e-6 (the rest is the transient's small
    nonlinearity), while Exudyn's reference-configuration value is 6.5e-3 off.
    """
    gravity_loaded_mechanism(mbs, node_type=node_type)
    mbs.Assemble()
    exudyn_first = exudyn_undamped_frequencies(mbs)[0]
    assert_allclose(exudyn_first / (2 * np.pi), 38.81173295, rtol=1e-8)  # the stored reference (Hz)
    result, identified, predicted = _mechanism_transient_check(mbs)
    assert len(identified) == 2 and result.is_stable
    assert_allclose(identified.imag, predicted.imag, rtol=transient_tolerance)
    assert_allclose(-identified.real / np.abs(identified), -predicted.real / np.abs(predicted), atol=2e-5)  # damping ratios
    first = identified[np.argmin(np.abs(identified))]
    assert abs(abs(first.imag) - exudyn_first) / exudyn_first > 5e-3  # the transient refutes the reference-configuration value


def test_gravity_loaded_mechanism_modes_do_not_depend_on_the_rotation_parameters():
    """At its static equilibrium the mechanism's modes are the same with Euler parameters, Rxyz and rotation vectors.

    An equilibrium's modes are a property of the mechanism; the rotation
    vectors there are not zero, where Exudyn's Lie-group node differs most
    from a conventional parameterization (1e-9: the numerical derivatives).
    """
    results = []
    for node_type in (exu.NodeType.RotationEulerParameters, exu.NodeType.RotationRxyz, exu.NodeType.RotationRotationVector):
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        gravity_loaded_mechanism(mbs, node_type=node_type)
        results.append(exumodal.solve_modes(exumodal.linearize(mbs, at="static")).eigenvalues)
    assert_allclose(results[1], results[0], rtol=1e-9)
    assert_allclose(results[2], results[0], rtol=1e-9)


# --- ANCFThinPlateTests.py -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "simply_supported, stored, closed_form_factors, mesh_error",
    [
        # free-free: 6 rigid-body modes; the script's comment gives the plate's constants
        pytest.param(False, [131.040492, 190.554163, 236.652584], [1.364614, 1.985504, 2.459086], 1e-2, id="free-free"),
        # simply supported (Navier): omega_mn = (m^2 + n^2) pi^2 / L^2 sqrt(D / rho t)
        pytest.param(True, [185.547681, 458.805714, 458.805714, 694.995670], [2, 5, 5, 8], 0.1, id="simply-supported"),
    ],
)
def test_ancf_thin_plate_eigenmodes(mbs, simply_supported, stored, closed_form_factors, mesh_error):
    """ANCFThinPlateTests.py, eigenmode cases: 1 m square plate, 20 mm thick, E = 2e10, nu = 0.3, 4 x 4 elements.

    Stored: free-free 131.040492, 190.554163, 236.652584 rad/s (after the 6
    rigid-body modes); simply supported (spherical joints at all boundary
    nodes) 185.547681, 458.805714 (twice), 694.995670 rad/s. The closed forms
    in the script's comments are met within the 4 x 4 mesh's error (free-free
    below 1 %; simply supported 3 %, 4 % and 9 %); Exudyn's own solve agrees
    to round-off (2e-12 when issue 8 was filed).
    """
    model = ancf_thin_plate(mbs, simply_supported=simply_supported)
    mbs.Assemble()
    result = exumodal.solve_modes(exumodal.linearize(mbs))
    modes = np.abs(elastic(result))
    n = len(stored)
    assert result.is_stable
    assert len(result) - len(modes) == (0 if simply_supported else 12)  # free-free: 6 rigid-body double zeros
    assert_allclose(modes[:n], stored, rtol=1e-8)
    exudyn_frequencies, _ = mbs.ComputeODE2Eigenvalues(useSparseSolver=False, numberOfEigenvalues=n + 6)  # the sparse one starts at random
    exudyn_modes = np.sqrt(np.abs(exudyn_frequencies))[0 if simply_supported else 6 :][:n]
    assert_allclose(modes[:n], exudyn_modes, rtol=1e-10)
    scale = np.pi**2 * np.sqrt(model["plate_stiffness"] / model["mass_per_area"])  # the script's eigenvaluesFact (L = 1 m)
    assert_allclose(modes[:n], scale * np.array(closed_form_factors), rtol=mesh_error)


# --- objectFFRFreducedOrderTest.py ---------------------------------------------------------------


@pytest.fixture(scope="module")
def rotor_fem():
    """The rotor disc's FEM model with its modal basis (shared: the builders only read it)."""
    return rotor_disc_fem()


def test_cms_rotor_at_rest(mbs, rotor_fem):
    """objectFFRFreducedOrderTest.py at zero spin: CMS rotor (8 modes) on two damped spring bearings.

    Exudyn's undamped ComputeODE2Eigenvalues gives 378.460599, 378.898085,
    1157.579811 rad/s (the values of issue 8; the script stores only a
    transient's sum). exumodal's undamped modes (D = 0) agree to 1.1e-7:
    Exudyn's solver takes the lower triangle of the projected stiffness
    (scipy's eigh), which the CMS body's numerically differentiated Jacobian
    makes unsymmetric by 2e-9, and its sparse basis in the script varies
    between runs by 4e-8; exumodal solves the full matrices. With the
    bearings' damping, every mode agrees with Exudyn's complex eigenvalues,
    which also use the full matrices.
    """
    cms_rotor(mbs, rotor_fem)
    mbs.Assemble()
    lin = exumodal.linearize(mbs)
    undamped = exumodal.solve_modes(dataclasses.replace(lin, D=np.zeros_like(lin.D)))
    assert undamped.kinds.count("rigid") == 2  # the free rotation about the axis: a double zero
    frequencies = np.abs(elastic(undamped))
    assert_allclose(frequencies[:3], [378.460599, 378.898085, 1157.579811], rtol=2e-7)
    assert_allclose(frequencies, exudyn_undamped_frequencies(mbs)[1:], rtol=2e-7)

    damped = exumodal.solve_modes(lin)
    assert damped.is_stable
    reference = exudyn_damped_eigenvalues(mbs)
    reference = reference[np.abs(reference) > 1e-3]  # Exudyn computes the rigid-body double zero as about 1e-7
    assert_allclose(elastic(damped), reference, rtol=1e-10, atol=1e-12 * np.abs(reference).max())  # 2e-13 here


def test_spinning_cms_rotor_transient_does_not_grow(mbs, rotor_fem):
    """objectFFRFreducedOrderTest.py as scripted: spinning at 50 Hz (314.16 rad/s), unbalance 0.1 kg.

    The elastic (modal) coordinates swing about the unbalance's steady
    deflection; over 0.5 s (h = 2e-4 s, the script's spectral radius 0.5;
    with 1, Exudyn's Newton iteration fails at 0.15 s) their swing shrinks
    to about 0.55 of the first 50 ms. A mode growing at +15.4 1/s (what
    exumodal reported once) would have grown it e^6.9 = 1000-fold. The
    next test compares the modes themselves with this model's transient.
    """
    handles = cms_rotor(mbs, rotor_fem, spin=100 * np.pi)
    mbs.Assemble()
    history = exumodal.simulate(mbs, 0.5, 2e-4, spectral_radius=0.5)
    modal = history.coordinates[:, [i for i, label in enumerate(history.labels) if label.node == handles["modal_node"]]]
    window = 250  # 50 ms
    swing = lambda rows: np.ptp(modal[rows], axis=0).max()  # noqa: E731
    assert swing(slice(-window, None)) < 0.7 * swing(slice(0, window))


def test_spinning_cms_rotor_modes_against_its_transient(mbs, rotor_fem):
    """objectFFRFreducedOrderTest.py spinning at 50 Hz: exumodal's modes at its initial state against the transient.

    Independent reference: Exudyn's own transient of the same model (h = 2.5e-5 s, spectral radius 0.5;
    with 1, Exudyn's Newton iteration fails), its body-frame modal (CMS) coordinates from 20 to 400 ms, their
    poles identified by the matrix pencil (:func:`exumodal.identify_modes`). Isotropic bearings make the
    linearization in body-frame increments time-invariant, so the frozen modes are the response's exponents
    (the unbalance only adds a constant deflection in that frame, which the identification removes).

    The reference node is an Euler-parameter node and the bearings are damped (2e6 N s/m) spring-dampers at
    314 rad/s, the setting where Exudyn's analytic connector Jacobian omits d(c v)/dq (issue 20); here the
    bearings' markers are super-element markers, which have no analytic Jacobian, so Exudyn differentiates
    their forces numerically, that term is in, and exumodal's modes match the transient.

    Compared: the six lightly damped modes the unbalance excites (amplitude 3e-3 to 1 of the largest; the
    seventh, 1137 1/s, is excited at 4e-4 and identified only in some windows; the bearing-damped -606 + 1029i
    has decayed by 20 ms). Im lambda rtol 3e-4: the integrator's period error, (omega h)^2 / 12 = 1.2e-4 at
    1496 1/s, measured <= 1.7e-4 (about fourfold smaller at h = 1.25e-5 s); Re lambda atol 1e-2 1/s: the
    numerical damping and the identification's spread over windows starting at 15 to 50 ms, measured
    <= 3.6e-3 1/s. Every identified oscillation above 1e-3 of the largest amplitude is one of exumodal's
    modes (the combination tone 143.9 + 586.2 = 730.0 1/s of the nonlinear response stays at 4e-4).
    """
    handles = cms_rotor(mbs, rotor_fem, spin=100 * np.pi)
    mbs.Assemble()
    with pytest.warns(exumodal.NonEquilibriumWarning):  # spinning, and its unbalance not yet balanced by the bearings
        result = exumodal.solve_modes(exumodal.linearize(mbs))
    growing = result.eigenvalues[[kind == "unstable" for kind in result.kinds]]
    assert result.is_stable, f"growing modes {growing}"
    assert result.kinds.count("rigid") == 2  # the free rotation about the spin axis: a double zero

    history = exumodal.simulate(mbs, 0.4, 2.5e-5, spectral_radius=0.5)
    modal = history.coordinates[:, [i for i, label in enumerate(history.labels) if label.node == handles["modal_node"]]]
    identified = identify_modes(history.time, modal / np.abs(modal).max(), t_start=0.02)
    amplitude = np.abs(identified.amplitudes).max(axis=1)
    amplitude /= amplitude.max()

    values = result.eigenvalues
    light = values[(values.imag > 100.0) & (np.abs(values.real) < 10.0)]
    assert len(light) == 7  # about 143.9, 586.2, 1122.7, 1137.4, 1325.6, 1380.2, 1496.0 1/s
    for mode in light[np.abs(light.imag - 1137.4) > 1.0]:  # all but the barely excited one
        nearest = np.argmin(np.abs(identified.eigenvalues - mode))
        assert amplitude[nearest] > 1e-3, f"mode {mode} not excited"
        assert_allclose(identified.eigenvalues[nearest].imag, mode.imag, rtol=3e-4, err_msg=f"mode {mode}")
        assert_allclose(identified.eigenvalues[nearest].real, mode.real, rtol=0, atol=1e-2, err_msg=f"mode {mode}")
    for pole in identified.eigenvalues[(amplitude > 1e-3) & (identified.eigenvalues.imag > 100.0)]:
        assert np.min(np.abs(values - pole)) < 1e-3 * abs(pole), f"identified pole {pole} is none of exumodal's modes"

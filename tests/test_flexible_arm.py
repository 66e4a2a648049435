"""Verification of the flexible arm (models/flexible_arm.py) against Euler-Bernoulli beam theory.

Reference: the exact frequency equation of a uniform Euler-Bernoulli beam
EI w'''' + rhoA w_tt = 0 on 0 <= x <= L, derived below and solved here; it is
independent of the finite-element model.

Boundary conditions (the natural boundary conditions of Hamilton's principle with the hub's and
the tip mass's kinetic energy and the hub torque's virtual work, as in
Meirovitch, "Principles and Techniques of Vibrations", 1997, for distributed
systems with lumped boundary elements; for the elastically restrained root see
Rao and Mirza, "A note on vibrations of generally restrained beams", J. Sound
Vib. 130(3), 1989, and Grossi and Albarracin, "Eigenfrequencies of generally
restrained beams", J. Appl. Math. 2003(10), 503-516):

    x = 0:  w = 0
            EI w'' = J w_tt' - tau,   tau = -(kp y + kd y_t)    (hub: inertia J, PD torque tau)
    x = L:  EI w'' = 0
            EI w''' = m_tip w_tt                               (point mass at the free end)

with y the sensed quantity: w'(0) (hub angle), w(L) (tip displacement) or
w'(L) (tip angle). For the collocated case and w ~ e^{i omega t} the root
condition reads EI w''(0) = (kp - J omega^2) w'(0): a rotational spring kp
(clamped for kp -> inf, pinned for kp = 0) softened by the hub inertia; the
tip condition EI w'''(L) = -m_tip omega^2 w(L). A Kelvin-Voigt bending damping
d (moment EI w'' + d w_t'') replaces EI by E*(s) = EI + d s throughout.

With w = e^{st} (A cosh bx + B sinh bx + C cos bx + D sin bx) and
b^4 = -rhoA s^2 / E*(s), the four conditions are a 4x4 homogeneous system
in (A, B, C, D); its determinant is the frequency equation. Undamped
(s = i omega, b real): a real function of omega, solved by brentq on
bracketed sign changes. Damped or non-collocated: complex roots, by the
secant method. omega_n = (beta_n L)^2 sqrt(EI / (rhoA L^4)).

Limits (Blevins, "Formulas for Natural Frequency and Mode Shape", 1979,
Table 8-1; Thomson and Dahleh, "Theory of Vibration with Applications",
5th ed., Table 9.5-1 and Appendix D): clamped-free beta_n L = 1.87510407,
4.69409113, 7.85475744, from 1 + cos(bL) cosh(bL) = 0; pinned-free (hinged-free)
a rigid-body mode and beta_n L = 3.92660231, 7.06858275, 10.21017612, from
tan(bL) = tanh(bL).

Tests whose names say "exudyn" use Exudyn's own constrained eigen-solver
(mbs.ComputeODE2Eigenvalues) and check the model itself; the others check it
through exumodal's API, as a user does.
"""

import importlib.util
import warnings
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq, newton

import exumodal
from exumodal.errors import InputTypeError, ParameterError
from exumodal.models import flexible_arm

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: the arm of all tests (passed explicitly, independent of the builder's defaults)
ARM = dict(length=1.0, EI=5.0, rhoA=0.25)
#: sqrt(EI / (rhoA L^4)) [rad/s]: omega_n = (beta_n L)^2 * OMEGA_SCALE
OMEGA_SCALE = np.sqrt(ARM["EI"] / (ARM["rhoA"] * ARM["length"] ** 4))
#: Blevins Table 8-1: clamped-free and pinned-free beta_n L
BETA_CLAMPED_FREE = np.array([1.87510407, 4.69409113, 7.85475744])
BETA_PINNED_FREE = np.array([3.92660231, 7.06858275, 10.21017612])


# --------------------------------------------------------------------------
# the independent reference: the Euler-Bernoulli frequency equation
# --------------------------------------------------------------------------


def boundary_matrix(s, *, length, EI, rhoA, kp=0.0, kd=0.0, hub_inertia=0.0, tip_mass=0.0, bending_damping=0.0, sensor="hub"):
    """The 4x4 boundary-condition matrix for w = e^{st} (A cosh bx + B sinh bx + C cos bx + D sin bx).

    Rows: w(0) = 0; E* w''(0) - J s^2 w'(0) - (kp + kd s) y = 0 (divided by
    E* b^2; for kp = inf: w'(0) = 0); w''(L) = 0; E* w'''(L) - m_tip s^2 w(L) = 0
    (divided by E* b^3). Rows at x = L are divided by cosh(bL) against overflow.
    """
    s = complex(s)
    E = EI + bending_damping * s
    b = (-rhoA * s**2 / E) ** 0.25
    bL = b * length
    ch, sh, c, sn = np.cosh(bL), np.sinh(bL), np.cos(bL), np.sin(bL)
    w_0 = np.array([1, 0, 1, 0])
    w_0x = b * np.array([0, 1, 0, 1])
    w_0xx = b**2 * np.array([1, 0, -1, 0])
    w_L = np.array([ch, sh, c, sn])
    w_Lx = b * np.array([sh, ch, -sn, c])
    w_Lxx = b**2 * np.array([ch, sh, -c, -sn])
    w_Lxxx = b**3 * np.array([sh, ch, sn, -c])
    sensed = {"hub": w_0x, "tip": w_L, "tip_angle": w_Lx}[sensor]
    if np.isinf(kp):
        root = w_0x / b
    else:
        root = (E * w_0xx - hub_inertia * s**2 * w_0x - (kp + kd * s) * sensed) / (E * b**2)
    tip = (E * w_Lxxx - tip_mass * s**2 * w_L) / (E * b**3)
    return np.array([w_0, root, w_Lxx / (b**2 * ch), tip / ch])


def characteristic(s, **beam):
    """det of :func:`boundary_matrix`: zero at the eigenvalues s."""
    return np.linalg.det(boundary_matrix(s, **beam))


def undamped_frequencies(count, **beam):
    """The lowest ``count`` natural frequencies omega > 0 [rad/s] of an undamped beam (kd = 0, d = 0).

    For s = i omega the matrix is real; its determinant changes sign at each
    simple root, which brentq refines on a fine grid of beta L in (0.01, 4 (count + 2)).
    A rigid-body mode (omega = 0) is not returned.
    """
    scale = np.sqrt(beam["EI"] / (beam["rhoA"] * beam["length"] ** 4))
    f = lambda omega: characteristic(1j * omega, **beam).real  # noqa: E731
    grid = np.linspace(0.01, 4.0 * (count + 2), 4000) ** 2 * scale
    values = [f(omega) for omega in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if fa * fb < 0:
            roots.append(brentq(f, a, b, xtol=1e-13, rtol=1e-14))
            if len(roots) == count:
                break
    assert len(roots) == count, f"found only {len(roots)} roots"
    return np.array(roots)


def complex_roots(max_frequency, **beam):
    """All eigenvalues s of the beam with 0 < Im s < max_frequency, from secant runs on a grid of starts.

    The starts (Re s in [-40, 40], Im s in (1, max_frequency)) do not depend on
    the model under test; roots found from several starts are merged.
    """
    roots = []
    for re in np.linspace(-40.0, 40.0, 9):
        for im in np.linspace(1.0, max_frequency, 60):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    root = newton(lambda s: characteristic(s, **beam), complex(re, im), tol=1e-12, maxiter=100)
            except (RuntimeError, OverflowError, ZeroDivisionError):
                continue
            if not (0.5 < root.imag < max_frequency) or abs(characteristic(root, **beam)) > 1e-8:
                continue
            if all(abs(root - other) > 1e-6 * abs(root) for other in roots):
                roots.append(root)
    return np.array(sorted(roots, key=lambda root: root.imag))


def nearest(roots, value):
    return roots[np.argmin(np.abs(roots - value))]


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def flexible(result):
    """Natural frequencies [rad/s] of the modes that are not rigid-body modes."""
    return result.natural_frequencies[[kind != "rigid" for kind in result.kinds]]


def rigid_modes(result):
    """Number of rigid-body modes reported, checking that they come first.

    A free rotation is a double eigenvalue lambda = 0 of the quadratic problem, reported twice
    (position and velocity of the free rotation).
    """
    count = result.kinds.count("rigid")
    assert result.kinds[:count] == ("rigid",) * count
    return count


def exudyn_frequencies(mbs):
    """Undamped natural frequencies [rad/s] by Exudyn's own solver (constraint null space by SVD), sorted."""
    mbs.Assemble()
    squared, _ = mbs.ComputeODE2Eigenvalues()
    return np.sqrt(np.abs(squared))


def exudyn_eigenvalues(mbs):
    """Damped eigenvalues (Im >= 0) by Exudyn's own solver, sorted by |lambda|."""
    mbs.Assemble()
    values, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    values = values[values.imag >= 0]
    return values[np.argsort(np.abs(values))]


# (id, builder arguments beyond ARM, reference arguments beyond ARM, number of rigid-body modes)
KP_SPRING = 10.0 * ARM["EI"] / ARM["length"]  # kp L / EI = 10
CASES = [
    ("clamped", dict(hub_inertia=0.02, kp=1e6 * ARM["EI"] / ARM["length"]), dict(kp=np.inf), 0),
    ("pinned", dict(hub_inertia=0.0, kp=0.0), dict(), 1),
    ("spring", dict(hub_inertia=0.0, kp=KP_SPRING), dict(kp=KP_SPRING), 0),
    ("spring+hub", dict(hub_inertia=0.02, kp=KP_SPRING), dict(kp=KP_SPRING, hub_inertia=0.02), 0),
    (
        "spring+hub+tip",
        dict(hub_inertia=0.02, tip_mass=0.1, kp=KP_SPRING),
        dict(kp=KP_SPRING, hub_inertia=0.02, tip_mass=0.1),
        0,
    ),
    ("free hub", dict(hub_inertia=0.02, kp=0.0), dict(hub_inertia=0.02), 1),
    ("stiff spring+tip", dict(hub_inertia=0.0, tip_mass=0.25, kp=100 * KP_SPRING), dict(kp=100 * KP_SPRING, tip_mass=0.25), 0),
]
CASE_IDS = [case[0] for case in CASES]


# --------------------------------------------------------------------------
# the reference solver reproduces the textbook limits
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "beam, beta",
    [
        (dict(kp=np.inf), BETA_CLAMPED_FREE),
        (dict(kp=1e9), BETA_CLAMPED_FREE),
        (dict(kp=0.0, hub_inertia=1e6), BETA_CLAMPED_FREE),
        (dict(kp=0.0), BETA_PINNED_FREE),
    ],
    ids=["clamped kp=inf", "kp->inf", "J->inf", "pinned kp=0"],
)
def test_reference_limits(beam, beta):
    """Blevins Table 8-1: clamped-free beta L = 1.875104, 4.694091, 7.854757; pinned-free 3.926602, 7.068583, 10.210176 (rel 1e-7)."""
    assert_allclose(undamped_frequencies(3, **ARM, **beam), beta**2 * OMEGA_SCALE, rtol=1e-7)


@pytest.mark.parametrize("ratio", [0.3, 10.0, 100.0], ids=["kL/EI=0.3", "kL/EI=10", "kL/EI=100"])
def test_reference_rotational_spring_closed_form(ratio):
    """Spring-hinged free beam (Rao and Mirza 1989, J=m=0): K (1 + cos l cosh l) + l (cos l sinh l - sin l cosh l) = 0, K = kL/EI.

    K = 0 gives tan l = tanh l (pinned-free), K -> inf 1 + cos l cosh l = 0 (clamped-free).
    """
    f = lambda lam: ratio * (1 + np.cos(lam) * np.cosh(lam)) + lam * (np.cos(lam) * np.sinh(lam) - np.sin(lam) * np.cosh(lam))  # noqa: E731
    lam = np.sqrt(undamped_frequencies(3, **ARM, kp=ratio * ARM["EI"] / ARM["length"]) / OMEGA_SCALE)
    assert_allclose(f(lam) / np.cosh(lam), 0.0, atol=1e-9)
    assert np.all(np.diff(lam) > 1.0)  # three distinct roots, not one found three times


@pytest.mark.parametrize("ratio", [0.2, 1.0, 5.0], ids=["m/rhoAL=0.2", "m/rhoAL=1", "m/rhoAL=5"])
def test_reference_tip_mass_closed_form(ratio):
    """Clamped-free beam with a tip mass (Blevins Ch. 8): 1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0, mu = m / (rhoA L).

    Checks the sign of the tip-mass condition EI w'''(L) = -m omega^2 w(L): mass lowers every frequency.
    """
    f = lambda lam: 1 + np.cos(lam) * np.cosh(lam) + ratio * lam * (np.cos(lam) * np.sinh(lam) - np.sin(lam) * np.cosh(lam))  # noqa: E731
    tip_mass = ratio * ARM["rhoA"] * ARM["length"]
    lam = np.sqrt(undamped_frequencies(3, **ARM, kp=np.inf, tip_mass=tip_mass) / OMEGA_SCALE)
    assert_allclose(f(lam) / np.cosh(lam), 0.0, atol=1e-9)
    assert np.all(lam < BETA_CLAMPED_FREE)


# --------------------------------------------------------------------------
# acceptance through exumodal's API
# --------------------------------------------------------------------------


def test_clamped_limit(mbs):
    """kp -> inf (kp L / EI = 1e6): the first three bending frequencies against clamped-free, Blevins Table 8-1.

    rtol 1e-4: the 16-element mesh's error (below 1e-4, test_exudyn_mesh_convergence) plus the finite kp's
    -2e-6 (the frequency equation at kp L / EI = 1e6); measured -6.2e-6, -1.9e-5, +4.0e-5."""
    flexible_arm.build(mbs, **ARM, hub_inertia=0.02, kp=1e6 * ARM["EI"] / ARM["length"], sensor="hub")
    result = exumodal.modal_analysis(mbs, n_modes=3)
    assert result.kinds == ("oscillatory",) * 3
    assert_allclose(result.natural_frequencies, BETA_CLAMPED_FREE**2 * OMEGA_SCALE, rtol=1e-4)


def test_pinned_limit(mbs):
    """kp = 0, J = 0: a rigid-body mode (lambda = 0, reported twice), then the pinned-free beta L = 3.926602, 7.068583, 10.210176 (Blevins Table 8-1).

    rtol 3e-4: the 16-element mesh's error, measured -1.2e-5, +2.1e-5 and +2.24e-4 (the third mode, beta L = 10.2,
    has the largest; Exudyn's own solver gives the same)."""
    flexible_arm.build(mbs, **ARM, hub_inertia=0.0, kp=0.0)
    result = exumodal.modal_analysis(mbs, n_modes=5)
    assert rigid_modes(result) == 2
    assert_allclose(flexible(result)[:3], BETA_PINNED_FREE**2 * OMEGA_SCALE, rtol=3e-4)


@pytest.mark.parametrize("arm, beam, rigid", [case[1:] for case in CASES], ids=CASE_IDS)
def test_frequency_equation(mbs, arm, beam, rigid):
    """Hub PD (kd = 0) as a rotational spring, with hub inertia and tip mass: the first three frequencies
    against the roots of the 4x4 boundary-condition determinant (rel 3e-4: the 16-element mesh's error, measured
    at most 2.24e-4, the pinned case's third mode; 4.3e-5 in the other cases)."""
    flexible_arm.build(mbs, **ARM, **arm, sensor="hub")
    result = exumodal.modal_analysis(mbs, n_modes=5)
    assert rigid_modes(result) == 2 * rigid
    assert_allclose(flexible(result)[:3], undamped_frequencies(3, **ARM, **beam), rtol=3e-4)


@pytest.mark.parametrize("kp, kd", [(1.0, 0.1), (100.0, 0.1), (1e4, 10.0)], ids=["soft", "medium", "stiff"])
def test_collocated_pd_is_stable(mbs, kp, kd):
    """A collocated PD with kp, kd > 0 is passive: every mode of the closed loop decays or is undamped (Re lambda <= 0)."""
    flexible_arm.build(mbs, **ARM, hub_inertia=0.02, kp=kp, kd=kd, sensor="hub")
    result = exumodal.modal_analysis(mbs)
    assert result.is_stable
    assert result.kinds.count("rigid") == 0


# the non-collocated loop: tip displacement sensed, torque at the hub, Kelvin-Voigt damping in the beam
TIP_LOOP = dict(hub_inertia=0.02, kd=0.1, bending_damping=0.02, sensor="tip")
KP_STABLE, KP_UNSTABLE = 10.0, 25.0  # N (= N m/m); the loop turns unstable at kp = 22.52 N


@pytest.mark.parametrize("kp, stable", [(KP_STABLE, True), (KP_UNSTABLE, False)], ids=["kp=10 stable", "kp=25 unstable"])
def test_tip_sensed_instability(mbs, kp, stable):
    """Tip-displacement PD on the hub (non-collocated, non-minimum-phase, Cannon and Schmitz 1984):
    stable at kp = 10 N, unstable at kp = 25 N; the eigenvalues below 150 rad/s agree with the complex
    roots of the Euler-Bernoulli frequency equation with the same feedback (rel 1e-4)."""
    flexible_arm.build(mbs, **ARM, **TIP_LOOP, kp=kp)
    result = exumodal.modal_analysis(mbs)
    assert result.is_stable is stable
    assert result.kinds.count("unstable") == (0 if stable else 1)
    reference = complex_roots(150.0, **ARM, **TIP_LOOP, kp=kp)
    low = result.eigenvalues[(np.abs(result.eigenvalues) < 150.0) & (result.eigenvalues.imag > 0)]
    assert len(low) == len(reference) == 3
    assert_allclose(low, [nearest(reference, value) for value in low], rtol=1e-4)
    assert bool(np.any(reference.real > 0)) is not stable


# --------------------------------------------------------------------------
# the transient grows at the unstable eigenvalue's rate
# --------------------------------------------------------------------------

STEP, END_TIME = 1e-3, 3.0


def growth_rate(times, signal, start):
    """Slope of a linear fit of log |peak| over time (peaks of |signal| after ``start``, parabolically refined)."""
    magnitude = np.abs(signal)
    i = np.flatnonzero((magnitude[1:-1] > magnitude[:-2]) & (magnitude[1:-1] >= magnitude[2:])) + 1
    a, b, c = magnitude[i - 1], magnitude[i], magnitude[i + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    peaks, peak_times = b - 0.25 * (a - c) * shift, times[i] + shift * (times[1] - times[0])
    keep = peak_times > start
    assert keep.sum() >= 10
    return np.polyfit(peak_times[keep], np.log(peaks[keep]), 1)[0], 2 * np.mean(np.diff(peak_times[keep]))


@pytest.fixture(scope="module")
def unstable_transient():
    """The tip-sensed arm at kp = 25 N, started by a rigid rotation at 1e-5 rad/s (no strain at t = 0).

    exumodal.simulate: generalized-alpha with spectral radius 1 (no numerical damping), constant step
    1 ms, every step stored; the tip's y grows from 1e-8 m to about 1e-2 m (linear range).
    """
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    arm = flexible_arm.build(mbs, **ARM, **TIP_LOOP, kp=KP_UNSTABLE)
    rate = 1e-5
    for node in arm.nodes:
        x = mbs.GetNode(node)["referenceCoordinates"][0]
        mbs.SetNodeParameter(node, "initialVelocities", [0.0, x * rate, rate])
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    # the stiff axial/shear terms put the force residual's round-off above absoluteTolerance: converge on increments
    settings.timeIntegration.newton.residualMode = 1
    settings.timeIntegration.newton.useModifiedNewton = False  # modified Newton's small increments are no small error
    history = exumodal.simulate(mbs, END_TIME, step=STEP, settings=settings)  # spectral radius 1: no numerical damping
    container.Reset()
    return history.time, history.coordinates[:, history.column(f"node{int(arm.tip_node)}/q1")]


def test_transient_growth_matches_modal(mbs, unstable_transient):
    """The envelope of the tip-sensed transient at kp = 25 N grows at Re lambda of exumodal's unstable mode (rel 1e-2),
    and oscillates at its Im lambda (rel 1e-2)."""
    flexible_arm.build(mbs, **ARM, **TIP_LOOP, kp=KP_UNSTABLE)
    result = exumodal.modal_analysis(mbs)
    unstable = result.eigenvalues[[kind == "unstable" for kind in result.kinds]]
    assert len(unstable) == 1
    rate, period = growth_rate(*unstable_transient, start=END_TIME / 3)
    assert_allclose(rate, unstable[0].real, rtol=1e-2)
    assert_allclose(period, 2 * np.pi / unstable[0].imag, rtol=1e-2)


def test_transient_growth_matches_beam_theory(unstable_transient):
    """The same transient's growth rate against the unstable complex root of the Euler-Bernoulli frequency equation (rel 1e-2)."""
    reference = complex_roots(150.0, **ARM, **TIP_LOOP, kp=KP_UNSTABLE)
    unstable = reference[reference.real > 0]
    assert len(unstable) == 1
    rate, period = growth_rate(*unstable_transient, start=END_TIME / 3)
    assert_allclose(rate, unstable[0].real, rtol=1e-2)
    assert_allclose(period, 2 * np.pi / unstable[0].imag, rtol=1e-2)


# --------------------------------------------------------------------------
# the model itself, by Exudyn's own eigen-solver
# --------------------------------------------------------------------------


@pytest.mark.parametrize("arm, beam, rigid", [case[1:] for case in CASES], ids=CASE_IDS)
def test_exudyn_frequency_equation(mbs, arm, beam, rigid):
    """Exudyn's constrained eigen-solver on the same models: the first three frequencies against the frequency equation
    (rel 3e-4, the mesh's error as in test_frequency_equation; measured at most 2.24e-4)."""
    flexible_arm.build(mbs, **ARM, **arm, sensor="hub")
    frequencies = exudyn_frequencies(mbs)
    assert np.all(frequencies[:rigid] < 1e-2 * frequencies[rigid])  # zero within round-off
    assert_allclose(frequencies[rigid : rigid + 3], undamped_frequencies(3, **ARM, **beam), rtol=3e-4)


def test_exudyn_mesh_convergence():
    """Clamped limit, 2, 4, 8, 16 quadratic elements: the error of the first three frequencies against
    clamped-free (Blevins Table 8-1) falls with the mesh; at 16 (the default) it is below 1e-4 (0.5% required),
    and 16 and 32 elements agree to 1e-4 (converged)."""
    clamped = dict(**ARM, hub_inertia=0.02, kp=1e6 * ARM["EI"] / ARM["length"])
    exact = BETA_CLAMPED_FREE**2 * OMEGA_SCALE
    errors = []
    for n in (2, 4, 8, 16, 32):
        container = exu.SystemContainer()
        system = container.AddSystem()
        flexible_arm.build(system, **clamped, n_elements=n)
        errors.append(exudyn_frequencies(system)[:3] / exact - 1)
        container.Reset()
    errors = np.abs(np.array(errors))
    assert np.all(np.diff(errors[:4, 2]) < 0)  # mode 3 converges monotonically up to 16 elements
    assert np.all(errors[3] < 1e-4)
    assert_allclose(errors[4], errors[3], atol=1e-4)


def test_exudyn_linear_elements_converge_slower(mbs):
    """2-node elements (element_order=1) converge with h^2: 16 of them leave the clamped third frequency 2-4% high
    (Blevins Table 8-1), the reason for the quadratic default."""
    flexible_arm.build(mbs, **ARM, hub_inertia=0.02, kp=1e6 * ARM["EI"] / ARM["length"], n_elements=16, element_order=1)
    error = exudyn_frequencies(mbs)[2] / (BETA_CLAMPED_FREE[2] ** 2 * OMEGA_SCALE) - 1
    assert 0.02 < error < 0.04


@pytest.mark.parametrize(
    "loop",
    [dict(TIP_LOOP, kp=KP_STABLE), dict(TIP_LOOP, kp=KP_UNSTABLE), dict(hub_inertia=0.02, kp=20.0, kd=0.5, sensor="hub")],
    ids=["tip kp=10", "tip kp=25", "hub PD"],
)
def test_exudyn_damped_eigenvalues(mbs, loop):
    """Exudyn's complex eigenvalues (controller included, as native items) against the complex roots of the frequency equation (rel 1e-4)."""
    flexible_arm.build(mbs, **ARM, **loop)
    values = exudyn_eigenvalues(mbs)
    low = values[(np.abs(values) < 150.0) & (values.imag > 0)]
    reference = complex_roots(150.0, **ARM, **loop)
    assert len(low) == len(reference) == 3
    assert_allclose(low, [nearest(reference, value) for value in low], rtol=1e-4)


# --------------------------------------------------------------------------
# the example
# --------------------------------------------------------------------------


def test_example(capsys):
    """examples/flexible_arm.py: hub PD kp = 20 N m/rad, kd = 0.5 N m s/rad; its three lowest closed-loop eigenvalues
    against the complex roots of the frequency equation (rel 1e-4); classically the hub is free (a rigid mode)."""
    spec = importlib.util.spec_from_file_location("example_flexible_arm", EXAMPLES / "flexible_arm.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main()
    parameters = dict(module.PARAMETERS)
    beam = {key: parameters.pop(key) for key in ("length", "EI", "rhoA")}
    reference = complex_roots(150.0, **beam, **parameters)
    low = result.eigenvalues[:3]
    assert np.all(low.imag > 0)
    assert_allclose(low, [nearest(reference, value) for value in low], rtol=1e-4)
    assert result.is_stable
    assert "rigid" in capsys.readouterr().out


# --------------------------------------------------------------------------
# handles and argument checks
# --------------------------------------------------------------------------


@pytest.mark.parametrize("sensor, coordinate", [("hub", (0, 2)), ("tip", (-1, 1)), ("tip_angle", (-1, 2))], ids=["hub", "tip", "tip_angle"])
def test_handles(mbs, sensor, coordinate):
    """Sensor and actuator are MarkerNodeCoordinate on (node, coordinate); the joint fixes x and y of the hub node."""
    arm = flexible_arm.build(mbs, n_elements=4, kp=-2.0, kd=0.1, sensor=sensor, tip_mass=0.1)
    assert len(arm.nodes) == 9 and len(arm.elements) == 4
    node, local = coordinate
    assert arm.controller.sensor_coordinate == (arm.nodes[node], local)
    assert arm.controller.actuator_coordinate == (arm.hub_node, 2)
    assert arm.controller.sensor == arm.sensor_marker
    assert arm.controller.kp == -2.0  # negative gains are allowed
    constrained = set()
    for item in arm.joint:
        ground, moving = mbs.GetObject(item)["markerNumbers"]
        marker = mbs.GetMarker(moving)
        constrained.add((int(marker["nodeNumber"]), int(marker["coordinate"])))
    assert constrained == {(arm.hub_node, 0), (arm.hub_node, 1)}
    assert int(mbs.GetObject(arm.hub)["nodeNumber"]) == arm.hub_node
    assert int(mbs.GetObject(arm.tip_body)["nodeNumber"]) == arm.tip_node


def test_no_controller_without_gains(mbs):
    arm = flexible_arm.build(mbs, n_elements=2)
    assert arm.controller is None and arm.tip_body is None
    assert exumodal.controllers_of(mbs) == ()


REJECTED = [
    ("n_elements", 0, ParameterError, "n_elements must be >= 1"),
    ("n_elements", 2.5, InputTypeError, "n_elements must be an integer"),
    ("length", 0.0, ParameterError, "length must be > 0"),
    ("EI", -1.0, ParameterError, "EI must be > 0"),
    ("rhoA", 0.0, ParameterError, "rhoA must be > 0"),
    ("hub_inertia", -0.1, ParameterError, "hub_inertia must be >= 0"),
    ("tip_mass", -1.0, ParameterError, "tip_mass must be >= 0"),
    ("kp", float("nan"), ParameterError, "kp must be finite"),
    ("kd", "1", InputTypeError, "kd must be a real number"),
    ("sensor", "base", ParameterError, "sensor must be one of"),
    ("sensor", 1, InputTypeError, "sensor must be a string"),
    ("EA", 0.0, ParameterError, "EA must be > 0"),
    ("GA", -1.0, ParameterError, "GA must be > 0"),
    ("rotary_inertia", -1.0, ParameterError, "rotary_inertia must be >= 0"),
    ("bending_damping", -1.0, ParameterError, "bending_damping must be >= 0"),
    ("element_order", 3, ParameterError, "element_order must be 1"),
]


@pytest.mark.parametrize("argument, value, error, match", REJECTED, ids=[f"{case[0]}={case[1]!r}" for case in REJECTED])
def test_rejects_impossible_parameters(mbs, argument, value, error, match):
    with pytest.raises(error, match=f"flexible_arm.build: {match}"):
        flexible_arm.build(mbs, **{argument: value})

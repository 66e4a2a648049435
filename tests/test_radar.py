"""Verification of the satellite-tracking radar (models/radar.py).

Independent references, none of them computed by exumodal or Exudyn:

- the mass matrix assembled by hand from rigid-body kinematics: per body
  sum(m Jv^T Jv + Jw^T R I R^T Jw), the joint axes a_j and origins p_j
  chained through the joints, Jw = [a_j], Jv = [a_j x (c - p_j)] (e.g.
  Siciliano et al., "Robotics: Modelling, Planning and Control", 2009,
  Sec. 7.2); the stiffness of the mast's foot less the gravity softening
  g sum(m z) of an inverted pendulum; the PD gains on the joint coordinates;
- for a rigid mast, Lagrange's equations of the two servo axes of a balanced
  dish with principal inertias (J_el about the elevation axis, J_bore about the
  boresight, J_cross about the third axis) on a turntable (J_tt about the
  vertical):

      J_az(el) az'' + J_az'(el) el' az' = tau_az,    J_az(el) = J_tt + J_bore sin^2 el + J_cross cos^2 el
      J_el el'' - J_az'(el) az'^2 / 2 = tau_el,       tau = kp (ref - angle) + kd (ref' - rate)

  whose linearization at rest gives the closed forms |lambda| = sqrt(kp / J),
  zeta = kd / (2 sqrt(kp J)) per axis, and which scipy integrates for the
  tracking run;
- for the transient: the trapezoidal rule's image of an eigenvalue,
  lambda_h = (2 / h) atanh(lambda h / 2) (its sampled pole is
  z = (1 + lambda h / 2) / (1 - lambda h / 2)), which is what a sampled free
  response shows; Exudyn's generalized-alpha with spectral radius 1 is
  Newmark's average acceleration, the trapezoidal rule for M q'' + D q' + K q = 0.
"""

import importlib.util
import inspect
import math
import re
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
import scipy.linalg
from exudyn.itemInterface import SensorKinematicTree
from helpers import companion_eigenvalues, read_rrd, rrd_verifies, upper_half
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import exumodal
from exumodal.errors import InputTypeError, ParameterError
from exumodal.linearize import global_index
from exumodal.models import radar
from exumodal.verify import verify

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: the radar of all tests (passed explicitly, independent of the builder's defaults)
RADAR = dict(
    mast_height=5.0,
    mast_mass=500.0,
    mast_inertia=(1060.0, 1060.0, 45.0),
    mast_stiffness=8.0e6,
    mast_damping=8.0e3,
    turntable_mass=200.0,
    turntable_inertia=(100.0, 100.0, 150.0),
    turntable_com_height=0.5,
    elevation_height=1.0,
    dish_mass=300.0,
    dish_inertia=(300.0, 600.0, 300.0),
    gravity=9.81,
    azimuth_kp=2.4e4,
    azimuth_kd=3.8e3,
    elevation_kp=1.8e4,
    elevation_kd=2.3e3,
)
#: a torsionally flexible mast: its torsion mode is near 17 Hz
TORSION = dict(torsion_stiffness=5.0e5, torsion_damping=50.0)
#: the dish's principal inertias (about the elevation axis, the boresight, the cross axis) and the turntable's about z
J_EL, J_BORE, J_CROSS = RADAR["dish_inertia"]
J_TT = RADAR["turntable_inertia"][2]
#: g sum(m z): the gravity softening of each bending coordinate [N m/rad]
GRAVITY_STIFFNESS = RADAR["gravity"] * (
    RADAR["mast_mass"] * RADAR["mast_height"] / 2
    + RADAR["turntable_mass"] * (RADAR["mast_height"] + RADAR["turntable_com_height"])
    + RADAR["dish_mass"] * (RADAR["mast_height"] + RADAR["elevation_height"])
)
STEP = 5e-4


def azimuth_inertia(elevation):
    """J_az(el) = J_tt + J_bore sin^2 el + J_cross cos^2 el: the turntable and dish about the vertical axis."""
    return J_TT + J_BORE * np.sin(elevation) ** 2 + J_CROSS * np.cos(elevation) ** 2


def azimuth_inertia_slope(elevation):
    """dJ_az / d el = (J_bore - J_cross) sin 2 el."""
    return (J_BORE - J_CROSS) * np.sin(2 * elevation)


def build(mbs, **kwargs):
    return radar.build(mbs, **{**RADAR, **kwargs})


def mode_of(modes, label):
    """The index of the mode whose shape lies most in the coordinate ``label``."""
    share = np.abs(modes.shapes[list(modes.labels).index(label)]) / np.linalg.norm(modes.shapes, axis=0)
    return int(np.argmax(share))


def trapezoidal_image(eigenvalue, step):
    """What a trapezoidal-rule transient shows of a mode: lambda_h = (2 / h) atanh(lambda h / 2)."""
    return 2.0 / step * np.arctanh(eigenvalue * step / 2.0)


# --------------------------------------------------------------------------
# the reference: rigid-body kinematics by hand
# --------------------------------------------------------------------------

_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def rotation(axis, angle):
    """Rotation matrix about a unit axis (Rodrigues' formula)."""
    a = _AXES[axis]
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * skew @ skew


def hand_mass_matrix(azimuth, elevation, torsion):
    """M of the joint coordinates at rest at a pointing, mast upright, from the bodies' Jacobians."""
    p = RADAR
    joints = [("z", [0.0, 0.0, 0.0], 0.0)] if torsion else []  # (axis, offset from the previous joint, angle)
    joints += [("x", [0.0, 0.0, 0.0], 0.0), ("y", [0.0, 0.0, 0.0], 0.0)]
    joints += [("z", [0.0, 0.0, p["mast_height"]], azimuth), ("x", [0.0, 0.0, p["elevation_height"]], elevation)]
    n = len(joints)
    # body: (joint it rides on, mass, centre of mass and inertia in that joint's frame)
    bodies = [
        (n - 3, p["mast_mass"], [0.0, 0.0, p["mast_height"] / 2], np.diag(p["mast_inertia"])),
        (n - 2, p["turntable_mass"], [0.0, 0.0, p["turntable_com_height"]], np.diag(p["turntable_inertia"])),
        (n - 1, p["dish_mass"], [0.0, 0.0, 0.0], np.diag(p["dish_inertia"])),
    ]
    R, origin, axes, origins, frames = np.eye(3), np.zeros(3), [], [], []
    for axis, offset, angle in joints:
        origin = origin + R @ np.array(offset)
        axes.append(R @ _AXES[axis])
        origins.append(origin)
        R = R @ rotation(axis, angle)
        frames.append(R)
    M = np.zeros((n, n))
    for joint, mass, com, inertia in bodies:
        centre = origins[joint] + frames[joint] @ np.array(com)
        Jw, Jv = np.zeros((3, n)), np.zeros((3, n))
        for j in range(joint + 1):
            Jw[:, j] = axes[j]
            Jv[:, j] = np.cross(axes[j], centre - origins[j])
        M += mass * Jv.T @ Jv + Jw.T @ frames[joint] @ inertia @ frames[joint].T @ Jw
    return M


def hand_damping_stiffness(torsion, include_controllers):
    """D, K: the mast's foot springs (less gravity on the bending coordinates), the PD gains on the servo angles."""
    p = RADAR
    stiffness = ([TORSION["torsion_stiffness"]] if torsion else []) + [p["mast_stiffness"] - GRAVITY_STIFFNESS] * 2
    damping = ([TORSION["torsion_damping"]] if torsion else []) + [p["mast_damping"]] * 2
    on = 1.0 if include_controllers else 0.0
    K = np.diag(stiffness + [on * p["azimuth_kp"], on * p["elevation_kp"]])
    D = np.diag(damping + [on * p["azimuth_kd"], on * p["elevation_kd"]])
    return D, K


# --------------------------------------------------------------------------
# geometry and linearized matrices
# --------------------------------------------------------------------------

POINTINGS = [(0.0, 0.0), (0.4, 0.7), (-2.0, 1.2), (3.0, math.pi / 2)]
POINTING_IDS = ["north-horizon", "az23-el40", "az-115-el69", "zenith"]


@pytest.mark.parametrize("azimuth, elevation", POINTINGS, ids=POINTING_IDS)
def test_boresight_follows_the_documented_convention(mbs, azimuth, elevation):
    """boresight = (-sin az cos el, cos az cos el, sin el): the dish link's local y axis, by Exudyn's own sensor."""
    handles = build(mbs, azimuth_reference=azimuth, elevation_reference=elevation)
    dish = handles.coordinate("elevation")  # link i moves with joint i
    sensors = [
        mbs.AddSensor(
            SensorKinematicTree(
                objectNumber=handles.tree, linkNumber=dish, localPosition=point, outputVariableType=exu.OutputVariableType.Position, storeInternal=True
            )
        )
        for point in ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    ]
    mbs.Assemble()
    centre, ahead = (np.array(mbs.GetSensorValues(sensor, configuration=exu.ConfigurationType.Initial)) for sensor in sensors)
    expected = [-math.sin(azimuth) * math.cos(elevation), math.cos(azimuth) * math.cos(elevation), math.sin(elevation)]
    assert_allclose(ahead - centre, expected, rtol=0, atol=1e-14)
    # the dish's centre (on the elevation axis) is at the mast height plus the yoke's
    assert_allclose(centre, [0.0, 0.0, RADAR["mast_height"] + RADAR["elevation_height"]], rtol=0, atol=1e-14)


@pytest.mark.parametrize("torsion", [False, True], ids=["torsion-rigid", "torsion-flexible"])
@pytest.mark.parametrize("azimuth, elevation", POINTINGS, ids=POINTING_IDS)
def test_linearized_matrices_by_hand(mbs, azimuth, elevation, torsion):
    """M, D, K of the closed loop at rest at a pointing against hand-assembled ones; eigenvalues by numpy.

    Tolerances: M is Exudyn's composite-rigid-body mass matrix (analytic), equal to round-off;
    the tree's gravity terms in K come from Exudyn's numerical differentiation (errors of about 1e-3
    N m/rad out of g sum(m z) = 4.07e4 N m/rad were seen), so K is compared to 1e-6 of that.
    """
    handles = build(mbs, azimuth_reference=azimuth, elevation_reference=elevation, **(TORSION if torsion else {}))
    lin = exumodal.linearize(mbs)
    expected_names = (("torsion",) if torsion else ()) + ("bend_x", "bend_y", "azimuth", "elevation")
    assert handles.coordinate_names == expected_names
    assert lin.labels == tuple(handles.label(name) for name in expected_names)
    M = hand_mass_matrix(azimuth, elevation, torsion)
    D, K = hand_damping_stiffness(torsion, include_controllers=True)
    assert_allclose(lin.M, M, rtol=0, atol=1e-12 * np.abs(M).max())
    assert_allclose(lin.D, D, rtol=0, atol=1e-9 * np.abs(D).max())
    assert_allclose(lin.K, K, rtol=0, atol=1e-6 * GRAVITY_STIFFNESS)
    result = exumodal.solve_modes(lin)
    assert result.is_stable and all(kind == "oscillatory" for kind in result.kinds)
    assert_allclose(np.sort_complex(result.eigenvalues), upper_half(companion_eigenvalues(M, D, K)), rtol=1e-9)


@pytest.mark.parametrize("torsion", [False, True], ids=["torsion-rigid", "torsion-flexible"])
def test_controllers_add_their_gains_on_the_joint_coordinates(mbs, torsion):
    """include_controllers=True minus False: kp and kd on the diagonal at azimuth and elevation, nothing else.

    The mechanics-only analysis has the two servo axes free (two double zeros: 4 rigid-body modes)."""
    handles = build(mbs, azimuth_reference=0.4, elevation_reference=0.7, **(TORSION if torsion else {}))
    closed, open_ = exumodal.linearize(mbs), exumodal.linearize(mbs, include_controllers=False)
    gains_K, gains_D = np.zeros_like(closed.K), np.zeros_like(closed.D)
    for axis, controller in (("azimuth", handles.azimuth_controller), ("elevation", handles.elevation_controller)):
        i = global_index(mbs, handles.node, handles.coordinate(axis))
        gains_K[i, i], gains_D[i, i] = RADAR[f"{axis}_kp"], RADAR[f"{axis}_kd"]
        assert controller.sensor_coordinate == controller.actuator_coordinate == (handles.node, handles.coordinate(axis))
        assert controller.sensor == handles.marker(axis) and controller.name == axis
    assert_allclose(closed.K - open_.K, gains_K, rtol=0, atol=1e-9 * RADAR["azimuth_kp"])
    assert_allclose(closed.D - open_.D, gains_D, rtol=0, atol=1e-9 * RADAR["azimuth_kd"])
    assert_allclose(closed.M, open_.M, rtol=0, atol=0)
    classical = exumodal.solve_modes(open_)
    assert classical.kinds.count("rigid") == 4
    assert classical.kinds.count("oscillatory") == len(handles.coordinate_names) - 2


@pytest.mark.parametrize("torsion", [False, True], ids=["torsion-rigid", "torsion-flexible"])
@pytest.mark.parametrize("elevation", [0.0, math.pi / 6, math.pi / 3, math.pi / 2], ids=["el0", "el30", "el60", "el90"])
def test_stiff_mast_closed_form(mbs, elevation, torsion):
    """A (nearly) rigid mast: per servo axis lambda = -kd / 2J + i sqrt(kp / J - (kd / 2J)^2).

    J = J_az(el) for the azimuth, J_el for the elevation. With foot stiffnesses of 1e12 N m/rad the
    mast's share is of order kp / k = 2e-8 (a 4e-9 difference was seen), hence rtol 1e-6."""
    stiff = dict(mast_stiffness=1e12, torsion_stiffness=1e12 if torsion else None)
    handles = build(mbs, azimuth_reference=0.3, elevation_reference=elevation, **stiff)
    result = exumodal.modal_analysis(mbs)
    for axis, inertia in (("azimuth", azimuth_inertia(elevation)), ("elevation", J_EL)):
        kp, kd = RADAR[f"{axis}_kp"], RADAR[f"{axis}_kd"]
        expected = complex(-kd / (2 * inertia), math.sqrt(kp / inertia - (kd / (2 * inertia)) ** 2))
        mode = mode_of(result, handles.label(axis))
        assert_allclose(result.eigenvalues[mode], expected, rtol=1e-6)
        assert_allclose(result.natural_frequencies[mode], math.sqrt(kp / inertia), rtol=1e-6)
        assert_allclose(result.damping_ratios[mode], kd / (2 * math.sqrt(kp * inertia)), rtol=1e-6)


def test_negative_gain_is_unstable(mbs):
    """Positive feedback on the azimuth (kp < 0, stiff mast): a real root +sqrt(|kp| / J_az) for small kd."""
    handles = build(mbs, mast_stiffness=1e12, azimuth_kp=-1e3, azimuth_kd=0.0, elevation_reference=0.5)
    result = exumodal.modal_analysis(mbs)
    assert not result.is_stable
    (mode,) = [i for i, kind in enumerate(result.kinds) if kind == "unstable"]
    shape = result.shapes[:, mode]
    assert abs(shape[list(result.labels).index(handles.label("azimuth"))]) >= 0.99 * np.linalg.norm(shape)  # the azimuth swings
    assert_allclose(result.eigenvalues[mode], math.sqrt(1e3 / azimuth_inertia(0.5)), rtol=1e-6)


# --------------------------------------------------------------------------
# a meshed mast: the rigid finite element method against the Euler-Bernoulli beam
# --------------------------------------------------------------------------


def cantilever_with_tip_body(EI, mass_per_length, length, tip, count):
    """The ``count`` lowest circular frequencies of a clamped Euler-Bernoulli beam with a rigid body at its free end.

    ``tip`` = (M, S, J): the body's mass, first and second moments about the beam's tip, its inertia
    for (deflection W, slope W'). W = a (cosh bx - cos bx) + b (sinh bx - sin bx) is clamped at
    x = 0; the stationarity of U - omega^2 T gives at x = L

        EI W''' + omega^2 (M W + S W') = 0,    EI W'' - omega^2 (S W + J W') = 0

    with b^4 = omega^2 m / EI: the roots of the 2 x 2 determinant in b, bracketed on a fine grid
    (checked: 1 + cos cosh = 0 without a body, b L = 1.24792 for a tip mass M = m L, Blevins, Table 8-8).
    """
    M, S, J = tip

    def determinant(b):
        w2 = EI * b**4 / mass_per_length
        c, s, ch, sh = np.cos(b * length), np.sin(b * length), np.cosh(b * length), np.sinh(b * length)
        W, W1 = np.array([ch - c, sh - s]), b * np.array([sh + s, ch - c])
        W2, W3 = b**2 * np.array([ch + c, sh + s]), b**3 * np.array([sh - s, ch + c])
        return np.linalg.det(np.array([EI * W3 + w2 * (M * W + S * W1), EI * W2 - w2 * (S * W + J * W1)])) / ch**2

    grid = np.linspace(1e-3, (count + 2) * math.pi / length, 20000)
    values = [determinant(b) for b in grid]
    roots = [brentq(determinant, a, b, xtol=1e-14) for a, b, fa, fb in zip(grid, grid[1:], values, values[1:]) if fa * fb < 0]
    return math.sqrt(EI / mass_per_length) * np.array(roots[:count]) ** 2


def test_cantilever_reference():
    """The reference itself: without a body 1 + cos(bL) cosh(bL) = 0; a tip mass m L: bL = 1.24792 (Blevins, Table 8-8)."""
    roots = np.array([1.8751040687, 4.6940911330, 7.8547574382])
    assert_allclose(cantilever_with_tip_body(1.0, 1.0, 1.0, (0.0, 0.0, 0.0), 3), roots**2, rtol=1e-9)
    assert_allclose(math.sqrt(cantilever_with_tip_body(1.0, 1.0, 1.0, (1.0, 0.0, 0.0), 1)[0]), 1.24792, atol=1e-5)


def bending_y_frequencies(mbs, elements, count):
    """The ``count`` lowest frequencies of the modes in the bend_y coordinates of a radar with a meshed mast."""
    rod = RADAR["mast_mass"] * RADAR["mast_height"] ** 2 / 12
    handles = build(
        mbs, mast_elements=elements, gravity=0.0, mast_damping=0.0, mast_inertia=(rod, rod, 45.0), azimuth_reference=0.0, elevation_reference=0.0
    )
    result = exumodal.modal_analysis(mbs)
    rows = [list(result.labels).index(handles.label(name)) for name in handles.coordinate_names if name.startswith("bend_y")]
    assert len(rows) == elements
    share = np.linalg.norm(result.shapes[rows], axis=0) / np.linalg.norm(result.shapes, axis=0)
    in_plane = share > 1 - 1e-9
    assert in_plane.sum() == elements  # the plane is decoupled at this pointing: one mode per piece
    assert np.all(np.abs(result.damping_ratios[in_plane]) < 1e-8)  # undamped: no mast damping, no servo in the plane
    return np.sort(result.natural_frequencies[in_plane])[:count]


def test_meshed_mast_converges_to_the_beam():
    """A meshed mast's bending modes converge as 1 / N^2 to the Euler-Bernoulli cantilever's with the turntable and dish on top.

    At azimuth 0, elevation 0, without gravity or mast damping, the bend_y plane is decoupled from
    the servos: the turntable and the dish ride on the mast's top as one rigid body. About the top,
    in the plane: M = 200 + 300 kg, S = 200 * 0.5 + 300 * 1.0 kg m (their centres of mass above it),
    J = 100 + 200 * 0.5^2 + 600 + 300 * 1.0^2 kg m^2 (the dish's 600 about its boresight, y).
    The beam: EI = mast_stiffness H / 3, m = 100 kg/m, a thin rod (mast_inertia m H^2 / 12, no
    rotary inertia of the cross-section). Seen: errors 2.1e-4, 7.4e-4, 3.1e-3 (N = 20) and
    5.4e-5, 1.9e-4, 7.7e-4 (N = 40) in the lowest three (2.90, 18.5, 63.1 Hz), ratios 4.001-4.008; the
    Richardson extrapolation (4 f_40 - f_20) / 3 within 2.1e-6 of the beam.
    """
    p = RADAR
    tip = (
        p["turntable_mass"] + p["dish_mass"],
        p["turntable_mass"] * p["turntable_com_height"] + p["dish_mass"] * p["elevation_height"],
        p["turntable_inertia"][1] + p["turntable_mass"] * p["turntable_com_height"] ** 2 + J_BORE + p["dish_mass"] * p["elevation_height"] ** 2,
    )
    beam = cantilever_with_tip_body(p["mast_stiffness"] * p["mast_height"] / 3, p["mast_mass"] / p["mast_height"], p["mast_height"], tip, 3)
    coarse, fine = (bending_y_frequencies(exu.SystemContainer().AddSystem(), elements, 3) for elements in (20, 40))
    assert np.all(np.abs(fine / beam - 1) < 1e-3)
    assert_allclose((coarse - beam) / (fine - beam), 4.0, rtol=5e-3)  # second order
    assert_allclose((4 * fine - coarse) / 3, beam, rtol=1e-5)


def test_meshed_mast_buckling_stiffness():
    """The builder's buckling stiffness of a meshed mast is where Exudyn's linearized stiffness turns singular.

    Exudyn's K of the bend_y coordinates is k A + G in the mast's stiffness k (springs A, gravity
    G from the kinematic tree): two linearizations give A and G, and the largest eigenvalue of
    -G v = k A v the critical k. The builder computes it from its own energy sum; just above it
    the mast stands (one bending mode near 0 Hz), just below the builder refuses."""

    def bend_y_block(stiffness):
        mbs = exu.SystemContainer().AddSystem()
        handles = build(mbs, mast_elements=4, mast_stiffness=stiffness, azimuth_reference=0.0, elevation_reference=0.0)
        lin = exumodal.linearize(mbs)
        rows = [list(lin.labels).index(handles.label(f"bend_y_{i}")) for i in range(1, 5)]
        return lin.K[np.ix_(rows, rows)]

    k1, k2 = 8e6, 1.6e7
    K1, K2 = bend_y_block(k1), bend_y_block(k2)
    springs = (K2 - K1) / (k2 - k1)
    critical = scipy.linalg.eigh(-(K1 - k1 * springs), springs, eigvals_only=True)[-1]
    assert 1e4 < critical < 1e6
    with pytest.raises(ParameterError, match="mast_stiffness about x must exceed the stiffness at which gravity buckles the mast") as refused:
        build(exu.SystemContainer().AddSystem(), mast_elements=4, mast_stiffness=(1 - 1e-5) * critical)
    assert_allclose(float(re.search(r"buckles the mast, (\S+) N m/rad", str(refused.value)).group(1)), critical, rtol=1e-5)  # 6 digits
    mbs = exu.SystemContainer().AddSystem()
    build(mbs, mast_elements=4, mast_stiffness=(1 + 1e-3) * critical, azimuth_reference=0.0, elevation_reference=0.0)
    result = exumodal.modal_analysis(mbs)
    assert result.is_stable
    assert np.min(result.natural_frequencies) < 0.05 * math.sqrt(critical / RADAR["mast_mass"])


def test_one_mast_element_by_hand(mbs):
    """One element: a spring EI / h = mast_stiffness / 3 at half height, carrying the upper half of the mast.

    The stiffness by hand: the spring less gravity's g sum(m z) over what the joint carries, the
    upper half (250 kg, its centre 1.25 m above the joint) and the turntable and dish (2.5 m above
    the joint, plus their heights above the mast's top)."""
    handles = build(mbs, mast_elements=1, azimuth_reference=0.0, elevation_reference=0.0)
    lin = exumodal.linearize(mbs)
    p = RADAR
    half = p["mast_height"] / 2
    carried = p["mast_mass"] / 2 * half / 2 + p["turntable_mass"] * (half + p["turntable_com_height"]) + p["dish_mass"] * (half + p["elevation_height"])
    assert handles.coordinate_names == ("bend_x_1", "bend_y_1", "azimuth", "elevation")
    for name in ("bend_x_1", "bend_y_1"):
        row = list(lin.labels).index(handles.label(name))
        assert_allclose(lin.K[row, row], p["mast_stiffness"] / 3 - p["gravity"] * carried, rtol=1e-7)
        assert_allclose(lin.D[row, row], p["mast_damping"] / 3, rtol=1e-12)


# --------------------------------------------------------------------------
# the transient confirms the modes
# --------------------------------------------------------------------------


@pytest.mark.parametrize("mast, modes, time_step", [({}, 4, STEP), (TORSION, 5, STEP)], ids=["torsion-rigid", "torsion-flexible"])
def test_transient_confirms_the_modes(mbs, mast, modes, time_step):
    """Acceptance: every mode's frequency from a free response within 1e-3 of the modal solve.

    The free response: both references stepped by 1e-6 rad at t = 0 from a fixed pointing
    (constant loads from then on), linearized at its final rest (``at="static"``). The amplitude
    is small because the dish's inertia depends on the elevation (dJ_az/del / J_az = 0.5 /rad
    here): a step of 1e-5 rad moved the identified azimuth mode by 6e-5 through the
    nonlinearity, 1e-6 rad by 5e-6. What remains is the trapezoidal rule's own error, about
    -(omega h)^2 / 12: 7.5e-6 at the mast's 3.1 Hz, and at the torsion mode (15.3 Hz damped,
    zeta = 0.41) 8e-5 in frequency and 1.6e-4 in damping ratio. Against the rule's image of the
    modal eigenvalue the transient agrees to 2e-5 (seen: 7e-6, the azimuth mode).
    """
    pointing, step = (0.3, 0.6), 1e-6
    handles = build(
        mbs,
        azimuth=pointing[0],
        elevation=pointing[1],
        azimuth_reference=pointing[0] + step,
        elevation_reference=pointing[1] + step,
        **mast,
    )
    result = verify(mbs, 5.0, time_step, at="static")
    # the static equilibrium is the commanded pointing with the mast upright
    commanded = np.zeros(len(handles.coordinate_names))
    commanded[[handles.coordinate("azimuth"), handles.coordinate("elevation")]] = pointing[0] + step, pointing[1] + step
    at_commanded = exumodal.modal_analysis(mbs, at=(commanded, np.zeros_like(commanded)))
    assert_allclose(result.modal.eigenvalues, at_commanded.eigenvalues, rtol=1e-9)
    assert len(result.comparisons) == len(result.modal) == modes
    assert all(comparison.identified is not None for comparison in result.comparisons), result.table()
    assert result.max_frequency_error <= 1e-3, result.table()
    assert result.max_damping_error <= 1e-3, result.table()
    for comparison in result.comparisons:
        image = trapezoidal_image(comparison.modal, time_step)
        assert abs(comparison.identified - image) <= 2e-5 * abs(comparison.modal), result.table()


def test_transient_confirms_the_meshed_mast_modes(mbs):
    """A mast of two elements: each of its six modes (the second bending modes at 20.9 and 27.2 Hz among them) is
    excited by the free response of test_transient_confirms_the_modes, matched, and agrees with the modal solve in
    frequency and damping ratio (``ModeComparison.agrees``: FREQUENCY_TOLERANCE and DAMPING_TOLERANCE, both 1e-3;
    seen 2.4e-5 and 4.7e-6), at the trapezoidal rule's image of its eigenvalue to 2e-5 (seen 4e-6; a step of 1e-4 s).

    And nothing else: before issue 21 the identification also listed one to four modes the modal solve does not have
    (a real pole at -5.1 1/s, others near 21, 27 and 28.7 Hz, their number changing with the run and the BLAS
    threads), so that verify disagreed. They were noise poles (amplitudes about 2e-6 of the largest mode's, just
    above verify's excitation threshold, where the weakest predicted mode has 3e-3); the model order above the noise
    floor and the tests across orders leave them out: verify agrees, with exactly the six predicted rows.
    """
    pointing, step, time_step = (0.3, 0.6), 1e-6, 1e-4
    build(mbs, azimuth=pointing[0], elevation=pointing[1], azimuth_reference=pointing[0] + step, elevation_reference=pointing[1] + step, mast_elements=2)
    result = verify(mbs, 5.0, time_step, at="static")
    assert len(result.comparisons) == len(result.modal) == 6, result.table()
    assert [comparison.mode for comparison in result.comparisons] == [1, 2, 3, 4, 5, 6]
    for comparison in result.comparisons:
        assert comparison.is_excited and comparison.identified is not None, result.table()
        assert comparison.agrees and comparison.verdict == "agrees", result.table()
        assert abs(comparison.identified - trapezoidal_image(comparison.modal, time_step)) <= 2e-5 * abs(comparison.modal), result.table()
    assert result.agrees and not result.unchecked


def test_a_strongly_damped_mode_that_moves_between_orders_is_identified(mbs):
    """The meshed mast stepped by 1e-5 rad, 2 s at 2.5e-4 s: its 0.90 Hz mode (zeta 0.52, decayed within the first
    second, beside the 1.07 Hz one with zeta 0.49) moves by more than 1e-2 from one model order to the next. Before
    issue 21 the stability test left it out and the fit explained the signals to 0.11 only: mode 1 "MISSING" with an
    "UNPREDICTED" row at 20.7 Hz. It explains more than 50 times the noise, so it is kept: every predicted mode is
    found, the first within 1e-2 of the modal solve (the window's limit here; 5 s agree to 1e-3), nothing else."""
    pointing, step = (0.3, 0.6), 1e-5
    build(mbs, azimuth=pointing[0], elevation=pointing[1], azimuth_reference=pointing[0] + step, elevation_reference=pointing[1] + step, mast_elements=2)
    result = verify(mbs, 2.0, 2.5e-4, at="static")
    assert [comparison.mode for comparison in result.comparisons] == [1, 2, 3, 4, 5, 6], result.table()
    assert all(comparison.identified is not None for comparison in result.comparisons), result.table()
    first = result.comparisons[0]
    assert abs(first.identified - first.modal) < 1e-2 * abs(first.modal), result.table()
    assert result.identified.residual < 1e-2


# --------------------------------------------------------------------------
# tracking a satellite pass, logged to Rerun
# --------------------------------------------------------------------------

#: a fast pass (an aircraft-like flyover, or a satellite pass 20 times sped up): 16 s, elevation 34 -> 70 -> 34 deg
FAST_PASS = radar.SatellitePass(max_elevation=math.radians(70.0), culmination_time=8.0, time_scale=2.0)
PASS_DURATION = 16.0


def rigid_tracking(trajectory, time):
    """The rigid-mast radar tracking ``trajectory``: Lagrange's equations of the two axes, by scipy (DOP853)."""
    p = RADAR

    def rhs(t, y):
        az, el, az_t, el_t = y
        (az_ref, az_ref_t), (el_ref, el_ref_t) = trajectory.azimuth(t), trajectory.elevation(t)
        tau_az = p["azimuth_kp"] * (az_ref - az) + p["azimuth_kd"] * (az_ref_t - az_t)
        tau_el = p["elevation_kp"] * (el_ref - el) + p["elevation_kd"] * (el_ref_t - el_t)
        slope = azimuth_inertia_slope(el)
        return [az_t, el_t, (tau_az - slope * el_t * az_t) / azimuth_inertia(el), (tau_el + 0.5 * slope * az_t**2) / J_EL]

    start = [trajectory.azimuth(0.0)[0], trajectory.elevation(0.0)[0], trajectory.azimuth(0.0)[1], trajectory.elevation(0.0)[1]]
    solution = solve_ivp(rhs, (time[0], time[-1]), start, t_eval=time, method="DOP853", rtol=1e-11, atol=1e-13)
    return solution.y[0], solution.y[1]


def rigid_linearization(az_t, el, el_t, az_tt):
    """M, D, K of the rigid two-axis equations linearized about a moving state.

    d/dq of J_az(el) az'' + J_az'(el) el' az' - tau_az and J_el el'' - J_az'(el) az'^2 / 2 - tau_el at the
    state's accelerations: the mass matrix's dependence on el adds J_az'(el) az'' to K[az, el].
    """
    p = RADAR
    slope, curvature = azimuth_inertia_slope(el), 2 * (J_BORE - J_CROSS) * math.cos(2 * el)
    M = np.diag([azimuth_inertia(el), J_EL])
    D = np.array([[p["azimuth_kd"] + slope * el_t, slope * az_t], [-slope * az_t, p["elevation_kd"]]])
    K = np.array([[p["azimuth_kp"], curvature * el_t * az_t + slope * az_tt], [0.0, p["elevation_kp"] - 0.5 * curvature * az_t**2]])
    return M, D, K


def error_bound(disturbance, kp, kd, inertia):
    """max |e| for J e'' + kd e' + kp e = w: ||h||_1 max |w| with h the impulse response of 1 / (J s^2 + kd s + kp).

    For zeta < 1 the half-waves of h shrink by r = exp(-zeta pi / sqrt(1 - zeta^2)), so
    ||h||_1 = (1 + r) / ((1 - r) kp); J is the largest inertia of the run (the smallest zeta)."""
    zeta = kd / (2 * math.sqrt(kp * inertia))
    r = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    return (1 + r) / (1 - r) * np.max(np.abs(disturbance)) / kp


def test_satellite_pass_rates_and_accelerations():
    """The pass's rates and accelerations are the derivatives of its angles (central differences, error O(dt^2))."""
    trajectory = radar.SatellitePass(max_elevation=1.1, culmination_time=3.0, time_scale=1.5, culmination_azimuth=0.5, direction=-1)
    t, dt = np.linspace(-5.0, 11.0, 161), 1e-4
    for angle, acceleration in ((trajectory.azimuth, trajectory.azimuth_acceleration), (trajectory.elevation, trajectory.elevation_acceleration)):
        assert_allclose(angle(t)[1], (angle(t + dt)[0] - angle(t - dt)[0]) / (2 * dt), rtol=0, atol=1e-8)
        assert_allclose(acceleration(t), (angle(t + dt)[1] - angle(t - dt)[1]) / (2 * dt), rtol=0, atol=1e-7)
    assert_allclose(trajectory.elevation(3.0), (1.1, 0.0), atol=1e-15)  # culmination
    assert_allclose(trajectory.azimuth(3.0), (0.5, -1 / 1.5), atol=1e-15)  # fastest there: direction / time_scale
    orbit = radar.SatellitePass.from_orbit(altitude=500e3, speed=7.6e3, max_elevation=math.radians(60.0), culmination_time=0.0)
    assert_allclose(orbit.time_scale, 500e3 / (7.6e3 * math.tan(math.radians(60.0))), rtol=1e-15)  # H / (V tan el_max) = 38 s


def test_tracking_a_pass_logged_to_rerun(mbs, tmp_path):
    """The radar tracks a fast pass; the Rerun file holds the run and the modes along it.

    - the file verifies and gives back the TimeHistory's azimuth exactly;
    - the tracking errors equal the rigid-mast Lagrange equations' (scipy) to 1e-3 of their
      largest value: the mast's compliance changes them by about 1e-4 (seen: 8e-6 azimuth, 1e-4
      elevation), the trapezoidal rule's error is (omega h)^2 / 12 < 1e-6;
    - they stay within the L1 bound of the servo loop driven by the torque the trajectory
      needs, w_az = J_az r_az'' + J_az' r_el' r_az', w_el = J_el r_el'' - J_az' r_az'^2 / 2;
    - the linearization about a moving state: for a stiff mast, exumodal's M, D, K of the two
      servo axes equal the Jacobians of the rigid two-axis equations by hand, gyroscopic terms
      J_az' az' and J_az' el' and the mass matrix's J_az'(el) az'' included;
    - the azimuth mode slows down as the dish rises: modal_at's eigenvalues against the rigid
      two-axis equations' (rtol 5e-4: the mast's coupling, seen 1.2e-4) and its natural
      frequency against sqrt(kp / J_az(el)) at rest (rtol 2e-3: the gyroscopic coupling of the
      two axes at up to 0.5 rad/s, seen 1.0e-3).
    """
    handles = build(mbs, azimuth_reference=FAST_PASS.azimuth, elevation_reference=FAST_PASS.elevation)
    path = tmp_path / "pass.rrd"
    times = [0.0, PASS_DURATION / 4, PASS_DURATION / 2]
    with pytest.warns(exumodal.NonEquilibriumWarning):  # tracking: moving, not an equilibrium
        history = exumodal.simulate(mbs, PASS_DURATION, STEP, rrd=path, entity="radar", modal_at=times)
    t = history.time
    columns = {name: history.column(handles.label(name)) for name in handles.coordinate_names}
    azimuth, elevation = history.coordinates[:, columns["azimuth"]], history.coordinates[:, columns["elevation"]]

    # the Rerun file
    assert rrd_verifies(path)
    series = read_rrd(path)
    logged_times, logged = series["/radar/coordinates/azimuth"]  # named after the radar's coordinate markers
    assert_allclose(logged_times, t, rtol=0, atol=5e-10)  # Rerun stores whole nanoseconds
    assert_allclose(logged, azimuth, rtol=0, atol=0)
    assert_allclose(series["/radar/controllers/azimuth: reference"][1], FAST_PASS.azimuth(t)[0], rtol=0, atol=1e-15)
    assert_allclose(series["/radar/controllers/azimuth: sensed azimuth"][1], azimuth, rtol=0, atol=0)
    assert_allclose(series["/radar/modes/frequencies/mode1 f_d [Hz]"][0], times, rtol=0, atol=5e-10)
    assert_allclose(series["/radar/modes/frequencies/mode1 f_d [Hz]"][1], [modes.damped_frequencies_hz[0] for _, modes in history.modes], rtol=1e-15)
    assert_allclose(series["/radar/modes/frequencies/mode1 f_n [Hz]"][1], [modes.natural_frequencies_hz[0] for _, modes in history.modes], rtol=1e-15)

    # tracking errors against the rigid-mast equations and their bound
    error_az, error_el = FAST_PASS.azimuth(t)[0] - azimuth, FAST_PASS.elevation(t)[0] - elevation
    rigid_az, rigid_el = rigid_tracking(FAST_PASS, t)
    rigid_error_az, rigid_error_el = FAST_PASS.azimuth(t)[0] - rigid_az, FAST_PASS.elevation(t)[0] - rigid_el
    assert_allclose(error_az, rigid_error_az, rtol=0, atol=1e-3 * np.abs(rigid_error_az).max())
    assert_allclose(error_el, rigid_error_el, rtol=0, atol=1e-3 * np.abs(rigid_error_el).max())
    (_, az_t), (el_ref, el_t) = FAST_PASS.azimuth(t), FAST_PASS.elevation(t)
    w_az = azimuth_inertia(el_ref) * FAST_PASS.azimuth_acceleration(t) + azimuth_inertia_slope(el_ref) * el_t * az_t
    w_el = J_EL * FAST_PASS.elevation_acceleration(t) - 0.5 * azimuth_inertia_slope(el_ref) * az_t**2
    bound_az = error_bound(w_az, RADAR["azimuth_kp"], RADAR["azimuth_kd"], azimuth_inertia(el_ref).max())
    bound_el = error_bound(w_el, RADAR["elevation_kp"], RADAR["elevation_kd"], J_EL)
    assert np.abs(error_az).max() <= bound_az  # seen 5.2e-3 rad <= 7.5e-3 rad
    assert np.abs(error_el).max() <= bound_el
    # the mast barely moves: the reaction torques over its stiffness
    assert np.abs(history.coordinates[:, [columns["bend_x"], columns["bend_y"]]]).max() < 1e-4

    # the modes along the pass
    stiff_container = exu.SystemContainer()
    stiff_mbs = stiff_container.AddSystem()
    build(stiff_mbs, mast_stiffness=1e12, azimuth_reference=FAST_PASS.azimuth, elevation_reference=FAST_PASS.elevation)
    servos = [columns["azimuth"], columns["elevation"]]
    elevations, frequencies = [], []
    for time, modes in history.modes:
        row = int(np.argmin(np.abs(t - time)))
        mode = mode_of(modes, handles.label("azimuth"))
        assert mode == 0  # the slowest mode: mode1 in the Rerun file
        az_t, el_t = history.velocities[row, columns["azimuth"]], history.velocities[row, columns["elevation"]]
        torque = handles.azimuth_controller.force(t[row], azimuth[row], az_t)
        az_tt = (torque - azimuth_inertia_slope(elevation[row]) * el_t * az_t) / azimuth_inertia(elevation[row])
        M, D, K = rigid_linearization(az_t, elevation[row], el_t, az_tt)
        # a stiff mast linearized about the same moving state (mast upright): the rigid equations' Jacobians
        q, v = history.coordinates[row].copy(), history.velocities[row].copy()
        q[[columns["bend_x"], columns["bend_y"]]] = v[[columns["bend_x"], columns["bend_y"]]] = 0.0
        with pytest.warns(exumodal.NonEquilibriumWarning):
            stiff = exumodal.linearize(stiff_mbs, at=(q, v, time))
        block = np.ix_(servos, servos)
        for computed, expected in ((stiff.M, M), (stiff.D, D)):
            assert_allclose(computed[block], expected, rtol=0, atol=1e-8 * np.abs(expected).max())
        # K's M'(q) q'' term uses the model's instantaneous accelerations: a stiff mast at rest still
        # accelerates under the servo reactions (its spring acts once displaced), which couples the axes
        # by up to 6e-6 kp here; the rigid equations have no such accelerations
        assert_allclose(stiff.K[block], K, rtol=0, atol=1e-5 * np.abs(K).max())
        rigid = upper_half(companion_eigenvalues(M, D, K))
        assert_allclose(modes.eigenvalues[mode], rigid[np.argmin(np.abs(rigid - modes.eigenvalues[mode]))], rtol=5e-4)
        assert_allclose(modes.natural_frequencies[mode], math.sqrt(RADAR["azimuth_kp"] / azimuth_inertia(elevation[row])), rtol=2e-3)
        elevations.append(elevation[row])
        frequencies.append(modes.natural_frequencies[mode])
    assert np.all(np.diff(elevations) > 0) and np.all(np.diff(frequencies) < 0)
    # from 34 to 70 deg elevation the azimuth mode drops by sqrt(J_az(34 deg) / J_az(70 deg)) - 1 = -13 %
    assert_allclose(frequencies[-1] / frequencies[0], math.sqrt(azimuth_inertia(elevations[0]) / azimuth_inertia(elevations[-1])), rtol=2e-3)


def test_example(tmp_path, capsys):
    """examples/radar.py: at its fixed pointing (80 deg) the azimuth servo mode is sqrt(kp / J_az(80 deg)).

    The example uses the builder's defaults, which are this file's RADAR; the mast couples in at
    1e-4 (seen 3e-5)."""
    defaults = {name: parameter.default for name, parameter in inspect.signature(radar.build).parameters.items()}
    assert {name: defaults[name] for name in RADAR} == RADAR
    spec = importlib.util.spec_from_file_location("example_radar", EXAMPLES / "radar.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    path = tmp_path / "radar.rrd"
    with pytest.warns(exumodal.NonEquilibriumWarning):  # the modes along the tracking pass
        run = example.main(rrd=path)
    output = capsys.readouterr().out
    assert "rigid" in output and "closed loop" in output
    closed_loop = run["closed_loop"]
    assert closed_loop.is_stable and "rigid" not in closed_loop.kinds
    assert_allclose(closed_loop.natural_frequencies[0], math.sqrt(RADAR["azimuth_kp"] / azimuth_inertia(math.radians(80.0))), rtol=1e-4)
    assert run["mechanics_only"].kinds.count("rigid") == 4
    assert max(run["tracking_error"]) < 1e-3  # rad: a slow, real pass
    assert rrd_verifies(path)


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(mast_mass=0.0), ParameterError, "radar.build: mast_mass must be > 0, got 0.0"),
        (dict(mast_height=-5.0), ParameterError, "radar.build: mast_height must be > 0, got -5.0"),
        (dict(dish_mass=math.nan), ParameterError, "radar.build: dish_mass must be finite, got nan"),
        (dict(dish_inertia=(300.0, 700.0, 300.0)), ParameterError, r"dish_inertia = \(300.0, 700.0, 300.0\) is not a rigid body's: .* dish_inertia\[1\] = 700.0 > 600.0"),
        (dict(dish_inertia=(300.0, 600.0)), ParameterError, "radar.build: dish_inertia must be three principal moments of inertia, got 2 values"),
        (dict(turntable_inertia=150.0), InputTypeError, "radar.build: turntable_inertia must be three principal moments of inertia, got 150.0"),
        (dict(mast_inertia=(1060.0, -1.0, 45.0)), ParameterError, r"radar.build: mast_inertia\[1\] must be > 0, got -1.0"),
        (
            dict(mast_stiffness=4.0e4),
            ParameterError,
            r"mast_stiffness about x must exceed the stiffness at which gravity buckles the mast, 40711.5 N m/rad \(g sum\(m z\) for the lumped mast\), "
            "got 40000.0",
        ),
        (dict(mast_stiffness=(8e6, 1e4)), ParameterError, "mast_stiffness about y must exceed the stiffness at which gravity buckles the mast"),
        (dict(mast_elements=2.5), InputTypeError, r"radar.build: mast_elements must be an integer, got 2.5 \(float\)"),
        (dict(mast_elements=0), ParameterError, "radar.build: mast_elements must be >= 1, got 0"),
        (
            dict(mast_elements=4, mast_inertia=(1000.0, 1000.0, 45.0)),
            ParameterError,
            r"radar.build: with mast_elements the mast is a rod: mast_inertia about x must be at least a thin rod's m H\^2 / 12 = 1041.67 kg m\^2, got 1000.0",
        ),
        (dict(mast_stiffness=(8e6, 8e6, 8e6)), ParameterError, r"mast_stiffness must be one value or a pair \(about x, about y\), got 3 values"),
        (dict(mast_damping=-1.0), ParameterError, "radar.build: mast_damping must be >= 0, got -1.0"),
        (dict(torsion_stiffness=0.0), ParameterError, "radar.build: torsion_stiffness must be > 0, got 0.0"),
        (dict(elevation_height=-1.0), ParameterError, "radar.build: elevation_height must be >= 0, got -1.0"),
        (dict(gravity=-9.81), ParameterError, "radar.build: gravity must be >= 0, got -9.81"),
        (dict(azimuth_kp="fast"), InputTypeError, "radar.build: azimuth_kp must be a real number, got 'fast'"),
        (dict(elevation_reference=lambda t: 0.5), InputTypeError, r"radar.build: the elevation reference must return a pair \(angle, rate\)"),
        (dict(azimuth_reference=lambda t: (0.5, math.nan)), ParameterError, "radar.build: azimuth_rate must be finite, got nan"),
        (dict(azimuth=math.inf), ParameterError, "radar.build: azimuth must be finite, got inf"),
    ],
    ids=[
        "mast-mass-zero",
        "mast-height-negative",
        "dish-mass-nan",
        "dish-inertia-triangle",
        "dish-inertia-two-values",
        "turntable-inertia-scalar",
        "mast-inertia-negative",
        "mast-buckles",
        "mast-buckles-about-y",
        "mast-elements-float",
        "mast-elements-zero",
        "mast-elements-inertia-below-a-rod",
        "mast-stiffness-three-values",
        "mast-damping-negative",
        "torsion-stiffness-zero",
        "elevation-height-negative",
        "gravity-negative",
        "gain-string",
        "reference-not-a-pair",
        "reference-rate-nan",
        "initial-angle-inf",
    ],
)
def test_bad_builder_parameters(mbs, kwargs, error, message):
    with pytest.raises(error, match=message):
        build(mbs, **kwargs)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(max_elevation=math.pi / 2), ParameterError, r"SatellitePass: max_elevation must be in \(0, pi/2\) rad, got 1.57"),
        (dict(max_elevation=0.0), ParameterError, r"SatellitePass: max_elevation must be in \(0, pi/2\) rad, got 0.0"),
        (dict(time_scale=0.0), ParameterError, "SatellitePass: time_scale must be > 0, got 0.0"),
        (dict(direction=0), ParameterError, "SatellitePass: direction must be \\+1 or -1, got 0"),
        (dict(culmination_time="noon"), InputTypeError, "SatellitePass: culmination_time must be a real number, got 'noon'"),
    ],
    ids=["zenith", "horizon", "time-scale-zero", "direction-zero", "time-string"],
)
def test_bad_satellite_pass(kwargs, error, message):
    with pytest.raises(error, match=message):
        radar.SatellitePass(**{**dict(max_elevation=1.0, culmination_time=5.0, time_scale=2.0), **kwargs})


def test_unknown_coordinate(mbs):
    handles = build(mbs)
    with pytest.raises(ParameterError, match="Radar: no coordinate 'torsion'; it has bend_x, bend_y, azimuth, elevation"):
        handles.coordinate("torsion")

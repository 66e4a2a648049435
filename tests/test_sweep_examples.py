"""The sweep examples run, and their tracked modes agree with independent values at every point.

A sweep's tracks are checked, not only its set of eigenvalues: each tracked mode's eigenvalue at each point
is compared with an independent solution for that same mode there (a closed form's branch, a root of the beam's
frequency equation continued in the gain, the hand-assembled radar's mode with the largest share of a
coordinate), so that a track that jumps to another mode fails.
"""

import math
import warnings

import exudyn as exu
import numpy as np
from helpers import rrd_verifies
from numpy.testing import assert_allclose
from scipy.optimize import brentq, newton
from test_examples import load_example, radar_defaults_are_the_tests

from exumodal.models import radar


def test_one_dof_root_locus(tmp_path, capsys):
    """Both root loci, track by track, equal Eq. 26-28 written here at every point (1e-10, the acceptance's tolerance).

    m = 1, k = 100, c = 7.2 with Kp = 44, Kd = 4.8 fixed (scenario VI, no force). Over Kp (0 to 100) one track, the
    pair -(c + Kd) / 2 + i sqrt(k + Kp - ((c + Kd) / 2)^2). Over Kd (0 to 40) track 0 is the pair
    omega_e (-zeta + i sqrt(1 - zeta^2)) up to critical damping (Kd = 16.8) and then the slower overdamped root
    omega_e (-zeta + sqrt(zeta^2 - 1)), track 1 the faster one omega_e (-zeta - sqrt(zeta^2 - 1)) from there on
    (none before). The file is complete.
    """
    results, differences = load_example("one_dof_root_locus").main(tmp_path / "root_locus.rrd")
    m, k, c, kp, kd = 1.0, 100.0, 7.2, 44.0, 4.8

    kp_values = np.linspace(0.0, 100.0, 51)
    assert_allclose(results["kp"].axes["kp"], kp_values, rtol=0, atol=0)
    assert results["kp"].eigenvalues.shape == (51, 1)
    half = (c + kd) / (2 * m)
    assert_allclose(results["kp"].eigenvalues[:, 0], -half + 1j * np.sqrt((k + kp_values) / m - half**2), rtol=1e-10)

    kd_values = np.linspace(0.0, 40.0, 41)
    assert_allclose(results["kd"].axes["kd"], kd_values, rtol=0, atol=0)
    assert results["kd"].eigenvalues.shape == (41, 2)
    omega = math.sqrt((k + kp) / m)
    zeta = (c + kd_values) / (2 * math.sqrt((k + kp) * m))
    root = np.sqrt(zeta**2 - 1 + 0j)  # i sqrt(1 - zeta^2) below critical damping, real above
    assert_allclose(results["kd"].eigenvalues[:, 0], omega * (-zeta + root), rtol=1e-10)
    faster = np.where(zeta > 1, omega * (-zeta - root), np.nan)
    assert_allclose(results["kd"].eigenvalues[:, 1], faster, rtol=1e-10)  # NaN (no mode) where it matches NaN

    assert differences["kp"] < 1e-10 and differences["kd"] < 1e-10
    assert rrd_verifies(tmp_path / "root_locus.rrd")
    assert "largest relative difference from Eq. 26-28" in capsys.readouterr().out


def beam_root(kp, start):
    """The root of the Euler-Bernoulli frequency equation (test_flexible_arm.py) of the example's tip-sensed loop nearest
    ``start``, by the secant method."""
    from test_flexible_arm import ARM, TIP_LOOP, characteristic

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return complex(newton(lambda s: characteristic(s, **ARM, **TIP_LOOP, kp=kp), start, tol=1e-13, maxiter=100))


def test_flexible_arm_sweep(tmp_path, capsys):
    """The tracked mode that goes unstable against the beam's frequency equation, continued in kp, at every point.

    Reference (tests/test_flexible_arm.py, Euler-Bernoulli beam with the hub, the tip-sensed PD and Kelvin-Voigt
    damping): the root that is the free-hub arm's first bending mode at kp = 0 (seeded at its undamped frequency,
    33.58 rad/s), followed by secant steps of 0.5 N to 40 N: it falls to 26 rad/s, meets the arm's swing and
    crosses into the right half-plane. The example's track of that mode equals it at all 9 points (rtol 1e-4, as
    test_flexible_arm compares the tip loop below 150 rad/s; measured <= 5.4e-6, the 16-element mesh's error), so a
    track that swapped with the swing where their frequencies merge would fail. The boundary: where the continued
    root's Re lambda = 0 (brentq), 22.5210 N; the sweep's bisection gives 22.5214 (rtol 1e-4; measured 2e-5).
    That mode is the classical first bending mode at kp = 0 (MAC > 0.99).
    """
    import inspect

    from test_flexible_arm import ARM, TIP_LOOP, undamped_frequencies

    from exumodal.models import flexible_arm

    example = load_example("flexible_arm_sweep")
    assert example.LOOP == TIP_LOOP
    defaults = inspect.signature(flexible_arm.build).parameters
    assert {name: defaults[name].default for name in ARM} == ARM

    gains = np.linspace(0.0, 40.0, 9)
    run = example.main(tmp_path / "arm.rrd", gains=gains)
    result, mode = run["result"], run["mode"]

    root = beam_root(0.0, 1j * undamped_frequencies(1, **ARM, hub_inertia=TIP_LOOP["hub_inertia"])[0])
    track = [root]
    for low, high in zip(gains[:-1], gains[1:]):
        for kp in np.linspace(low, high, 11)[1:]:
            root = beam_root(kp, root)
        track.append(root)
    track = np.array(track)
    assert track[0].imag > 30.0 and track[-1].real > 0.0  # the bending mode, unstable at the end
    assert_allclose(result.eigenvalues[:, mode], track, rtol=1e-4)

    near = track[np.argmin(np.abs(gains - 20.0))]
    boundary = brentq(lambda kp: beam_root(kp, near).real, 20.0, 25.0, xtol=1e-10)
    assert_allclose(run["boundary"].value, boundary, rtol=1e-4)
    (onset,) = run["boundary"].eigenvalues
    assert_allclose(onset, beam_root(boundary, near), rtol=1e-4)

    classical = run["classical"]
    assert classical.kinds[run["closest"]] == "oscillatory" and run["likeness"][run["closest"]] > 0.99
    # the first bending mode: the lowest oscillatory classical mode (the free hub gives the rigid ones below it)
    assert run["closest"] == classical.kinds.index("oscillatory")
    assert "the mode that goes unstable is tracked mode" in capsys.readouterr().out


def hand_servo_modes(azimuth, elevation):
    """The radar's azimuth and elevation modes at rest at a pointing, from test_radar's hand-assembled M, D, K.

    numpy's eigen-solve of the state matrix; a servo's mode is the one (Im lambda > 0) whose displacement
    shape has the largest share in that coordinate (order bend_x, bend_y, azimuth, elevation).
    """
    import scipy.linalg
    from test_radar import hand_damping_stiffness, hand_mass_matrix

    M = hand_mass_matrix(azimuth, elevation, torsion=False)
    D, K = hand_damping_stiffness(torsion=False, include_controllers=True)
    n = len(M)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    values, vectors = scipy.linalg.eig(state)
    upper = values.imag > 0
    values, shapes = values[upper], np.abs(vectors[:n, upper])
    share = shapes / np.linalg.norm(shapes, axis=0)
    return values[np.argmax(share[2])], values[np.argmax(share[3])]


def test_radar_pass_sweep(tmp_path):
    """Along the pass the azimuth and elevation modes keep their tracks: at every pointing each tracked mode's
    eigenvalue is that servo's mode of the hand-assembled radar there (test_radar's rigid-body kinematics by hand,
    numpy's eigen-solve; rtol 1e-9 as test_radar compares its modes with the hand matrices), so a swap of tracks
    fails. The azimuth frequency falls as the dish rises to the culmination (80 deg at t = 45 s) and rises again,
    symmetric in time; its shape is the azimuth's at every pointing."""
    example = load_example("radar_pass_sweep")
    radar_defaults_are_the_tests()  # the example's radar has test_radar's parameters
    times = np.linspace(0.0, 90.0, 11)
    run = example.main(tmp_path / "pass.rrd", times=times)
    result, azimuth, elevation = run["result"], run["azimuth"], run["elevation"]
    assert azimuth != elevation
    expected = np.array([hand_servo_modes(float(example.PASS.azimuth(t)[0]), float(example.PASS.elevation(t)[0])) for t in times])
    assert_allclose(result.eigenvalues[:, azimuth], expected[:, 0], rtol=1e-9)
    assert_allclose(result.eigenvalues[:, elevation], expected[:, 1], rtol=1e-9)
    row = radar.COORDINATES[1:].index("azimuth")
    for i, modes in enumerate(result.results):
        share = np.abs(modes.shapes[row]) / np.linalg.norm(modes.shapes, axis=0)
        assert result.order[i, azimuth] == int(np.argmax(share))
    f = result.natural_frequencies_hz[:, azimuth]
    assert np.all(np.diff(f[:6]) < 0) and np.all(np.diff(f[5:]) > 0)
    assert_allclose(f, f[::-1], rtol=1e-9)
    assert math.isclose(np.degrees(example.PASS.elevation(45.0)[0]), 80.0)
    assert rrd_verifies(tmp_path / "pass.rrd")


def test_rotor_campbell(tmp_path, capsys):
    """The rotor's Campbell diagram: each tracked tilt mode's damped frequency at every speed the root of the inertial
    model's characteristic equation continued in the speed (numpy's eigenvalues of the 4-DOF model of
    tests/rigid_bodies.py, the AMB on the centre's y), its whirl constant along the sweep and the forward one's
    critical speed where it meets the spin (between the points: the sweep interpolates, to 1e-3 here); the file
    verifies."""
    from rigid_bodies import rotor_model, upper_eigenvalues

    from exumodal.models import rotor

    result, critical = load_example("rotor_campbell").main(tmp_path / "rotor_campbell.rrd")
    assert rrd_verifies(tmp_path / "rotor_campbell.rrd")
    container = exu.SystemContainer()
    built = rotor.build(container.AddSystem())
    speeds = np.array(result.axes["spin"])

    def tilt_frequencies(spin):
        M, D, K = rotor_model(built.mass, built.transverse, built.polar, bearings=(1.0e7, 6.0e6, 2.0e3, 1.0e3), spin=spin,
                              extra_stiffness=np.diag([4.0e6, 0, 0, 0]), extra_damping=np.diag([1.5e3, 0, 0, 0]))
        values = upper_eigenvalues(M, D, K)
        return np.sort(values.imag)

    whirl = result.whirl
    for sense in ("forward", "backward"):
        (mode,) = [j for j in range(whirl.shape[1]) if set(whirl[1:, j]) == {sense}]
        expected = [tilt_frequencies(spin)[3 if sense == "forward" else 2] for spin in speeds]
        assert_allclose(result.damped_frequencies[:, mode], expected, rtol=1e-8)
    (speed,) = critical
    assert_allclose(tilt_frequencies(speed)[3], speed, rtol=1e-3)
    assert "critical speeds (forward whirl = spin): " in capsys.readouterr().out

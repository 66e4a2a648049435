"""examples/amb_rotor.py (issue 23, item 6): ROSS's rotor on two active magnetic bearings, exact, beside ROSS.

The data are ROSS's own (tests/data/amb_rotor.npz, made by tests/data/make_amb_rotor.py from ross-rotordynamics
2.3.0; CI does not need ROSS). References, independent of exumodal:
- ROSS's bearing model, written out here: k(w) = ks + ki Re Cc(i w), c(w) = ki Im Cc(i w) / w with
  Cc(s) = kp + kd s / (1 + s / n_f) (ki_pid = 0, k_amp = k_sense = 1); ROSS evaluates it through a smoothing
  spline of a 50-point table, 3e-4 off the formula at 500 rad/s;
- ROSS's run_modal(500): the eigenvalues of M, C(500) + 500 G, K(500), refined from ROSS's matrices by the data
  script (ROSS's own printed values scatter by 3e-6 from run to run), with ROSS's whirl labels;
- numpy: each bearing axis's loop sensitivity S = 1 / (1 + c_j g_j), g_j = e_j^T (K + s D + s^2 M + sum of the
  other axes' c_i e_i e_i^T)^-1 e_j, the bearings' transfer functions c_i(s) = ki Cc(s) with ks in K.
"""

import importlib.util
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def amb():
    spec = importlib.util.spec_from_file_location("amb_rotor", ROOT / "examples" / "amb_rotor.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def data(amb):
    return amb.load()


@pytest.fixture(scope="module")
def compared(amb):
    return amb.compare()


def ross_coefficients(data, b, omega):
    """ROSS's bearing formula, written out: ks + ki (kp + kd w^2 / n_f / (1 + (w / n_f)^2)), ki kd / (1 + (w / n_f)^2)."""
    ks, ki, kp, kd, n_f = (float(data[name][b]) for name in ("amb_ks", "amb_ki", "amb_kp", "amb_kd", "amb_n_f"))
    return ks + ki * (kp + kd * omega**2 / n_f / (1 + (omega / n_f) ** 2)), ki * kd / (1 + (omega / n_f) ** 2)


def test_the_stored_matrices_are_rosss_model(amb, data):
    """K(500) and C(500) are the mechanics plus ROSS's bearing blocks on the bearing nodes' x and y; the bearings'
    coefficients are the formula's within ROSS's spline smoothing (3e-4); ks + ki kp = 0: no static stiffness."""
    for speed_index, speed in enumerate(data["amb_speeds"]):
        stiffness, damping = data["K_mech"].copy(), data["C_mech"].copy()
        for b, dofs in enumerate(data["amb_dofs"]):
            block = np.ix_(dofs, dofs)
            stiffness[block] += data["amb_k_ross"][b, speed_index]
            damping[block] += data["amb_c_ross"][b, speed_index]
            k, c = ross_coefficients(data, b, speed)
            assert_allclose(np.diag(data["amb_k_ross"][b, speed_index]), [k, k], rtol=3e-4)
            assert_allclose(np.diag(data["amb_c_ross"][b, speed_index]), [c, c], rtol=1e-3)
            assert_allclose(amb.bearing_coefficients(data, b, speed), (k, c), rtol=1e-12)
        K, C = (data[f"{name}_{int(speed)}"] for name in ("K", "C"))
        assert_allclose(stiffness, K, rtol=0, atol=1e-9 * np.abs(K).max())
        assert_allclose(damping, C, rtol=0, atol=1e-9 * np.abs(C).max())
    assert abs(data["amb_ks"][0] + data["amb_ki"][0] * data["amb_kp"][0]) < 1e-9 * abs(data["amb_ks"][0])


def test_rosss_modes_and_whirl_from_its_matrices(amb, data):
    """exumodal's dense solve of ROSS's run_modal(500) problem gives ROSS's eigenvalues (to their error bounds) and the
    example's whirl its labels: Backward, Forward, ..., None for the torsion modes."""
    ross = exumodal.solve_modes(exumodal.LinearizedSystem(M=data["M"], D=data["C_500"] + 500.0 * data["G"], K=data["K_500"]))
    labels = amb.whirl(ross.shapes, ross.eigenvalues)
    for value, label, printed in zip(data["modal_evalues_refined"], data["modal_whirl"], data["modal_evalues"]):
        nearest = int(np.argmin(np.abs(ross.eigenvalues - value)))
        assert abs(ross.eigenvalues[nearest] - value) <= max(ross.error_bounds[nearest], 1e-9 * abs(value))
        assert abs(printed.imag - value.imag) < 3e-6 * abs(value)  # ROSS's printed wd, scattered from run to run
        assert labels[nearest] == str(label).lower().replace("none", "")


def test_the_model_is_the_matrices_with_the_bearings_as_controllers(amb, data):
    """Linearized without the controllers: ROSS's M, the shaft's K with ks on the bearing axes, C + Omega G (1e-14)."""
    mbs = exu.SystemContainer().AddSystem()
    model = amb.build(mbs, speed=1200.0)
    lin = exumodal.linearize(mbs, include_controllers=False)
    stiffness = data["K_mech"].copy()
    for _, b, dof in amb.bearing_axes(data):
        stiffness[dof, dof] += data["amb_ks"][b]
    assert_allclose(lin.M, data["M"], rtol=0, atol=1e-14 * np.abs(data["M"]).max())
    assert_allclose(lin.K, stiffness, rtol=0, atol=1e-14 * np.abs(stiffness).max())
    assert_allclose(lin.D, data["C_mech"] + 1200.0 * data["G"], rtol=0, atol=1e-14 * np.abs(lin.D).max())
    assert sorted(model["controllers"]) == ["amb0_x", "amb0_y", "amb1_x", "amb1_y"]


def test_the_exact_poles_are_rosss_formula_at_their_own_frequency(compared, data):
    """Each mode ROSS's run_modal and the closed loop share is, exactly, ROSS's bearing model evaluated at the mode's
    own frequency, not the spin's (1e-6 against ROSS's 6e-5 to 2e-4 for the modes the bearings move), with ROSS's
    whirl; ROSS's four lowest (10-23 rad/s, log decrements 2.2-2.4) come from bearings 579 N/m stiff at 500 rad/s,
    which near 10 rad/s are 0.23 N/m: the closed loop has no such modes, and its lateral rigid-body poles stay at 0."""
    rows, _, exact = compared
    assert [row["exact"] is None for row in rows] == [True] * 4 + [False] * 8
    for row in rows[4:]:
        assert row["own_gap"] < 2e-6 and row["exact_whirl"] == row["ross_whirl"]
        if row["ross_whirl"]:  # the bearings move it: ROSS's frozen bearings put it 50x further off
            assert row["gap"] > 50 * row["own_gap"]
    assert_allclose(ross_coefficients(data, 0, 10.0)[0], 0.2323, rtol=1e-3)
    assert_allclose(ross_coefficients(data, 0, 500.0)[0], 579.2106, rtol=1e-6)
    zero = [value for value, kind in zip(exact.eigenvalues, exact.kinds) if kind == "rigid"]
    assert len(zero) == 7 and exact.is_stable


def test_each_bearing_axis_sensitivity_is_numpys(compared, data):
    """At ROSS's speed of its estimate (0): S of each bearing axis, the other three closed, equals numpy's
    1 / (1 + c_j g_j) (1e-9); it grows as 1 / f^2 towards 0 Hz (the closed loop's poles at 0), so its peak is the
    grid's low end, and ROSS's 10 ms chirp estimate (0.99 in every 100 Hz bin) does not see it."""
    _, loops, _ = compared
    n_f = float(data["amb_n_f"][0])
    axes = [int(dof) for dofs in data["amb_dofs"] for dof in dofs]
    stiffness = data["K_mech"].copy()
    for b, dofs in enumerate(data["amb_dofs"]):
        stiffness[dofs, dofs] += data["amb_ks"][b]
    for j, (name, loop) in enumerate(loops.items()):
        rows = [int(np.argmin(np.abs(loop.frequencies_hz - f))) for f in (0.5, 20.0, 103.0, 300.0, 1000.0)]
        for row in rows:
            s = 2j * np.pi * loop.frequencies_hz[row]
            bearing = [float(data["amb_ki"][i // 2]) * (float(data["amb_kp"][i // 2]) + float(data["amb_kd"][i // 2]) * s / (1 + s / n_f))
                       for i in range(4)]
            P = stiffness + s * data["C_mech"] + s**2 * data["M"]  # speed 0: no gyroscopic term
            for i, dof in enumerate(axes):
                if i != j:
                    P[dof, dof] += bearing[i]
            g = np.linalg.solve(P, np.eye(len(P))[:, axes[j]])[axes[j]]
            # near 0 Hz P is nearly singular (the rigid-body motions): both solves lose digits as its condition grows
            # (seen 2.3e-7 at 0.5 Hz, where cond(P) = 2e14; 1.3e-10 and less from 20 Hz on)
            tolerance = max(1e-9, 1e-20 * np.linalg.cond(P))
            assert_allclose(loop.S[row, 0, 0], 1 / (1 + bearing[j] * g), rtol=tolerance, err_msg=f"{name} at {loop.frequencies_hz[row]:g} Hz")
        assert loop.peak_at_grid_edge and loop.max_frequency_hz == loop.frequencies_hz[0] and loop.zone == "D"
        low = np.abs(loop.S[:2, 0, 0]) * loop.frequencies_hz[:2] ** 2  # |S| f^2 about constant at the low end
        assert_allclose(low[0], low[1], rtol=0.05)
        b, a = int(name[3]), "xy".index(name[-1])
        assert_allclose(np.abs(data["senstest_S"][b, a, 1:]), 0.99, atol=0.005)  # ROSS's estimate, flat


def test_a_transient_shows_the_exact_pole_not_rosss(amb, data):
    """Started in the exact 648.7 rad/s mode, Exudyn's transient (step 1e-5 s, 0.05 s) shows the exact pole through the
    integrator's own root (1e-7; seen 6e-9), 3.5e-6 from the exact pole itself (the step's period error) and 6e-5
    from ROSS's."""
    identified, value, mapped = amb.transient_pole()
    assert abs(identified - mapped) < 1e-7 * abs(value)
    assert abs(mapped - value) < 5e-6 * abs(value)
    assert abs(identified - complex(data["modal_evalues_refined"][4])) > 5e-5 * abs(value)
    assert_in_readme(amb.transient_report(identified, value, mapped, data))


def test_the_readme_prints_the_comparison(amb, data, compared):
    """The README's comparison is what the example prints (the transient's line: the test above)."""
    assert_in_readme(amb.report(*compared, data))


def assert_in_readme(text):
    readme = " ".join((ROOT / "README.md").read_text().split())
    missing = [line for line in text.splitlines() if " ".join(line.split()) not in readme]
    assert not missing, f"README.md lacks the example's lines: {missing}"

"""The sweep examples run, and their key numbers agree with independent values."""

import math

import numpy as np
from helpers import rrd_verifies
from numpy.testing import assert_allclose
from test_examples import load_example

from exumodal.models import radar


def test_one_dof_root_locus(tmp_path, capsys):
    """Both root loci equal Eq. 26-28 at every point (1e-10, the acceptance's tolerance); the file is complete."""
    results, differences = load_example("one_dof_root_locus").main(tmp_path / "root_locus.rrd")
    assert differences["kp"] < 1e-10 and differences["kd"] < 1e-10
    assert results["kp"].eigenvalues.shape == (51, 1) and results["kd"].eigenvalues.shape == (41, 2)
    assert rrd_verifies(tmp_path / "root_locus.rrd")
    assert "largest relative difference from Eq. 26-28" in capsys.readouterr().out


def test_flexible_arm_sweep(tmp_path, capsys):
    """The tip-sensed loop turns unstable at kp = 22.52 N (test_flexible_arm.py: stable at 10, unstable at 25; the
    Euler-Bernoulli roots agree there), through the mode that is the classical first bending mode at kp = 0 (MAC > 0.99)."""
    run = load_example("flexible_arm_sweep").main(tmp_path / "arm.rrd", gains=np.linspace(0.0, 40.0, 9))
    assert_allclose(run["boundary"].value, 22.52, rtol=1e-3)
    classical = run["classical"]
    assert classical.kinds[run["closest"]] == "oscillatory" and run["likeness"][run["closest"]] > 0.99
    # the first bending mode: the lowest oscillatory classical mode (the free hub gives the rigid ones below it)
    assert run["closest"] == classical.kinds.index("oscillatory")
    assert "the mode that goes unstable is tracked mode" in capsys.readouterr().out


def test_radar_pass_sweep(tmp_path):
    """Along the pass the azimuth mode keeps its track, whose shape is the azimuth's at every pointing, and its
    frequency falls as the dish rises to the culmination (80 deg at t = 45 s) and rises again, symmetric in time."""
    example = load_example("radar_pass_sweep")
    times = np.linspace(0.0, 90.0, 11)
    run = example.main(tmp_path / "pass.rrd", times=times)
    result, azimuth = run["result"], run["azimuth"]
    row = radar.COORDINATES[1:].index("azimuth")
    for i, modes in enumerate(result.results):
        share = np.abs(modes.shapes[row]) / np.linalg.norm(modes.shapes, axis=0)
        assert result.order[i, azimuth] == int(np.argmax(share))
    f = result.natural_frequencies_hz[:, azimuth]
    assert np.all(np.diff(f[:6]) < 0) and np.all(np.diff(f[5:]) > 0)
    assert_allclose(f, f[::-1], rtol=1e-9)
    assert math.isclose(np.degrees(example.PASS.elevation(45.0)[0]), 80.0)
    assert rrd_verifies(tmp_path / "pass.rrd")

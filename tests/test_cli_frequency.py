"""``exumodal frf`` and ``exumodal sensitivity`` (issue 23, item 3), run as a user runs them (the installed entry point,
a separate process): JSON only on stdout with --json, one line per error, exit codes 0 / 2.

References, independent of exumodal: the reference's 1-DOF loop m x'' + (c + kd) x' + (k + kp) x = F + kp x_ref + kd x_ref'
(models/one_dof.py, m = 1, k = 100, kp = 44, kd = 4.8):
- a unit force: X / F = 1 / (k + kp - m w^2 + i w (c + kd)); a unit reference (v_ref = i w x_ref):
  X / X_ref = (kp + i w kd) / (k + kp - m w^2 + i w (c + kd));
- its sensitivity S = (m s^2 + c s + k) / (m s^2 + (c + kd) s + k + kp) and, with c = 0, its peak by hand
  (test_sensitivity.py): with a = 2 (m kp^2 + kd^2 k) / (kd^2 - 2 m kp), w^2 = (k - a) / m and
  max|S|^2 = a^2 / ((a + kp)^2 + kd^2 w^2): w = 15.18 rad/s, max|S| = 1.15378.
"""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import rrd_verifies
from numpy.testing import assert_allclose


ROOT = Path(__file__).resolve().parents[1]
ONE_DOF = str(ROOT / "models" / "one_dof.py")
EXUMODAL = Path(sys.executable).with_name("exumodal")
LOOP = ("--param", "kp=44", "--param", "kd=4.8", "--param", "force=0")
m, k, kp, kd = 1.0, 100.0, 44.0, 4.8


def run(command, *arguments, cwd):
    return subprocess.run([str(EXUMODAL), command, ONE_DOF, *arguments], cwd=cwd, capture_output=True, text=True, timeout=600)


def complex_values(nested):
    array = np.array(nested, dtype=float)
    return array[..., 0] + 1j * array[..., 1]


def test_frf_json_is_the_closed_form(tmp_path):
    """A force and the controller's reference into the mass (c = 1), 0 to 5 Hz: every value is the closed form (1e-12);
    the one peak is mode 1, whose eigenvalue solves m s^2 + (c + kd) s + k + kp = 0."""
    done = run("frf", *LOOP, "--param", "c=1", "--input", "node0/q0", "--input", "pd0", "--output", "node0/q0", "--freq", "0:5:201",
               "--json", "--rrd", "frf.rrd", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    hz = np.linspace(0.0, 5.0, 201)
    w = 2 * np.pi * hz
    plant = k + kp - m * w**2 + 1j * w * (1.0 + kd)
    assert_allclose(document["frequencies_hz"], hz, rtol=1e-15)
    assert document["inputs"] == ["node0/q0", "pd0"] and document["outputs"] == ["node0/q0"] and document["quantity"] == "displacement"
    assert_allclose(complex_values(document["values"])[:, 0, :], np.column_stack([1 / plant, (kp + 1j * w * kd) / plant]), rtol=1e-12)
    assert_allclose(document["magnitude"], np.abs(complex_values(document["values"])), rtol=1e-15)
    expected = np.roots([m, 1.0 + kd, k + kp])
    for peak in document["peaks"]:
        assert peak["mode"] == 1 and peak["output"] == "node0/q0"
        assert_allclose(complex(*peak["eigenvalue"]), expected[np.argmax(expected.imag)], rtol=1e-12)
        assert_allclose(peak["natural_frequency_hz"], np.sqrt((k + kp) / m) / (2 * np.pi), rtol=1e-12)
    assert sorted(peak["input"] for peak in document["peaks"]) == ["node0/q0", "pd0"]
    assert document["rrd"] == "frf.rrd" and rrd_verifies(tmp_path / "frf.rrd")


def test_sensitivity_json_peak_is_the_closed_form(tmp_path):
    """c = 0 on a logarithmic grid: S is the closed form (1e-12) on np.geomspace's frequencies, max|S| the peak by hand (1e-9),
    ISO 14839-3 zone A; no gain margin (L never crosses the negative real axis): null."""
    done = run("sensitivity", *LOOP, "--controller", "pd0", "--freq", "0.1:10:300", "--log", "--json", "--rrd", "s.rrd", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    hz = np.geomspace(0.1, 10.0, 300)
    s = 2j * np.pi * hz
    assert_allclose(document["frequencies_hz"], hz, rtol=1e-15)
    assert_allclose(complex_values(document["S"])[:, 0, 0], (m * s**2 + k) / (m * s**2 + kd * s + k + kp), rtol=1e-12)
    a = 2 * (m * kp**2 + kd**2 * k) / (kd**2 - 2 * m * kp)
    w = np.sqrt((k - a) / m)
    assert_allclose(document["max_abs"], np.sqrt(a**2 / ((a + kp) ** 2 + kd**2 * w**2)), rtol=1e-9)
    assert_allclose(document["max_frequency_hz"], w / (2 * np.pi), rtol=1e-6)
    assert document["zone"] == "A" and document["controller"] == "pd0" and document["closed_loop_stable"] is True
    assert document["gain_margin"] is None and document["phase_crossover_hz"] is None
    assert document["rrd"] == "s.rrd" and rrd_verifies(tmp_path / "s.rrd")


def test_text_output_is_the_tables(tmp_path):
    """Without --json: the peaks table and the loop's summary, the same text as FrequencyResponse.table() and
    LoopSensitivity.summary(); the closed form's peak of S in it."""
    response = run("frf", *LOOP, "--param", "c=1", "--input", "pd0", "--output", "node0/q0", "--freq", "0.5:4:50", cwd=tmp_path)
    assert response.returncode == 0, response.stderr
    assert response.stdout.startswith("resonance peaks of the displacement per unit input, 50 frequencies from 0.5 to 4 Hz")
    assert re.search(r"node0/q0 <- pd0 +\S+ +\S+ +\S+ +1 ", response.stdout)
    loop = run("sensitivity", *LOOP, "--controller", "pd0", "--freq", "0.1:10:300", cwd=tmp_path)
    assert loop.returncode == 0, loop.stderr
    assert_allclose(float(re.search(r"max \|S\| (\S+) ", loop.stdout)[1]), 1.15378, rtol=1e-5)
    assert "ISO 14839-3 zone A" in loop.stdout and "gain margin inf" in loop.stdout


@pytest.mark.parametrize(
    "command, arguments, message",
    [
        ("frf", ("--input", "pd0", "--output", "node0/q0", "--freq", "0:5"), "--freq must be START:STOP:COUNT [Hz] with numbers START, STOP and a whole COUNT >= 1"),
        ("frf", ("--input", "pd0", "--output", "node0/q0", "--freq", "0:5:0"), "a whole COUNT >= 1, e.g. 0.1:100:500, got '0:5:0'"),
        ("frf", ("--input", "pd0", "--output", "node0/q0", "--freq", "0:5:10", "--log"), "--freq 0:5:10 with --log: a logarithmic grid needs START > 0"),
        ("frf", ("--input", "pd0", "--output", "node0/q0", "--freq=-1:5:10"), "frequencies must be a non-empty 1-D sequence of finite values >= 0 [Hz]"),
        ("frf", ("--input", "pd0", "--output", "node1/q0", "--freq", "0:5:10"), "output 'node1/q0' is not a coordinate of the linearization; it has node0/q0"),
        ("frf", ("--input", "pd0", "--output", "node0/q0", "--freq", "0:5:10", "--classical"), "its feedback is not in the linearization"),
        ("sensitivity", ("--controller", "pd7", "--freq", "0:5:10"), "controller 'pd7' is not one of this system's controllers: pd0"),
        ("sensitivity", ("--freq", "0:5:10"), "the following arguments are required: --controller"),
    ],
    ids=["two-part", "zero-count", "log-from-zero", "negative", "unknown-output", "classical-reference", "unknown-controller", "no-controller"],
)
def test_bad_input_is_one_line_exit_2(tmp_path, command, arguments, message):
    done = run(command, *LOOP, *arguments, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert message in done.stderr.strip().splitlines()[-1] and done.stderr.strip().splitlines()[-1].startswith("exumodal: error: ")


def test_a_file_that_is_not_rerun_is_not_replaced(tmp_path):
    (tmp_path / "notes.rrd").write_text("my notes")
    done = run("sensitivity", *LOOP, "--controller", "pd0", "--freq", "0.1:10:30", "--rrd", "notes.rrd", cwd=tmp_path)
    assert done.returncode == 2 and "exists and is not a Rerun file: not replaced (--force replaces it)" in done.stderr
    assert (tmp_path / "notes.rrd").read_text() == "my notes"

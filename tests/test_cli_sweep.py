"""``exumodal sweep``, run as a user runs it (the installed entry point, a separate process): exit codes 0 / 1 / 2,
JSON only on stdout with --json, one line per error; the numbers against Eq. 24 of the reference (1-DOF)."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import rrd_verifies
from numpy.testing import assert_allclose

from exumodal.cli import main

ROOT = Path(__file__).resolve().parents[1]
ONE_DOF = str(ROOT / "models" / "one_dof.py")
EXUMODAL = Path(sys.executable).with_name("exumodal")
README = (ROOT / "README.md").read_text()


def run(*arguments, cwd):
    return subprocess.run([str(EXUMODAL), "sweep", *arguments], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_json_root_locus_equals_the_closed_form(tmp_path):
    """kp from 0 to 100 in 11 points (c = 7.2, kd = 4.8): each point's eigenvalue is Eq. 24's (1e-10); the Rerun file is complete."""
    done = run(ONE_DOF, "--param", "kp=0:100:11", "--param", "c=7.2", "--param", "kd=4.8", "--param", "force=0", "--json", "--rrd", "locus.rrd", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    kp = np.linspace(0.0, 100.0, 11)
    assert document["axes"] == {"kp": kp.tolist()}
    values = np.array([complex(*point["modes"][0]["eigenvalue"]) for point in document["points"]])
    assert_allclose(values, -6.0 + 1j * np.sqrt(100.0 + kp - 36.0), rtol=1e-10)
    assert all(point["is_stable"] for point in document["points"]) and document["boundaries"] == [] and document["failures"] == []
    assert document["rrd"] == "locus.rrd" and rrd_verifies(tmp_path / "locus.rrd")


def test_text_names_the_boundary(tmp_path):
    """Negative kp: the loop diverges where k + kp < 0, the boundary kp = -100 is bisected and printed."""
    done = run(ONE_DOF, "--param", "kp=-150:50:5", "--param", "c=1", "--param", "force=0", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (line,) = [line for line in done.stdout.splitlines() if line.startswith("boundary")]
    value = float(re.search(r"kp = (\S+) to 1e-06", line)[1])
    assert_allclose(value, -100.0, rtol=1e-6)
    assert "real lambda" in line
    assert done.stderr == ""


def test_failing_points_exit_1_and_keep_the_others(tmp_path):
    script = tmp_path / "fragile.py"
    script.write_text(
        "from exumodal.models import one_dof\n"
        "def build(mbs, *, kp):\n"
        "    if kp == 50.0:\n"
        "        raise ValueError('no model at kp = 50')\n"
        "    return one_dof.build(mbs, kp=kp, force=0.0)\n"
    )
    done = run(str(script), "--param", "kp=0:100:3", "--json", cwd=tmp_path)
    assert done.returncode == 1
    document = json.loads(done.stdout)
    assert [point["is_stable"] for point in document["points"]] == [True, None, True]
    (failure,) = document["failures"]
    assert failure["point"] == 1 and failure["parameters"] == {"kp": 50.0} and "no model at kp = 50" in failure["error"]
    lines = done.stderr.strip().splitlines()
    assert lines[0].startswith("exumodal: sweep: point 1 (kp=50): ModelError: build: ") and "fragile.py, line 4" in lines[0]
    assert lines[-1] == "exumodal: sweep: 1 point(s) failed; the others are reported"


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--param", "kp=0:100"], "--param kp=0:100: a range is START:STOP:COUNT"),
        (["--param", "kp=0:100:0"], "a whole COUNT >= 1"),
        (["--param", "gain=1"], "--param gain: the builder has no parameter 'gain'"),
        (["--param", "kp=1", "--n-modes", "0"], "--n-modes: N must be >= 1"),
        (["--param", "kp=1", "--boundary-tolerance", "-1"], "--boundary-tolerance: RTOL must be > 0"),
    ],
    ids=["two-part range", "zero count", "unknown name", "n-modes", "tolerance"],
)
def test_bad_input_is_one_line_exit_2(tmp_path, arguments, message):
    done = run(ONE_DOF, *arguments, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("exumodal: error: ") and message in line


def test_command_line_section_names_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    options = set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", capsys.readouterr().out)) - {"--help"}
    start = README.index("\n## Command line\n")
    documented = README[start : README.index("\n## ", start + 1)]
    assert [option for option in sorted(options) if f"`{option}" not in documented and f"[{option}" not in documented] == []


def test_static_json_is_clean_and_names_the_boundary(tmp_path):
    """--at static (Exudyn's static solver in each worker): stdout is JSON only; examples/two_mass_noncollocated.py turns
    unstable at kd = 1.16543 (test_sweep.py's companion-matrix root), tracked mode 2 going unstable."""
    done = run(str(ROOT / "examples" / "two_mass_noncollocated.py"), "--param", "kd=0:2:5", "--at", "static", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (boundary,) = json.loads(done.stdout)["boundaries"]
    assert boundary["along"] == "kd" and boundary["refined"] and len(boundary["modes"]) == 1
    assert_allclose(boundary["value"], 1.1654262, rtol=1e-6)

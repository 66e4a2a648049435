"""Sweeps from plain scripts, as Exudyn users write them: no `if __name__ == "__main__":` (issue 22, items 1 and 3).

Each script runs in a fresh interpreter (a subprocess with a time limit: a pool whose workers run the script's sweep
again would never end). Before issue 22 the README's sweep snippet, run so, printed 70-145 lines of multiprocessing
RuntimeError tracebacks and returned 11 BrokenProcessPool failures with exit code 0: forkserver workers import the
main script again, and the unguarded script started its sweep again in each.

References: the one-mass loop of the README, m x'' + (c + kd) x' + (k + kp) x = 0 with m = 1, k = 100, c + kd = 12:
lambda = -6 +- i sqrt(k + kp - 36), unstable where k + kp < 0 (kp = -100) or c + kd < 0 (kd = -7.2); the
non-collocated two-mass loop turns unstable at kd = 1.1654262 (test_sweep.py's companion-matrix root).
"""

import json
import re
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
#: a sweep of a few points takes seconds; a pool that re-runs the script's sweep in its workers never ends
TIME_LIMIT = 300


def sweep_snippets():
    """The Python blocks of the README's sweep section: the sweeps, then the Dask cluster."""
    start = README.index("### Sweeps: root loci")
    return re.findall(r"```python\n(.*?)```", README[start : README.index("\n### ", start + 1)], flags=re.S)


def run_script(tmp_path, text, *arguments):
    """Run ``text`` as the script ``tmp_path / "script.py"`` (or with ``python -c`` where ``arguments`` say so) from
    ``tmp_path``, where ``examples`` is the clone's; return the finished process."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    script = tmp_path / "script.py"
    script.write_text(text)
    command = [sys.executable, *(arguments or [str(script)])]
    return subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=TIME_LIMIT)


def test_the_readme_sweeps_run_as_a_plain_script(tmp_path):
    """The README's sweep snippet as a user copies it into a file and runs it: exit 0, one ExecutorWarning per sweep
    saying that the pool forks, no traceback; and the results it computed (read back as JSON) are the closed form."""
    snippet = sweep_snippets()[0]
    assert snippet.startswith("import numpy as np\nimport exumodal\n") and "__main__" not in snippet
    report = 'import json\njson.dump({"locus": [str(v) for v in locus.eigenvalues[[0, -1], 0]], "boundaries": [(b.axis, b.value) for b in gains.boundaries]}, open("report.json", "w"))\n'
    done = run_script(tmp_path, snippet + report)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "RuntimeError" not in done.stderr, done.stderr
    notes = [line for line in done.stderr.splitlines() if "ExecutorWarning" in line]
    assert len(notes) == 2, done.stderr  # one per sweep of the snippet
    assert all("script.py sweeps at line" in line and "forked worker processes" in line for line in notes)
    result = json.loads((tmp_path / "report.json").read_text())
    assert_allclose([complex(v) for v in result["locus"]], [-6 + 8j, -6 + np.sqrt(164.0) * 1j], rtol=1e-12)
    limits = {"kp": -100.0, "kd": -7.2}  # k + kp = 0 and c + kd = 0, on every grid line that crosses them
    assert {axis for axis, _ in result["boundaries"]} == set(limits)
    assert_allclose([value for _, value in result["boundaries"]], [limits[axis] for axis, _ in result["boundaries"]], rtol=1e-6)
    assert (tmp_path / "gains.rrd").stat().st_size > 0


def test_a_builder_defined_in_a_plain_script_runs_in_forked_workers(tmp_path):
    """The builder a function of the unguarded script itself: forked workers have it; the points are the closed form."""
    done = run_script(tmp_path, textwrap.dedent("""\
        import exumodal
        from exumodal.models import one_dof

        def build(mbs, kp):
            one_dof.build(mbs, c=7.2, kd=4.8, kp=kp, force=0.0)

        result = exumodal.sweep(build, {"kp": [0.0, 28.0, 64.0]})
        print(repr([complex(v) for v in result.eigenvalues[:, 0]]), len(result.failures))
        """))
    assert done.returncode == 0, done.stderr
    values, failures = done.stdout.strip().rsplit(" ", 1)
    assert failures == "0"
    assert_allclose(eval(values), -6 + 1j * np.sqrt(np.array([100.0, 128.0, 164.0]) - 36.0), rtol=1e-12)
    assert "ExecutorWarning" in done.stderr and "Traceback" not in done.stderr


def test_a_guarded_script_keeps_the_forkserver_pool(tmp_path):
    """Under the guard the workers may import the script again: the default pool as it is, no ExecutorWarning."""
    done = run_script(tmp_path, textwrap.dedent("""\
        import exumodal
        from exumodal.models import one_dof

        if __name__ == "__main__":
            result = exumodal.sweep(one_dof, {"kp": [0.0, 28.0], "c": 7.2, "kd": 4.8, "force": 0.0})
            print(complex(result.eigenvalues[1, 0]))
        """))
    assert done.returncode == 0, done.stderr
    assert_allclose(complex(done.stdout.strip()), -6 + 1j * np.sqrt(128.0 - 36.0), rtol=1e-12)
    assert done.stderr == ""


def test_a_session_without_a_script_file_forks(tmp_path):
    """`python -c` (as an interactive session or a notebook: no script file) with a builder of its own."""
    code = textwrap.dedent("""\
        import exumodal
        from exumodal.models import one_dof

        def build(mbs, kp):
            one_dof.build(mbs, kp=kp, force=0.0)

        print(len(exumodal.sweep(build, {"kp": [0.0, 10.0]}).failures))
        """)
    done = run_script(tmp_path, "", "-c", code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "0"
    assert "the main module has no script file (an interactive session or a notebook)" in done.stderr


def test_the_readme_dask_snippet_runs_as_a_script_with_its_guard(tmp_path):
    """The README's Dask snippet, as written (with the guard it explains): the boundary of the non-collocated loop."""
    pytest.importorskip("distributed")
    snippet = sweep_snippets()[1]
    assert 'if __name__ == "__main__":' in snippet
    done = run_script(tmp_path, snippet)
    assert done.returncode == 0, done.stderr
    assert_allclose(float(done.stdout.strip().splitlines()[-1]), 1.1654262, rtol=1e-6)


def failing_build(mbs, *, kp):
    """The one-mass loop, which cannot be built for kp >= 50."""
    if kp >= 50.0:
        raise ValueError(f"no model for kp = {kp}")
    one_dof.build(mbs, kp=kp, force=0.0)


def test_a_sweep_whose_every_point_fails_raises_with_the_first_failure():
    with pytest.raises(exumodal.SweepError, match=r"sweep: every one of the 2 points failed; the first, point 0 \(kp=50\): ValueError: no model for kp = 50.0"):
        exumodal.sweep(failing_build, {"kp": [50.0, 60.0]}, executor=exumodal.SerialExecutor())


def test_a_sweep_with_failed_points_warns_with_their_count():
    with pytest.warns(exumodal.FailedPointsWarning, match=r"sweep: 2 of 3 points failed \(SweepResult.failures has each; the others are kept\); the first, point 1 \(kp=50\)"):
        result = exumodal.sweep(failing_build, {"kp": [0.0, 50.0, 60.0]}, executor=exumodal.SerialExecutor())
    assert [failure.index for failure in result.failures] == [1, 2]
    assert_allclose(result.eigenvalues[0, 0], 10j, rtol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error", exumodal.FailedPointsWarning)
        exumodal.sweep(failing_build, {"kp": [0.0, 10.0]}, executor=exumodal.SerialExecutor())  # none failed: silent

"""The exumodal command line, run as a user runs it: the installed entry point, a separate process, any working directory.

Its output is an interface: exit codes 0 done / 1 a check failed / 2 bad
input, results on stdout (JSON only with --json), one line per error and per
warning on stderr.
"""

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import chain_matrices, companion_eigenvalues, read_rrd, rrd_verifies, upper_half
from numpy.testing import assert_allclose

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
MODELS = ROOT / "models"
TWO_MASS = str(EXAMPLES / "two_mass_noncollocated.py")
#: the console script pip installed beside this interpreter
EXUMODAL = Path(sys.executable).with_name("exumodal")


def run(*arguments, cwd, env=None):
    assert EXUMODAL.is_file(), f"the exumodal entry point is not installed beside {sys.executable}"
    return subprocess.run(
        [str(EXUMODAL), *arguments], cwd=cwd, capture_output=True, text=True, timeout=600, env=None if env is None else {**os.environ, **env}
    )


def error_line(done):
    """The one line an error gives on stderr (exit code 2, no traceback)."""
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("exumodal: error: ")
    return lines[0]


def script(tmp_path, text, name="model.py"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


def two_mass_eigenvalues(kp=40.0, kd=0.5):
    """Independent: the hand-assembled matrices of examples/two_mass_noncollocated.py, PD terms in row 2, column 1."""
    M, D, K = chain_matrices([1.0, 0.5], [100.0, 50.0], [0.4, 0.4])
    K[1, 0] += kp
    D[1, 0] += kd
    return upper_half(companion_eigenvalues(M, D, K)), (M, D, K)


def trapezoidal(eigenvalue, step):
    """The eigenvalue a transient by the trapezoidal rule shows: its poles are z = (1 + lambda h / 2) / (1 - lambda h / 2)."""
    return np.log((1 + eigenvalue * step / 2) / (1 - eigenvalue * step / 2)) / step


# --- table1 ---------------------------------------------------------------------------------------------------


def test_table1_json_reproduces_the_paper(tmp_path):
    """Table 1 of the reference, values as printed (Hz, zeta), Eq. (26)-(28) and the FEDEM periods (Fig. 8, 9)."""
    done = run("table1", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)  # stdout is JSON only: no solver banners
    assert report["agree"] is True
    rows = {row["scenario"]: row for row in report["scenarios"]}
    printed = {"I": 1.59, "II": 1.06, "III": 1.91, "IV": 1.82, "V": 1.87, "VI": 1.65}
    printed_zeta = {"I": 0.0, "II": 0.0, "III": 0.0, "IV": 0.3, "V": 0.2, "VI": 0.5}
    assert sorted(rows) == sorted(printed)
    for name, row in rows.items():
        omega = math.sqrt(row["k"] + row["kp"])
        zeta = (row["c"] + row["kd"]) / (2 * omega)
        assert row["f_modal_hz"] == pytest.approx(omega * math.sqrt(1 - zeta**2) / (2 * math.pi), rel=1e-9)
        assert row["zeta_modal"] == pytest.approx(zeta, abs=1e-9)
        assert round(row["f_modal_hz"], 2) == printed[name] == row["f_paper_hz"]
        assert round(row["zeta_modal"], 1) == printed_zeta[name]
    assert rows["II"]["f_classical_hz"] == pytest.approx(0.0, abs=1e-12)
    assert round(rows["III"]["f_classical_hz"], 2) == 1.59
    fedem = {"I": 0.6285, "II": 0.9475, "III": 0.5240, "IV": 0.5490, "V": 0.5345, "VI": 0.6045}
    for name, row in rows.items():
        assert row["period_paper_s"] == fedem[name]
        assert row["period_transient_s"] == pytest.approx(1.0 / row["f_modal_hz"], rel=1e-5)
        assert row["f_transient_hz"] == pytest.approx(row["f_modal_hz"], rel=1e-5)
        assert row["zeta_transient"] == pytest.approx(row["zeta_modal"], abs=1e-3)
        assert round(row["period_transient_s"], 2) == round(fedem[name], 2)
    rrd = tmp_path / "table1.rrd"
    assert report["rrd"] == "table1.rrd" and rrd_verifies(rrd)
    entities = {path.split("/")[2] for path in read_rrd(rrd)}
    assert entities == set(printed)


def test_table1_text(tmp_path):
    done = run("table1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "all agree: (b) = (a) to 1e-09" in done.stdout
    for name in ("I", "II", "III", "IV", "V", "VI"):
        assert f"\n{name:>4}  " in done.stdout


def test_table1_rrd_option(tmp_path):
    done = run("table1", "--rrd", "out/t.rrd", cwd=tmp_path)
    assert "cannot write the Rerun file 'out/t.rrd'" in error_line(done)
    (tmp_path / "out").mkdir()
    done = run("table1", "--rrd", "out/t.rrd", cwd=tmp_path)
    assert done.returncode == 0 and rrd_verifies(tmp_path / "out" / "t.rrd")
    assert done.stderr == ""


def test_table1_with_rerun_off_says_so(tmp_path):
    done = run("table1", cwd=tmp_path, env={"RERUN": "off"})
    assert done.returncode == 0
    assert "transients NOT written to table1.rrd: RERUN=off in the environment" in done.stdout
    assert done.stderr.startswith("exumodal: RerunDisabledWarning: Rerun file 'table1.rrd': RERUN=off in the environment")
    assert not (tmp_path / "table1.rrd").exists()


# --- 1. exit codes --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "parameters, require_stable, code",
    [([], True, 0), (["--param", "kd=2"], False, 0), (["--param", "kd=2"], True, 1)],
    ids=["stable-required", "unstable-not-required", "unstable-required"],
)
def test_modes_require_stable(tmp_path, parameters, require_stable, code):
    done = run("modes", TWO_MASS, "--at", "static", *parameters, *(["--require-stable"] if require_stable else []), cwd=tmp_path)
    assert done.returncode == code, done.stderr
    kd = 2.0 if parameters else 0.5
    expected, _ = two_mass_eigenvalues(kd=kd)
    growing = [number for number, value in enumerate(expected, start=1) if value.real > 0]
    assert (code == 1) == bool(growing and require_stable)
    assert done.stdout.strip().endswith("UNSTABLE: at least one mode grows (Re lambda > 0)" if growing else "stable")
    if code == 1:
        assert done.stderr == f"exumodal: --require-stable: unstable, mode(s) {growing} grow (Re lambda > 0)\n"
    else:
        assert done.stderr == ""


def test_verify_agrees_exit_0(tmp_path):
    done = run("verify", TWO_MASS, "--t-end", "20", "--json", "--rrd", "two.rrd", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["agrees"] is True and report["period_s"] is None
    expected, _ = two_mass_eigenvalues()
    assert_allclose([complex(*mode["modal"]) for mode in report["modes"]], expected, rtol=1e-10)
    # the transient's modes are the trapezoidal rule's image of the modal ones
    assert_allclose([complex(*mode["transient"]) for mode in report["modes"]], trapezoidal(expected, 5e-4), rtol=1e-8)
    assert rrd_verifies(tmp_path / "two.rrd") and report["rrd"] == "two.rrd"


def test_verify_a_mode_too_fast_for_the_step_is_not_checked(tmp_path):
    """At h = 0.01 s the trapezoidal rule's frequency error of mode 2 (omega h = 0.13) is 1.4e-3, above the 1e-3
    agreement (and above the half of it verify leaves to the integrator): the step cannot check that mode, its row says so, and it is no failure (exit 0, issue 21); its
    difference is still reported, the trapezoidal rule's own (the Cayley image of lambda) to 1e-4."""
    done = run("verify", TWO_MASS, "--t-end", "20", "--step", "0.01", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["agrees"] is True and report["frequency_tolerance"] == 1e-3
    expected, _ = two_mass_eigenvalues()
    transient = trapezoidal(expected, 0.01)
    assert_allclose([mode["frequency_error"] for mode in report["modes"]], transient.imag / expected.imag - 1, rtol=1e-4)
    assert abs(report["modes"][1]["frequency_error"]) > 1e-3 > abs(report["modes"][0]["frequency_error"])
    assert report["modes"][0]["verdict"] == "agrees"
    assert report["modes"][1]["verdict"] == "too fast for the step: the integrator's own frequency error (omega h)^2 / 12 = 1.4e-03 exceeds 0.0005"
    text = run("verify", TWO_MASS, "--t-end", "20", "--step", "0.01", cwd=tmp_path)
    assert text.returncode == 0 and "\nagree: f_d within 0.001 (relative), zeta within 0.001; 1 mode not checked (see its row)" in text.stdout


def test_verify_a_mode_the_transient_does_not_excite_is_not_checked(tmp_path):
    """Two uncoupled masses on springs (sqrt(100) and sqrt(400) rad/s); only the first is pushed: the second mode is
    not seen, says why, and is no failure (exit 0, issue 21: a transient that cannot excite a mode cannot check it)."""
    path = script(
        tmp_path,
        """\
        from exumodal.models import one_dof

        def build(mbs):
            one_dof.build(mbs, k=100.0, force=10.0)
            one_dof.build(mbs, k=400.0, force=0.0)
        """,
    )
    done = run("verify", path, "--t-end", "2", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert_allclose([mode["modal"][1] for mode in report["modes"]], [10.0, 20.0], rtol=1e-12)
    assert report["modes"][0]["transient"] is not None and report["modes"][1]["transient"] is None
    assert report["modes"][1]["verdict"].startswith("not excited: its amplitude at the window's start is 0.0e+00")


# --- 2. every error is one line -------------------------------------------------------------------------------

SYNTAX_ERROR = "import exumodal\n\ndef build(mbs:\n    pass\n"
USER_FUNCTION_RAISES = """\
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, Node1D, ObjectMass1D

    def force(mbs, t, load):
        if t >= 0.25:
            raise ValueError(f"no force at t = {t:g}")
        return 0.0

    def build(mbs, *, start=0.0):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialVelocities=[1.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
        mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=0.0, loadUserFunction=lambda mbs, t, load: force(mbs, t + start, load)))
    """
RAISES = """\
    def build(mbs, *, k=1.0):
        if k > 0:
            raise ValueError(f"k = {k}: the part is not made")
    """


@pytest.mark.parametrize(
    "make, arguments, message",
    [
        (lambda tmp: script(tmp, SYNTAX_ERROR), [], "load_model: {script}, line 3: SyntaxError: '(' was never closed"),
        (lambda tmp: script(tmp, RAISES), ["--param", "k=2"], "build: {script}, line 3: ValueError: k = 2: the part is not made"),
        (lambda tmp: script(tmp, "import no_such_module\n"), [], "load_model: {script}, line 1: ModuleNotFoundError: No module named 'no_such_module'"),
        (lambda tmp: TWO_MASS, ["--param", "m1=-1"], "build: {script}, line 28: ExudynValueError: parameter ObjectMass1D.mass may not be negative"),
        (
            lambda tmp: script(tmp, USER_FUNCTION_RAISES),
            ["--param", "start=1"],
            "exudyn.ModelError: Error in Python USER FUNCTION 'LoadCoordinate::loadVectorUserFunction': "
            "ValueError: no force at t = 1 [...] [{script}, line 5]",
        ),
        (lambda tmp: script(tmp, "def build(mbs):\n    pass\n", "model.txt"), [], "load_model: model script '{script}' is not a Python file (.py)"),
        (lambda tmp: str(tmp), [], "load_model: model script '{script}' is a directory, not a Python file"),
        (lambda tmp: "missing.py", [], "load_model: model script 'missing.py' does not exist"),
        (lambda tmp: str(EXAMPLES / "active_mass.py"), [], "load_model: model script '{script}' does not define its builder build(mbs, **parameters)"),
    ],
    ids=["syntax-error", "raises", "import-error", "exudyn-rejects", "user-function", "not-python", "directory", "missing", "no-builder"],
)
def test_model_errors_are_one_line_with_file_and_line(tmp_path, make, arguments, message):
    path = make(tmp_path)
    done = run("modes", path, *arguments, cwd=tmp_path)
    assert error_line(done).startswith("exumodal: error: " + message.format(script=path))
    assert done.stdout == ""


def test_a_transient_that_fails_in_the_model_names_its_line(tmp_path):
    path = script(tmp_path, USER_FUNCTION_RAISES)
    line = error_line(run("verify", path, "--t-end", "1", "--at", "initial", cwd=tmp_path))  # "static" is at t = 1
    assert line.startswith("exumodal: error: simulate: at t = 0.25")
    assert line.endswith(f"ValueError: no force at t = 0.25) [{path}, line 5]")


def test_traceback_option_shows_the_whole_thing(tmp_path):
    path = script(tmp_path, RAISES)
    done = run("modes", path, "--traceback", cwd=tmp_path)
    assert done.returncode == 2
    assert "Traceback (most recent call last)" in done.stderr
    assert f'File "{path}", line 3, in build' in done.stderr
    assert done.stderr.strip().splitlines()[-1] == f"exumodal: error: build: {path}, line 3: ValueError: k = 1.0: the part is not made"


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["bogus"], "invalid choice: 'bogus'"),
        (["modes"], "the following arguments are required: script"),
        (["modes", TWO_MASS, "--param", "kx=1"], "--param kx: the builder has no parameter 'kx'; it takes m1, m2, k1, k2, c, kp, kd, force"),
        (["modes", TWO_MASS, "--param", "kp"], "--param must be NAME=VALUE, got 'kp'"),
        (["modes", TWO_MASS, "--n-modes", "0"], "--n-modes: N must be >= 1, got 0"),
        (["modes", TWO_MASS, "--at", "static", "--n-modes", "9"], "n_modes=9 exceeds the 2 modes"),
        (["modes", TWO_MASS, "--at", "final"], "argument --at: invalid choice: 'final'"),
        (["verify", TWO_MASS, "--t-end", "-1"], "--t-end: T must be > 0, got -1.0"),
        (["verify", TWO_MASS, "--t-end", "1", "--t-start", "2"], "--t-start: T must be in [0, --t-end=1.0), got 2.0"),
        (["verify", TWO_MASS, "--spectral-radius", "1.5"], "--spectral-radius: R must be in [0, 1], got 1.5"),
        (["verify", TWO_MASS, "--t-end", "1", "--channel", "node9/q0"], "no coordinate 'node9/q0'; it has node1/q0 (node1/x), node2/q0 (node2/x)"),
    ],
    ids=["command", "no-script", "unknown-parameter", "no-value", "zero-modes", "too-many-modes", "bad-at", "negative-t-end", "late-t-start", "spectral-radius", "unknown-channel"],
)
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, arguments, message):
    assert message in error_line(run(*arguments, cwd=tmp_path))


def test_other_errors_name_their_kind():
    """An error that is not exumodal's (a bug, or an Exudyn error that exumodal does not translate): its kind, and where to look."""
    from exumodal.cli.common import error_message

    assert error_message(ZeroDivisionError("division by zero"), None) == "ZeroDivisionError: division by zero (--traceback shows where)"
    assert error_message(np.linalg.LinAlgError("Singular matrix"), None) == "numpy.LinAlgError: Singular matrix (--traceback shows where)"


# --- 3. builders ----------------------------------------------------------------------------------------------

ONE_DOF_BUILDERS = {
    "positional-or-keyword": "def build(mbs, k=100.0, c=0.0):\n    return one_dof.build(mbs, k=k, c=c)\n",
    "var-keyword": "def build(mbs, **parameters):\n    return one_dof.build(mbs, **parameters)\n",
    "keyword-only": "def build(mbs, *, k=100.0, c=0.0):\n    return one_dof.build(mbs, k=k, c=c)\n",
}


@pytest.mark.parametrize("kind", list(ONE_DOF_BUILDERS), ids=list(ONE_DOF_BUILDERS))
def test_builders_of_every_kind_take_param(tmp_path, kind):
    """m = 1 kg, k = 400 N/m (an int), c = 2.5 N s/m: lambda = -c / 2 + i sqrt(k - c^2 / 4)."""
    path = script(tmp_path, "from exumodal.models import one_dof\n\n" + ONE_DOF_BUILDERS[kind])
    done = run("modes", path, "--param", "k=400", "--param", "c=2.5", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (mode,) = json.loads(done.stdout)["modes"]
    assert_allclose(complex(*mode["eigenvalue"]), complex(-1.25, math.sqrt(400 - 1.25**2)), rtol=1e-12)


@pytest.mark.parametrize(
    "model, value, message",
    [
        (MODELS / "one_dof.py", "kp=nan", "ParameterError: one_dof.build: kp must be finite, got nan"),
        (MODELS / "one_dof.py", "force=-inf", "ParameterError: one_dof.build: force must be finite, got -inf"),
        (MODELS / "one_dof.py", "k=stiff", "InputTypeError: one_dof.build: k must be a real number, got 'stiff' (str)"),
        (EXAMPLES / "two_mass_noncollocated.py", "kd=inf", "ParameterError: PDController: kd must be finite, got inf"),
        (MODELS / "chain.py", "n=2.5", "InputTypeError: chain.build: n must be an integer, got 2.5 (float)"),
    ],
    ids=["nan", "minus-inf", "word", "inf-in-controller", "float-for-int"],
)
def test_param_values_are_parsed_then_checked_by_the_builder(tmp_path, model, value, message):
    line = error_line(run("modes", str(model), "--param", value, cwd=tmp_path))
    assert line.startswith(f"exumodal: error: build: {model}, line ") and line.endswith(message)


@pytest.mark.parametrize("command", ["modes", "sweep"])
def test_a_malformed_or_repeated_param_is_an_error(tmp_path, command):
    """Issue 22: kp=[1,2,abc] became the string '[1,2,abc]' and that point failed; a repeated --param silently took
    the last. Both are one-line errors now (exit 2), for modes and for sweep alike."""
    model = str(MODELS / "one_dof.py")
    malformed = run(command, model, "--param", "kp=[1,2,abc]", cwd=tmp_path)
    assert malformed.returncode == 2
    assert error_line(malformed) == (
        "exumodal: error: --param kp=[1,2,abc]: '[1,2,abc]' is not a Python literal: give numbers, True/False/None and "
        "quoted strings, e.g. kp=[1,2,5] or sensor='tip'"
    )
    repeated = run(command, model, "--param", "kp=1", "--param", "kp=2", cwd=tmp_path)
    assert repeated.returncode == 2
    assert error_line(repeated) == "exumodal: error: --param kp: given twice (kp=1 and kp=2); give each parameter once"


def test_param_lists_and_ints(tmp_path):
    """models/chain.py with n=3 (an int) and one mass per element (a list): the hand-assembled chain's eigenvalues."""
    masses = [1.0, 2.0, 0.5]
    done = run("modes", str(MODELS / "chain.py"), "--param", "n=3", "--param", f"mass={masses}", "--param", "damping=0.1", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    eigenvalues = [complex(*mode["eigenvalue"]) for mode in json.loads(done.stdout)["modes"]]
    expected = upper_half(companion_eigenvalues(*chain_matrices(masses, [100.0] * 3, [0.1] * 3)))
    assert_allclose(eigenvalues, expected[np.argsort(np.abs(expected))], rtol=1e-10)


def test_modes_of_a_large_model_are_solved_sparse(tmp_path):
    """models/chain.py with 600 masses and --n-modes: linearized and solved sparse, its band in the JSON; the two
    lowest modes against the fixed-free chain's closed form omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1)))."""
    n = 600
    done = run("modes", str(MODELS / "chain.py"), "--param", f"n={n}", "--param", "force=0.0", "--n-modes", "2", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    eigenvalues = np.array([complex(*mode["eigenvalue"]) for mode in report["modes"]])
    expected = 2.0 * np.sqrt(100.0) * np.sin((2 * np.arange(1, 3) - 1) * np.pi / (2 * (2 * n + 1)))
    assert_allclose(eigenvalues, 1j * expected, rtol=1e-9)
    band = report["band"]
    assert band["center"] == [0.0, 0.0] and band["radius"] > expected[-1] and band["count"] >= 4
    assert "deflated Arnoldi" in band["check"]
    assert json.loads(run("modes", TWO_MASS, "--json", cwd=tmp_path).stdout)["band"] is None


# --- 4. never destroy a user's file ---------------------------------------------------------------------------


def test_rrd_refuses_to_replace_a_file_that_is_not_a_rerun_file(tmp_path):
    victim = tmp_path / "victim.py"
    victim.write_text(Path(TWO_MASS).read_text())
    done = run("verify", str(victim), "--t-end", "1", "--rrd", str(victim), cwd=tmp_path)
    assert f"--rrd: '{victim}' exists and is not a Rerun file: not replaced (--force replaces it)" in error_line(done)
    assert victim.read_text() == Path(TWO_MASS).read_text()
    done = run("table1", "--rrd", str(victim), cwd=tmp_path)
    assert "is not a Rerun file: not replaced" in error_line(done)
    assert victim.read_text() == Path(TWO_MASS).read_text()


def test_rrd_force_replaces_and_says_so(tmp_path):
    notes = tmp_path / "notes.rrd"
    notes.write_text("my notes")
    done = run("verify", TWO_MASS, "--t-end", "1", "--rrd", "notes.rrd", "--force", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "exumodal: replacing 'notes.rrd', which is not a Rerun file (--force)\n"
    assert rrd_verifies(notes)


def test_rrd_replacing_a_rerun_file_is_said(tmp_path):
    first = run("verify", TWO_MASS, "--t-end", "0.5", "--rrd", "two.rrd", cwd=tmp_path)
    assert first.returncode == 0 and first.stderr == ""
    assert (tmp_path / "two.rrd").read_bytes()[:4] == b"RRF2"  # what rerun-sdk 0.41 writes
    second = run("verify", TWO_MASS, "--t-end", "1", "--rrd", "two.rrd", cwd=tmp_path)
    assert second.returncode == 0 and second.stderr == "exumodal: replacing the Rerun file 'two.rrd'\n"
    times, _ = read_rrd(tmp_path / "two.rrd")["/model/coordinates/node1/x"]
    assert_allclose(times.max(), 1.0, rtol=1e-12)  # the second run's, not the first's


# --- 5. modes --at, --json; verify --t-start, --channel, --spectral-radius -------------------------------------

PRINTS = """\
    from exumodal.models import one_dof

    print("loading the model")

    def build(mbs, **parameters):
        print("building", parameters)
        return one_dof.build(mbs, **parameters)
    """


@pytest.mark.parametrize("at, position, time", [("initial", 0.0, 0.0), ("static", 10.0 / 400.0, 1.0)], ids=["initial", "static"])
def test_modes_json_operating_point_and_clean_stdout(tmp_path, at, position, time):
    """A 1-DOF mass on k = 400 N/m under F = 10 N: its static equilibrium is F / k; the script's prints go to stderr."""
    done = run("modes", script(tmp_path, PRINTS), "--param", "k=400", "--at", at, "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["labels"] == ["node0/q0"]
    point = report["operating_point"]
    assert point["at"] == at and point["time"] == time and point["velocities"] == [0.0]  # "static": the end of Exudyn's load steps
    assert_allclose(point["coordinates"], [position], rtol=1e-10, atol=1e-15)
    said = "loading the model\nbuilding {'k': 400}\n"
    if at == "initial":  # at rest under the force: not an equilibrium, and the warning says so
        said += "exumodal: NonEquilibriumWarning: linearize: the operating point is not an equilibrium"
    assert done.stderr.startswith(said)


def test_modes_json_shapes(tmp_path):
    """Shapes of the two-mass example against numpy's eigenvectors of the hand-assembled state matrix, scaled alike."""
    done = run("modes", TWO_MASS, "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["labels"] == ["node1/q0", "node2/q0"]  # node 0 is the ground
    _, (M, D, K) = two_mass_eigenvalues()
    state = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    values, vectors = np.linalg.eig(state)
    for mode in report["modes"]:
        eigenvalue = complex(*mode["eigenvalue"])
        expected = vectors[:2, np.argmin(np.abs(values - eigenvalue))]
        expected = expected / expected[np.argmax(np.abs(expected))]  # largest entry 1, as exumodal scales
        assert_allclose([complex(*entry) for entry in mode["shape"]], expected, rtol=1e-9)


STEP_LOAD = """\
    \"\"\"1 kg on 100 N/m and 0.5 N s/m, released from 0.1 m; a force of 10 N is switched on at t = 1 s.\"\"\"
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

    def build(mbs):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.1]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
        ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=100.0, damping=0.5))
        mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=0.0, loadUserFunction=lambda mbs, t, load: 10.0 if t >= 1.0 else 0.0))
    """


def test_verify_t_start_after_a_load_change(tmp_path):
    """omega_d = sqrt(k / m - (c / 2 m)^2): the zero-crossing period is right only from after the load step on."""
    path = script(tmp_path, STEP_LOAD)
    period = 2 * math.pi / math.sqrt(100.0 - 0.25**2)
    after = run("verify", path, "--t-end", "3", "--t-start", "1.0", "--json", cwd=tmp_path)
    assert after.returncode == 0 and after.stderr == ""
    assert_allclose(json.loads(after.stdout)["period_s"], period, rtol=1e-5)
    whole = run("verify", path, "--t-end", "3", "--json", cwd=tmp_path)
    assert abs(json.loads(whole.stdout)["period_s"] / period - 1) > 1e-3  # the load step is inside the window
    # 6. warnings: one clean line each, advice in the command line's options; the poles fitted to the
    # load step are modes the modal solve does not predict: verify disagrees
    warning, disagreement = whole.stderr.splitlines()
    assert whole.returncode == 1 and disagreement.startswith("exumodal: verify: modal and transient modes disagree")
    assert warning.startswith("exumodal: AccuracyWarning: identify_modes: the ")
    assert "(--t-start)" in warning and "(--channel)" in warning and "order=" not in warning
    assert ".py:" not in warning and "warnings.warn" not in warning


def test_verify_channel(tmp_path):
    """Both modes of the two-mass example are identified from the velocity of mass 2 alone."""
    done = run("verify", TWO_MASS, "--t-end", "20", "--channel", "node2/q0", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    expected, _ = two_mass_eigenvalues()
    assert_allclose([complex(*mode["transient"]) for mode in report["modes"]], trapezoidal(expected, 5e-4), rtol=1e-8)


def test_verify_spectral_radius_adds_numerical_damping(tmp_path):
    """An undamped 1-DOF oscillator (omega = 10 rad/s) at h = 0.02 s: generalized-alpha with spectral radius 1
    (the trapezoidal rule) keeps zeta = 0 and shows omega_d = (2 / h) atan(omega h / 2); below 1 it damps, more so
    the smaller the radius."""
    zeta, frequency_error = {}, {}
    for radius in ("1", "0.8", "0.5"):
        done = run("verify", str(MODELS / "one_dof.py"), "--step", "0.02", "--t-end", "20", "--spectral-radius", radius, "--json", cwd=tmp_path)
        (mode,) = json.loads(done.stdout)["modes"]
        zeta[radius], frequency_error[radius] = mode["damping_error"], mode["frequency_error"]
    assert_allclose(zeta["1"], 0.0, atol=1e-12)
    assert_allclose(frequency_error["1"], (2 / 0.02) * math.atan(10 * 0.02 / 2) / 10 - 1, rtol=1e-6)
    assert 0.0 < zeta["0.8"] < zeta["0.5"]


# --- 6. warnings ----------------------------------------------------------------------------------------------


def test_warnings_are_one_line_each(tmp_path):
    path = script(
        tmp_path,
        """\
        import warnings
        import exumodal
        from exumodal.models import one_dof

        def build(mbs):
            warnings.warn("this model is\\n  approximate", exumodal.AccuracyWarning)
            warnings.warn("so is this one", UserWarning)
            return one_dof.build(mbs)
        """,
    )
    done = run("modes", path, "--at", "static", cwd=tmp_path)
    assert done.returncode == 0
    assert done.stderr == "exumodal: AccuracyWarning: this model is approximate\nexumodal: UserWarning: so is this one\n"


# --- issue 8: what the command line says about the operating point and a hidden controller ------------------

LOAD_CONTROLLER = """\
    \"\"\"The README's two-mass model with its PD written as a load user function, its dependency not declared.\"\"\"
    import exudyn as exu
    from exudyn.itemInterface import LoadCoordinate
    from exumodal.models import chain

    def build(mbs):
        markers = chain.build(mbs, n=2, mass=[1.0, 0.5], stiffness=[100.0, 50.0], damping=0.4, force=0.0).markers
        sensed = mbs.GetMarker(markers[0])["nodeNumber"]

        def pd(mbs_, t, load):
            x = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates)
            v = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates_t)
            return 1.0 - 40.0 * x - 0.5 * v

        mbs.AddLoad(LoadCoordinate(markerNumber=markers[1], load=0.0, loadUserFunction=pd))
    """


def test_verify_exposes_a_controller_the_linearization_cannot_see(tmp_path):
    """The modal solve sees the mechanics only (1.13, 2.25 Hz), the transient swings at 1.46, 2.05 Hz: exit 1, said why."""
    done = run("verify", script(tmp_path, LOAD_CONTROLLER), "--t-end", "20", cwd=tmp_path)
    assert done.returncode == 1
    warning, disagreement = done.stderr.splitlines()
    assert warning.startswith("exumodal: ClosedLoopWarning: linearize: the forces of load user function(s) 1 (load1)")
    assert disagreement.startswith("exumodal: verify: modal and transient modes disagree")
    table = done.stdout[done.stdout.index("f_d modal [Hz]") :]
    rows = [row.rstrip() for row in table.splitlines()[2:]]
    assert "UNPREDICTED: in the transient only" in table and any(row.endswith("DIFFERS") for row in rows)
    assert not any(row.endswith("agrees") for row in rows)  # no row, whichever mode it pairs
    assert "\nDISAGREEMENT: see the rows" in done.stdout
    expected, _ = two_mass_eigenvalues()
    for value in expected:  # every mode the transient shows is listed
        assert f"{abs(value.imag) / (2 * math.pi):.3f}" in table


def test_modes_json_says_whether_it_is_an_equilibrium_and_how_accurate(tmp_path, mbs):
    """The JSON's accuracy columns are the Python API's: the same model through exumodal.modal_analysis in this
    process gives the same condition numbers, error bounds and backward errors (the command line solves the model
    as the API does and JSON carries the doubles; 1e-12 relative). The bounds are far below the eigenvalues."""
    import exumodal

    initial = json.loads(run("modes", TWO_MASS, "--json", cwd=tmp_path).stdout)
    static = json.loads(run("modes", TWO_MASS, "--json", "--at", "static", cwd=tmp_path).stdout)
    assert initial["operating_point"]["is_equilibrium"] is False and static["operating_point"]["is_equilibrium"] is True
    exumodal.load_model(TWO_MASS).build(mbs)
    api = exumodal.modal_analysis(mbs, at="static")
    assert len(static["modes"]) == len(api) == 2
    assert_allclose([complex(*mode["eigenvalue"]) for mode in static["modes"]], api.eigenvalues, rtol=1e-12)
    for name, values in (("condition_number", api.condition_numbers), ("error_bound", api.error_bounds), ("backward_error", api.backward_errors)):
        assert_allclose([mode[name] for mode in static["modes"]], values, rtol=1e-12, err_msg=name)
    for mode in static["modes"]:
        eigenvalue = complex(*mode["eigenvalue"])
        assert 0 < mode["error_bound"] < 1e-12 * abs(eigenvalue) and 0 < mode["backward_error"] < 1e-14


@pytest.mark.parametrize("scenario", ["I", "IV", "V", "VI"], ids=["I-zeta-0", "IV-zeta-0.3", "V-zeta-0.2", "VI-zeta-0.5"])
def test_modes_json_condition_number_of_one_dof_is_tisseurs_closed_form(tmp_path, scenario):
    """For m lambda^2 + d lambda + k (d = c + Kd, k = k + Kp: the closed loop of Table 1's scenarios) with a simple
    root lambda, Tisseur's relative condition number ("Backward error and condition of polynomial eigenvalue
    problems", Linear Algebra Appl. 309, 2000) with 1 x 1 matrices (2-norms are absolute values, y = x = 1) is
    kappa = (|lambda|^2 m + |lambda| d + k) / (|lambda| |2 m lambda + d|),
    for an underdamped root sqrt((1 + zeta) / (1 - zeta)): 1 undamped, sqrt(3) at zeta = 0.5. To 1e-12 relative
    (a closed form of well-conditioned quantities). The error bound covers at least the first-order error
    kappa |lambda| eta of the backward error eta."""
    parameters = {
        "I": dict(k=100.0, c=0.0, kp=0.0, kd=0.0),
        "IV": dict(k=100.0, c=7.2, kp=44.0, kd=0.0),
        "V": dict(k=100.0, c=0.0, kp=44.0, kd=4.8),
        "VI": dict(k=100.0, c=7.2, kp=44.0, kd=4.8),
    }[scenario]
    options = [item for name, value in parameters.items() for item in ("--param", f"{name}={value}")]
    done = run("modes", str(MODELS / "one_dof.py"), *options, "--at", "static", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (mode,) = json.loads(done.stdout)["modes"]
    m, d, k = 1.0, parameters["c"] + parameters["kd"], parameters["k"] + parameters["kp"]
    eigenvalue = complex(*mode["eigenvalue"])
    assert_allclose(eigenvalue, complex(-d / 2, math.sqrt(k - d**2 / 4)), rtol=1e-12)  # the root by hand
    size = abs(eigenvalue)
    kappa = (size**2 * m + size * d + k) / (size * abs(2 * m * eigenvalue + d))
    zeta = d / (2 * math.sqrt(k * m))
    assert_allclose(kappa, math.sqrt((1 + zeta) / (1 - zeta)), rtol=1e-12)  # the two closed forms agree
    assert_allclose(mode["condition_number"], kappa, rtol=1e-12)
    assert mode["error_bound"] >= kappa * size * mode["backward_error"]


def test_modes_json_has_the_controller_participation_the_table_shows(tmp_path, mbs):
    """Issue 22: `modes --json` lacked the table's controller column. A mass held by a PID (its integrator a
    controller state): per mode the API's controller_participation (1e-12), the integrator's mode above 0.9; without
    controller states (a PD) the entry is null."""
    import exumodal

    path = script(
        tmp_path,
        """\
        import exumodal
        from exumodal.models import one_dof

        def build(mbs):
            handles = one_dof.build(mbs, k=100.0, force=10.0)
            exumodal.PIDController(mbs, sensor=handles.marker, kp=44.0, ki=50.0, kd=4.8)
        """,
    )
    done = run("modes", path, "--json", "--at", "static", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    modes = json.loads(done.stdout)["modes"]
    exumodal.load_model(path).build(mbs)
    api = exumodal.modal_analysis(mbs, at="static")
    assert_allclose([mode["controller_participation"] for mode in modes], api.controller_participation, rtol=1e-12)
    assert max(mode["controller_participation"] for mode in modes) > 0.9
    plain = json.loads(run("modes", TWO_MASS, "--json", "--at", "static", cwd=tmp_path).stdout)["modes"]
    assert all(mode["controller_participation"] is None for mode in plain)

"""The linearization's stages as a user meets them, and the guards that keep the pipeline's seams where they are.

- ``find_operating_point`` and ``linearize(at=OperatingPoint)``: the static equilibrium of a spring under a force
  is F / k at the end of the static solver's load steps (closed form); a linearization at the point found equals
  one at ``at="static"``;
- a result carries its origin: ``ModalResult.operating_point`` and ``solver``;
- ``modal_analysis(solve_options=)`` and ``sweep(linearize_options=, solve_options=)`` checked before any work, and
  passed to every point: a 50-mass chain's modes by Arnoldi on sparse matrices against numpy's eigenvalues of its
  hand-assembled state matrix (tests/helpers.py);
- the architecture's rules, read from the source (ast): Exudyn is called in ``linearize/`` only by its adapter
  (``model.py``), and no module outside ``linearize/`` imports one of its internal modules; ruff's pyflakes checks
  and line length (pyproject.toml) hold; the ``>>>`` examples of linearize, solve_modes and sweep run (doctest).
"""

import ast
import contextlib
import doctest
import importlib
import shutil
import subprocess
import sys
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
import threadpoolctl
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import chain, one_dof
from helpers import chain_matrices, companion_eigenvalues, upper_half

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "exumodal"


def test_the_static_point_found_is_the_closed_form_and_linearizes_as_at_static(mbs):
    """m = 1, k = 400 under F = 10 N: x = F / k = 0.025 m at t = 1 s (Exudyn's default load steps end there)."""
    one_dof.build(mbs, k=400.0, force=10.0)
    point = exumodal.find_operating_point(mbs)
    assert isinstance(point, exumodal.OperatingPoint) and point.origin == "static" and point.time == 1.0
    assert_allclose(point.coordinates, [10.0 / 400.0], rtol=1e-12)
    assert_allclose(point.velocities, [0.0], atol=0.0)
    given, static = exumodal.linearize(mbs, at=point), exumodal.linearize(mbs, at="static")
    assert given.operating_point is point
    for field in ("M", "D", "K", "coordinates", "velocities"):
        assert_allclose(getattr(given, field), getattr(static, field), rtol=1e-14, atol=0.0)
    assert given.time == static.time == 1.0


def test_an_operating_point_of_another_model_is_refused(mbs):
    chain.build(mbs, n=2, force=0.0)
    with pytest.raises(exumodal.ParameterError, match=r"linearize: the operating point's coordinates must have shape \(2,\) for this model, got \(3,\)"):
        exumodal.linearize(mbs, at=exumodal.OperatingPoint(np.zeros(3), np.zeros(3)))


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(coordinates=[0.0, np.nan], velocities=[0.0, 0.0]), exumodal.ParameterError, "OperatingPoint: coordinates must be finite"),
        (dict(coordinates=[0.0, 0.0], velocities=[0.0]), exumodal.ParameterError, r"OperatingPoint: velocities must have shape \(2,\)"),
        (dict(coordinates=[0.0], velocities=[0.0], time="1"), exumodal.InputTypeError, "OperatingPoint: time must be a real number"),
        (dict(coordinates=[0.0], velocities=[0.0], origin="guess"), exumodal.ParameterError, "OperatingPoint: origin must be one of"),
    ],
    ids=["nan", "velocities-short", "time-string", "origin"],
)
def test_bad_operating_points(kwargs, error, match):
    with pytest.raises(error, match=match):
        exumodal.OperatingPoint(**kwargs)


@pytest.mark.parametrize("at, origin", [("initial", "initial"), ("static", "static"), (([0.02], [0.0], 0.5), "given")], ids=["initial", "static", "given"])
def test_modes_carry_the_operating_point_and_solver(mbs, at, origin):
    """The result says what it is about: the linearization's operating point, whatever the route, and its solver."""
    one_dof.build(mbs, k=400.0, c=2.0, force=10.0)
    with pytest.warns(exumodal.NonEquilibriumWarning) if origin != "static" else contextlib.nullcontext():
        lin = exumodal.linearize(mbs, at=at)
    result = exumodal.solve_modes(lin)
    assert result.operating_point is lin.operating_point and result.operating_point.origin == origin
    assert result.solver == "dense"
    expected = {"initial": [0.0], "static": [0.025], "given": [0.02]}[origin]
    assert_allclose(result.operating_point.coordinates, expected, rtol=1e-12)


def _chain(mbs, kp=20.0):
    """50 masses (more than the sparse solver's smallest size), a PD on the last; no load: the initial state is the equilibrium."""
    chain.build(mbs, n=50, stiffness=100.0, damping=0.1, force=0.0, controllers=[dict(sensor=49, kp=kp, kd=0.5)])


def _chain_reference(kp):
    """The lowest three modes (Im > 0) of the hand-assembled chain with the PD's gains on the last mass."""
    M, D, K = chain_matrices([1.0] * 50, [100.0] * 50, [0.1] * 50)
    K[49, 49] += kp
    D[49, 49] += 0.5
    values = upper_half(companion_eigenvalues(M, D, K))
    return values[np.argsort(np.abs(values))[:3]]


def test_modal_analysis_passes_its_solve_options(mbs):
    _chain(mbs)
    result = exumodal.modal_analysis(mbs, 3, sparse=True, solve_options=dict(solver="arnoldi", threads=1))
    assert result.solver == "arnoldi" and result.band is not None
    assert_allclose(result.eigenvalues, _chain_reference(20.0), rtol=1e-10)


def _blas_threads_seen():
    return {library["internal_api"]: library["num_threads"] for library in threadpoolctl.threadpool_info() if library["user_api"] == "blas"}


def test_solve_modes_holds_blas_to_its_threads_and_then_lets_go(monkeypatch):
    """threads=1 holds every BLAS library to one thread during the solve (each call: the second finds the
    libraries cached), and they are as they were afterwards; threads=None leaves them alone."""
    import exumodal.eigen as eigen

    seen, solve = [], eigen._solve
    monkeypatch.setattr(eigen, "_solve", lambda *args: (seen.append(_blas_threads_seen()), solve(*args))[1])
    lin = exumodal.LinearizedSystem(M=[[1.0]], D=[[12.0]], K=[[144.0]])
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads_seen()
        assert before and set(before.values()) == {2}
        exumodal.solve_modes(lin)
        exumodal.solve_modes(lin, threads=1)
        exumodal.solve_modes(lin, threads=None)
        assert _blas_threads_seen() == before
    assert seen == [{api: 1 for api in before}] * 2 + [before]


def test_a_sweep_passes_its_options_to_every_point():
    """linearize_options and solve_options reach each point: sparse matrices, Arnoldi, the static solver's settings."""
    settings = exu.SimulationSettings()
    settings.staticSolver.loadStepDuration = 2.5
    gains = [10.0, 40.0]
    result = exumodal.sweep(
        _chain,
        {"kp": gains},
        n_modes=3,
        at="static",
        linearize_options=dict(sparse=True, static_settings=settings),
        solve_options=dict(solver="arnoldi"),
        executor=exumodal.SerialExecutor(),
    )
    assert not result.failures
    for kp, modes in zip(gains, result.results):
        assert modes.solver == "arnoldi" and modes.band is not None
        assert modes.operating_point.origin == "static" and modes.operating_point.time == 2.5  # loadStepStart 0 + 2.5
        assert_allclose(modes.eigenvalues, _chain_reference(kp), rtol=1e-10)


def _never_built(mbs, kp=1.0):
    raise AssertionError("the sweep ran a point before checking its options")


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(linearize_options=dict(at="static")), exumodal.ParameterError, r"linearize_options\['at'\]: pass at= to sweep itself"),
        (dict(linearize_options=dict(spares=True)), exumodal.ParameterError, "linearize takes no 'spares' here; it takes independent, static_settings, sparse"),
        (dict(linearize_options=dict(sparse="yes")), exumodal.InputTypeError, r"linearize_options\['sparse'\] must be True, False or None"),
        (dict(linearize_options=[("sparse", True)]), exumodal.InputTypeError, "linearize_options must be a dict"),
        (dict(solve_options=dict(n_modes=3)), exumodal.ParameterError, "solve_modes takes no 'n_modes' here; it takes sigma, which, solver"),
        (dict(solve_options=dict(solver="lapack")), exumodal.ParameterError, r"sweep: solve_options: solver must be one of \('auto'"),
        (dict(solve_options=dict(which="nearest")), exumodal.ParameterError, "sweep: solve_options: which='nearest' needs a shift sigma"),
        (dict(solve_options=dict(factorization="mumps")), exumodal.ParameterError, "sweep: solve_options: factorization must be one of"),
    ],
    ids=["at", "misspelt", "sparse-type", "not-a-dict", "n-modes", "solver", "nearest-without-sigma", "factorization"],
)
def test_sweep_options_are_checked_before_any_point(kwargs, error, match):
    with pytest.raises(error, match=match):
        exumodal.sweep(_never_built, {"kp": [1.0, 2.0]}, executor=exumodal.SerialExecutor(), **kwargs)


# --- the architecture's rules ----------------------------------------------------------------------------------------


def _imports(path):
    """(module imported, names) of every import statement of a source file, relative ones resolved to exumodal's."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    if path.name != "__init__.py":
        package = package.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, ()) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            found.append((module, tuple(alias.name for alias in node.names)))
    return found


LINEARIZE = sorted((PACKAGE / "linearize").glob("*.py"))


@pytest.mark.parametrize("path", LINEARIZE, ids=[path.name for path in LINEARIZE])
def test_exudyn_is_called_in_linearize_only_through_its_adapter(path):
    """Only model.py imports exudyn (rotations.py the rotation formulas of exudyn.rigidBodyUtilities, which call no
    system), and no other module calls an Exudyn system (``mbs.X``, ``.systemData``) or Exudyn itself (``exu.X``)."""
    exudyn = [module for module, _ in _imports(path) if module.split(".")[0] == "exudyn"]
    if path.name == "model.py":
        return
    assert exudyn == (["exudyn.rigidBodyUtilities"] if path.name == "rotations.py" else []), f"{path.name} imports {exudyn}"
    calls = [
        f"line {node.lineno}: {ast.unparse(node)}"
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Attribute) and (node.attr == "systemData" or (isinstance(node.value, ast.Name) and node.value.id in ("mbs", "exu")))
    ]
    assert calls == [], f"{path.name} calls Exudyn outside the adapter: {calls}"


OUTSIDE = sorted(path for path in PACKAGE.rglob("*.py") if "linearize" not in path.relative_to(PACKAGE).parts)


@pytest.mark.parametrize("path", OUTSIDE, ids=[str(path.relative_to(PACKAGE)) for path in OUTSIDE])
def test_no_module_outside_linearize_imports_its_internals(path):
    internal = [module for module, _ in _imports(path) if module.startswith("exumodal.linearize.")]
    assert internal == [], f"{path.relative_to(ROOT)} imports {internal}: import from exumodal.linearize"


def test_ruff_finds_nothing():
    """pyflakes and the line length of pyproject.toml on the package, models, examples, tests and benchmarks."""
    if shutil.which("ruff") is None and importlib.util.find_spec("ruff") is None:
        pytest.fail("ruff is part of the test extra (pip install '.[test]')")
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "exumodal", "models", "examples", "tests", "benchmarks"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.parametrize("module, name", [("exumodal.linearize", "linearize"), ("exumodal.eigen", "solve_modes"), ("exumodal.sweep", "sweep")])
def test_docstring_examples_run(module, name):
    function = getattr(importlib.import_module(module), name)
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    tests = finder.find(function, name, globs={})
    assert tests and tests[0].examples, f"{module}.{name} has no >>> examples"
    for test in tests:
        runner.run(test)
    assert runner.failures == 0, f"{runner.failures} of {runner.tries} examples of {module}.{name} failed (see the output above)"

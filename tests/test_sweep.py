"""Parameter sweeps (exumodal.sweep) against closed forms and independent computations.

- the reference's 1-DOF system (Bratland and Rolvag, Eq. 24): m x'' + (c + Kd) x' + (k + Kp) x = ..., so
  lambda = (-(c + Kd) +- sqrt((c + Kd)^2 - 4 m (k + Kp))) / 2m at every point of a root locus, and the loop is
  unstable exactly where k + Kp < 0 or c + Kd < 0;
- the flexible arm's tip-sensed loop (models/flexible_arm.py), whose boundary is checked against a direct
  bisection on ``is_stable`` of exumodal.modal_analysis (scipy.optimize.bisect);
- two oscillators whose frequencies cross (tests/data/two_oscillators.py).
"""

import concurrent.futures
import functools
import multiprocessing
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
import scipy.optimize
from numpy.testing import assert_allclose, assert_array_equal

import exumodal
from exumodal.models import flexible_arm, one_dof

DATA = Path(__file__).resolve().parent / "data"
TWO_OSCILLATORS = DATA / "two_oscillators.py"
#: the reference's scenario VI without its force (so that the initial state is the equilibrium)
ONE_DOF = dict(m=1.0, k=100.0, c=7.2, kp=44.0, kd=4.8, force=0.0)
#: the tip-sensed arm of test_flexible_arm.py, coarser (8 elements) for speed: the sweep and the direct bisection use the same model
TIP_LOOP = dict(n_elements=8, hub_inertia=0.02, kd=0.1, bending_damping=0.02, sensor="tip")


def one_dof_roots(m, k, c, kp, kd, **_):
    """Eq. 24's two roots, + and - branch of the principal square root."""
    damping, stiffness = np.asarray(c + kd, dtype=float), np.asarray(k + kp, dtype=float)
    root = np.sqrt(damping**2 - 4 * m * stiffness + 0j)
    return (-damping + root) / (2 * m), (-damping - root) / (2 * m)


@pytest.mark.parametrize(
    "axis, values",
    [("kp", np.linspace(0.0, 100.0, 51)), ("kd", np.linspace(0.0, 40.0, 41))],
    ids=["kp 0-100 (underdamped)", "kd 0-40 (through critical damping at 16.8)"],
)
def test_one_dof_root_locus_equals_the_closed_form(axis, values):
    """Every tracked eigenvalue equals a root of Eq. 24 at every point (1e-10 relative), and each track stays on
    one branch: the oscillatory mode is the + branch, behind critical damping the two real roots keep their tracks."""
    result = exumodal.sweep(one_dof, {**ONE_DOF, axis: values}, executor=exumodal.SerialExecutor())
    plus, minus = one_dof_roots(**{**ONE_DOF, axis: values})
    assert_allclose(result.eigenvalues[:, 0], plus, rtol=1e-10)
    split = np.flatnonzero(np.isnan(result.eigenvalues).any(axis=1) == False)  # noqa: E712 (points with two modes)
    if axis == "kd":
        assert result.eigenvalues.shape == (41, 2) and split.tolist() == list(range(17, 41))
        assert_allclose(result.eigenvalues[split, 1], minus[split], rtol=1e-10)
    else:
        assert result.eigenvalues.shape == (51, 1)
    assert result.boundaries == () and all(result.is_stable)
    assert [point[axis] for point in result.points] == values.tolist()


def test_stability_map_boundaries_are_the_closed_form():
    """Negative gains: unstable where k + Kp < 0 (a real root crosses 0) or c + Kd < 0 (a pair crosses the imaginary
    axis); the bisected boundaries are Kp = -k = -100 along kp and Kd = -c = -7.2 along kd (to the 1e-6 tolerance)."""
    kp, kd = np.linspace(-150.0, 50.0, 9), np.linspace(-15.0, 5.0, 5)
    result = exumodal.sweep(one_dof, {**ONE_DOF, "kp": kp, "kd": kd}, executor=exumodal.SerialExecutor())
    assert result.shape == (9, 5) and list(result.axes) == ["kp", "kd"]
    # kp = -100 is a point: k + kp = 0, a rigid mode, which counts as stable
    expected_stable = (ONE_DOF["k"] + kp[:, None] >= 0) & (ONE_DOF["c"] + kd[None, :] >= 0)
    assert_array_equal(np.array(result.is_stable).reshape(result.shape), expected_stable)
    along_kp = [b for b in result.boundaries if b.axis == "kp"]
    along_kd = [b for b in result.boundaries if b.axis == "kd"]
    # the lines along kp change stability where kd > -7.2 (3 of 5), those along kd where kp >= -100 (7 of 9)
    assert len(along_kp) == 3 and len(along_kd) == 7
    for boundary in along_kp:
        assert boundary.refined
        assert_allclose(boundary.value, -ONE_DOF["k"], rtol=1e-6)
        assert boundary.unstable["kp"] < boundary.value < boundary.stable["kp"]
        (value,) = boundary.eigenvalues
        assert value.imag == 0 and value.real > 0  # static divergence: a real root through 0
    for boundary in along_kd:
        assert_allclose(boundary.value, -ONE_DOF["c"], rtol=1e-6)
        (value,) = boundary.eigenvalues
        assert value.real > 0
        if boundary.stable["kp"] > -ONE_DOF["k"]:
            assert value.imag > 0 and len(boundary.modes) == 1 and boundary.modes[0] >= 0  # flutter: a pair through the imaginary axis
        else:  # k + kp = 0: the roots 0 and -(c + kd), the second through 0
            assert value.imag == 0


def test_stability_map_data_per_point():
    """max Re lambda per point equals the closed form's (1e-10), on the grid's shape."""
    kp, kd = np.linspace(-150.0, 50.0, 5), np.linspace(-15.0, 5.0, 3)
    result = exumodal.sweep(one_dof, {**ONE_DOF, "kp": kp, "kd": kd}, executor=exumodal.SerialExecutor(), boundary_tolerance=None)
    plus, minus = one_dof_roots(**{**ONE_DOF, "kp": kp[:, None], "kd": kd[None, :]})
    assert_allclose(result.max_real_parts.reshape(result.shape), np.maximum(plus.real, minus.real), rtol=1e-10, atol=1e-12)
    assert all(not boundary.refined for boundary in result.boundaries)


def test_tip_sensed_arm_boundary_against_a_direct_bisection():
    """The tip-sensed arm turns unstable near kp = 22.5 N: the sweep's boundary equals scipy's bisection on
    modal_analysis(...).is_stable to 1e-4 (relative), and names the mode that goes unstable."""

    def stable(kp):
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        flexible_arm.build(mbs, **TIP_LOOP, kp=kp)
        return 1.0 if exumodal.modal_analysis(mbs).is_stable else -1.0

    direct = scipy.optimize.bisect(stable, 10.0, 25.0, xtol=1e-6)
    result = exumodal.sweep(flexible_arm, {**TIP_LOOP, "kp": [10.0, 17.5, 25.0]}, boundary_tolerance=1e-6)
    (boundary,) = result.boundaries
    assert boundary.axis == "kp" and boundary.refined
    assert_allclose(boundary.value, direct, rtol=1e-4)
    assert 20.0 < boundary.value < 25.0
    # one tracked mode goes unstable: oscillatory and stable at kp = 10, unstable at kp = 25; at the boundary it has
    # just crossed the imaginary axis
    (mode,) = boundary.modes
    (value,) = boundary.eigenvalues
    assert result.kinds[0, mode] == "oscillatory" and result.kinds[-1, mode] == "unstable"
    assert 0 < value.real < 1e-4 * abs(value)


def test_non_collocated_boundary_against_the_companion_matrix():
    """examples/two_mass_noncollocated.py (the README's Dask example; here on the default pool) turns unstable as kd rises: the boundary equals the
    root of max Re lambda of the hand-assembled matrices' companion matrix (numpy eigvals, scipy brentq), 1e-6."""
    from helpers import chain_matrices, companion_eigenvalues

    def growth(kd):
        M, D, K = chain_matrices([1.0, 0.5], [100.0, 50.0], [0.4, 0.4])
        K[1, 0] += 40.0
        D[1, 0] += kd
        return np.max(companion_eigenvalues(M, D, K).real)

    model = Path(__file__).resolve().parents[1] / "examples" / "two_mass_noncollocated.py"
    result = exumodal.sweep(model, {"kd": np.linspace(0.0, 2.0, 21)}, at="static")
    (boundary,) = result.boundaries
    assert_allclose(boundary.value, scipy.optimize.brentq(growth, 0.5, 2.0, xtol=1e-12), rtol=1e-6)


def _square(x):
    return x * x


@pytest.mark.parametrize("executor", ["serial", "fork", "forkserver", "default", "dask"])
def test_results_are_identical_whatever_the_executor(executor, request):
    """The same sweep on one core, on process pools of either start method and on a Dask LocalCluster: the same
    eigenvalues and tracks (bit for bit), points and stability."""
    grid = {"k2": np.linspace(50.0, 150.0, 9), "coupling": [0.0, 2.0], "damping": 0.1}
    reference = exumodal.sweep(TWO_OSCILLATORS, grid, executor=exumodal.SerialExecutor())
    if executor == "serial":
        pool = exumodal.SerialExecutor()
    elif executor == "dask":
        pool = request.getfixturevalue("dask_executor")
    elif executor == "default":
        pool = None
    else:
        pool = concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context(executor))
    result = exumodal.sweep(TWO_OSCILLATORS, grid, executor=pool)
    assert_array_equal(result.eigenvalues, reference.eigenvalues)
    assert_array_equal(result.order, reference.order)
    assert result.points == reference.points and result.is_stable == reference.is_stable
    if isinstance(pool, concurrent.futures.ProcessPoolExecutor):
        assert pool.submit(_square, 3).result() == 9  # a given executor is left running
        pool.shutdown()


def test_crossing_modes_keep_their_identity_in_a_sweep():
    """Two uncoupled oscillators (Exudyn), k2 from 50 to 150 through k1 = 100: one track is sqrt(k1) throughout,
    the other sqrt(k2) (1e-12), although their frequency order changes."""
    k2 = np.linspace(50.0, 150.0, 21)
    result = exumodal.sweep(TWO_OSCILLATORS, {"k2": k2}, executor=exumodal.SerialExecutor())
    assert result.eigenvalues.shape == (21, 2)
    mass_1 = int(np.argmin(np.abs(result.eigenvalues[0] - 10j)))
    assert_allclose(result.eigenvalues[:, mass_1], 10j, rtol=1e-12)
    assert_allclose(result.eigenvalues[:, 1 - mass_1], 1j * np.sqrt(k2), rtol=1e-12)


def test_veering_modes_follow_their_branches_in_a_sweep():
    """Coupling 1 N/m, k2 through k1 in steps of 0.25: the tracks are the lower and upper branch of the coupled pair."""
    k2 = np.linspace(95.0, 105.0, 41)
    result = exumodal.sweep(TWO_OSCILLATORS, {"k2": k2, "coupling": 1.0}, executor=exumodal.SerialExecutor())
    mean, half = (100.0 + k2) / 2 + 1.0, np.hypot((k2 - 100.0) / 2, 1.0)
    assert_allclose(result.eigenvalues[:, 0], 1j * np.sqrt(mean - half), rtol=1e-12)
    assert_allclose(result.eigenvalues[:, 1], 1j * np.sqrt(mean + half), rtol=1e-12)


@pytest.mark.parametrize("executor", ["serial", "default"])
def test_a_failing_point_is_reported_and_the_others_kept(executor):
    """k2 = 75 raises in the builder: its failure names the point and the error; the other points are solved, and
    the tracks continue across the gap."""
    k2 = [50.0, 75.0, 100.0, 125.0]
    with pytest.warns(exumodal.FailedPointsWarning, match=r"sweep: 1 of 4 points failed .*; the first, point 1 \(k2=75, k1=90, fail_at=75\)"):
        result = exumodal.sweep(
            TWO_OSCILLATORS, {"k2": k2, "k1": 90.0, "fail_at": 75.0}, executor=exumodal.SerialExecutor() if executor == "serial" else None
        )
    (failure,) = result.failures
    assert failure.index == 1 and failure.point == {"k2": 75.0, "k1": 90.0, "fail_at": 75.0}
    assert "ModelError" in failure.error and "no model for k2 = 75.0" in failure.error and "two_oscillators.py, line" in failure.error
    assert "k2=75" in str(failure)
    assert result.results[1] is None and result.is_stable[1] is None and np.all(np.isnan(result.eigenvalues[1]))
    assert result.is_stable[0] is result.is_stable[2] is result.is_stable[3] is True
    mass_1 = int(np.argmin(np.abs(result.eigenvalues[0] - np.sqrt(90.0) * 1j)))
    assert_allclose(result.eigenvalues[[0, 2, 3], mass_1], np.sqrt(90.0) * 1j, rtol=1e-12)
    assert_allclose(result.eigenvalues[[0, 2, 3], 1 - mass_1], 1j * np.sqrt([50.0, 100.0, 125.0]), rtol=1e-12)


def test_a_failing_bisection_point_stops_its_boundary(tmp_path):
    """A point inside a bracket fails: reported (index None), the boundary kept as far as it was narrowed."""
    script = tmp_path / "fragile.py"
    script.write_text(
        "from exumodal.models import one_dof\n"
        "def build(mbs, *, kp):\n"
        "    if -110.0 < kp < -90.0:\n"
        "        raise RuntimeError('no model near kp = -100')\n"
        "    return one_dof.build(mbs, k=100.0, c=1.0, kp=kp, force=0.0)\n"
    )
    with pytest.warns(exumodal.FailedPointsWarning, match=r"sweep: 1 bisection point\(s\) failed"):
        result = exumodal.sweep(script, {"kp": [-200.0, 0.0]}, executor=exumodal.SerialExecutor())
    (boundary,) = result.boundaries
    assert not boundary.refined
    assert boundary.unstable["kp"] <= -110.0 and boundary.stable["kp"] >= -90.0
    assert result.failures and all(failure.index is None and "no model near" in failure.error for failure in result.failures)


def test_a_path_of_points_interpolates_its_boundary():
    """A list of points (kp and kd change together): the boundary is bisected along the straight line between them,
    where k + kp = 0 (kd stays above -c)."""
    points = [dict(ONE_DOF, kp=0.0, kd=0.0), dict(ONE_DOF, kp=-200.0, kd=-2.0)]
    result = exumodal.sweep(one_dof, points, executor=exumodal.SerialExecutor())
    (boundary,) = result.boundaries
    assert boundary.axis is None and boundary.value is None and boundary.refined
    assert_allclose(boundary.stable["kp"], -100.0, rtol=1e-6)
    assert_allclose(boundary.stable["kd"], -1.0, rtol=1e-6)  # the same fraction of the way
    assert result.axes == {} and result.shape == (2,)


@pytest.mark.parametrize(
    "model",
    [one_dof, one_dof.build, functools.partial(one_dof.build, m=1.0), str(Path(one_dof.__file__))],
    ids=["module", "function", "partial", "script"],
)
def test_every_kind_of_model_gives_the_same_modes(model):
    result = exumodal.sweep(model, {**ONE_DOF, "kp": [0.0, 44.0]}, executor=None)
    assert_allclose(result.eigenvalues[:, 0], one_dof_roots(**{**ONE_DOF, "kp": np.array([0.0, 44.0])})[0], rtol=1e-10)


def test_warnings_of_the_points_are_said_once():
    """The 1-DOF under its force, linearized at its initial state, is not at an equilibrium: one warning for all points."""
    with pytest.warns(exumodal.NonEquilibriumWarning, match=r"sweep: at 3 of 3 points \(kp=0; kp=10; kp=20\): linearize: the operating point is not"):
        exumodal.sweep(one_dof, {**ONE_DOF, "force": 10.0, "kp": [0.0, 10.0, 20.0]}, executor=exumodal.SerialExecutor())


@pytest.mark.parametrize("executor", ["serial", "default"])
def test_a_deprecation_every_point_meets_is_counted_at_every_point(tmp_path, executor):
    """Exudyn says a deprecated parameter once per process: in a pool each worker's first point alone saw it, and the
    sweep said "at 2 of 6 points" where all 6 use it (issue 22). Each point now sees its own uses."""
    script = tmp_path / "old_mass.py"
    script.write_text(
        "from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D\n"
        "def build(mbs, *, k):\n"
        "    node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))\n"
        "    mass = mbs.AddObject(ObjectMass1D(physicsMass=1.0, nodeNumber=node))\n"
        "    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))\n"
        "    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))], stiffness=k))\n"
        "    mbs.Assemble()\n"
    )
    stiffness = [100.0, 121.0, 144.0, 169.0, 196.0, 225.0]
    with pytest.warns(DeprecationWarning, match=r"sweep: at 6 of 6 points .*physicsMass is deprecated"):
        result = exumodal.sweep(script, {"k": stiffness}, executor=exumodal.SerialExecutor() if executor == "serial" else None)
    assert_allclose(result.eigenvalues[:, 0], 1j * np.sqrt(stiffness), rtol=1e-12)  # omega = sqrt(k / m), m = 1


def test_fixed_and_integer_parameters():
    """An integer axis is bisected over integers: the chain's number of masses is not, but the points say so."""
    result = exumodal.sweep(one_dof, {"kp": range(-120, 0, 30), "c": 1.0, "force": 0.0}, executor=exumodal.SerialExecutor())
    (boundary,) = result.boundaries
    assert boundary.refined and boundary.unstable["kp"] == -101 and boundary.stable["kp"] == -100
    assert all(isinstance(point["kp"], int) for point in result.points)


@pytest.mark.parametrize(
    "model, parameters, kwargs, error, match",
    [
        (one_dof, {"gain": [1.0]}, {}, exumodal.ParameterError, "the builder has no parameter 'gain'; it takes m, k, c, kp, kd"),
        (one_dof, {"kp": []}, {}, exumodal.ParameterError, r"parameters\['kp'\] has no values"),
        (one_dof, [], {}, exumodal.ParameterError, "empty list of points"),
        (one_dof, [{"kp": 1.0}, 3], {}, exumodal.InputTypeError, r"parameters\[1\] must be a dict"),
        (one_dof, "kp=1", {}, exumodal.InputTypeError, "parameters must be a dict"),
        (42, {"kp": [1.0]}, {}, exumodal.InputTypeError, "model must be a model script"),
        ("no_such_model.py", {"kp": [1.0]}, {}, exumodal.ModelError, "does not exist"),
        (one_dof, {"kp": [1.0]}, {"executor": "pool"}, exumodal.InputTypeError, "executor must be a concurrent.futures.Executor"),
        (one_dof, {"kp": [1.0]}, {"boundary_tolerance": 0.0}, exumodal.ParameterError, "boundary_tolerance must be > 0"),
        (one_dof, {"kp": [1.0]}, {"progress": "yes"}, exumodal.InputTypeError, "progress must be True, False or None"),
    ],
    ids=["unknown name", "empty axis", "no points", "not a dict", "a string", "not a model", "missing script", "executor", "tolerance", "progress"],
)
def test_bad_input_is_refused_before_any_work(model, parameters, kwargs, error, match):
    with pytest.raises(error, match=match):
        exumodal.sweep(model, parameters, **kwargs)


def test_a_lambda_cannot_go_to_a_process_pool_but_runs_serially():
    builder = lambda mbs, kp: one_dof.build(mbs, kp=kp, force=0.0)  # noqa: E731
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        with pytest.raises(exumodal.InputTypeError, match=r"cannot be sent to the worker processes .*SerialExecutor\(\)"):
            exumodal.sweep(builder, {"kp": [1.0, 2.0]}, executor=pool)
    result = exumodal.sweep(builder, {"kp": [1.0, 2.0]}, executor=exumodal.SerialExecutor())
    assert_allclose(result.damped_frequencies[:, 0], np.sqrt([101.0, 102.0]), rtol=1e-12)


def test_a_path_whose_points_name_other_parameters():
    """Points that set different parameters (kp, then kd): the change of stability is reported, not bisected."""
    points = [dict(ONE_DOF, kp=0.0), {key: value for key, value in ONE_DOF.items() if key != "kp"} | {"kd": -20.0}]
    result = exumodal.sweep(one_dof, points, executor=exumodal.SerialExecutor())
    (boundary,) = result.boundaries
    assert not boundary.refined and boundary.unstable == points[1] and boundary.stable == points[0]

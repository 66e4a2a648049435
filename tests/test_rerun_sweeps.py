"""A sweep in Rerun (exumodal.rerun.log_sweep), read back with Rerun's own reader: what is drawn is the sweep's data."""

import numpy as np
import pytest
from helpers import blueprint_views, rrd_verifies, timeline_components as components
from numpy.testing import assert_allclose

import exumodal
from exumodal.models import one_dof
from exumodal.rerun import log_sweep

ONE_DOF = dict(m=1.0, k=100.0, c=7.2, kp=44.0, kd=4.8, force=0.0)


@pytest.fixture(scope="module")
def kd_sweep():
    return exumodal.sweep(one_dof, {**ONE_DOF, "kd": np.linspace(0.0, 40.0, 21)}, executor=exumodal.SerialExecutor())


def test_one_parameter_sweep_root_locus_and_campbell(kd_sweep, tmp_path):
    """The poles on the kd timeline are each point's eigenvalues and conjugates; the Campbell series are f_n and zeta
    of the tracked modes, over kd itself (the timeline's values are kd = 0, 2, ..., 40; before issue 22 the point's
    index, which the plots' x axis showed as #0 ... #20); the default blueprint has the root locus, both Campbell
    views and the point's table."""
    path = tmp_path / "kd.rrd"
    log_sweep(kd_sweep, path)
    assert rrd_verifies(path)
    poles = components(path, "/sweep/root_locus/poles", "Points2D:positions", "kd")
    assert sorted(poles) == list(range(0, 41, 2))
    for kd, positions in poles.items():
        i = kd // 2
        values = kd_sweep.eigenvalues[i][np.isfinite(kd_sweep.eigenvalues[i])]
        # drawn at (Re, -Im): +Im up in Rerun's y-down 2-D space; each eigenvalue and its conjugate
        assert_allclose(np.array(positions), np.vstack([np.column_stack([values.real, -values.imag]), np.column_stack([values.real, values.imag])]), rtol=1e-6)
    for group, expected in (("frequency", kd_sweep.natural_frequencies_hz), ("damping", kd_sweep.damping_ratios)):
        rows = components(path, f"/sweep/campbell/{group}", "Scalars:scalars", "kd")
        assert_allclose(np.array([rows[kd] for kd in range(0, 41, 2)], dtype=float), expected, rtol=1e-12)
    views = blueprint_views(path)
    kinds = [kind for kind, _, _ in views]
    assert kinds.count("2D") == 1 and kinds.count("TimeSeries") == 2 and kinds.count("TextDocument") == 2
    texts = {i: text for i, (text,) in components(path, "/sweep/point", "TextDocument:text", "kd").items()}
    assert "kd = 16" in texts[16] and "overdamped" not in texts[16] and texts[20].count("overdamped") == 2


@pytest.mark.parametrize(
    "values, timeline, positions",
    [
        (np.linspace(0.0, 1.5, 7), "kd x 100", [0, 25, 50, 75, 100, 125, 150]),
        ([-3.0, 0.0, 12.0], "kd", [-3, 0, 12]),
        (np.linspace(0.0, 1.0, 4), "kd x 1000 (rounded)", [0, 333, 667, 1000]),
    ],
    ids=["quarters", "whole", "thirds"],
)
def test_the_sweeps_timeline_is_its_parameter(tmp_path, values, timeline, positions):
    """A sequence timeline holds whole numbers: kd in steps of 0.25 is on "kd x 100"; thirds have no power of ten
    and are rounded to 1/100 of their spacing, which the name says."""
    result = exumodal.sweep(one_dof, {**ONE_DOF, "kd": values}, executor=exumodal.SerialExecutor())
    path = tmp_path / "kd.rrd"
    log_sweep(result, path)
    rows = components(path, "/sweep/campbell/damping", "Scalars:scalars", timeline)
    assert sorted(rows) == positions
    assert_allclose([rows[p][0] for p in positions], result.damping_ratios[:, 0], rtol=1e-12)


def test_two_parameter_sweep_stability_map(tmp_path):
    """A 2-D grid: an image of the grid's shape, stable cells blue (where k + kp >= 0 and c + kd >= 0), a stability map
    view instead of the Campbell views, and the boundaries' table."""
    kp, kd = np.linspace(-150.0, 50.0, 5), np.linspace(-15.0, 5.0, 3)
    result = exumodal.sweep(one_dof, {**ONE_DOF, "kp": kp, "kd": kd}, executor=exumodal.SerialExecutor(), boundary_tolerance=1e-3)
    path = tmp_path / "map.rrd"
    log_sweep(result, path, entity="gains")
    ((image,),) = components(path, "/gains/stability_map/max_real_part", "Image:buffer", "point").values()
    ((format_,),) = components(path, "/gains/stability_map/max_real_part", "Image:format", "point").values()
    assert (format_["height"], format_["width"]) == (3, 5)
    pixels = np.array(image, dtype=np.uint8).reshape(3, 5, 3)[::-1]  # rows: kd upwards
    blue = pixels[:, :, 2] > pixels[:, :, 0]
    assert (blue.T == ((100.0 + kp[:, None] >= 0) & (7.2 + kd[None, :] >= 0))).all()
    kinds = [kind for kind, _, _ in blueprint_views(path)]
    assert kinds.count("2D") == 2 and "TimeSeries" not in kinds
    ((table,),) = components(path, "/gains/boundaries", "TextDocument:text", "point").values()
    assert table.count("| kp |") + table.count("| kd |") == len(result.boundaries) > 0


def test_log_sweep_refuses_other_objects(kd_sweep, tmp_path):
    with pytest.raises(exumodal.InputTypeError, match="result must be an exumodal.SweepResult"):
        log_sweep(kd_sweep.results[0], tmp_path / "x.rrd")
    with pytest.raises(exumodal.ParameterError, match="entity must be a Rerun entity path"):
        log_sweep(kd_sweep, tmp_path / "x.rrd", entity="a b")


def test_rerun_off_writes_nothing(kd_sweep, tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    with pytest.warns(exumodal.RerunDisabledWarning):
        log_sweep(kd_sweep, tmp_path / "off.rrd")
    assert not (tmp_path / "off.rrd").exists()


def test_modes_selects_what_is_drawn(kd_sweep, tmp_path):
    """modes=[2]: the Campbell series and the loci are tracked mode 2's only (its values, its name)."""
    path = tmp_path / "one.rrd"
    log_sweep(kd_sweep, path, modes=[2])
    (names,) = components(path, "/sweep/campbell/frequency", "SeriesLines:names", "kd").values()
    assert names == ["mode 2"]
    rows = components(path, "/sweep/campbell/frequency", "Scalars:scalars", "kd")
    assert_allclose(np.array([rows[kd] for kd in range(0, 41, 2)], dtype=float)[:, 0], kd_sweep.natural_frequencies_hz[:, 1], rtol=1e-12)
    poles = components(path, "/sweep/root_locus/poles", "Points2D:positions", "kd")
    assert sorted(poles) == list(range(18, 41, 2))  # mode 2 exists behind critical damping (kd = 16.8) only
    for bad, match in (([3], "mode numbers 1 ... 2"), ("2", "a sequence of mode numbers")):
        with pytest.raises((exumodal.ParameterError, exumodal.InputTypeError), match=match):
            log_sweep(kd_sweep, tmp_path / "bad.rrd", modes=bad)

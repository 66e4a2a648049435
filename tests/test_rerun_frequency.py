"""A frequency response and a loop's sensitivity in Rerun (exumodal.rerun.log_frequency_response, log_sensitivity), read
back with Rerun's own reader: what is drawn is the result's data, on a timeline that reads in Hz."""

from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
from helpers import blueprint_views, rrd_verifies, timeline_components
from numpy.testing import assert_allclose

import exumodal
from exumodal.rerun import log_frequency_response, log_sensitivity

ROOT = Path(__file__).resolve().parents[1]
HZ = np.linspace(0.01, 6.0, 600)  # steps of 0.01 Hz: the timeline is "frequency [Hz] x 100", 1 ... 600
TIMELINE = "frequency [Hz] x 100"


@pytest.fixture(scope="module")
def two_mass():
    mbs = exu.SystemContainer().AddSystem()
    model = exumodal.load_model(ROOT / "examples" / "two_mass_noncollocated.py").build(mbs)
    names = [f"node{mbs.GetMarker(marker)['nodeNumber']}/q0" for marker in model["markers"]]
    return mbs, model["controller"], names


def test_bode_views_are_the_response(two_mass, tmp_path):
    """20 log10 |value| and the unwrapped phase per pair on the frequency timeline; each pair's peaks marked at their
    frequencies, named with their modes; the peaks' table; two time-series views and the table in the blueprint."""
    mbs, controller, (m1, m2) = two_mass
    response = exumodal.frequency_response(mbs, [m2, controller], [m1], HZ, at="static")
    path = tmp_path / "frf.rrd"
    log_frequency_response(response, path)
    assert rrd_verifies(path)
    magnitude = timeline_components(path, "/frequency_response/magnitude_db", "Scalars:scalars", TIMELINE)
    assert sorted(magnitude) == list(range(1, 601))
    assert_allclose([magnitude[p] for p in range(1, 601)], 20 * np.log10(np.abs(response.values[:, 0, :])), rtol=1e-12)
    phase = np.array([timeline_components(path, "/frequency_response/phase_deg", "Scalars:scalars", TIMELINE)[p] for p in range(1, 601)])
    assert_allclose(np.exp(1j * np.radians(phase)), response.values[:, 0, :] / np.abs(response.values[:, 0, :]), atol=1e-12)
    assert np.all(np.abs(np.diff(phase, axis=0)) < 90)  # unwrapped: no jump of 360
    peaks = timeline_components(path, "/frequency_response/magnitude_db/peaks/0", "Scalars:scalars", TIMELINE)
    expected = [p for p in response.peaks if p.input == m2]
    assert sorted(peaks) == [round(p.frequency_hz * 100) for p in expected] and len(expected) == 2
    (names,) = timeline_components(path, "/frequency_response/magnitude_db/peaks/0", "SeriesPoints:names", TIMELINE).values()
    assert names == [f"peaks of {m1} <- {m2} (1.47 Hz: mode 1, 2.04 Hz: mode 2)"]
    (table,) = timeline_components(path, "/frequency_response/peaks", "TextDocument:text", TIMELINE).values()
    assert f"| {m1} <- {controller.name} | 1.47 |" in table[0]
    kinds = sorted(kind for kind, _, _ in blueprint_views(path))
    assert kinds == ["TextDocument", "TimeSeries", "TimeSeries"]


def test_sensitivity_views_are_the_loop(two_mass, tmp_path):
    """|S| and |T| in dB, the ISO 14839-3 limits (20 log10 of 3, 4, 5), the refined peak, arg L, the Nyquist curve at
    (Re L, -Im L) and the margins' text."""
    mbs, controller, _ = two_mass
    loop = exumodal.sensitivity(mbs, controller, HZ, at="static")
    path = tmp_path / "s.rrd"
    log_sensitivity(loop, path)
    assert rrd_verifies(path)
    entity = f"/sensitivity/{controller.name}"
    gains = timeline_components(path, f"{entity}/gain_db", "Scalars:scalars", TIMELINE)
    assert_allclose([gains[p] for p in range(1, 601)], 20 * np.log10(np.abs(np.column_stack([loop.S[:, 0, 0], loop.T[:, 0, 0]]))), rtol=1e-12)
    zones = timeline_components(path, f"{entity}/gain_db/zones", "Scalars:scalars", TIMELINE)
    assert_allclose(zones[1], [9.5424, 12.0412, 13.9794], rtol=1e-4)
    (peak,) = timeline_components(path, f"{entity}/gain_db/peak", "Scalars:scalars", TIMELINE).items()
    assert peak[0] == round(loop.max_frequency_hz * 100)
    assert_allclose(peak[1], [20 * np.log10(loop.max_abs)], rtol=1e-12)
    (curve,) = timeline_components(path, f"{entity}/nyquist/L", "LineStrips2D:strips", TIMELINE).values()
    assert_allclose(np.array(curve[0]), np.column_stack([loop.L[:, 0, 0].real, -loop.L[:, 0, 0].imag]), rtol=1e-6)
    (text,) = timeline_components(path, f"{entity}/margins", "TextDocument:text", TIMELINE).values()
    assert f"ISO 14839-3 zone {loop.zone}" in text[0] and f"phase margin {loop.phase_margin_deg:.6g} deg" in text[0]
    kinds = sorted(kind for kind, _, _ in blueprint_views(path))
    assert kinds == ["2D", "TextDocument", "TimeSeries", "TimeSeries"]


def test_a_log_grid_reads_in_rounded_hz(two_mass, tmp_path):
    """A logarithmic grid has no whole factor: at least 100 steps between its closest frequencies, "(rounded)".

    The closest are 0.1 Hz and 0.1 * 10^(2/49) Hz, 0.00986 Hz apart: 10^4 would
    give 98.6 steps, so the factor is 10^5.
    """
    mbs, controller, (m1, _) = two_mass
    hz = np.logspace(-1, 1, 50)
    log_frequency_response(exumodal.frequency_response(mbs, [controller], [m1], hz, at="static"), tmp_path / "log.rrd")
    (timeline,) = {kind.split("along ")[-1] for kind in (title for _, title, _ in blueprint_views(tmp_path / "log.rrd")) if "along" in kind}
    assert 100 / (0.1 * (10 ** (2 / 49) - 1)) > 10**4
    assert timeline == "frequency [Hz] x 100000 (rounded)"


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda path: log_frequency_response("response", path), exumodal.InputTypeError, "response must be an exumodal.FrequencyResponse, got str"),
        (lambda path: log_sensitivity(None, path), exumodal.InputTypeError, "loop must be an exumodal.LoopSensitivity, got NoneType"),
    ],
    ids=["response", "loop"],
)
def test_bad_input_names_the_item(call, error, message, tmp_path):
    with pytest.raises(error, match=message):
        call(tmp_path / "x.rrd")
    assert not (tmp_path / "x.rrd").exists()


def test_a_file_that_is_not_a_rerun_file_is_not_replaced(two_mass, tmp_path):
    mbs, controller, (m1, _) = two_mass
    victim = tmp_path / "notes.txt"
    victim.write_text("mine")
    with pytest.raises(exumodal.OutputPathError, match="exists and is not a Rerun file"):
        log_frequency_response(exumodal.frequency_response(mbs, [controller], [m1], HZ[:5], at="static"), victim)
    assert victim.read_text() == "mine"


@pytest.mark.parametrize(
    "values, label, factor",
    [
        (np.arange(100.0, 5000.0, 100.0), "f", 1),
        ([0.05, 2.5, 4000.0], "f x 100", 100),
        # the closest are 0.00182 Hz apart: 10^5 puts 182 steps between them; 1e-9 of 5e8 once passed the grid as whole
        (np.geomspace(0.1, 5000.0, 600), "f x 100000 (rounded)", 10**5),
    ],
    ids=["whole", "hundredths", "wide-log-grid"],
)
def test_scaled_timeline_says_its_factor(values, label, factor):
    from exumodal.rerun.streams import scaled_timeline

    name, positions, scale = scaled_timeline("f", values)
    assert (name, scale) == (label, factor)
    assert_allclose(positions / scale, values, rtol=0, atol=0.5 / scale)

"""The default blueprints in the real Rerun viewer (a virtual display, Mesa's software Vulkan driver): the 3-D views show the model.

Renders examples/screenshots/make_screenshots.py's files, the radar's satellite pass, an animated
bending mode of the flexible arm and the two-mass loop's sensitivity, and compares the pixels of
each view with its background: where the model or a curve is, they differ. Needs xvfb-run (``.ci/run`` installs it).
"""

import importlib.util
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import exumodal

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "screenshots" / "make_screenshots.py"


@pytest.fixture(scope="module")
def screenshots():
    if shutil.which("xvfb-run") is None:
        if os.environ.get("CI"):
            pytest.fail("xvfb-run is missing: .ci/run installs xvfb, xauth and mesa-vulkan-drivers")
        pytest.skip("xvfb-run is not installed (apt-get install xvfb xauth mesa-vulkan-drivers; CI installs them)")
    spec = importlib.util.spec_from_file_location("make_screenshots", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def pixels(png):
    from PIL import Image

    with Image.open(png) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def differing_from_background(region):
    """The share of a region's pixels that differ from its most common colour (the view's background) by more than 40 of 255."""
    colors, counts = np.unique(region.reshape(-1, 3), axis=0, return_counts=True)
    background = colors[np.argmax(counts)]
    return float(np.mean(np.abs(region - background).max(axis=2) > 40)), background


def test_radar_pass_in_the_viewer(screenshots, tmp_path):
    """The 3-D view (left 3/5 of the window below the tab bar): mast, dish and ground plane differ from the dark
    background on a good part of it (seen 16 %), bright dish and plane pixels among them (seen 14 %)."""
    with pytest.warns(exumodal.NonEquilibriumWarning):  # the modes along the tracking pass
        rrd = screenshots.radar_pass(tmp_path / "radar.rrd")
    image = pixels(screenshots.screenshot(rrd, tmp_path / "radar.png"))
    height, width, _ = image.shape
    view = image[int(0.1 * height) : int(0.95 * height), int(0.02 * width) : int(0.58 * width)]
    share, background = differing_from_background(view)
    assert background.max() < 60, f"the 3-D view's background should be dark, got {background}"
    assert share > 0.05
    assert np.mean(view.min(axis=2) > 150) > 0.02  # the white dish and the grey ground plane


def test_mode_animation_in_the_viewer(screenshots, tmp_path):
    """The mode's view (left 4/5): the blue deformed centre line over the grey ghost of the undeformed arm
    (seen 1.3 % of the view differing from the background, 19 000 blue and 22 000 grey pixels)."""
    image = pixels(screenshots.screenshot(screenshots.arm_modes(tmp_path / "modes.rrd"), tmp_path / "modes.png"))
    height, width, _ = image.shape
    view = image[int(0.08 * height) : int(0.95 * height), int(0.02 * width) : int(0.78 * width)]
    share, _ = differing_from_background(view)
    assert share > 0.002
    red, blue = view[..., 0], view[..., 2]
    assert np.sum((blue > 150) & (blue - red > 60)) > 500  # the animated beam, drawn in blue
    assert np.sum((np.abs(red - blue) < 12) & (red > 90) & (red < 200)) > 500  # the grey ghost


def test_sensitivity_view_in_the_viewer(screenshots, tmp_path):
    """The |S| and |T| plot (top left) spans its frequencies: the red |S| and the blue |T| curves rise and fall over
    much of the plot's height (seen 77 % and 93 % of its rows), not the flat pieces of a view zoomed to its cursor
    (the viewer's default before the x axis was set to the whole grid)."""
    image = pixels(screenshots.screenshot(screenshots.two_mass_sensitivity(tmp_path / "loop.rrd"), tmp_path / "loop.png"))
    height, width, _ = image.shape
    view = image[int(0.07 * height) : int(0.47 * height), int(0.02 * width) : int(0.58 * width)]
    red, green, blue = view[..., 0], view[..., 1], view[..., 2]
    s_curve = (red > 150) & (red - blue > 80) & (red - green > 80)
    t_curve = (blue > 150) & (blue - red > 60)
    assert np.mean(s_curve.any(axis=1)) > 0.3 and np.mean(t_curve.any(axis=1)) > 0.3
    assert np.mean(s_curve.any(axis=0)) > 0.9  # |S| across the whole width

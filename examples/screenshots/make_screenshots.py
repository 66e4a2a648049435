"""The README's screenshots: the radar's satellite pass, a mode shape of the flexible arm, the sweep of its
tip-sensed loop and the two-mass loop's sensitivity, as the Rerun viewer shows them.

Run from the clone: ``python examples/screenshots/make_screenshots.py`` writes ``radar_pass.rrd``,
``flexible_arm_modes.rrd``, ``flexible_arm_sweep.rrd``, ``two_mass_sensitivity.rrd`` and their PNGs beside this script. The viewer renders on a virtual
display with Mesa's software Vulkan driver: it needs ``xvfb-run`` (Debian packages xvfb, xauth,
mesa-vulkan-drivers; ``.ci/run`` installs them).
"""

import importlib.util
import subprocess
import sys
from pathlib import Path

import exudyn as exu
import numpy as np

import exumodal
from exumodal.models import flexible_arm

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent
#: the viewer's window [pixels]
WINDOW = (1600, 1000)


def screenshot(rrd, png, window=WINDOW):
    """Open ``rrd`` in the Rerun viewer (its default blueprint) on a virtual display and save what it shows to ``png``."""
    size = f"{window[0]}x{window[1]}"
    command = ["xvfb-run", "-a", "-s", f"-screen 0 {size}x24", sys.executable, "-m", "rerun", str(rrd), "--new", "--screenshot-to", str(png), "--window-size", size]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    if done.returncode != 0 or not Path(png).is_file():
        raise RuntimeError(f"the Rerun viewer did not write {png} (exit code {done.returncode}): {done.stderr.strip()[-2000:]}")
    return Path(png)


def example(name):
    """The example ``examples/<name>.py``, loaded as a module."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def radar_pass(rrd):
    """examples/radar.py's tracked satellite pass, with the satellite and the dish's line of sight."""
    example("radar").main(rrd=rrd)
    return Path(rrd)


def arm_modes(rrd, modes=(2,)):
    """The first bending mode (mode 2) of examples/flexible_arm.py's arm, animated."""
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    flexible_arm.build(mbs, **example("flexible_arm").PARAMETERS)
    result = exumodal.modal_analysis(mbs, n_modes=4)
    exumodal.log_modes(result, mbs, rrd, modes=list(modes), entity="flexible_arm")
    return Path(rrd)


def arm_sweep(rrd):
    """examples/flexible_arm_sweep.py: the tip-sensed loop's root locus and Campbell diagram over kp."""
    example("flexible_arm_sweep").main(rrd=rrd)
    return Path(rrd)


def two_mass_sensitivity(rrd):
    """examples/two_mass_noncollocated.py's loop, about its static equilibrium: |S|, |T|, Nyquist and its margins."""
    mbs = exu.SystemContainer().AddSystem()
    model = example("two_mass_noncollocated").build(mbs)
    loop = exumodal.sensitivity(mbs, model["controller"], np.linspace(0.05, 4.0, 400), at="static")
    exumodal.rerun.log_sensitivity(loop, rrd, entity="two_mass")
    return Path(rrd)


def main(folder=HERE):
    folder = Path(folder)
    makers = (("radar_pass", radar_pass), ("flexible_arm_modes", arm_modes), ("flexible_arm_sweep", arm_sweep), ("two_mass_sensitivity", two_mass_sensitivity))
    for name, make in makers:
        print(screenshot(make(folder / f"{name}.rrd"), folder / f"{name}.png"))


if __name__ == "__main__":
    main(*sys.argv[1:2])

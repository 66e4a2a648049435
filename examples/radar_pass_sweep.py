"""The radar's closed-loop modes along a satellite pass, tracked from pointing to pointing (a Campbell diagram).

This file is also a model script: ``build(mbs, *, t)`` is the radar of
models/radar.py at rest, pointing where the pass of examples/radar.py is at
time ``t`` [s] (a balanced dish: every pointing is a static equilibrium).
The sweep over t follows each mode along the pass, so the azimuth mode
keeps its number while its frequency drops as the dish rises (its inertia
about the vertical axis grows from m R^2 / 4 to m R^2 / 2).

``python examples/radar_pass_sweep.py`` prints the azimuth and elevation
modes along the pass and writes ``radar_pass_sweep.rrd`` (the Campbell
diagram over the pass, the root locus, each pointing's modes). The same
from the command line: ``exumodal sweep examples/radar_pass_sweep.py
--param t=0:90:31 --rrd radar_pass_sweep.rrd``.
"""

import math
import sys

import numpy as np

import exumodal
import exumodal.rerun
from exumodal.models import radar

#: the pass of examples/radar.py: a 500 km orbit (7.6 km/s) culminating at 80 deg elevation, 45 s after the start
PASS = radar.SatellitePass.from_orbit(altitude=500e3, speed=7.6e3, max_elevation=math.radians(80.0), culmination_time=45.0)
TIMES = np.linspace(0.0, 90.0, 31)


def build(mbs, *, t=45.0):
    """The radar pointing at the pass's satellite at time ``t`` [s], at rest."""
    return radar.build(mbs, azimuth_reference=float(PASS.azimuth(t)[0]), elevation_reference=float(PASS.elevation(t)[0]))


def servo_mode(result, coordinate):
    """The tracked mode whose shape lies most in a radar coordinate (``"azimuth"``, ``"elevation"``) at the first pointing."""
    modes = result.results[0]
    row = radar.COORDINATES[1:].index(coordinate)  # the default radar has no torsion coordinate
    share = np.abs(modes.shapes[row]) / np.linalg.norm(modes.shapes, axis=0)
    return int(np.flatnonzero(result.order[0] == int(np.argmax(share)))[0])


def main(rrd="radar_pass_sweep.rrd", times=TIMES):
    result = exumodal.sweep(__file__, {"t": times})
    exumodal.rerun.log_sweep(result, rrd, entity="radar_pass")
    azimuth, elevation = servo_mode(result, "azimuth"), servo_mode(result, "elevation")
    print(f"the radar's servo modes along the pass (tracked: azimuth is mode {azimuth + 1}, elevation mode {elevation + 1} throughout)")
    print(f"{'t [s]':>6}  {'elevation [deg]':>15}  {'azimuth mode [Hz]':>17}  {'elevation mode [Hz]':>19}")
    frequencies = result.natural_frequencies_hz
    for i, t in enumerate(times):
        print(f"{t:>6.1f}  {math.degrees(PASS.elevation(t)[0]):>15.2f}  {frequencies[i, azimuth]:>17.5f}  {frequencies[i, elevation]:>19.5f}")
    print(f"written to {rrd} (replay: rerun {rrd})")
    return dict(result=result, azimuth=azimuth, elevation=elevation)


if __name__ == "__main__":
    main(*sys.argv[1:2])

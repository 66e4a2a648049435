"""A satellite-tracking radar: closed-loop modes at a fixed pointing, then a tracked pass logged to Rerun.

The radar (models/radar.py) is a 4 m dish on an elevation-over-azimuth
mount atop a flexible 5 m mast, with a PD servo on each axis. Classical
modal analysis sees the mechanics only: two free joints (rigid-body modes at
0 Hz) on a mast swaying at about 3 Hz. With the servos the joints swing at
about 1 Hz, and the azimuth mode slows down as the dish rises, because the
dish's inertia about the vertical axis grows from m R^2 / 4 (at the horizon)
to m R^2 / 2 (at the zenith).

Replay the pass with ``rerun radar.rrd``: the radar in 3-D with the satellite
(a point at a fixed distance in its direction, from the pass's angles) and the
dish's line of sight (an arrow along Exudyn's boresight of the dish), the
tracking plots, and, on the ``mode_phase`` timeline, the modes along the pass.

``python examples/radar.py --mast-elements 100`` meshes the mast as a beam
(the rigid finite element method, 2 N + 2 joint angles): its second and
third bending modes (near 21, 26 and 66, 77 Hz) join the table, which then
lists the lowest ten modes, and the pass runs on the meshed mast.
"""

import argparse
import math
from time import perf_counter

import exudyn as exu
import numpy as np
import rerun as rr

import exumodal
import exumodal.rerun
from exumodal.models import radar

#: a 500 km orbit (7.6 km/s) culminating at 80 deg elevation, 45 s after the start
PASS = radar.SatellitePass.from_orbit(altitude=500e3, speed=7.6e3, max_elevation=math.radians(80.0), culmination_time=45.0)
#: the tracking run: the pass's 90 s around the culmination, with a step that resolves the 3 Hz mast
DURATION, STEP = 90.0, 5e-3
#: the satellite and the line of sight are drawn this far from the dish [m], 30 frames per second of the pass
SIGHT_DISTANCE, SIGHT_RATE = 4.0, 30.0


def log_line_of_sight(stream, mbs, handles, history, entity="radar"):
    """Add the satellite and the dish's line of sight to the run's 3-D scene (``<entity>/scene``)."""
    rows = np.arange(0, len(history), max(1, round(1.0 / (SIGHT_RATE * STEP))))
    centre, sight, satellite = [], [], []
    for row in rows:
        mbs.systemData.SetODE2Coordinates(history.coordinates[row], configuration=exu.ConfigurationType.Visualization)
        centre.append(mbs.GetMarkerOutput(handles.dish, exu.OutputVariableType.Position, configuration=exu.ConfigurationType.Visualization))
        sight.append(handles.boresight(mbs, exu.ConfigurationType.Visualization))
        azimuth, elevation = PASS.azimuth(history.time[row])[0], PASS.elevation(history.time[row])[0]
        satellite.append([-math.sin(azimuth) * math.cos(elevation), math.cos(azimuth) * math.cos(elevation), math.sin(elevation)])
    centre, sight, satellite = np.array(centre), np.array(sight), np.array(satellite)
    times = exumodal.rerun.time_column(history.time[rows])
    stream.log(f"{entity}/scene/satellite", rr.Points3D.from_fields(radii=0.25, colors=[(255, 210, 0)], labels=["satellite"]), static=True)
    stream.send_columns(f"{entity}/scene/satellite", indexes=[times], columns=rr.Points3D.columns(positions=centre + SIGHT_DISTANCE * satellite))
    stream.log(f"{entity}/scene/line_of_sight", rr.Arrows3D.from_fields(radii=0.05, colors=[(255, 120, 0)]), static=True)
    stream.send_columns(f"{entity}/scene/line_of_sight", indexes=[times], columns=rr.Arrows3D.columns(origins=centre, vectors=SIGHT_DISTANCE * sight))


def dominated_by(modes, label):
    """The index of the mode whose shape lies most in the coordinate ``label``."""
    share = np.abs(modes.shapes[list(modes.labels).index(label)]) / np.linalg.norm(modes.shapes, axis=0)
    return int(np.argmax(share))


def main(rrd="radar.rrd", mast_elements=None):
    # 1. the modes at a fixed pointing: the culmination's
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    radar.build(mbs, mast_elements=mast_elements, azimuth_reference=0.0, elevation_reference=PASS.max_elevation)
    n_modes = None if mast_elements is None else 10
    start = perf_counter()
    closed_loop = exumodal.modal_analysis(mbs, n_modes=n_modes)
    solved = perf_counter() - start
    mechanics_only = exumodal.modal_analysis(mbs, n_modes=n_modes, include_controllers=False)
    print(f"pointing at {math.degrees(PASS.max_elevation):.0f} deg elevation, closed loop (azimuth and elevation PD servos):")
    print(closed_loop.table())
    mast = "a lumped mast" if mast_elements is None else f"a mast of {mast_elements} elements"
    print(f"{mbs.systemData.ODE2Size()} coordinates ({mast}): linearized and solved in {solved:.2f} s")
    print("\nmechanics only (classical):")
    print(mechanics_only.table())

    # 2. tracking the pass, logged to Rerun, with the modes along the way
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    handles = radar.build(mbs, mast_elements=mast_elements, azimuth_reference=PASS.azimuth, elevation_reference=PASS.elevation)
    times = [0.0, DURATION / 4, DURATION / 2]
    stream = exumodal.rerun.open_file(rrd)  # None with RERUN=off
    try:
        history = exumodal.simulate(mbs, DURATION, STEP, recording=stream, entity="radar", modal_at=times)
        if stream is not None:
            log_line_of_sight(stream, mbs, handles, history)
    finally:
        if stream is not None:
            stream.disconnect()
    azimuth = history.coordinates[:, history.column(handles.label("azimuth"))]
    elevation = history.coordinates[:, history.column(handles.label("elevation"))]
    tracking_error = (
        float(np.max(np.abs(PASS.azimuth(history.time)[0] - azimuth))),
        float(np.max(np.abs(PASS.elevation(history.time)[0] - elevation))),
    )
    print(f"\ntracking the pass for {DURATION:g} s (written to {rrd}):")
    print(f"largest tracking error: azimuth {tracking_error[0]:.3g} rad, elevation {tracking_error[1]:.3g} rad")
    print(f"{'t [s]':>6}  {'elevation [deg]':>15}  {'azimuth mode [Hz]':>17}  {'elevation mode [Hz]':>19}")
    for time, modes in history.modes:
        row = int(np.argmin(np.abs(history.time - time)))
        f_azimuth, f_elevation = (modes.natural_frequencies_hz[dominated_by(modes, handles.label(name))] for name in ("azimuth", "elevation"))
        print(f"{time:>6.1f}  {math.degrees(elevation[row]):>15.2f}  {f_azimuth:>17.5f}  {f_elevation:>19.5f}")
    return dict(closed_loop=closed_loop, mechanics_only=mechanics_only, history=history, tracking_error=tracking_error)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rrd", nargs="?", default="radar.rrd", help="the Rerun file to write (default radar.rrd)")
    parser.add_argument("--mast-elements", type=int, default=None, help="mesh the mast into this many elements (default: lumped)")
    arguments = parser.parse_args()
    main(arguments.rrd, mast_elements=arguments.mast_elements)

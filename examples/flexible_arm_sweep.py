"""The flexible arm's tip-sensed loop as kp rises through its instability near 22.5 N: which mode goes unstable.

The PD torque on the hub is fed by the tip's transverse displacement
(models/flexible_arm.py, ``sensor='tip'``): a non-collocated,
non-minimum-phase loop (Cannon and Schmitz 1984). The sweep tracks the
closed-loop modes from kp = 0 to 40 N, bisects the change of stability and
names the mode that goes unstable: by its track, its frequency at the start
of the sweep, and the classical (mechanics-only) mode of the arm it is most
like there (the largest MAC of the shapes).

``python examples/flexible_arm_sweep.py`` prints the boundary and writes
``flexible_arm_sweep.rrd`` (root locus, Campbell diagram and the modes of each
point; replay: ``rerun flexible_arm_sweep.rrd``). The same from the command
line: ``exumodal sweep models/flexible_arm.py --param kp=0:40:41 --param sensor=tip
--param kd=0.1 --param bending_damping=0.02 --param hub_inertia=0.02 --n-modes 6``.
"""

import sys

import exudyn as exu
import numpy as np

import exumodal
import exumodal.rerun
from exumodal.models import flexible_arm

#: the tip-sensed loop of tests/test_flexible_arm.py: kd on the tip velocity, Kelvin-Voigt damping in the beam
LOOP = dict(hub_inertia=0.02, kd=0.1, bending_damping=0.02, sensor="tip")
GAINS = np.linspace(0.0, 40.0, 41)
#: the lowest modes, where the loop acts (the higher bending modes and the beam's damping poles at -EI/d stay put)
N_MODES = 6


def classical_modes():
    """The arm's mechanics-only modes (no controller): a free hub (rigid modes) and the bending modes."""
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    flexible_arm.build(mbs, **LOOP)
    return exumodal.modal_analysis(mbs, n_modes=N_MODES, include_controllers=False)


def main(rrd="flexible_arm_sweep.rrd", gains=GAINS):
    result = exumodal.sweep(flexible_arm, {**LOOP, "kp": gains}, n_modes=N_MODES)
    (boundary,) = result.boundaries
    (mode,) = boundary.modes
    # the root locus and Campbell diagram of the modes the gain moves (f_n changes by more than 5 %): the arm's swing
    # and first bending mode, which merge in frequency where the loop turns unstable
    frequencies = result.natural_frequencies_hz
    with np.errstate(invalid="ignore", divide="ignore"):
        moving = np.flatnonzero(np.nanmax(frequencies, axis=0) > 1.05 * np.nanmin(frequencies, axis=0)) + 1
    exumodal.rerun.log_sweep(result, rrd, entity="tip_loop", modes=moving.tolist())
    (onset,) = boundary.eigenvalues
    start = result.results[0]
    shape = start.shapes[:, result.order[0, mode]]
    classical = classical_modes()
    likeness = exumodal.mac(shape[:, None], classical.shapes)[0]
    closest = int(np.argmax(likeness))
    print(f"tip-sensed PD on the hub, kd = {LOOP['kd']} N s, kp from {gains[0]:g} to {gains[-1]:g} N ({len(gains)} points):")
    print(f"unstable beyond kp = {boundary.value:.6g} N (bisected to {result.boundary_tolerance:g}, relative)")
    print(
        f"the mode that goes unstable is tracked mode {mode + 1}: {result.natural_frequencies_hz[0, mode]:.4g} Hz at kp = 0, "
        f"like the classical mode {closest + 1} ({classical.kinds[closest]}, {classical.natural_frequencies_hz[closest]:.4g} Hz; "
        f"MAC {likeness[closest]:.3f}); it crosses the imaginary axis at f_d = {onset.imag / (2 * np.pi):.4g} Hz"
    )
    print(f"written to {rrd} (replay: rerun {rrd})")
    return dict(result=result, boundary=boundary, mode=mode, classical=classical, closest=closest, likeness=likeness)


if __name__ == "__main__":
    main(*sys.argv[1:2])

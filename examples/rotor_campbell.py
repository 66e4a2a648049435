"""The Campbell diagram of a rigid rotor on anisotropic bearings with an active magnetic bearing on one axis.

The rotor of ``models/rotor.py`` (exumodal.models.rotor) swept from rest to
1000 rad/s, each speed linearized about its steady state (``at="steady"``:
the spin held, the sag under gravity balanced) in spatial rotation
increments, where a rotor's modes are its inertial whirl: the tilt modes
split into a backward whirl falling and a forward whirl rising with the
speed (I_t w^2 -+ I_p Omega w - k_tilt = 0 for isotropic bearings), the
translational ones, on bearings stiffer along y and with the AMB on y, stay
linear orbits. A critical speed is where a forward whirl's frequency meets
the spin (synchronous, 1X, unbalance excitation); the translational modes'
linear orbits, half forward, meet it at their constant frequencies.

``python examples/rotor_campbell.py`` prints each speed's whirl frequencies
and log decrements and the critical speeds, and writes ``rotor_campbell.rrd``
(replay: ``rerun rotor_campbell.rrd``): the Campbell diagram with forward and
backward whirl named, the damping along the speed and each speed's modes.
"""

import sys
import warnings
from pathlib import Path

import numpy as np

import exumodal
import exumodal.rerun

MODEL = Path(__file__).resolve().parents[1] / "models" / "rotor.py"
SPEEDS = np.linspace(0.0, 1000.0, 21)


def critical_speeds(result):
    """Speeds [rad/s] where a forward whirl's damped frequency equals the spin (linear between the sweep's points)."""
    speeds, frequencies, whirl = np.array(result.axes["spin"]), result.damped_frequencies, result.whirl
    found = []
    for mode in range(frequencies.shape[1]):
        forward = np.array([sense == "forward" for sense in whirl[:, mode]])
        gap = frequencies[:, mode] - speeds
        for i in np.flatnonzero(forward[:-1] & forward[1:] & (np.sign(gap[:-1]) != np.sign(gap[1:]))):
            found.append(speeds[i] - gap[i] * (speeds[i + 1] - speeds[i]) / (gap[i + 1] - gap[i]))
    return sorted(found)


def main(rrd="rotor_campbell.rrd"):
    with warnings.catch_warnings():  # a steady spin is no equilibrium; in spatial increments a rotor's equations are constant
        warnings.simplefilter("ignore", exumodal.NonEquilibriumWarning)
        result = exumodal.sweep(str(MODEL), {"spin": SPEEDS}, at="steady")
    print(f"{'spin [rad/s]':>12}  " + "  ".join(f"{'mode ' + str(j + 1):>22}" for j in range(result.eigenvalues.shape[1])))
    for i, speed in enumerate(SPEEDS):
        cells = [f"{f:8.2f} {d:6.3f} {w or '-':>8}" for f, d, w in zip(result.damped_frequencies[i], result.log_decrements[i], result.whirl[i])]
        print(f"{speed:12.0f}  " + "  ".join(cells))
    print("(per mode: damped frequency [rad/s], log decrement, whirl)")
    critical = critical_speeds(result)
    print("critical speeds (forward whirl = spin): " + (", ".join(f"{speed:.1f} rad/s" for speed in critical) or "none below 1000 rad/s"))
    exumodal.rerun.log_sweep(result, rrd)
    print(f"written to {rrd} (replay: rerun {rrd})")
    return result, critical


if __name__ == "__main__":
    main(*sys.argv[1:2])

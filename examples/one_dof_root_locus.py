"""Root loci of the reference's 1-DOF system over Kp and over Kd, beside the closed form of Eq. 26-28.

m x'' + (c + Kd) x' + (k + Kp) x = F (Bratland and Rolvag, Eq. 24), with the
paper's m = 1 kg, k = 100 N/m, c = 7.2 Ns/m and the gains of scenario VI
(Kp = 44 N/m, Kd = 4.8 Ns/m) as the fixed values: Kp from 0 to 100 N/m
moves the pair up along a line Re lambda = -(c + Kd) / 2m; Kd from 0 to 40
Ns/m moves it on the circle |lambda| = sqrt((k + Kp) / m) down to the real
axis (critical damping at Kd = 16.8 Ns/m), where it splits into two
overdamped roots. Eq. 26-28: omega_e = sqrt((k + Kp) / m),
zeta = (c + Kd) / (2 sqrt((k + Kp) m)), lambda = omega_e (-zeta +- sqrt(zeta^2 - 1)).

``python examples/one_dof_root_locus.py`` prints the largest difference from
the closed form and writes ``root_locus.rrd`` (replay: ``rerun root_locus.rrd``):
a tab per sweep with the root locus (the closed form as white rings), the
Campbell diagram and each point's modes; the sweep's timeline moves the poles.
"""

import sys

import numpy as np
import rerun as rr

import exumodal
import exumodal.rerun
import exumodal.rerun.sweeps
from exumodal.models import one_dof

#: the paper's system, scenario VI, without its step force (the initial state is then the equilibrium)
SYSTEM = dict(m=1.0, k=100.0, c=7.2, kp=44.0, kd=4.8, force=0.0)
#: the two sweeps; neither meets critical damping (Kd = 16.8) at a point, where the double root is known to sqrt(eps) only
SWEEPS = {"kp": np.linspace(0.0, 100.0, 51), "kd": np.linspace(0.0, 40.0, 41)}


def closed_form(m, k, c, kp, kd, **_):
    """Eq. 26-28: both roots, lambda = omega_e (-zeta + sqrt(zeta^2 - 1)) and with -sqrt."""
    omega = np.sqrt((k + kp) / m)
    zeta = (c + kd) / (2 * np.sqrt((k + kp) * m))
    root = np.sqrt(zeta**2 - 1 + 0j)
    return omega * (-zeta + root), omega * (-zeta - root)


def main(rrd="root_locus.rrd"):
    results, differences = {}, {}
    stream = exumodal.rerun.open_file(rrd)  # None with RERUN=off
    try:
        for name, values in SWEEPS.items():
            result = exumodal.sweep(one_dof, {**SYSTEM, name: values})
            exact = np.concatenate(closed_form(**{**SYSTEM, name: values}))
            # every computed eigenvalue (and its conjugate) against the nearest closed-form root
            computed = result.eigenvalues[np.isfinite(result.eigenvalues)]
            nearest = exact[np.argmin(np.abs(computed[:, None] - exact[None, :]), axis=1)]
            differences[name] = float(np.max(np.abs(computed - nearest) / np.abs(nearest)))
            results[name] = result
            if stream is not None:
                exumodal.rerun.log_sweep(result, stream, entity=name)
                rings = exumodal.rerun.sweeps.complex_plane(np.concatenate([exact, exact.conj()]))
                stream.log(f"{name}/root_locus/closed_form", rr.Points2D(rings, colors=[(255, 255, 255)], radii=rr.Radius.ui_points(4.0)), static=True)
    finally:
        if stream is not None:
            stream.disconnect()
    for name, values in SWEEPS.items():
        result = results[name]
        print(f"{name} from {values[0]:g} to {values[-1]:g} ({len(values)} points): {result.eigenvalues.shape[1]} tracked mode(s), "
              f"largest relative difference from Eq. 26-28: {differences[name]:.1e}")
    print(f"written to {rrd} (replay: rerun {rrd})")
    return results, differences


if __name__ == "__main__":
    main(*sys.argv[1:2])

"""A flexible arm held by a PD controller on its hub angle (collocated).

Classical modal analysis sees the mechanics only: a free hub (a rigid-body
mode at 0 Hz) carrying a flexible link. The PD torque on the hub acts like a
rotational spring kp and damper kd at the root: the rigid-body mode becomes a
damped swing of the whole arm, and the bending modes shift and get damped.

``python examples/flexible_arm.py --elements 2000`` meshes the link finely
(12 003 coordinates): exumodal then linearizes sparse and finds the lowest
modes by shift-invert Arnoldi (the classical table needs the free hub's rigid
mode, which only the dense solver finds, and is left out). The beam's stiff
shear term makes P(0)'s condition about 1e14 there: the modes come with error
bounds of up to a few 1/s, and where one of Arnoldi's estimates cannot be told
from zero the modes above it are refused (how many depends on the machine's
rounding; ``--modes 20`` found all 20 on this repository's machine).
"""

import argparse
import time

import exudyn as exu

import exumodal
from exumodal.models import flexible_arm

#: the arm (an aluminium strip 1 m x 30 mm x 3 mm on a hub) and its hub PD gains
PARAMETERS = dict(length=1.0, EI=5.0, rhoA=0.25, hub_inertia=0.02, kp=20.0, kd=0.5, sensor="hub")


def main(n_modes=6, elements=16):
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    flexible_arm.build(mbs, n_elements=elements, **PARAMETERS)

    start = time.perf_counter()
    lin = exumodal.linearize(mbs)
    linearized = time.perf_counter()
    closed_loop = exumodal.solve_modes(lin, n_modes=n_modes)
    solved = time.perf_counter()
    print(f"closed loop (hub PD, kp = {PARAMETERS['kp']} N m/rad, kd = {PARAMETERS['kd']} N m s/rad):")
    print(closed_loop.table())
    kind = "sparse" if lin.is_sparse else "dense"
    print(f"{lin.size} coordinates, {kind}: linearize {linearized - start:.2f} s, solve {solved - linearized:.2f} s")
    if not lin.is_sparse:
        print("\nmechanics only (classical):")
        print(exumodal.modal_analysis(mbs, n_modes=n_modes, include_controllers=False).table())
    return closed_loop


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, default=16, help="beam elements of the link (default 16)")
    parser.add_argument("--modes", type=int, default=6, help="modes to print (default 6)")
    arguments = parser.parse_args()
    main(n_modes=arguments.modes, elements=arguments.elements)

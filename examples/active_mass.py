"""A mass held only by a P-controller (the reference's Fig. 4, scenario II).

Classical modal analysis sees the mechanics only: a free mass, 0 Hz. The
closed loop swings at sqrt(Kp / m) / 2 pi = 1.06 Hz.
"""

import exudyn as exu

import exumodal
from exumodal.models import one_dof


def main():
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    one_dof.build(mbs, m=1.0, k=0.0, kp=44.0)

    # about the static equilibrium under the force F (the initial state, at rest, is not one)
    closed_loop = exumodal.modal_analysis(mbs, at="static")
    mechanics_only = exumodal.modal_analysis(mbs, include_controllers=False, at="static")
    print("closed loop (controller included):")
    print(closed_loop.table())
    print("\nmechanics only (classical):")
    print(mechanics_only.table())
    return closed_loop


if __name__ == "__main__":
    main()

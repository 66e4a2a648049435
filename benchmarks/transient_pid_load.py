"""Cost of controller states in a transient: a PID-controlled chain against the same chain with PD only, per step.

The chain of 100 masses (models/chain.py, force on the last) with 10
controllers to ground at every tenth mass: once exumodal.PDController
(kp, kd), once exumodal.PIDController (kp, kd, ki, with a filtered
derivative: two states per controller, 20 controller states in all). Both
through exumodal.simulate, which for the PID chain also computes consistent
initial accelerations (the mass matrix is singular). The cost per step is
the difference of a long and a short run divided by their difference in
steps, so that the fixed costs of a run (sensors, solver start, the initial
accelerations) do not count; the whole runs' ratio is printed beside it.
Target: PID / PD <= 1.2 per step. Each time is the best of a few
repetitions, PD and PID alternating.

Both with Exudyn's sparse linear solver (``linearSolver.solverType =
EigenSparse``, passed in ``settings=``), which a chain of this size wants
(about twice as fast as the dense default here), and with the dense default:
with modified Newton each iteration is one back-substitution, O(n^2) dense,
so the 20 more coordinates (120^2 / 100^2 = 1.44) cost more there.

Run: python benchmarks/transient_pid_load.py (OPENBLAS_NUM_THREADS=1 for one BLAS thread).
"""

import os
import sys
import time

import exudyn as exu

import exumodal
from exumodal.models import chain as chain_model

KP, KD, KI, FILTER, STEP = 44.0, 4.8, 50.0, 0.005, 5e-4
SHORT, LONG, REPEAT = 2000, 20000, 3


def chain(mbs, pid):
    handles = chain_model.build(mbs, n=100, mass=1.0, stiffness=100.0, damping=7.2, force=10.0)
    for i in range(0, 100, 10):
        if pid:
            exumodal.PIDController(mbs, sensor=handles.markers[i], kp=KP, kd=KD, ki=KI, derivative_filter=FILTER)
        else:
            exumodal.PDController(mbs, sensor=handles.markers[i], kp=KP, kd=KD)
    mbs.Assemble()


def solver_settings(solver):
    settings = exu.SimulationSettings()
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.newton.useModifiedNewton = True  # as exumodal.simulate's default settings
    settings.linearSolver.solverType = solver
    return settings


def run_time(pid, steps, settings):
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    chain(mbs, pid)
    exumodal.simulate(mbs, STEP, step=STEP, settings=settings)  # adds the recording sensors before timing
    start = time.perf_counter()
    exumodal.simulate(mbs, steps * STEP, step=STEP, settings=settings)
    return time.perf_counter() - start


def main():
    exu.config.printToConsole = False
    print(f"exudyn {exu.config.Version()}, python {sys.version.split()[0]}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    print("100-mass chain, 10 controllers, step 5e-4 s")
    for solver, label in ((exu.LinearSolverType.EigenSparse, "sparse solver (EigenSparse)"), (exu.LinearSolverType.EXUdense, "dense solver (Exudyn's default)")):
        settings = solver_settings(solver)
        best = {(pid, steps): float("inf") for pid in (False, True) for steps in (SHORT, LONG)}
        for _ in range(REPEAT):
            for steps in (SHORT, LONG):
                for pid in (False, True):
                    best[pid, steps] = min(best[pid, steps], run_time(pid, steps, settings))
        per_step = {pid: (best[pid, LONG] - best[pid, SHORT]) / (LONG - SHORT) for pid in (False, True)}
        print(f" {label}")
        for pid, title in ((False, "PD (no states)"), (True, "PID, filtered derivative (20 states)")):
            print(f"  {title:38s} {SHORT} steps {best[pid, SHORT]:7.3f} s, {LONG} steps {best[pid, LONG]:7.3f} s, per step {1e6 * per_step[pid]:7.1f} us")
        print(f"  PID / PD per step: {per_step[True] / per_step[False]:5.2f} (target <= 1.2); whole {LONG}-step runs: {best[True, LONG] / best[False, LONG]:5.2f}")


if __name__ == "__main__":
    main()

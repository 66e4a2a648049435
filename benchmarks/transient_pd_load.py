"""Cost of exumodal's PD controller in a transient, and of Rerun logging, as ratios measured in one run.

1. exumodal-PD / native spring-dampers: the same model twice, once with
   exumodal.PDController (collocated, x_ref = 0) and once with Exudyn's native
   CoordinateSpringDamper to ground with stiffness kp and damping kd, which is
   the same force. A PD law written as a Python load user function is timed as
   well, for scale. Models: the reference's 1-DOF (scenario VI) and a chain of
   100 masses with 10 controllers; 20k steps of 5e-4 s each, through
   exumodal.simulate. Target: ratio <= 1.5.
2. Rerun logging overhead: simulate(..., rrd=...) / simulate(...) - 1 for
   100k steps, with the 3-D scene (60 frames per simulated second) and
   without it (scene_rate=None). Target: <= 10 % with the scene.

Each time is the best of a few repetitions; for the logging overhead, runs with
and without the file alternate, so that a change of the machine's load hits both.
Run: python benchmarks/transient_pd_load.py (OPENBLAS_NUM_THREADS=1 for one BLAS thread).
"""

import os

import sys
import tempfile
import time
from pathlib import Path

import exudyn as exu
from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, NodePointGround, ObjectConnectorCoordinateSpringDamper

import exumodal
from exumodal.models import chain as chain_model

KP, KD, STEP = 44.0, 4.8, 5e-4


def chain(mbs, n_masses, controlled, mode):
    """n masses on springs (force on the last); 'controlled' masses held to ground by a PD law written in the given way."""
    handles = chain_model.build(mbs, n=n_masses, mass=1.0, stiffness=100.0, damping=7.2, force=10.0)
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    python_loads = []
    for i in controlled:
        marker, node = handles.markers[i], handles.nodes[i]
        if mode == "native":
            mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=KP, damping=KD))
        elif mode == "exumodal":
            exumodal.PDController(mbs, sensor=marker, kp=KP, kd=KD)
        else:

            def pd_load(mbs_, t, load, node=node):
                x = mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates)
                v = mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates_t)
                return -KP * x - KD * v

            python_loads.append((mbs.AddLoad(LoadCoordinate(markerNumber=marker, loadUserFunction=pd_load)), node))
    mbs.Assemble()
    for load, node in python_loads:
        mbs.systemData.AddODE2LoadDependencies(load, mbs.systemData.GetNodeLTGODE2(node))


def best_time(n_masses, controlled, mode, steps, repeat=3, **simulate_kwargs):
    return best_times(n_masses, controlled, mode, steps, repeat, [simulate_kwargs])[0]


def best_times(n_masses, controlled, mode, steps, repeat, variants):
    """The best wall time of simulate with each keyword set of ``variants``, the variants alternating."""
    best = [float("inf")] * len(variants)
    for _ in range(repeat):
        for i, kwargs in enumerate(variants):
            container = exu.SystemContainer()
            mbs = container.AddSystem()
            chain(mbs, n_masses, controlled, mode)
            exumodal.simulate(mbs, STEP, step=STEP, **kwargs)  # adds the recording sensors and scene markers before timing
            start = time.perf_counter()
            exumodal.simulate(mbs, steps * STEP, step=STEP, **kwargs)
            best[i] = min(best[i], time.perf_counter() - start)
    return best


def main():
    exu.config.printToConsole = False
    print(f"exudyn {exu.config.Version()}, python {sys.version.split()[0]}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    print("\n1. PD controller cost in a transient (20k steps), wall time ratio to native spring-dampers (target <= 1.5)")
    for title, n_masses, controlled in (("1-DOF (scenario VI)", 1, [0]), ("100-mass chain, 10 controllers", 100, range(0, 100, 10))):
        native = best_time(n_masses, controlled, "native", 20000)
        pd = best_time(n_masses, controlled, "exumodal", 20000)
        python = best_time(n_masses, controlled, "python", 20000, repeat=1)
        print(f"  {title:32s} native {native:7.3f} s  exumodal-PD {pd:7.3f} s  ratio {pd / native:5.2f}"
              f"   (Python load user function: {python:7.3f} s, ratio {python / native:5.1f})")
    print("\n2. Rerun logging overhead, 100k steps: plots of every step, and the 3-D scene at 60 frames/s (target <= 10 % with the scene)")
    with tempfile.TemporaryDirectory() as folder:
        rrd = Path(folder) / "bench.rrd"
        for title, n_masses, controlled, repeat in (("1-DOF (scenario VI)", 1, [0], 7), ("100-mass chain, 10 controllers", 100, range(0, 100, 10), 3)):
            plain, plots, scene = best_times(n_masses, controlled, "exumodal", 100000, repeat, [{}, dict(rrd=rrd, scene_rate=None), dict(rrd=rrd)])
            size = rrd.stat().st_size / 1e6
            print(
                f"  {title:32s} simulate {plain:7.3f} s  with .rrd: plots {plots:7.3f} s ({100 * (plots / plain - 1):5.1f} %), "
                f"plots and 3-D scene {scene:7.3f} s ({100 * (scene / plain - 1):5.1f} %, target 10 %), {size:.0f} MB"
            )


if __name__ == "__main__":
    main()

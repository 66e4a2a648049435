"""Parallel sweeps: 200 analyses of a 100-coordinate model on process pools and a Dask LocalCluster against a plain loop.

The model is models/chain.py with 100 masses and a non-collocated PD
controller (sensed at mass 0, pushing mass 99), kp over 200 values; each
analysis builds the Exudyn system, linearizes it and solves its 100 modes.
Ratios are measured in one run, side by side, in interleaved rounds, the best
of each kind (target: >= 1.7x with 2 workers on 2 cores). The machine's load
average is printed before and after: other processes on the cores lower the
ratios. Every run must give the same eigenvalues, bit for bit.

- plain loop: build, linearize, solve_modes in a Python loop in this process;
- exumodal.sweep with the default executor (a 2-worker ProcessPoolExecutor started by
  forkserver, exumodal preloaded, one BLAS thread per worker), and with plain 2-worker
  pools started by fork and by spawn (the BLAS threads of the environment);
- exumodal.sweep on a 2-worker Dask LocalCluster (one thread each, which Dask also
  sets as the BLAS threads of its workers) through ``client.get_executor()``; the
  cluster's start is timed separately.

The process pools' start is inside their time (a pool is made per sweep).

Run: python benchmarks/sweep_parallel.py (OPENBLAS_NUM_THREADS=1 for one BLAS thread per process).
"""

import concurrent.futures
import multiprocessing
import os
import sys
import time

import exudyn as exu
import numpy as np
from numpy.testing import assert_array_equal

import exumodal
from exumodal.models import chain

POINTS = 200
PARAMETERS = dict(n=100, damping=0.5, force=0.0)
GAINS = np.linspace(10.0, 60.0, POINTS)


def build(mbs, *, kp):
    """The 100-mass chain with a non-collocated PD controller of gain kp."""
    return chain.build(mbs, **PARAMETERS, controllers=[dict(sensor=0, actuator=99, kp=kp, kd=0.5)])


def plain_loop():
    eigenvalues = []
    for kp in GAINS:
        container = exu.SystemContainer()
        mbs = container.AddSystem()
        build(mbs, kp=float(kp))
        eigenvalues.append(exumodal.solve_modes(exumodal.linearize(mbs)).eigenvalues)
    return eigenvalues


def timed(run):
    start = time.perf_counter()
    value = run()
    return time.perf_counter() - start, value


def sweep_on(make):
    """A function running the sweep on a new executor from ``make()`` (None: the default), shut down afterwards."""

    def run():
        executor = make()
        try:
            return exumodal.sweep(build, {"kp": GAINS}, executor=executor, boundary_tolerance=None)
        finally:
            if executor is not None:
                executor.shutdown()

    return run


def pool(method):
    return lambda: concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context(method))


def main(rounds=3):
    print(f"exudyn {exu.config.Version()}, python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; {rounds} rounds, the best of each")
    print(f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    runs = {
        "plain loop": plain_loop,
        "sweep, default (forkserver pool, one BLAS thread per worker)": sweep_on(lambda: None),
        "sweep, fork pool": sweep_on(pool("fork")),
        "sweep, spawn pool": sweep_on(pool("spawn")),
    }
    try:
        import distributed
    except ImportError:
        distributed = None
        print("dask[distributed] is not installed (pip install 'exumodal[dask]'): no Dask run")
    times = {name: [] for name in runs}
    cluster = client = None
    if distributed is not None:
        start = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        started = time.perf_counter() - start
        dask_name = f"sweep, Dask LocalCluster (2 workers, one thread each; its start {started:.1f} s)"
        runs[dask_name] = lambda: exumodal.sweep(build, {"kp": GAINS}, executor=client.get_executor(), boundary_tolerance=None)
        times[dask_name] = []
    try:
        reference = None
        for _ in range(rounds):  # interleaved: a busy moment of the machine slows every kind alike
            for name, run in runs.items():
                seconds, value = timed(run)
                times[name].append(seconds)
                eigenvalues = value if name == "plain loop" else [r.eigenvalues for r in value.results]
                reference = eigenvalues if reference is None else reference
                for computed, expected in zip(eigenvalues, reference):
                    assert_array_equal(computed, expected)  # the same numbers whatever ran them
    finally:
        if client is not None:
            client.close()
            cluster.close()
    loop = min(times["plain loop"])
    print(f"{POINTS} analyses of a {PARAMETERS['n']}-coordinate chain (best of {rounds}; all rounds in s):")
    for name, seconds in times.items():
        print(f"  {name:<78} {min(seconds):7.2f} s  {loop / min(seconds):5.2f}x the plain loop   ({', '.join(f'{t:.1f}' for t in seconds)})")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()

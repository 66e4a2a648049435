"""Parallel sweeps: 200 analyses of a 100-coordinate model on process pools and a Dask LocalCluster against a plain loop.

The model is models/chain.py with 100 masses and a non-collocated PD
controller (sensed at mass 0, pushing mass 99), kp over 200 values; each
analysis builds the Exudyn system, linearizes it and solves its 100 modes.
Ratios are measured in one run, side by side (target: >= 1.7x with 2 workers
on 2 cores). The machine's load average is printed before and after: other
processes on the cores lower the ratios.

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


def main():
    print(f"exudyn {exu.config.Version()}, python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    print(f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    grid = {"kp": GAINS}
    loop, loop_values = timed(plain_loop)
    rows = [("plain loop", loop)]
    reference = None
    for name, make in (
        ("sweep, default (forkserver pool)", lambda: None),
        ("sweep, fork pool", lambda: concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork"))),
        ("sweep, spawn pool", lambda: concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"))),
    ):
        def run():
            executor = make()
            try:
                return exumodal.sweep(build, grid, executor=executor, boundary_tolerance=None)
            finally:
                if executor is not None:
                    executor.shutdown()

        seconds, result = timed(run)
        rows.append((name, seconds))
        reference = result if reference is None else reference
        assert_array_equal(result.eigenvalues, reference.eigenvalues)
    try:
        import distributed
    except ImportError:
        print("dask[distributed] is not installed (pip install 'exumodal[dask]'): no Dask run")
    else:
        start = time.perf_counter()
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with distributed.Client(cluster) as client:
                started = time.perf_counter() - start
                seconds, result = timed(lambda: exumodal.sweep(build, grid, executor=client.get_executor(), boundary_tolerance=None))
        assert_array_equal(result.eigenvalues, reference.eigenvalues)
        rows.append((f"sweep, Dask LocalCluster (2 workers; its start: {started:.1f} s)", seconds))
    for computed, swept in zip(loop_values, reference.results):
        assert_array_equal(computed, swept.eigenvalues)
    print(f"{POINTS} analyses of a {PARAMETERS['n']}-coordinate chain:")
    for name, seconds in rows:
        print(f"  {name:<60} {seconds:7.2f} s   {loop / seconds:5.2f}x the plain loop")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()

"""The closed-loop frequency response of a large model against its limit, as ratios measured in one run (issue 23, item 5).

The model: a chain of N masses (random masses 0.5-2 kg and springs 5-20 kN/m, seeded; 0.5 N s/m dampers) held by
3 PD controllers at a quarter, half and three quarters of its length, linearized sparse. The response of the first
and the last mass to a force on the last, at 200 frequencies from 0.1 to 20 Hz:

- ``frequency_response(lin, ..., peak_modes=False)``: the response and its peaks;
- the limit: for each frequency one ``scipy.sparse.linalg.splu`` of P(i w) = K + i w D - w^2 M and one solve, the
  assembly of P outside the timer, the same matrices, in the same run: no solver does less;
- ``peak_modes=True``, where it finishes in the time limit: the peaks' nearest modes (one shift-invert Arnoldi run
  per distinct peak frequency; a long chain's spectrum is dense, so a grid of 200 points shows many peaks);
- the linearization, for scale; the process's peak resident memory up to the end of frequency_response.

- the response on 2 worker processes (``executor=``), the blocks of frequencies shipped with the linearization.

Target: the response within 1.5x of the limit, memory < 4 GB. Times are noisy on a shared 2-core machine: the
response and the limit are timed twice, alternately, and the least of each is reported, with their ratio. Run: python benchmarks/frequency_response.py [N]
(default 100 000). OPENBLAS_NUM_THREADS is set to 1 unless given (the BLAS plays no part in SuperLU's sparse
factorization; the dense kernels it calls are small).
"""

import concurrent.futures
import multiprocessing
import os
import resource
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import exudyn as exu  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse  # noqa: E402
import scipy.sparse.linalg  # noqa: E402

import exumodal  # noqa: E402
from exumodal.models import chain  # noqa: E402

FREQUENCIES = np.linspace(0.1, 20.0, 200)
TARGET_RATIO, TARGET_GB = 1.5, 4.0
#: the response and the limit are each timed this many times, alternately; the least of each is reported
ROUNDS = 2
#: peak_modes=True is skipped above this many distinct peak frequencies (each is an Arnoldi run)
MAX_PEAK_LOOKUPS = 20


def build(n):
    rng = np.random.default_rng(23)
    mbs = exu.SystemContainer().AddSystem()
    handles = chain.build(mbs, n=n, mass=rng.uniform(0.5, 2.0, n), stiffness=rng.uniform(5e3, 2e4, n), damping=0.5, force=0.0,
                          controllers=[dict(sensor=i, kp=200.0, kd=5.0) for i in (n // 4, n // 2, 3 * n // 4)])
    first, last = (f"node{mbs.GetMarker(handles.markers[i])['nodeNumber']}/q0" for i in (0, -1))
    return mbs, first, last


def timed(call):
    start = time.perf_counter()
    result = call()
    return result, time.perf_counter() - start


def limit(lin, column, frequencies):
    """Seconds of one splu and one solve per frequency, P(i w) assembled beforehand; the solutions' rows."""
    M, D, K = (scipy.sparse.csc_array(matrix, dtype=complex) for matrix in (lin.M, lin.D, lin.K))
    b = np.zeros(lin.size, dtype=complex)
    b[column] = 1.0
    seconds, solutions = 0.0, []
    for w in 2 * np.pi * frequencies:
        P = (K + 1j * w * D - w**2 * M).tocsc()
        start = time.perf_counter()
        solutions.append(scipy.sparse.linalg.splu(P).solve(b))
        seconds += time.perf_counter() - start
    return seconds, np.array(solutions)


def main(n=100_000):
    print(f"chain of {n} masses, 3 PD controllers, {len(FREQUENCIES)} frequencies; OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    mbs, first, last = build(n)
    lin, t_linearize = timed(lambda: exumodal.linearize(mbs, sparse=True))
    labels = [str(label) for label in lin.labels]
    response_times, limit_times = [], []
    for _ in range(ROUNDS):  # alternately, so that a busy spell slows both
        response, seconds = timed(lambda: exumodal.frequency_response(lin, [last], [first, last], FREQUENCIES, peak_modes=False, progress=False))
        response_times.append(seconds)
        gigabytes = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0**2
        seconds, solutions = limit(lin, labels.index(last), FREQUENCIES)
        limit_times.append(seconds)
    t_response, t_limit = min(response_times), min(limit_times)
    rows = [labels.index(first), labels.index(last)]
    expected = solutions[:, rows]  # the first mass barely moves far from the force: relative to each output's largest
    agreement = np.max(np.abs(response.values[:, :, 0] - expected) / np.abs(expected).max(axis=0))
    distinct = sorted({peak.frequency_hz for peak in response.peaks})
    print(f"linearize (sparse, {lin.size} coordinates)      {t_linearize:8.2f} s")
    print(f"frequency_response, peak_modes=False       {t_response:8.2f} s   {len(response.peaks)} peaks at {len(distinct)} frequencies"
          f"   (least of {', '.join(f'{t:.2f}' for t in response_times)})")
    print(f"limit: one splu + solve per frequency      {t_limit:8.2f} s   (least of {', '.join(f'{t:.2f}' for t in limit_times)})")
    ratio = t_response / t_limit
    print(f"ratio to the limit                         {ratio:8.2f} x   (target <= {TARGET_RATIO}x: {'met' if ratio <= TARGET_RATIO else 'MISSED'})")
    print(f"largest difference from the limit's solutions, relative to each output's largest: {agreement:.1e}")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("forkserver")) as pool:
        pool.submit(int).result()  # the workers started
        parallel, t_parallel = timed(lambda: exumodal.frequency_response(lin, [last], [first, last], FREQUENCIES, peak_modes=False, executor=pool, progress=False))
    assert np.array_equal(parallel.values, response.values)
    print(f"the same on 2 worker processes             {t_parallel:8.2f} s   ({t_response / t_parallel:.2f}x faster than one)")
    if len(distinct) <= MAX_PEAK_LOOKUPS:
        with_modes, t_modes = timed(lambda: exumodal.frequency_response(lin, [last], [first, last], FREQUENCIES, progress=False))
        print(f"frequency_response, peak_modes=True        {t_modes:8.2f} s   ({t_modes / t_limit:.1f}x the limit)")
    else:
        print(f"frequency_response, peak_modes=True: not run ({len(distinct)} peak frequencies, each an Arnoldi run)")
    print(f"peak memory (resident) {gigabytes:.2f} GB (target < {TARGET_GB} GB: {'met' if gigabytes < TARGET_GB else 'MISSED'})")


if __name__ == "__main__":
    main(*(int(argument) for argument in sys.argv[1:2]))

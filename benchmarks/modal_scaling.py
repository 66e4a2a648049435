"""Large models: time and memory of the sparse linearization and solve, as ratios measured in one run (issue 11).

1. Scaling: a chain of masses with 4 PD controllers and the flexible arm with
   its hub PD controller (exumodal.models.flexible_arm, the gains of
   examples/flexible_arm.py) at n = 1e3, 1e4, 1e5 coordinates, and the arm
   with 2000 elements: linearize(sparse=True) and solve_modes(n_modes=20)
   timed separately, each with its peak memory.
2. Against Exudyn's own dense complex eigenvalues,
   mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True), at n = 1000 and
   2000 (the largest sizes where it finishes in minutes): the time ratio and
   the largest relative difference of the 20 lowest eigenvalues.
   Target: >= 300x faster at 2000 coordinates, eigenvalues equal to 1e-8.
3. Against the physical limit: one scipy.sparse.linalg.splu of P(sigma) =
   sigma^2 M + sigma D + K (bordered with the scaled constraint Jacobian
   where there are constraints; the ordering exumodal chose) plus the Arnoldi
   iterations of scipy.sparse.linalg.eigs on the companion shift-invert
   operator, scaled to as many operator applications as exumodal made.
   Target: exumodal within 3x.
4. SuperLU against PARDISO (pypardiso, where it imports) through
   solve_modes(factorization=...) on a 3-D lattice of masses and springs
   (the 7-point Laplacian of a cube, one face held by springs) near n = 1e5.
5. The issue's target: the 20 lowest damped modes of a 100 000-coordinate
   controlled model, linearize + solve, in < 30 s and < 4 GB.

Every case runs in a fresh subprocess; its peak memory is the process's peak
resident set (resource.getrusage ru_maxrss, which sees C allocations),
reset between phases through /proc/self/clear_refs; "of which LU" is the time
exumodal spent in its factorizations. Cases that exceed their time limit are
reported as such, with the phases they finished.
Run: python benchmarks/modal_scaling.py [--quick]. OPENBLAS_NUM_THREADS=1 is
set for every case but one, which runs with the default BLAS threads.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

N_MODES = 20
#: the targets of issue 11
TARGET_SECONDS, TARGET_GB, TARGET_SPEEDUP, TARGET_AGREEMENT, TARGET_LIMIT_RATIO = 30.0, 4.0, 300.0, 1e-8, 3.0
#: the arm of examples/flexible_arm.py (an aluminium strip on a hub with a PD torque on the hub angle)
ARM = dict(length=1.0, EI=5.0, rhoA=0.25, hub_inertia=0.02, kp=20.0, kd=0.5, sensor="hub")
CHAIN = dict(mass=1.0, stiffness=100.0, damping=0.5, force=0.0)
PD = dict(kp=44.0, kd=4.8)
# two eigenvalues closer than this (relative) count as one in the "distinct" column
_SAME = 1e-6


# --- the child: one case in a fresh process --------------------------------------------------------


def _peak_mb():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _reset_peak():
    """Reset the process's peak resident set to its current size (Linux >= 4.0); False where that is not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _build(mbs, model, size):
    """Add the case's model to mbs; returns nothing (the handles are not needed)."""
    import numpy as np
    from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

    import exumodal
    from exumodal.models import chain, flexible_arm

    if model == "chain":
        sensors = np.linspace(0, size - 1, 4).astype(int)
        chain.build(mbs, n=size, controllers=[dict(sensor=int(i), **PD) for i in sensors], **CHAIN)
    elif model == "arm":
        flexible_arm.build(mbs, n_elements=size, **ARM)
    else:  # a cube of side**3 masses, springs to the 6 neighbours, the face z = 0 held by springs to ground
        ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
        markers = np.empty((size, size, size), dtype=int)
        for index in np.ndindex(markers.shape):
            node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.0], initialVelocities=[0.0]))
            mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
            markers[index] = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
        spring = dict(stiffness=CHAIN["stiffness"], damping=CHAIN["damping"])
        for axis in range(3):
            first, second = np.moveaxis(markers, axis, 0)[:-1].ravel(), np.moveaxis(markers, axis, 0)[1:].ravel()
            for a, b in zip(first, second):
                mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[int(a), int(b)], **spring))
        for marker in markers[:, :, 0].ravel():
            mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, int(marker)], **spring))
        for marker in markers[[0, 0, -1, -1], [0, -1, 0, -1], -1]:  # the corners of the free face
            exumodal.PDController(mbs, sensor=int(marker), **PD)
    mbs.Assemble()


def _physical_limit(lin, ordering):
    """One splu of P(0) (bordered like exumodal's) and one eigs for N_MODES modes; seconds and applications."""
    import numpy as np
    import scipy.sparse
    import scipy.sparse.linalg

    M, D, K, G = (scipy.sparse.csc_array(A) for A in (lin.M, lin.D, lin.K, lin.constraint_jacobian))
    n, m = lin.size, G.shape[0]
    start = time.perf_counter()
    if m:
        scale = scipy.sparse.linalg.norm(K, 1) / scipy.sparse.linalg.norm(G, 1)
        zero = scipy.sparse.csc_array((m, m))
        P = scipy.sparse.block_array([[K, scale * G.T], [scale * G, zero]], format="csc")
        M, D = (scipy.sparse.block_diag([A, zero], format="csc") for A in (M, D))
        lu = scipy.sparse.linalg.splu(P, permc_spec="COLAMD")
    else:
        lu = scipy.sparse.linalg.splu(K, permc_spec=ordering, diag_pivot_thresh=0.1, options=dict(SymmetricMode=True))
    factorized = time.perf_counter()
    size = n + m
    applications = 0

    def shift_invert(z):  # (A - 0 B)^-1 B [u; w] = [x; u], x = -P(0)^-1 (M w + D u)
        nonlocal applications
        applications += 1
        u, w = z[:size], z[size:]
        return np.concatenate([-lu.solve(M @ w + D @ u), u])

    operator = scipy.sparse.linalg.LinearOperator((2 * size, 2 * size), matvec=shift_invert, dtype=float)
    v0 = np.random.default_rng(1).standard_normal(2 * size)
    scipy.sparse.linalg.eigs(operator, k=2 * N_MODES, which="LM", tol=1e-13, v0=v0)
    return dict(lu=factorized - start, arnoldi=time.perf_counter() - factorized, applications=applications, fill=lu.L.nnz + lu.U.nnz)


def _solve(lin, factorization):
    """solve_modes with its operator applications, factorizations and their time counted; the result and the counts."""
    import exumodal
    import exumodal.eigen.sparse as arnoldi

    counts = dict(applications=0, factorizations=0, lu=0.0)
    apply, factorize = arnoldi.ShiftInvert.__call__, arnoldi.factorize

    def counted_apply(self, z):
        counts["applications"] += 1
        return apply(self, z)

    def timed_factorize(*args, **kwargs):
        start = time.perf_counter()
        factor = factorize(*args, **kwargs)
        counts["lu"] += time.perf_counter() - start
        counts["factorizations"] += 1
        counts["ordering"], counts["fill"] = factor.ordering, counts.get("fill", factor.fill)
        return factor

    arnoldi.ShiftInvert.__call__, arnoldi.factorize = counted_apply, timed_factorize
    try:
        start = time.perf_counter()
        result = exumodal.solve_modes(lin, n_modes=N_MODES, factorization=factorization)
        counts["seconds"] = time.perf_counter() - start
    finally:
        arnoldi.ShiftInvert.__call__, arnoldi.factorize = apply, factorize
    return result, counts


def _eigenvalue_pairs(values):
    return [[float(value.real), float(value.imag)] for value in values]


def run_case(case, output):
    """Run one case, appending one JSON line per finished phase to ``output``."""
    import exudyn as exu
    import numpy as np

    import exumodal

    exu.config.printToConsole = False

    def report(**record):
        with open(output, "a") as stream:
            stream.write(json.dumps(record) + "\n")

    mbs = exu.SystemContainer().AddSystem()
    start = time.perf_counter()
    _build(mbs, case["model"], case["size"])
    report(phase="build", seconds=time.perf_counter() - start, coordinates=mbs.systemData.ODE2Size(), rss_mb=_peak_mb(), reset=_reset_peak())
    if case["kind"] == "exudyn":
        start = time.perf_counter()
        values, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
        seconds = time.perf_counter() - start
        upper = values[values.imag >= 0]
        report(phase="exudyn", seconds=seconds, peak_mb=_peak_mb(), eigenvalues=_eigenvalue_pairs(upper[np.argsort(np.abs(upper))][:N_MODES]))
        return
    start = time.perf_counter()
    lin = exumodal.linearize(mbs, sparse=True)
    report(phase="linearize", seconds=time.perf_counter() - start, peak_mb=_peak_mb(), coordinates=lin.size, constraints=lin.constraint_jacobian.shape[0])
    if case.get("limit"):  # first: a solve that exceeds its time limit still leaves the limit measured
        report(phase="limit", **_physical_limit(lin, "MMD_AT_PLUS_A"))
    for factorization in case["factorizations"]:
        _reset_peak()
        result, counts = _solve(lin, factorization)
        values = result.eigenvalues
        distance = np.abs(values[:, None] - values[None, :]) / np.abs(values)[:, None]
        np.fill_diagonal(distance, np.inf)
        report(
            phase=f"solve {factorization}",
            peak_mb=_peak_mb(),
            distinct=int(np.count_nonzero(distance.min(axis=1) > _SAME)),
            backward_error=float(result.backward_errors.max()),
            error_bound=float((result.error_bounds / np.abs(values)).max()),
            band=str(result.band),
            eigenvalues=_eigenvalue_pairs(values),
            **counts,
        )
        del result
    if case.get("dense"):  # exumodal's dense solver (scaled companion QZ of every eigenvalue) as a second reference
        start = time.perf_counter()
        result = exumodal.solve_modes(lin.to_dense(), n_modes=N_MODES, solver="dense")
        report(phase="dense", seconds=time.perf_counter() - start, eigenvalues=_eigenvalue_pairs(result.eigenvalues))


# --- the parent: the cases, side by side ---------------------------------------------------------


def run(case, timeout, threads_one=True):
    """Run ``case`` in a fresh process; its records by phase (those finished within ``timeout`` seconds)."""
    environment = dict(os.environ)
    if threads_one:
        environment["OPENBLAS_NUM_THREADS"] = "1"
    else:
        environment.pop("OPENBLAS_NUM_THREADS", None)
    with tempfile.TemporaryDirectory() as folder:
        output = Path(folder) / "case.jsonl"
        start = time.perf_counter()
        try:
            process = subprocess.run(
                [sys.executable, __file__, "--case", json.dumps(case), "--output", str(output)],
                env=environment, timeout=timeout, capture_output=True, text=True,
            )
            error = process.stderr.strip().splitlines()[-1] if process.returncode else None
        except subprocess.TimeoutExpired:
            error = f"not finished after {timeout:.0f} s"
        records = {}
        if output.exists():
            records = {record["phase"]: record for record in map(json.loads, output.read_text().splitlines())}
        records["error"], records["wall"] = error, time.perf_counter() - start
        return records


def _complex(pairs):
    import numpy as np

    return np.array([complex(*pair) for pair in pairs])


def max_relative_difference(reference, values):
    """The largest distance of an eigenvalue of either list to the nearest of the other, relative to its modulus
    (both ways: a mode found twice instead of another one shows)."""
    import numpy as np

    reference, values = _complex(reference), _complex(values)
    distance = np.abs(reference[:, None] - values[None, :])
    return float(max((distance.min(axis=1) / np.abs(reference)).max(), (distance.min(axis=0) / np.abs(values)).max()))


def _time(record, key="seconds"):
    return f"{record[key]:8.2f} s" if record else "       - "


def _memory(record):
    return f"{record['peak_mb'] / 1024:6.2f} GB" if record else "      - "


def print_scaling_row(name, records):
    lin, solve, limit = records.get("linearize"), records.get("solve superlu"), records.get("limit")
    coordinates = records.get("build", {}).get("coordinates", "?")
    line = f"  {name:6s} n = {coordinates:>7}  linearize {_time(lin)} {_memory(lin)}   solve {_time(solve)} {_memory(solve)}"
    if solve:
        line += (
            f"  (LU {solve['lu']:6.2f} s, {solve['factorizations']} LU, {solve['applications']} applications; "
            f"{solve['distinct']}/{N_MODES} distinct, backward error {solve['backward_error']:.0e})"
        )
    if limit:
        plain = limit["lu"] + limit["arnoldi"]
        line += f"\n{'':20s}limit: LU {limit['lu']:6.2f} s + eigs {limit['arnoldi']:6.2f} s ({limit['applications']} applications) = {plain:6.2f} s"
    if limit and solve:
        same = limit["lu"] + limit["arnoldi"] / limit["applications"] * solve["applications"]
        line += (
            f"; at exumodal's {solve['applications']} applications {same:6.2f} s: "
            f"exumodal / limit = {solve['seconds'] / same:5.1f} (target <= {TARGET_LIMIT_RATIO:g}), / plain eigs limit = {solve['seconds'] / plain:5.1f}"
        )
    if records["error"]:
        line += f"\n{'':20s}stopped: {records['error']}"
    print(line, flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only (a smoke run of a minute)")
    parser.add_argument("--case", help=argparse.SUPPRESS)
    parser.add_argument("--output", help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.case:
        return run_case(json.loads(arguments.case), arguments.output)

    import exudyn as exu
    import scipy

    try:
        import pypardiso  # noqa: F401

        factorizations = ["superlu", "pardiso"]
    except ImportError:
        factorizations = ["superlu"]
    if arguments.quick:
        sizes, arm_sizes, exudyn_sizes, side, timeout = [1000], [166], [300, 600], 12, 120
    else:
        # the arm's coordinates: 3 (2 n_elements + 1); 166, 1666, 16666 elements: 999, 9999, 99999; 2000 elements: 12 003
        sizes, arm_sizes, exudyn_sizes, side, timeout = [1000, 10_000, 100_000], [166, 1666, 2000, 16666], [1000, 2000], 46, 200
    print(
        f"exudyn {exu.config.Version()}, scipy {scipy.__version__}, python {sys.version.split()[0]}, "
        f"{os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
        f"every case in a fresh process with OPENBLAS_NUM_THREADS=1 unless said otherwise "
        f"(solve_modes limits BLAS/MKL to 1 thread by default in any case)"
    )
    print(f"\n1.+3. Scaling, {N_MODES} lowest damped modes; peak memory of each phase is the process's peak resident set;")
    print("      limit: one splu of P(0) plus eigs on the same shift-invert operator (target exumodal / limit <= 3)")
    results = {}
    for model, model_sizes in (("chain", sizes), ("arm", arm_sizes)):
        for size in model_sizes:
            records = run(dict(kind="exumodal", model=model, size=size, factorizations=["superlu"], limit=True), timeout)
            results[model, size] = records
            print_scaling_row(model, records)

    print(f"\n2. Against Exudyn's ComputeODE2Eigenvalues(computeComplexEigenvalues=True) (dense); target >= {TARGET_SPEEDUP:g}x at n = 2000, "
          f"eigenvalues to {TARGET_AGREEMENT:g}")
    arm_elements = {1000: 166, 2000: 333}
    for model in ("chain", "arm"):
        for n in exudyn_sizes:
            size = n if model == "chain" else arm_elements.get(n, max(1, round((n / 3 - 1) / 2)))
            # exumodal's dense solver as a second reference where it takes seconds
            ours = run(dict(kind="exumodal", model=model, size=size, factorizations=["superlu"], dense=n <= 1000), 3 * timeout)
            theirs = run(dict(kind="exudyn", model=model, size=size), 3 * timeout)
            print_comparison(model, ours, theirs)
    print("   with the default BLAS threads (OPENBLAS_NUM_THREADS unset):")
    n = exudyn_sizes[0]
    print_comparison(
        "chain",
        run(dict(kind="exumodal", model="chain", size=n, factorizations=["superlu"]), timeout, threads_one=False),
        run(dict(kind="exudyn", model="chain", size=n), 3 * timeout, threads_one=False),
    )

    print(f"\n4. Factorization on a 3-D lattice of {side}^3 masses and springs (7-point Laplacian, 4 PD controllers): "
          f"solve_modes(factorization=...){'' if 'pardiso' in factorizations else '; pypardiso does not import: SuperLU only'}")
    records = run(dict(kind="exumodal", model="lattice", size=side, factorizations=factorizations), 4 * timeout)
    print(f"  n = {records.get('build', {}).get('coordinates', '?')}: build {_time(records.get('build'))}, linearize {_time(records.get('linearize'))} {_memory(records.get('linearize'))}")
    for factorization in factorizations:
        solve = records.get(f"solve {factorization}")
        if solve:
            print(f"  {factorization:8s} solve {_time(solve)} {_memory(solve)}, of which LU {solve['lu']:6.2f} s "
                  f"({solve['factorizations']} LU, {solve['ordering']}, fill {solve['fill'] / 1e6:.1f} M), {solve['applications']} applications")
    if all(f"solve {f}" in records for f in factorizations) and len(factorizations) == 2:
        superlu, pardiso = records["solve superlu"], records["solve pardiso"]
        print(f"  SuperLU / PARDISO: {superlu['seconds'] / pardiso['seconds']:.1f}x in time, {superlu['peak_mb'] / pardiso['peak_mb']:.1f}x in peak memory; "
              f"eigenvalues agree to {max_relative_difference(superlu['eigenvalues'], pardiso['eigenvalues']):.1e}")
    if records["error"]:
        print(f"  stopped: {records['error']}")

    print(f"\n5. Target: {N_MODES} lowest damped modes of a 100 000-coordinate controlled model, linearize + solve < {TARGET_SECONDS:g} s and < {TARGET_GB:g} GB")
    for model, size in (("chain", sizes[-1]), ("arm", arm_sizes[-1])):
        records = results[model, size]
        lin, solve = records.get("linearize"), records.get("solve superlu")
        coordinates = records.get("build", {}).get("coordinates", "?")
        if lin and solve:
            total, peak = lin["seconds"] + solve["seconds"], max(lin["peak_mb"], solve["peak_mb"]) / 1024
            verdict = "met" if total < TARGET_SECONDS and peak < TARGET_GB else "MISSED"
            verdict += " (--quick: not the target's size)" if arguments.quick else ""
            print(f"  {model:6s} n = {coordinates}: {total:7.2f} s, {peak:5.2f} GB: {verdict}")
        else:
            print(f"  {model:6s} n = {coordinates}: not solved ({records['error']}): MISSED")


def print_comparison(model, ours, theirs):
    coordinates = ours.get("build", {}).get("coordinates", "?")
    exudyn, lin, solve = theirs.get("exudyn"), ours.get("linearize"), ours.get("solve superlu")
    if not (exudyn and lin and solve):
        print(f"  {model:6s} n = {coordinates:>5}: no comparison (exumodal: {ours['error']}; Exudyn: {theirs['error']})")
        return
    total = lin["seconds"] + solve["seconds"]
    difference = max_relative_difference(exudyn["eigenvalues"], solve["eigenvalues"])
    print(
        f"  {model:6s} n = {coordinates:>5}: Exudyn {exudyn['seconds']:8.2f} s {_memory(exudyn)}; exumodal linearize + solve {total:6.2f} s: "
        f"Exudyn / exumodal = {exudyn['seconds'] / total:6.1f} (solve alone {exudyn['seconds'] / solve['seconds']:6.1f}); "
        f"{N_MODES} lowest eigenvalues differ by {difference:.1e} (relative; exumodal's error bound {solve['error_bound']:.0e})"
        + (f"; from exumodal's dense solver by {max_relative_difference(ours['dense']['eigenvalues'], solve['eigenvalues']):.1e}, "
           f"Exudyn's from it by {max_relative_difference(ours['dense']['eigenvalues'], exudyn['eigenvalues']):.1e}" if "dense" in ours else "")
    )


if __name__ == "__main__":
    main()

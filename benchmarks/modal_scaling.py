"""Large models against their limit: the sparse linearization and solve, as ratios measured in one run (issue 24).

The limit of each case, timed in the same process as exumodal:

- assembly: the same M, D, K built directly with numpy/scipy from the model's parameters (the chains and the
  lattice; the flexible arm's ANCF matrices have no such formula here), checked equal to exumodal's to 1e-12;
- ComputeItem: Exudyn's own per-object calls that any linearization needs, ``mbs.ComputeItem`` of each
  object's MassMatrix, JacobianODE2 and JacobianODE2_t where it offers them;
- LU: one ``scipy.sparse.linalg.splu`` of P(0) = K (bordered [[K, s G^T], [s G, 0]] where there are
  constraints), with the ordering exumodal uses;
- eigs: one ``scipy.sparse.linalg.eigs`` run on the companion shift-invert operator (unscaled), k = 2 n_modes + 4
  eigenvalues with their vectors, default ncv, tol 1e-12, a seeded start vector; its operator applications counted.

exumodal: ``linearize(mbs, sparse=True)`` against assembly + ComputeItem (target <= 1.5x), ``solve_modes`` against
LU + eigs (target <= 2.5x), both against all four (target <= 4x), each with its operator applications and LUs;
its eigenvalues against the limit's (target 1e-8), the process's peak resident memory (target < 4 GB). Then
exumodal against Exudyn's dense ``ComputeODE2Eigenvalues(computeComplexEigenvalues=True)`` at 1000 and 2000
coordinates (target >= 300x at 2000, eigenvalues to 1e-8), and SuperLU against PARDISO (pypardiso, where it
imports) on a 3-D lattice.

Cases: the uniform chain (1 kg, 100 N/m, 0.5 N s/m, 4 collocated PD controllers), the random chain of
benchmarks/frequency_response.py (0.5-2 kg, 5-20 kN/m, 3 collocated PD controllers) and the same with the
controllers non-collocated (each pushes the mass before the one it senses: non-symmetric K and D), the flexible
arm of examples/flexible_arm.py (ANCF with its hub constraint and PD torque), a cube of masses and springs.
Every case runs in a fresh subprocess with OPENBLAS_NUM_THREADS=1; peak memory is the process's peak resident
set (ru_maxrss), reset between phases through /proc/self/clear_refs; each phase starts after a full garbage
collection. Times are noisy on a shared 2-core machine: the ratios are of one run. Run: python benchmarks/modal_scaling.py [--quick].
"""

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

#: the targets of issue 24
TARGET_LINEARIZE, TARGET_SOLVE, TARGET_TOTAL, TARGET_AGREEMENT, TARGET_GB, TARGET_SPEEDUP = 1.5, 2.5, 4.0, 1e-8, 4.0, 300.0
#: the arm of examples/flexible_arm.py (an aluminium strip on a hub with a PD torque on the hub angle)
ARM = dict(length=1.0, EI=5.0, rhoA=0.25, hub_inertia=0.02, kp=20.0, kd=0.5, sensor="hub")
UNIFORM = dict(mass=1.0, stiffness=100.0, damping=0.5, kp=44.0, kd=4.8)
LATTICE = dict(stiffness=100.0, damping=0.5, kp=44.0, kd=4.8)
#: the limit's ARPACK tolerance and the extra eigenvalues it asks for beyond two per mode
LIMIT_TOLERANCE, LIMIT_MARGIN = 1e-12, 4


# --- the models, through Exudyn and directly ---------------------------------------------------------------------------


def chain_parameters(model, size):
    """Masses, springs, dampers (arrays of ``size``) and controllers [(sensor, actuator, kp, kd)] of a chain case."""
    import numpy as np

    if model == "chain":
        sensors = np.linspace(0, size - 1, 4).astype(int)
        return dict(
            masses=np.full(size, UNIFORM["mass"]), stiffness=np.full(size, UNIFORM["stiffness"]), damping=np.full(size, UNIFORM["damping"]),
            controllers=[(int(i), int(i), UNIFORM["kp"], UNIFORM["kd"]) for i in sensors],
        )
    rng = np.random.default_rng(23)  # benchmarks/frequency_response.py's random chain
    masses, stiffness = rng.uniform(0.5, 2.0, size), rng.uniform(5e3, 2e4, size)
    shift = 1 if model == "noncollocated chain" else 0
    sensors = (size // 4, size // 2, 3 * size // 4)
    return dict(masses=masses, stiffness=stiffness, damping=np.full(size, 0.5), controllers=[(i, i - shift, 200.0, 5.0) for i in sensors])


def _build(mbs, model, size):
    """Add the case's model to mbs and assemble it."""
    import numpy as np
    from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

    import exumodal
    from exumodal.models import chain, flexible_arm

    if model.endswith("chain"):
        p = chain_parameters(model, size)
        controllers = [dict(sensor=s, actuator=a, kp=kp, kd=kd) for s, a, kp, kd in p["controllers"]]
        chain.build(mbs, n=size, mass=p["masses"], stiffness=p["stiffness"], damping=p["damping"], force=0.0, controllers=controllers)
    elif model == "arm":
        flexible_arm.build(mbs, n_elements=size, **ARM)
    else:  # a cube of size**3 masses, springs to the 6 neighbours, the face z = 0 held by springs to ground
        ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
        markers = np.empty((size, size, size), dtype=int)
        for index in np.ndindex(markers.shape):
            node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.0], initialVelocities=[0.0]))
            mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
            markers[index] = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
        spring = dict(stiffness=LATTICE["stiffness"], damping=LATTICE["damping"])
        for first, second in _lattice_pairs(markers):
            mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[int(first), int(second)], **spring))
        for marker in markers[:, :, 0].ravel():
            mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, int(marker)], **spring))
        for marker in _lattice_corners(markers):
            exumodal.PDController(mbs, sensor=int(marker), kp=LATTICE["kp"], kd=LATTICE["kd"])
    mbs.Assemble()


def _lattice_pairs(grid):
    """The (first, second) entries of ``grid`` joined by a spring: neighbours along each axis."""
    import numpy as np

    pairs = [(np.moveaxis(grid, axis, 0)[:-1].ravel(), np.moveaxis(grid, axis, 0)[1:].ravel()) for axis in range(3)]
    return list(zip(np.concatenate([a for a, _ in pairs]), np.concatenate([b for _, b in pairs])))


def _lattice_corners(grid):
    return grid[[0, 0, -1, -1], [0, -1, 0, -1], -1]


def direct_matrices(model, size):
    """M, D, K of the case built directly (scipy.sparse csc), or None for the arm; the coordinates in Exudyn's order."""
    import numpy as np
    import scipy.sparse

    def springs(first, second, value, n):  # first < 0: to ground
        rows, columns, values = [], [], []
        for a, b in ((first, first), (second, second)):
            keep = a >= 0
            rows.append(a[keep]), columns.append(b[keep]), values.append(value[keep])
        keep = first >= 0
        rows += [first[keep], second[keep]]
        columns += [second[keep], first[keep]]
        values += [-value[keep], -value[keep]]
        return scipy.sparse.csc_array((np.concatenate(values), (np.concatenate(rows), np.concatenate(columns))), shape=(n, n))

    def controlled(A, controllers, which):
        rows, columns, gains = zip(*[(actuator, sensor, gain[which]) for sensor, actuator, *gain in controllers])
        return (A + scipy.sparse.csc_array((gains, (rows, columns)), shape=A.shape)).tocsc()

    if model.endswith("chain"):
        p = chain_parameters(model, size)
        first, second = np.arange(size) - 1, np.arange(size)
        M = scipy.sparse.diags_array(p["masses"], format="csc")
        K, D = springs(first, second, p["stiffness"], size), springs(first, second, p["damping"], size)
        return M, controlled(D, p["controllers"], 1), controlled(K, p["controllers"], 0)
    if model == "lattice":
        n = size**3
        grid = np.arange(n).reshape(size, size, size)
        pairs = np.array(_lattice_pairs(grid), dtype=int).T
        first = np.concatenate([pairs[0], np.full(size * size, -1)])
        second = np.concatenate([pairs[1], grid[:, :, 0].ravel()])
        controllers = [(int(c), int(c), LATTICE["kp"], LATTICE["kd"]) for c in _lattice_corners(grid)]
        K = springs(first, second, np.full(len(first), LATTICE["stiffness"]), n)
        D = springs(first, second, np.full(len(first), LATTICE["damping"]), n)
        return scipy.sparse.eye_array(n, format="csc"), controlled(D, controllers, 1), controlled(K, controllers, 0)
    return None


def compute_item_seconds(mbs):
    """Seconds of the ComputeItem calls any linearization makes: each object's MassMatrix, JacobianODE2, JacobianODE2_t
    where it offers them (what it offers is read before the timer)."""
    import exudyn as exu

    wanted = [exu.ComputeItemType.MassMatrix, exu.ComputeItemType.JacobianODE2, exu.ComputeItemType.JacobianODE2_t]
    calls = []
    for number in range(mbs.systemData.NumberOfObjects()):
        index = exu.ObjectIndex(number)
        offers = set(mbs.ComputeItem(index))
        for what in wanted:
            try:  # offered but not analytic (exumodal differentiates the LHS), or a point mass's sparse triplets: no call
                if what in offers and mbs.ComputeItem(index, what) is not None:
                    calls.append((index, what))
            except (exu.ExudynValueError, exu.InternalError):
                pass
    start = _collected_start()
    for index, what in calls:
        mbs.ComputeItem(index, what)
    return time.perf_counter() - start, len(calls)


# --- the child: one case in a fresh process -----------------------------------------------------------------------------


def _collected_start():
    """The timer's start of a phase, after a full collection: the collector's debt of the imports and the model
    build (after the 2000-mass chain's, a 45 ms collection of 94 000 objects) is paid before the phase, not by
    whichever phase allocates next (timeit, for the same reason, turns the collector off)."""
    gc.collect()
    return time.perf_counter()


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


def limit(lin, n_modes):
    """One splu of P(0) (bordered like exumodal's) and one eigs of 2 n_modes + 4 eigenvalues: seconds, applications,
    and the n_modes lowest eigenvalues of the upper half plane."""
    import numpy as np
    import scipy.sparse
    import scipy.sparse.linalg

    M, D, K, G = (scipy.sparse.csc_array(A) for A in (lin.M, lin.D, lin.K, lin.constraint_jacobian))
    m = G.shape[0]
    start = _collected_start()
    if m:
        scale = scipy.sparse.linalg.norm(K, 1) / scipy.sparse.linalg.norm(G, 1)
        zero = scipy.sparse.csc_array((m, m))
        P = scipy.sparse.block_array([[K, scale * G.T], [scale * G, zero]], format="csc")
        M, D = (scipy.sparse.block_diag([A, zero], format="csc") for A in (M, D))
        lu = scipy.sparse.linalg.splu(P, permc_spec="COLAMD")
    else:
        lu = scipy.sparse.linalg.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1, options=dict(SymmetricMode=True))
    factorized = time.perf_counter()
    size, applications = M.shape[0], 0

    def shift_invert(z):  # (A - 0 B)^-1 B [u; w] = [x; u], x = -P(0)^-1 (M w + D u)
        nonlocal applications
        applications += 1
        u, w = z[:size], z[size:]
        return np.concatenate([-lu.solve(M @ w + D @ u), u])

    operator = scipy.sparse.linalg.LinearOperator((2 * size, 2 * size), matvec=shift_invert, dtype=float)
    v0 = np.random.default_rng(1).standard_normal(2 * size)
    nu, _ = scipy.sparse.linalg.eigs(operator, k=2 * n_modes + LIMIT_MARGIN, which="LM", tol=LIMIT_TOLERANCE, v0=v0)
    seconds = time.perf_counter() - factorized
    values = 1.0 / nu
    upper = values[values.imag >= 0]
    return dict(lu=factorized - start, eigs=seconds, applications=applications, eigenvalues=_pairs(upper[np.argsort(np.abs(upper))][:n_modes]))


def _solve(lin, n_modes, factorization):
    """solve_modes with its operator applications and factorizations counted; the result and the counts."""
    import exumodal
    import exumodal.eigen.factorization as lu
    import exumodal.eigen.sparse as arnoldi

    counts = dict(applications=0, factorizations=0, lu=0.0)
    apply, factorize = arnoldi.ShiftInvert.__call__, lu.factorize

    def counted_apply(self, z):
        counts["applications"] += 1
        return apply(self, z)

    def timed_factorize(*args, **kwargs):
        start = time.perf_counter()
        factor = factorize(*args, **kwargs)
        counts["lu"] += time.perf_counter() - start
        counts["factorizations"] += 1
        counts.setdefault("ordering", factor.ordering)
        counts.setdefault("fill", factor.fill)
        return factor

    arnoldi.ShiftInvert.__call__, lu.factorize = counted_apply, timed_factorize
    try:
        start = _collected_start()
        result = exumodal.solve_modes(lin, n_modes=n_modes, factorization=factorization)
        counts["seconds"] = time.perf_counter() - start
    finally:
        arnoldi.ShiftInvert.__call__, lu.factorize = apply, factorize
    return result, counts


def _pairs(values):
    return [[float(value.real), float(value.imag)] for value in values]


def run_case(case, output):
    """Run one case, appending one JSON line per finished phase to ``output``."""
    import exudyn as exu
    import numpy as np
    import scipy.sparse.linalg

    import exumodal

    exu.config.printToConsole = False

    def report(**record):
        with open(output, "a") as stream:
            stream.write(json.dumps(record) + "\n")

    model, size, n_modes = case["model"], case["size"], case["n_modes"]
    mbs = exu.SystemContainer().AddSystem()
    start = time.perf_counter()
    _build(mbs, model, size)
    report(phase="build", seconds=time.perf_counter() - start, coordinates=mbs.systemData.ODE2Size(), reset=_reset_peak())
    if case["kind"] == "exudyn":
        start = _collected_start()
        values, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
        seconds = time.perf_counter() - start
        upper = values[values.imag >= 0]
        report(phase="exudyn", seconds=seconds, peak_mb=_peak_mb(), eigenvalues=_pairs(upper[np.argsort(np.abs(upper))][:n_modes]))
        return
    start = _collected_start()
    direct = direct_matrices(model, size)
    assembly = time.perf_counter() - start
    item_seconds, item_calls = compute_item_seconds(mbs)
    _reset_peak()
    start = _collected_start()
    lin = exumodal.linearize(mbs, sparse=True)
    report(phase="linearize", seconds=time.perf_counter() - start, peak_mb=_peak_mb(), coordinates=lin.size,
           constraints=lin.constraint_jacobian.shape[0], compute_item=item_seconds, compute_item_calls=item_calls,
           assembly=assembly if direct is not None else None)
    if direct is not None:  # the limit's matrices are exumodal's
        difference = max(scipy.sparse.linalg.norm(A - B, 1) / scipy.sparse.linalg.norm(A, 1) for A, B in zip(direct, (lin.M, lin.D, lin.K)))
        if difference > 1e-12:
            raise AssertionError(f"the directly built matrices differ from exumodal's by {difference:.1e}")
    if case.get("limit"):  # first: a solve that exceeds its time limit still leaves the limit measured
        report(phase="limit", **limit(lin, n_modes))
    for factorization in case["factorizations"]:
        _reset_peak()
        result, counts = _solve(lin, n_modes, factorization)
        values = result.eigenvalues
        report(phase=f"solve {factorization}", peak_mb=_peak_mb(), backward_error=float(result.backward_errors.max()),
               error_bound=float((result.error_bounds / np.abs(values)).max()), eigenvalues=_pairs(values), **counts)
        del result


# --- the parent: the cases, side by side ---------------------------------------------------------------------------------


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
            process = subprocess.run([sys.executable, __file__, "--case", json.dumps(case), "--output", str(output)],
                                     env=environment, timeout=timeout, capture_output=True, text=True)
            error = process.stderr.strip().splitlines()[-1] if process.returncode else None
        except subprocess.TimeoutExpired:
            error = f"not finished after {timeout:.0f} s"
        records = {}
        if output.exists():
            records = {record["phase"]: record for record in map(json.loads, output.read_text().splitlines())}
        records["error"], records["wall"] = error, time.perf_counter() - start
        return records


def max_relative_difference(reference, values):
    """The largest distance of an eigenvalue of either list to the nearest of the other, relative to its modulus
    (both ways: a mode found twice instead of another one shows)."""
    import numpy as np

    reference, values = (np.array([complex(*pair) for pair in pairs]) for pairs in (reference, values))
    distance = np.abs(reference[:, None] - values[None, :])
    return float(max((distance.min(axis=1) / np.abs(reference)).max(), (distance.min(axis=0) / np.abs(values)).max()))


def _verdict(value, target, below=True):
    return "met" if (value <= target if below else value >= target) else "MISSED"


def print_case(name, n_modes, records, factorization="superlu"):
    """The case's row: linearize, solve and both against the limit, memory, agreement."""
    lin, solve, bound = records.get("linearize"), records.get(f"solve {factorization}"), records.get("limit")
    coordinates = records.get("build", {}).get("coordinates", "?")
    print(f"  {name} n = {coordinates}, {n_modes} modes:")
    if lin:
        item = f"ComputeItem {lin['compute_item']:.2f} s ({lin['compute_item_calls']} calls)"
        if lin["assembly"] is not None:
            floor = lin["assembly"] + lin["compute_item"]
            print(f"    linearize {lin['seconds']:7.2f} s  against assembly {lin['assembly']:.2f} s + {item} = {floor:.2f} s: "
                  f"{lin['seconds'] / floor:5.2f}x (target {TARGET_LINEARIZE}x: {_verdict(lin['seconds'] / floor, TARGET_LINEARIZE)})")
        else:
            print(f"    linearize {lin['seconds']:7.2f} s  against {item} (no direct assembly): {lin['seconds'] / lin['compute_item']:5.2f}x")
    if solve and bound:
        floor = bound["lu"] + bound["eigs"]
        ratio = solve["seconds"] / floor
        print(f"    solve     {solve['seconds']:7.2f} s  ({solve['applications']} applications, {solve['factorizations']} LU) against "
              f"LU {bound['lu']:.2f} s + eigs {bound['eigs']:.2f} s ({bound['applications']} applications, 1 LU) = {floor:.2f} s: "
              f"{ratio:5.2f}x (target {TARGET_SOLVE}x: {_verdict(ratio, TARGET_SOLVE)})")
        if lin and lin["assembly"] is not None:
            total = (lin["seconds"] + solve["seconds"]) / (floor + lin["assembly"] + lin["compute_item"])
            print(f"    linearize + solve {lin['seconds'] + solve['seconds']:7.2f} s: {total:5.2f}x the whole limit (target {TARGET_TOTAL}x: "
                  f"{_verdict(total, TARGET_TOTAL)})")
        agreement = max_relative_difference(bound["eigenvalues"], solve["eigenvalues"])
        peak = max(lin["peak_mb"], solve["peak_mb"]) / 1024 if lin else solve["peak_mb"] / 1024
        print(f"    eigenvalues agree with the limit's to {agreement:.1e} (target {TARGET_AGREEMENT:g}: {_verdict(agreement, TARGET_AGREEMENT)}); "
              f"exumodal's largest relative error bound {solve['error_bound']:.0e}, backward error {solve['backward_error']:.0e}; "
              f"peak memory {peak:.2f} GB (target < {TARGET_GB:g}: {_verdict(peak, TARGET_GB)})")
    if records["error"]:
        print(f"    stopped: {records['error']}")
    sys.stdout.flush()


def print_comparison(model, ours, theirs):
    coordinates = ours.get("build", {}).get("coordinates", "?")
    exudyn, lin, solve = theirs.get("exudyn"), ours.get("linearize"), ours.get("solve superlu")
    if not (exudyn and lin and solve):
        print(f"  {model:6s} n = {coordinates:>5}: no comparison (exumodal: {ours['error']}; Exudyn: {theirs['error']})")
        return
    total = lin["seconds"] + solve["seconds"]
    difference = max_relative_difference(exudyn["eigenvalues"], solve["eigenvalues"])
    speedup = exudyn["seconds"] / total
    print(f"  {model:6s} n = {coordinates:>5}: Exudyn {exudyn['seconds']:7.2f} s, exumodal linearize + solve {total:5.2f} s: "
          f"{speedup:6.1f}x (solve alone {exudyn['seconds'] / solve['seconds']:6.1f}x); eigenvalues differ by {difference:.1e} "
          f"(exumodal's relative error bound {solve['error_bound']:.0e})", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only (a smoke run of a minute)")
    parser.add_argument("--only", nargs="+", metavar="MODEL:SIZE:MODES", help="only these cases of part 1, e.g. 'random chain:50000:12'")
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
    # the arm's coordinates: 3 (2 n_elements + 1); 166 and 1666 elements: 999 and 9999
    if arguments.quick:
        cases = [("chain", 1000, 20), ("random chain", 2000, 12), ("noncollocated chain", 2000, 12), ("arm", 166, 20)]
        exudyn_sizes, side, timeout = [300], 12, 120
    else:
        cases = [("chain", 1000, 20), ("chain", 10_000, 20), ("chain", 100_000, 20), ("random chain", 50_000, 12),
                 ("random chain", 100_000, 20), ("noncollocated chain", 50_000, 12), ("noncollocated chain", 100_000, 20),
                 ("arm", 166, 20), ("arm", 1666, 20)]
        exudyn_sizes, side, timeout = [1000, 2000], 46, 300
    if arguments.only:
        cases = [(model, int(size), int(n_modes)) for model, size, n_modes in (case.split(":") for case in arguments.only)]
    print(f"exudyn {exu.config.Version()}, scipy {scipy.__version__}, python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; every case in a fresh process, OPENBLAS_NUM_THREADS=1")
    print(f"\n1. Against the limit (linearize <= {TARGET_LINEARIZE}x assembly + ComputeItem, solve <= {TARGET_SOLVE}x LU + eigs, "
          f"both <= {TARGET_TOTAL}x; eigs: k = 2 n_modes + {LIMIT_MARGIN}, default ncv, tol {LIMIT_TOLERANCE:g})")
    for model, size, n_modes in cases:
        print_case(model, n_modes, run(dict(kind="exumodal", model=model, size=size, n_modes=n_modes, factorizations=["superlu"], limit=True), timeout))
    if arguments.only:
        return

    print(f"\n2. Against Exudyn's ComputeODE2Eigenvalues(computeComplexEigenvalues=True) (dense), 20 modes; target >= {TARGET_SPEEDUP:g}x "
          f"at n = 2000, eigenvalues to {TARGET_AGREEMENT:g}")
    for model in ("chain", "arm"):
        for n in exudyn_sizes:
            size = n if model == "chain" else round((n / 3 - 1) / 2)
            case = dict(model=model, size=size, n_modes=20)
            print_comparison(model, run(dict(case, kind="exumodal", factorizations=["superlu"]), timeout), run(dict(case, kind="exudyn"), 3 * timeout))

    print(f"\n3. A 3-D lattice of {side}^3 masses and springs (4 PD controllers), 20 modes: SuperLU"
          + (" and PARDISO" if "pardiso" in factorizations else " (pypardiso does not import: no PARDISO)"))
    records = run(dict(kind="exumodal", model="lattice", size=side, n_modes=20, factorizations=factorizations, limit=True), 4 * timeout)
    for factorization in factorizations:
        print_case(f"lattice, {factorization}", 20, records, factorization)
        solve = records.get(f"solve {factorization}")
        if solve:
            print(f"    of the solve, LU {solve['lu']:.2f} s ({solve['ordering']}, fill {solve['fill'] / 1e6:.1f} M)")


if __name__ == "__main__":
    main()

"""Independent references for the tests: hand-assembled matrices and a dense numpy eigen-solve."""

import numpy as np
from numpy.testing import assert_allclose
from pytest import approx


def add_chain(mbs, masses, springs, dampers):
    """Masses in a row, joined to each other and the first to ground, no load (models/chain.py); their coordinate markers."""
    from exumodal.models import chain

    return list(chain.build(mbs, n=len(masses), mass=masses, stiffness=springs, damping=dampers, force=0.0).markers)


def chain_matrices(masses, springs, dampers):
    """Hand-assembled M, D, K of a chain: element i joins mass i-1 (ground for i = 0) and mass i."""
    n = len(masses)

    def assemble(values):
        A = np.zeros((n, n))
        for i, value in enumerate(values):
            A[i, i] += value
            if i > 0:
                A[i - 1, i - 1] += value
                A[i - 1, i] -= value
                A[i, i - 1] -= value
        return A

    return np.diag(np.asarray(masses, dtype=float)), assemble(dampers), assemble(springs)


def companion_eigenvalues(M, D, K):
    """All 2n eigenvalues of the state matrix [[0, I], [-M^-1 K, -M^-1 D]], by numpy (M invertible)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    return np.linalg.eigvals(state)


def upper_half(eigenvalues):
    """One eigenvalue per conjugate pair (Im > 0), sorted."""
    eigenvalues = np.asarray(eigenvalues)
    return np.sort_complex(eigenvalues[eigenvalues.imag > 0])


def read_rrd(path):
    """Read a Rerun file back with Rerun's own reader: {"<entity path>/<series name>": (times [s], values)} of its scalar series.

    exumodal logs a group (coordinates, velocities, ...) as one entity with a row of scalars per
    time and the series' names in a static ``SeriesLines`` (``SeriesPoints`` for the modes at chosen times); each
    column becomes one series here.
    """
    import rerun as rr

    names, columns = {}, {}
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        for kind in ("SeriesLines:names", "SeriesPoints:names"):
            if kind in batch.schema.names:
                names[chunk.entity_path] = batch.column(kind).to_pylist()[0]
        if "Scalars:scalars" in batch.schema.names:
            times = batch.column("time").cast("int64").to_numpy() / 1e9
            rows = batch.column("Scalars:scalars").to_pylist()
            columns.setdefault(chunk.entity_path, []).append((times, np.array(rows, dtype=float)))
    series = {}
    for entity, parts in columns.items():
        times = np.concatenate([t for t, _ in parts])
        values = np.concatenate([v for _, v in parts])
        order = np.argsort(times, kind="stable")
        for k, name in enumerate(names[entity]):
            series[f"{entity}/{name}"] = (times[order], values[order, k])
    return series


def rrd_entities(path):
    """The entity paths of a Rerun file and the component columns logged to each (static and temporal), by Rerun's reader."""
    import rerun as rr

    entities = {}
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        entities.setdefault(chunk.entity_path, set()).update(chunk.to_record_batch().schema.names)
    return entities


def rrd_verifies(path):
    """True if ``rerun rrd verify`` accepts the file."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    return done.returncode == 0


def blueprint_views(path):
    """The views of a Rerun file's default blueprint: [(kind, title, origin)], by Rerun's reader.

    exumodal sends a stream's blueprint again with each run it logs, each one holding the views of
    all runs so far; the viewer takes the last one sent, which is the one with the most views.
    """
    import rerun as rr

    reader = rr.chunk.RrdReader(str(path))
    blueprints = []
    for store in reader.blueprints():
        views = []
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            if "ViewBlueprint:space_origin" in batch.schema.names:
                kind, title, origin = (batch.column(f"ViewBlueprint:{name}").to_pylist()[-1][0] for name in ("class_identifier", "display_name", "space_origin"))
                views.append((kind, title, origin))
        blueprints.append(views)
    return max(blueprints, key=len)


def rrd_components(path, entity, component):
    """{time or sequence value: the rows' values} of one component of one entity, e.g. ("/run/scene/masses", "Points3D:positions")."""
    import rerun as rr

    rows = {}
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        index = next((name for name in ("time", "mode_phase") if name in batch.schema.names), None)
        keys = [None] * batch.num_rows if index is None else batch.column(index).cast("int64").to_pylist()
        for key, value in zip(keys, batch.column(component).to_pylist()):
            rows[key if key is None or index == "mode_phase" else key / 1e9] = value
    return rows


def timeline_components(path, entity, component, timeline):
    """{timeline value: the component's rows} of one entity, by Rerun's reader."""
    import rerun as rr

    rows = {}
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            keys = batch.column(timeline).cast("int64").to_pylist() if timeline in batch.schema.names else [None] * batch.num_rows
            rows.update(zip(keys, batch.column(component).to_pylist()))
    return rows


def assert_same_modes(actual, expected, rtol=1e-10):
    """Two solves of one system agree: eigenvalues to ``rtol`` relative, the same kinds, shapes equal up to scale.

    ``rtol`` is the caller's stated tolerance: 1e-10 for well-conditioned modes, more where a mode is ill-conditioned
    (the flexible arm's lowest has a relative condition number of 1e10: a backward-stable solve is only about
    1e10 eps = 2e-6 accurate there), never the results' own error bounds, which could be wrong. What the bounds
    promise is checked separately: each result lies within its bound of the exact eigenvalue, so the two differ by at
    most the sum of their bounds."""
    assert_allclose(actual.eigenvalues, expected.eigenvalues, rtol=rtol, atol=0)
    assert np.all(np.abs(actual.eigenvalues - expected.eigenvalues) <= actual.error_bounds + expected.error_bounds)
    assert actual.kinds == expected.kinds
    for shape, reference in zip(actual.shapes.T, expected.shapes.T):
        mac = abs(np.vdot(reference, shape)) / (np.linalg.norm(reference) * np.linalg.norm(shape))
        assert mac == approx(1.0, abs=1e-6)

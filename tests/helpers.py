"""Independent references for the tests: hand-assembled matrices and a dense numpy eigen-solve."""

import numpy as np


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
    time and the series' names in a static ``SeriesLines``; each column becomes one series here.
    """
    import rerun as rr

    names, columns = {}, {}
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        if "SeriesLines:names" in batch.schema.names:
            names[chunk.entity_path] = batch.column("SeriesLines:names").to_pylist()[0]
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

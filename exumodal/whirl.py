"""Whirl of the modes of a spinning rotor: forward or backward, from the sense of each mode's lateral orbit.

A mode x(t) = Re(phi e^(lambda t)) of a body spinning at Omega about the axis
e (written in spatial increments, :func:`exumodal.linearize`) moves its node
and its axis on elliptic orbits across e. With lateral axes a, b (a x b = e),
a point whose lateral components are (phi_a, phi_b) goes round e in the sense
of Im(phi_a conj(phi_b)) (for Im lambda > 0: positive is the sense of the
spin). The whirl is that sense of the mode's orbital angular momentum about
e, the translation's weighted by the body's mass and the axis's tilt
(d = theta x e: d_a = theta . b, d_b = -theta . a) by its transverse moment
of inertia (both from M):

    h = m Im(t_a conj(t_b)) + I_t Im(d_a conj(d_b)),

summed over the spinning bodies: ``"forward"`` if h > 0 (with the spin),
``"backward"`` if h < 0, ``""`` for a real eigenvalue, a mode without
lateral motion of a spinning body, or a linear orbit (|h| below 1e-8 of the
orbit's size m |t|^2 + I_t |d|^2). Bodies in body-frame increments are not
read: their orbits are seen from the spinning body.

A repeated eigenvalue (isotropic bearings: the cylindrical modes) has a plane
of shapes, whose orbits are any ellipse; :func:`circular_basis` chooses the
two of extreme h in it, a forward and a backward circular whirl, as rotor
engineers read them.
"""

import numpy as np

#: an orbit whose angular momentum is below this fraction of its size is a line (no sense)
_LINEAR = 1e-8
# relative distance of eigenvalues that count as one repeated eigenvalue (as the dense solver's shapes do)
_REPEATED = 1e-8
_AXES = ("tx", "ty", "tz", "rx", "ry", "rz")


def _lateral_axes(spin):
    """Unit vectors e = spin / |spin| and a, b across it, with a x b = e."""
    e = spin / np.linalg.norm(spin)
    a = np.cross(e, np.eye(3)[np.argmin(np.abs(e))])
    a /= np.linalg.norm(a)
    return e, a, np.cross(e, a)


def _orbit_rows(lin):
    """(weight, row_a, row_b) per spinning body and part (translation, tilt): row_a @ x and row_b @ x are a shape x's
    lateral components (t_a, t_b or d_a, d_b), weight the body's mass or transverse moment of inertia."""
    spinning = [node for node, frame in lin.rotation_frames.items() if frame == "spatial" and np.any(lin.spins[node])]
    index = {str(label): i for i, label in enumerate(lin.labels)} if spinning else {}
    rows = []
    for node in spinning:
        spin = lin.spins[node]
        _, a, b = _lateral_axes(spin)
        for axes, (along_a, along_b) in ((_AXES[:3], (a, b)), (_AXES[3:], (b, -a))):
            present = [(k, index[f"node{node}/{axis}"]) for k, axis in enumerate(axes) if f"node{node}/{axis}" in index]
            if not present:  # eliminated by the constraints: the other part shows the orbit
                continue
            at = [row for _, row in present]
            block = np.zeros((3, 3))
            block[np.ix_([k for k, _ in present], [k for k, _ in present])] = _dense(lin.M, at)
            row_a, row_b = np.zeros(lin.size), np.zeros(lin.size)
            row_a[at], row_b[at] = [along_a[k] for k, _ in present], [along_b[k] for k, _ in present]
            rows.append((block[0, 0] if axes[0] == "tx" else a @ block @ a, row_a, row_b))
    return rows


def whirl(lin, eigenvalues, right):
    """Per mode ``"forward"``, ``"backward"`` or ``""`` (see the module); all ``""`` where nothing spins in space.

    Parameters
    ----------
    lin : LinearizedSystem
        The linearization the modes are of.
    eigenvalues : numpy.ndarray
        lambda per mode.
    right : numpy.ndarray
        The right eigenvectors per mode (columns) in the linearization's coordinates (``lin.labels``).

    Returns
    -------
    tuple of str
    """
    momentum, size = np.zeros(len(eigenvalues)), np.zeros(len(eigenvalues))
    for weight, row_a, row_b in _orbit_rows(lin):
        along_a, along_b = row_a @ right, row_b @ right
        momentum += weight * np.imag(along_a * along_b.conj())
        size += weight * (np.abs(along_a) ** 2 + np.abs(along_b) ** 2)
    return tuple(
        "" if value.imag == 0 or scale == 0 or abs(h) <= _LINEAR * scale else ("forward" if h > 0 else "backward")
        for value, h, scale in zip(eigenvalues, momentum, size)
    )


def circular_basis(lin, eigenvalues, kinds, right):
    """A change of basis (modes x modes) that makes each repeated oscillatory eigenvalue's shapes circular whirls.

    Within the plane of shapes of a repeated eigenvalue (the columns of ``right`` of one group, in
    ``lin``'s coordinates) the orbital angular momentum is a Hermitian form c^H H c and the orbit's size
    c^H S c; the eigenvectors of H c = mu S c in the range of S are the shapes of extreme whirl, forward and
    backward, and S's null space (no lateral motion: an axial mode at the same frequency) is kept apart. The
    identity where nothing spins in space.
    """
    count = len(eigenvalues)
    basis = np.eye(count, dtype=complex)
    rows = _orbit_rows(lin)
    if not rows:
        return basis
    start = 0
    while start < count:
        stop = start + 1
        while stop < count and kinds[stop] == kinds[start] == "oscillatory" and abs(eigenvalues[stop] - eigenvalues[start]) <= _REPEATED * abs(eigenvalues[start]):
            stop += 1
        if stop - start > 1:
            group = right[:, start:stop]
            H = np.zeros((stop - start,) * 2, dtype=complex)
            S = np.zeros_like(H)
            for weight, row_a, row_b in rows:
                P, Q = row_a @ group, row_b @ group
                H += weight * (np.outer(Q.conj(), P) - np.outer(P.conj(), Q)) / 2j
                S += weight * (np.outer(P.conj(), P) + np.outer(Q.conj(), Q))
            sizes, vectors = np.linalg.eigh(S)
            moving = sizes > 1e-12 * sizes.max(initial=0.0)  # the combinations that move a spinning body across its axis
            if moving.any():
                scaled = vectors[:, moving] / np.sqrt(sizes[moving])
                _, rotation = np.linalg.eigh(scaled.conj().T @ H @ scaled)
                # forward (largest h) first, then what has no lateral motion (an axial mode of the same frequency)
                basis[start:stop, start:stop] = np.hstack([scaled @ rotation[:, ::-1], vectors[:, ~moving]])
        start = stop
    return basis


def _dense(M, rows):
    """M[rows][:, rows] as a numpy array (M dense or sparse)."""
    block = M[np.ix_(rows, rows)] if isinstance(M, np.ndarray) else M[rows][:, rows].toarray()
    return np.asarray(block, dtype=float)

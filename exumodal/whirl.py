"""Whirl of the modes of a spinning rotor: forward or backward, from the sense of each mode's lateral orbit.

A mode x(t) = Re(phi e^(lambda t)) of a body spinning at Omega about the axis
e (written in spatial increments, :func:`exumodal.linearize`) moves its node
and its axis on elliptic orbits across e. With lateral axes a, b (a x b = e),
a point whose lateral components are (phi_a, phi_b) goes round e in the sense
of Im(phi_a conj(phi_b)) (for Im lambda > 0: positive is the sense of the
spin). The whirl is that sense of the mode's orbital angular momentum about
e, the translation's weighted by the body's mass and the axis's tilt
(theta x e) by its transverse moment of inertia (both from M):

    h = m Im(t_a conj(t_b)) + I_t Im(d_a conj(d_b)),   d = theta x e,

summed over the spinning bodies: ``"forward"`` if h > 0 (with the spin),
``"backward"`` if h < 0, ``""`` for a real eigenvalue, a mode without
lateral motion of a spinning body, or a linear orbit (|h| below 1e-8 of the
orbit's size m |t|^2 + I_t |d|^2). Bodies in body-frame increments are not
read: their orbits are seen from the spinning body.
"""

import numpy as np

#: an orbit whose angular momentum is below this fraction of its size is a line (no sense)
_LINEAR = 1e-8
_AXES = ("tx", "ty", "tz", "rx", "ry", "rz")


def _lateral_axes(spin):
    """Unit vectors a, b across the spin axis e = spin / |spin|, with a x b = e."""
    e = spin / np.linalg.norm(spin)
    a = np.cross(e, np.eye(3)[np.argmin(np.abs(e))])
    a /= np.linalg.norm(a)
    return e, a, np.cross(e, a)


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
    index = {str(label): i for i, label in enumerate(lin.labels)}
    momentum, size = np.zeros(len(eigenvalues)), np.zeros(len(eigenvalues))
    for node, frame in lin.rotation_frames.items():
        spin = lin.spins[node]
        if frame != "spatial" or not np.any(spin):
            continue
        e, a, b = _lateral_axes(spin)
        rows = [index.get(f"node{node}/{axis}") for axis in _AXES]
        for part, weight_of in ((slice(0, 3), lambda M: M[0, 0]), (slice(3, 6), lambda M: a @ M @ a)):
            present = [(k, row) for k, row in enumerate(rows[part]) if row is not None]
            if not present:  # eliminated by the constraints: the other part shows the orbit
                continue
            motion = np.zeros((3, len(eigenvalues)), dtype=complex)
            for k, row in present:
                motion[k] = right[row]
            block = np.zeros((3, 3))
            at = [row for _, row in present]
            block[np.ix_([k for k, _ in present], [k for k, _ in present])] = _dense(lin.M, at)
            weight = weight_of(block)
            lateral = motion if part.start == 0 else np.cross(motion.T, e).T  # the tilt moves the axis by theta x e
            along_a, along_b = a @ lateral, b @ lateral
            momentum += weight * np.imag(along_a * along_b.conj())
            size += weight * (np.abs(along_a) ** 2 + np.abs(along_b) ** 2)
    senses = []
    for value, h, scale in zip(eigenvalues, momentum, size):
        if value.imag == 0 or abs(h) <= _LINEAR * scale or scale == 0:
            senses.append("")
        else:
            senses.append("forward" if h > 0 else "backward")
    return tuple(senses)


def _dense(M, rows):
    """M[rows][:, rows] as a numpy array (M dense or sparse)."""
    block = M[np.ix_(rows, rows)] if isinstance(M, np.ndarray) else M[rows][:, rows].toarray()
    return np.asarray(block, dtype=float)

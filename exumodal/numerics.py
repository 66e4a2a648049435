"""Numerical conventions shared by the linearization and the solvers."""

import numpy as np

#: the seed of every random number exumodal draws (probes of a model's state, Arnoldi start vectors, norm
#: estimates): the same model gives the same numbers, run after run
SEED = 20261213


def random_generator(offset=0):
    """A numpy random generator seeded with :data:`SEED` + ``offset`` (an offset per item probed on its own)."""
    return np.random.default_rng(SEED + offset)

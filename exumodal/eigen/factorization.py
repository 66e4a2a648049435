"""One sparse LU factorization of P(sigma), solved with many right-hand sides: SuperLU by default, PARDISO optionally.

The ordering matters more than the solver once meshes are 3-D. Measured
(20 modes at sigma = 0 of FE-like non-symmetric problems, one BLAS thread;
``python benchmarks/modal_scaling.py`` repeats the comparison on a 3-D mesh):
SuperLU with ``MMD_AT_PLUS_A`` was fastest on matrices that need no pivoting
(2-D, n = 100 000: 3.8 s against COLAMD's 5.3 s), but blew up on a bordered
matrix [[P, s G^T], [s G, 0]], whose zero block needs row exchanges: there
``COLAMD`` is used. PARDISO (``pip install exumodal[fast]``: pypardiso with
MKL) was 6x faster than SuperLU on a 3-D mesh (14 s against 88 s, n = 99 452);
it takes real matrices only, so a complex shift falls back to SuperLU.
"""

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import InputTypeError, ModelError, ParameterError

#: the factorizations :func:`factorize` knows
METHODS = ("superlu", "pardiso")


class SuperLU:
    """scipy's SuperLU: ``MMD_AT_PLUS_A`` with a preference for diagonal pivots, ``COLAMD`` where the matrix is bordered."""

    def __init__(self, matrix, bordered):
        options = dict(permc_spec="COLAMD") if bordered else dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1, options=dict(SymmetricMode=True))
        self.ordering = options["permc_spec"]
        self._lu = scipy.sparse.linalg.splu(scipy.sparse.csc_array(matrix), **options)
        self.dtype = self._lu.U.dtype
        self.fill = self._lu.L.nnz + self._lu.U.nnz

    def solve(self, rhs, transpose=False):
        trans = "T" if transpose else "N"
        if np.iscomplexobj(rhs) and not np.iscomplexobj(self._lu.U.data):
            return self._lu.solve(np.ascontiguousarray(rhs.real), trans=trans) + 1j * self._lu.solve(np.ascontiguousarray(rhs.imag), trans=trans)
        return self._lu.solve(rhs, trans=trans)


class Pardiso:
    """MKL PARDISO through pypardiso (real matrices), its solve phase called directly.

    pypardiso's own ``solve`` hashes and checks the matrix again at every call.
    """

    def __init__(self, matrix):
        import pypardiso  # an optional dependency: exumodal[fast]

        self._matrix = scipy.sparse.csr_matrix(matrix)
        self._matrix.sort_indices()
        self._solver = pypardiso.PyPardisoSolver()
        try:
            self._solver.factorize(self._matrix)
        except pypardiso.pardiso_wrapper.PyPardisoError as error:
            raise RuntimeError(str(error)) from error
        if self._solver.get_iparm(14):  # iparm(14): pivots PARDISO perturbed: a singular or nearly singular matrix
            raise RuntimeError(f"PARDISO perturbed {self._solver.get_iparm(14)} pivots")
        self.ordering = "METIS (PARDISO)"
        self.dtype = np.dtype(float)
        self.fill = int(self._solver.get_iparm(18))  # iparm(18): non-zeros in the factors

    def _solve_real(self, rhs, transpose):
        solver = self._solver
        solver.set_iparm(12, 2 if transpose else 0)  # iparm(12): 2 solves A^T x = b
        solver.set_phase(33)
        return solver._call_pardiso(self._matrix, np.asfortranarray(rhs, dtype=float))

    def solve(self, rhs, transpose=False):
        if np.iscomplexobj(rhs):
            return self._solve_real(rhs.real, transpose) + 1j * self._solve_real(rhs.imag, transpose)
        return self._solve_real(rhs, transpose)

    def __del__(self):
        solver = getattr(self, "_solver", None)
        if solver is not None:
            solver.free_memory(everything=True)


def factorize(matrix, method="superlu", bordered=False):
    """Factorize a sparse square matrix once for many solves.

    Parameters
    ----------
    matrix : scipy.sparse matrix
        P(sigma), or the bordered [[P, s G^T], [s G, 0]]; real or complex.
    method : str
        ``"superlu"`` (default) or ``"pardiso"`` (needs ``exumodal[fast]``;
        a complex matrix is factorized by SuperLU).
    bordered : bool
        Whether the matrix has a zero block that needs pivoting (SuperLU's ordering).

    Returns
    -------
    SuperLU or Pardiso
        With ``solve(rhs, transpose=False)``, ``ordering``, ``fill``.

    Raises
    ------
    ModelError
        If the matrix is singular.
    """
    if not isinstance(method, str):
        raise InputTypeError(f"solve_modes: factorization must be one of {METHODS}, got {method!r}")
    if method not in METHODS:
        raise ParameterError(f"solve_modes: factorization must be one of {METHODS}, got {method!r}")
    try:
        if method == "pardiso" and not np.iscomplexobj(matrix.data):
            try:
                return Pardiso(matrix)
            except ImportError as error:
                raise ParameterError(
                    "solve_modes: factorization='pardiso' needs pypardiso and MKL: pip install 'exumodal[fast]'"
                ) from error
        return SuperLU(matrix, bordered)
    except RuntimeError as error:  # SuperLU: "Factor is exactly singular"; PARDISO raises its own subclass
        raise ModelError(f"solve_modes: P(sigma) is singular: {error}") from error

"""SLEPc's polynomial eigen-solver for the sparse problem: TOAR with shift-and-invert, under MPI.

The same quadratic problem as :mod:`.sparse` (constraints bordered, G scaled
by s = ||K||_1 / ||G||_1: :class:`~exumodal.eigen.sparse.BorderedPencil`)
goes to SLEPc's PEP as P(lambda) = K + lambda D + lambda^2 M, its matrices
distributed by rows over the MPI processes (PETSc's default split), the
spectral transformation factorizing P(sigma) with MUMPS where PETSc has it
(else SuperLU_dist, else PETSc's own LU, which runs on one process only).
Run a script under ``mpiexec -n N python script.py``: every process builds and
linearizes the model (each holds the scipy matrices) and calls
:func:`exumodal.solve_modes`; every process gets the same eigenpairs and so
the same ``ModalResult``.

slepc4py is not a dependency of exumodal (see :data:`INSTALL`). A real PETSc
build takes real shifts only; a complex shift needs PETSc's complex build.

PEP computes right eigenvectors only. The left ones, for the condition numbers
and error bounds, come from a second TOAR run on the transposed problem
P(lambda)^T (its own LU of P(sigma)^T), asked for some more eigenvalues, as
the Arnoldi solver gets them. That run is also the completeness check: both
runs converge independently to the eigenvalues nearest sigma, and the band
(every eigenvalue found) reaches as far as they agree: it ends before a left
eigenvalue with no right partner (one the right run missed); a right one with
no left partner inside the modes asked for (a cluster such as rigid-body
modes split by round-off) is refused. Both eigenvectors are then refined by
residual inverse iteration with SLEPc's LU of P(sigma) (as in :mod:`.sparse`,
whose extra per-mode factorizations for modes far from sigma are not made here).
"""

import numpy as np
import scipy.optimize
import scipy.sparse

from ..errors import ModelError, ParameterError
from ..results import Band
from .pencil import Eigenpairs
from .refinement import refined
from .sparse import RIGID_ADVICE, BorderedPencil, _check_columns, _modes_inside

#: how to get slepc4py; named in the error when it cannot be imported
INSTALL = (
    "solver='slepc' needs slepc4py and petsc4py, which exumodal does not install: "
    "Debian/Ubuntu: apt-get install python3-slepc4py-real python3-petsc4py-real (PETSc with MUMPS, for the system "
    "Python and its numpy < 2: a venv with --system-site-packages, numpy<2, pyarrow<22), then "
    "export PETSC_DIR=/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real SLEPC_DIR=/usr/lib/slepcdir/slepc3.18/x86_64-linux-gnu-real; "
    "conda: conda install -c conda-forge petsc4py slepc4py; "
    "pip install petsc4py slepc4py builds PETSc from source (about 30 min, no MUMPS); "
    "or use solver='arnoldi'"
)
# the relative residual TOAR converges each eigenpair to
_TOLERANCE = 1e-13
_ITERATIONS = 1000
# the parallel direct solvers preferred for the LU of P(sigma), in this order
_DIRECT = ("mumps", "superlu_dist")
# a right and a left eigenvalue of the same mode agree to this (relative) before they are refined together
_MATCH = 1e-3


def partners(values, left_values):
    """Per right eigenvalue the index of its left one, -1 where none is: an assignment (nearest in all), kept where
    it is unambiguous: the left eigenvalue nearer than half the right one's distance to the others (or _MATCH)."""
    rows, columns = scipy.optimize.linear_sum_assignment(np.abs(values[:, None] - left_values[None, :]))
    distance = np.abs(values[:, None] - values[None, :])
    np.fill_diagonal(distance, np.inf)
    allowed = np.maximum(_MATCH * np.abs(values), 0.5 * distance.min(axis=1, initial=np.inf))
    partner = np.full(len(values), -1)
    good = np.abs(values[rows] - left_values[columns]) <= allowed[rows]
    partner[rows[good]] = columns[good]
    return partner


def _slepc():
    """petsc4py's PETSc and slepc4py's SLEPc, initialized; an ImportError naming the install routes if missing."""
    try:
        import petsc4py
        import slepc4py
    except ImportError as error:
        raise ImportError(INSTALL) from error
    try:
        petsc4py.init()
        slepc4py.init()
        from petsc4py import PETSc
        from slepc4py import SLEPc
    except (ImportError, ValueError) as error:  # ValueError: built for another numpy ("numpy.dtype size changed")
        raise ImportError(f"petsc4py or slepc4py does not load ({error}): Debian's are built for numpy < 2; {INSTALL}") from error
    return PETSc, SLEPc


def _distributed(PETSc, A):
    """A scipy sparse matrix as a PETSc AIJ matrix on COMM_WORLD, each process given its rows of PETSc's default split."""
    comm = PETSc.COMM_WORLD
    A = scipy.sparse.csr_array(A)
    A.sort_indices()
    size, rank, rows = comm.getSize(), comm.getRank(), A.shape[0]
    start = rank * (rows // size) + min(rank, rows % size)
    local = rows // size + (rank < rows % size)
    block = A[start : start + local]
    csr = (block.indptr.astype(PETSc.IntType), block.indices.astype(PETSc.IntType), block.data.astype(PETSc.ScalarType))
    matrix = PETSc.Mat().createAIJ(size=((local, rows), (local, rows)), csr=csr, comm=comm)
    matrix.assemble()
    return matrix


def _factor_package(PETSc):
    """The LU package of P(sigma): the first of :data:`_DIRECT` that PETSc has, else its own (one process only)."""
    for package in _DIRECT:
        if PETSc.Sys.hasExternalPackage(package):
            return package
    if PETSc.COMM_WORLD.getSize() > 1:
        raise ModelError(
            f"solve_modes: solver='slepc' on {PETSc.COMM_WORLD.getSize()} MPI processes needs a PETSc with MUMPS or "
            "SuperLU_dist for the LU of P(sigma) (this one has neither): run on one process or install such a PETSc"
        )
    return "petsc"


def _toar(PETSc, SLEPc, pencil, k, sigma, transpose):
    """The k eigenpairs nearest sigma of P(lambda) (or of P(lambda)^T) by TOAR with shift-and-invert.

    Returns the converged eigenvalues (sorted by distance to sigma, at most k), their eigenvectors (the same on
    every process) and the solver, whose spectral transformation holds the LU of P(sigma) (destroy it).
    """
    matrices = [A.T if transpose else A for A in (pencil.K, pencil.D, pencil.M)]
    operators = [_distributed(PETSc, A) for A in matrices]
    pep = SLEPc.PEP().create(PETSc.COMM_WORLD)
    pep.setOperators(operators)
    pep.setProblemType(SLEPc.PEP.ProblemType.GENERAL)
    pep.setType(SLEPc.PEP.Type.TOAR)
    pep.setDimensions(nev=k)
    pep.setTarget(sigma)
    pep.setWhichEigenpairs(SLEPc.PEP.Which.TARGET_MAGNITUDE)
    pep.setTolerances(tol=_TOLERANCE, max_it=_ITERATIONS)
    transformation = pep.getST()
    transformation.setType(SLEPc.ST.Type.SINVERT)
    ksp = transformation.getKSP()
    ksp.setType(PETSc.KSP.Type.PREONLY)
    ksp.getPC().setType(PETSc.PC.Type.LU)
    ksp.getPC().setFactorSolverType(_factor_package(PETSc))
    try:
        pep.solve()
    except PETSc.Error as error:
        raise ModelError(f"solve_modes: SLEPc's solve near sigma = {sigma} failed (a singular P(sigma) fails in its LU): {error}") from error
    count = min(pep.getConverged(), k)
    real, imaginary = operators[0].createVecs()
    gather = _gatherer(PETSc, real)
    values, vectors = np.zeros(count, dtype=complex), np.zeros((pencil.M.shape[0], count), dtype=complex)
    for i in range(count):
        values[i] = pep.getEigenpair(i, real, imaginary)
        vectors[:, i] = gather(real) + 1j * gather(imaginary)
    for item in operators + [real, imaginary]:
        item.destroy()
    order = np.argsort(np.abs(values - sigma), kind="stable")
    return values[order], vectors[:, order], pep


def _gatherer(PETSc, vector):
    """A function giving the entries of a distributed vector laid out as ``vector`` on every process."""
    scatter, whole = PETSc.Scatter.toAll(vector)

    def gather(distributed):
        scatter.scatter(distributed, whole, addv=PETSc.InsertMode.INSERT_VALUES, mode=PETSc.ScatterMode.FORWARD)
        return whole.getArray().copy()

    return gather


class _Factor:
    """The distributed LU of P(sigma) that SLEPc's shift-and-invert made, solving numpy right-hand sides (the same on
    every process) as the factors of :mod:`.factorization` do."""

    def __init__(self, PETSc, pep):
        self._ksp = pep.getST().getKSP()
        self._rhs, self._solution = self._ksp.getOperators()[0].createVecs()
        self._rows = slice(*self._rhs.getOwnershipRange())
        self._gather = _gatherer(PETSc, self._solution)
        self._complex = np.iscomplexobj(np.zeros(1, PETSc.ScalarType))

    def _solved(self, column, transpose):
        self._rhs.setArray(column[self._rows])
        (self._ksp.solveTranspose if transpose else self._ksp.solve)(self._rhs, self._solution)
        return self._gather(self._solution)

    def solve(self, rhs, transpose=False):
        """P(sigma)^-1 rhs (or P(sigma)^-T rhs) for a vector or the columns of a matrix."""
        rhs = np.asarray(rhs)
        columns = rhs.reshape(rhs.shape[0], -1)
        solution = np.zeros(columns.shape, dtype=np.result_type(rhs.dtype, float))
        for j, column in enumerate(columns.T):
            if self._complex or not np.iscomplexobj(column):
                solution[:, j] = self._solved(column, transpose)
            else:
                solution[:, j] = self._solved(column.real, transpose) + 1j * self._solved(column.imag, transpose)
        return solution.reshape(rhs.shape)


def slepc_eigenpairs(lin, n_modes, sigma, which):
    """Eigenvalues with right and left eigenvectors enough for the ``n_modes`` modes asked for, and the band they fill.

    Parameters
    ----------
    lin : LinearizedSystem
        Sparse, with or without constraints (bordered).
    n_modes : int
    sigma : float or complex or None
        The shift (None: 0); complex only in PETSc's complex build.
    which : str
        ``"smallest"`` or ``"nearest"``, as for :func:`exumodal.solve_modes`.

    Returns
    -------
    Eigenpairs
        As :func:`exumodal.eigen.sparse.arnoldi_eigenpairs` returns them, the same on every MPI process.

    Raises
    ------
    ImportError
        If slepc4py or petsc4py cannot be imported (:data:`INSTALL`).
    ParameterError
        If sigma is complex and PETSc real.
    ModelError
        If P(sigma) cannot be factorized, the two runs disagree on an eigenvalue among those asked for, or TOAR
        does not converge.
    """
    PETSc, SLEPc = _slepc()
    if sigma is None:
        sigma = 0.0
    if np.iscomplexobj(sigma) and not np.iscomplexobj(np.zeros(1, PETSc.ScalarType)):
        raise ParameterError(
            f"solve_modes: solver='slepc' with a real PETSc takes a real shift, got sigma={sigma}: use PETSc's complex "
            "build (apt-get install python3-slepc4py-complex python3-petsc4py-complex; PETSC_DIR and SLEPC_DIR ending in x86_64-linux-gnu-complex) or solver='arnoldi'"
        )
    bordered = BorderedPencil(lin)
    _check_columns(bordered, lin.labels)
    pencil = bordered.pencil
    limit = 2 * bordered.size - 2
    k = min(2 * n_modes + 6, limit)
    while True:
        try:
            values, right, solver = _toar(PETSc, SLEPc, pencil, k, sigma, transpose=False)
        except ModelError as error:
            raise ModelError(f"{error}; {RIGID_ADVICE}" if sigma == 0 else str(error)) from error
        asked = min(k + max(6, k // 2), limit)
        left_values, left_vectors, left_solver = _toar(PETSc, SLEPc, pencil, asked, sigma, transpose=True)
        left_solver.destroy()
        partner = partners(values, left_values)
        distance = np.abs(values - sigma)
        radius = float(distance.max(initial=0.0))
        if (partner < 0).any():
            # the band shrinks to exclude what could not be judged (no left eigenvector)
            radius = min(radius, float(distance[partner < 0].min()))
        beyond = np.abs(np.delete(left_values, partner[partner >= 0]) - sigma)
        if beyond.size and beyond.min() < radius:
            # an eigenvalue the right run missed: the band ends before it
            radius = float(beyond.min())
        converged, unpaired = len(values), values[partner < 0]
        values, right, partner = values[partner >= 0], right[:, partner >= 0], partner[partner >= 0]
        enough = _modes_inside(values, sigma, radius, which) >= n_modes
        if unpaired.size and not enough:
            solver.destroy()
            advice = RIGID_ADVICE if sigma == 0 else "use solver='arnoldi' or another sigma"
            raise ModelError(
                f"solve_modes: SLEPc's runs on the problem and on its transpose disagree on the eigenvalues "
                f"{np.array2string(unpaired, precision=3)} (a tight cluster: rigid-body modes split by round-off?); {advice}"
            )
        # a larger subspace helps TOAR converge where it did not (eigenvalues about equally far from sigma)
        if converged == k and enough or k >= limit:
            break
        solver.destroy()
        k = min(2 * k, limit)
    if converged < k:
        solver.destroy()
        raise ModelError(
            f"solve_modes: SLEPc's TOAR converged {converged} of {k} eigenpairs near sigma = {sigma} in {_ITERATIONS} "
            "restarts: try another sigma or solver='arnoldi'"
        )
    left = left_vectors[:, partner].conj()
    inside = np.abs(values - sigma) <= radius
    values, right, left, _ = refined(bordered, _Factor(PETSc, solver), values[inside], right[:, inside], left[:, inside])
    solver.destroy()
    far = radius - np.abs(values - sigma)
    band = Band(
        center=complex(sigma),
        radius=radius,
        count=len(values),
        check=(
            f"a TOAR run on the transposed problem, asked for {asked}, found no other inside; its nearest other "
            f"|lambda - sigma| = {beyond.min():.6g}"
            if beyond.size
            else f"not checked: a TOAR run on the transposed problem, asked for {asked}, found no other eigenvalue"
        ),
    )
    selection = scipy.sparse.eye_array(lin.size, bordered.size, format="csr")
    return Eigenpairs(pencil, selection, values, right, left, far, band)

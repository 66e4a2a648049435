"""solve_modes(..., solver="slepc"): SLEPc's TOAR on the same sparse problem as the Arnoldi solver.

Expected values: the Arnoldi solver and the dense solver (companion QZ) on the
same linearization, and the same SLEPc solve run serially; where slepc4py is
not importable the SLEPc tests are skipped, but the error that names the
install routes is tested everywhere.
"""

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from exudyn.itemInterface import CoordinateConstraint
from numpy.testing import assert_allclose

import exumodal
from exumodal.eigen.slepc import INSTALL
from exumodal.models import chain, flexible_arm

sys.path.insert(0, str(Path(__file__).parent))
import exudyn_models  # noqa: E402
from helpers import add_chain, assert_same_modes, chain_matrices, companion_eigenvalues, upper_half  # noqa: E402

SKIP_REASON = (
    "slepc4py is not importable here: it is installed outside exumodal's requirements (Debian: apt-get install "
    "python3-slepc4py-real python3-petsc4py-real, PETSC_DIR and SLEPC_DIR set; see exumodal.eigen.slepc.INSTALL)"
)


@pytest.fixture
def slepc():
    return pytest.importorskip("slepc4py", reason=SKIP_REASON)


def constrained_chain(mbs):
    """A controlled chain of 60 masses whose masses 10 and 30 are tied by a coordinate constraint (bordered form)."""
    markers = chain.build(mbs, n=60, damping=0.3, force=0.0, controllers=[dict(sensor=0, actuator=59, kp=30.0, kd=1.5)]).markers
    mbs.AddObject(CoordinateConstraint(markerNumbers=[markers[10], markers[30]]))


MODELS = {
    "chain-pd": lambda mbs: chain.build(
        mbs, n=60, damping=0.3, force=0.0, controllers=[dict(sensor=0, actuator=59, kp=30.0, kd=1.5), dict(sensor=40, actuator=2, kp=20.0, kd=0.8)]
    ),
    "chain-constrained": constrained_chain,
    "arm-hub": lambda mbs: flexible_arm.build(mbs, n_elements=16, tip_mass=0.1, kp=2.0, kd=0.3),
    "arm-tip-sensed": lambda mbs: flexible_arm.build(mbs, n_elements=16, kp=5.0, kd=0.5, sensor="tip"),
}


#: relative agreement of the solvers where the lowest mode's conditioning allows less than 1e-10: about 4 kappa eps
#: (kappa its relative condition number), as tests/test_sparse.py's SOLVER_AGREEMENT for the same two arms, where
#: Arnoldi and the dense solver were seen 8.9e-7 and 1.0e-7 apart
AGREEMENT = {"arm-hub": 1e-5, "arm-tip-sensed": 5e-6}


@pytest.mark.parametrize("name", MODELS, ids=list(MODELS))
def test_slepc_agrees_with_arnoldi_and_dense(slepc, mbs, name):
    MODELS[name](mbs)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    result = exumodal.solve_modes(lin, n_modes=6, solver="slepc")
    arnoldi = exumodal.solve_modes(lin, n_modes=6, solver="arnoldi")
    rtol = AGREEMENT.get(name, 1e-10)
    assert_same_modes(result, arnoldi, rtol=rtol)
    # condition numbers need the left eigenvectors, which the two solvers get from different runs
    assert_allclose(result.condition_numbers, arnoldi.condition_numbers, rtol=1e-6)
    assert_same_modes(result, exumodal.solve_modes(lin.to_dense(), n_modes=6), rtol=rtol)
    assert np.all(result.backward_errors < 1e-12)
    assert "TOAR run on the transposed problem" in result.table()
    assert result.band.count >= 12


def test_constrained_modes_satisfy_the_constraint(slepc, mbs):
    """The tied masses 10 and 30 move alike in every mode, and the eigenvalues are those of the dense null-space solve
    to 1e-10 (a well-conditioned constrained problem)."""
    constrained_chain(mbs)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    result = exumodal.solve_modes(lin, n_modes=8, solver="slepc")
    assert_allclose(result.shapes[10], result.shapes[30], rtol=0, atol=1e-10)
    assert_allclose(result.eigenvalues, exumodal.solve_modes(lin.to_dense(), n_modes=8).eigenvalues, rtol=1e-10)


@pytest.mark.parametrize("sigma", [-1.0, 30.0], ids=["left-of-zero", "far-right"])
def test_modes_nearest_a_real_shift(slepc, mbs, sigma):
    """which='nearest' with a real shift (a real PETSc build's): the dense solver's modes nearest sigma; at 30 1/s the
    eigenvalues are about equally far, where TOAR needs a larger subspace to converge."""
    chain.build(mbs, n=200, damping=0.05, force=0.0, controllers=[dict(sensor=10, actuator=150, kp=20.0, kd=0.5)])
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    result = exumodal.solve_modes(lin, n_modes=4, sigma=sigma, which="nearest", solver="slepc")
    dense = exumodal.solve_modes(lin.to_dense(), n_modes=4, sigma=sigma, which="nearest")
    assert_allclose(result.eigenvalues, dense.eigenvalues, rtol=1e-10)
    assert result.band.center == sigma


def test_a_repeated_eigenvalue_is_found_twice(slepc, mbs):
    """Two equal, uncoupled chains: every eigenvalue is double (of which a Krylov space holds one copy in exact
    arithmetic); each copy is found: every eigenvalue of one chain (a dense solve) twice."""
    masses, springs, dampers = [1.0] * 30, [100.0] * 30, [0.2] * 30
    add_chain(mbs, masses, springs, dampers)
    add_chain(mbs, masses, springs, dampers)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    result = exumodal.solve_modes(lin, n_modes=6, solver="slepc")
    single = upper_half(companion_eigenvalues(*chain_matrices(masses, springs, dampers)))  # one chain, dense
    assert_allclose(result.eigenvalues, np.repeat(single[np.argsort(np.abs(single))][:3], 2), rtol=1e-10)


@pytest.mark.parametrize(
    "build",
    [lambda mbs: chain.build(mbs, n=60, stiffness=[0.0] + [100.0] * 59, force=0.0), lambda mbs: exudyn_models.ancf_thin_plate(mbs, n_elements=4)],
    ids=["free-chain", "free-ancf-plate"],
)
def test_rigid_modes_are_refused(slepc, mbs, build):
    """A free chain and a free ANCF plate (whose rigid modes round-off splits into a cluster near 0, found differently
    by the runs on the problem and on its transpose): refused as the Arnoldi solver refuses them."""
    build(mbs)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    with pytest.raises(exumodal.ModelError, match="the sparse solver does not find rigid-body modes .* solve dense"):
        exumodal.solve_modes(lin, n_modes=3, solver="slepc")


def test_a_complex_shift(slepc, mbs):
    """The modes nearest 3 Hz (sigma = 2 pi i 3): the dense solver's in PETSc's complex build (PETSC_DIR, SLEPC_DIR of
    it); refused with the way to that build in the real one."""
    from petsc4py import PETSc

    chain.build(mbs, n=200, damping=0.05, force=0.0, controllers=[dict(sensor=10, actuator=150, kp=20.0, kd=0.5)])
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    sigma = 2j * math.pi * 3.0
    if not np.iscomplexobj(np.zeros(1, PETSc.ScalarType)):
        with pytest.raises(exumodal.ParameterError, match=r"solver='slepc' with a real PETSc takes a real shift, got sigma=18\.8\d*j.*complex build"):
            exumodal.solve_modes(lin, n_modes=4, sigma=sigma, which="nearest", solver="slepc")
        return
    result = exumodal.solve_modes(lin, n_modes=4, sigma=sigma, which="nearest", solver="slepc")
    assert_allclose(result.eigenvalues, exumodal.solve_modes(lin.to_dense(), n_modes=4, sigma=sigma, which="nearest").eigenvalues, rtol=1e-10)
    assert result.band.center == sigma


def test_missing_slepc4py_names_the_install_routes(mbs, monkeypatch):
    """Runs with or without slepc4py: an import of it that fails (here made to) says how to install it."""
    monkeypatch.setitem(sys.modules, "slepc4py", None)
    chain.build(mbs, n=60, force=0.0)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    with pytest.raises(ImportError, match=r"needs slepc4py and petsc4py.*apt-get install python3-slepc4py-real.*conda install") as raised:
        exumodal.solve_modes(lin, n_modes=2, solver="slepc")
    assert str(raised.value) == INSTALL


MPI_SCRIPT = """
import sys
import numpy as np
import exudyn as exu
import exumodal
from exumodal.models import chain
from petsc4py import PETSc

container = exu.SystemContainer()
mbs = container.AddSystem()
chain.build(mbs, n=300, damping=0.3, force=0.0, controllers=[dict(sensor=0, actuator=299, kp=30.0, kd=1.5)])
mbs.Assemble()
result = exumodal.solve_modes(exumodal.linearize(mbs, sparse=True), n_modes=6, solver="slepc")
np.save(f"{sys.argv[1]}/rank{PETSc.COMM_WORLD.getRank()}.npy", result.eigenvalues)
"""


def test_two_mpi_processes_give_every_process_the_serial_result(slepc, mbs, tmp_path):
    """`mpiexec -n 2 python script.py`: the matrices split by rows over two processes; each process returns the
    eigenvalues of the serial Arnoldi solve (1e-10)."""
    mpiexec = shutil.which("mpiexec")
    if mpiexec is None:
        pytest.skip("no mpiexec on this machine")
    script = tmp_path / "modes.py"
    script.write_text(MPI_SCRIPT)
    # Open MPI refuses root and more processes than cores unless told; MPICH ignores these
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")
    subprocess.run([mpiexec, "-n", "2", sys.executable, str(script), str(tmp_path)], env=env, check=True, timeout=300)
    chain.build(mbs, n=300, damping=0.3, force=0.0, controllers=[dict(sensor=0, actuator=299, kp=30.0, kd=1.5)])
    mbs.Assemble()
    serial = exumodal.solve_modes(exumodal.linearize(mbs, sparse=True), n_modes=6, solver="arnoldi")
    for rank in range(2):
        assert_allclose(np.load(tmp_path / f"rank{rank}.npy"), serial.eigenvalues, rtol=1e-10)

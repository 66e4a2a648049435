"""Sparse linearization and the sparse (shift-invert Arnoldi) eigen-solver.

Expected values: the dense path (Exudyn's dense system matrices, QZ) on the
same models (every model of the suite that is linearized in the model's
coordinates: the chain, arm, radar (lumped and meshed) and Exudyn examples,
3-D rigid bodies at equilibria, PID and state-space controllers, relative
sensing, saturation, the sweep tests' model), hand-assembled chain matrices,
the closed form of a fixed-free chain of n equal masses m and springs k
(Meirovitch, "Elements of Vibration Analysis", Sec. 4.12; the chain is half
of a fixed-fixed one of 2n + 1 masses): omega_j = 2 sqrt(k / m) sin((2 j - 1)
pi / (2 (2 n + 1))), and the compound pendulum's (tests/test_rotations.py).
"""

import contextlib
import math
import runpy
import sys
from pathlib import Path

import exudyn as exu
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from exudyn.itemInterface import LoadCoordinate
from numpy.testing import assert_allclose

import exumodal
from exumodal.controllers import controllers_of
from exumodal.eigen.sparse import BorderedPencil, _symmetric
from exumodal.linearize import DENSE_NODES, SPARSE_ABOVE
from exumodal.models import chain, flexible_arm, one_dof, radar

sys.path.insert(0, str(Path(__file__).parent))
import exudyn_models  # noqa: E402
import test_constraints  # noqa: E402
import test_controllers  # noqa: E402
import test_first_order  # noqa: E402
import test_rotations  # noqa: E402
import test_static  # noqa: E402
from data import two_oscillators  # noqa: E402
from rigid_bodies import NODE_TYPES, TURNS, physical_pendulum, spinning_box  # noqa: E402
from helpers import add_chain, assert_same_modes, chain_matrices, companion_eigenvalues, upper_half  # noqa: E402

# a beam 1e11 times stiffer in shear and tension than in bending on the hub of examples/flexible_arm.py
STIFF_BEAM = dict(length=1.0, EI=5.0, rhoA=0.25, hub_inertia=0.02, kp=20.0, kd=0.5, EA=5e11, GA=5e11)


def _starting_static(mbs, build, **kwargs):
    """``build(mbs, **kwargs)`` starting at its static equilibrium (Exudyn's static solver, dense)."""
    build(mbs, **kwargs)
    mbs.Assemble()
    equilibrium = exumodal.find_operating_point(mbs, sparse=False).coordinates
    for node in range(mbs.systemData.NumberOfNodes()):
        rows = list(mbs.systemData.GetNodeLTGODE2(node))
        if rows:
            mbs.SetNodeParameter(node, "initialCoordinates", equilibrium[rows].tolist())


# the models of the test suite whose linearization is in the model's coordinates
MODELS = {
    "one-dof": (lambda mbs: one_dof.build(mbs, k=100.0, c=7.2, kp=44.0, kd=4.8, force=10.0), dict(at="static")),
    "chain-non-collocated": (
        lambda mbs: chain.build(mbs, n=6, mass=[1.0, 2.0, 0.5, 1.0, 1.5, 1.0], stiffness=100.0, damping=0.3, force=2.0,
                                controllers=[dict(sensor=0, actuator=5, kp=30.0, kd=1.5), dict(sensor=5, actuator=2, kp=20.0, kd=0.8)]),
        dict(at="static"),
    ),
    "chain-moving": (
        lambda mbs: chain.build(mbs, n=4, damping=0.3, force=2.0, controllers=[dict(sensor=0, kp=30.0, kd=1.5)]),
        dict(),
    ),
    "arm-hub": (lambda mbs: flexible_arm.build(mbs, n_elements=8, tip_mass=0.1, kp=2.0, kd=0.3), dict()),
    "arm-tip-damped": (lambda mbs: flexible_arm.build(mbs, n_elements=8, kp=1.0, kd=0.1, sensor="tip", bending_damping=0.01), dict()),
    "radar": (lambda mbs: radar.build(mbs), dict(at="static")),
    "ancf-cable": (lambda mbs: exudyn_models.ancf_cable(mbs, n_elements=8), dict()),
    "constrained-mass": (lambda mbs: exudyn_models.constrained_mass_spring_damper(mbs, initial_velocity=0.0), dict(at="static")),
    "ancf-plate": (lambda mbs: exudyn_models.ancf_thin_plate(mbs, n_elements=2), dict()),
    "pendulum": (lambda mbs: test_constraints.add_pendulum(mbs, 1.0, 2.0), dict()),
    "pid": (lambda mbs: _pid(mbs, ki=50.0, kd=4.8), dict(at="static")),
    "pid-filters-lag": (lambda mbs: _pid(mbs, ki=50.0, kd=4.8, derivative_filter=0.02, measurement_filter=0.01, actuator_lag=0.005), dict(at="static")),
    "pid-saturation-unreached": (lambda mbs: _pid(mbs, ki=50.0, kd=4.8, reference=0.3, saturation=1e3), dict(at="static")),
    "pid-chain-moving": (lambda mbs: _pid_on_chain(mbs), dict()),
    "state-space-mimo": (lambda mbs: test_controllers.mimo(mbs, reference=[0.1, 0.0]), dict(at="static")),
    "relative-joint-pd": (lambda mbs: test_controllers.joint_pd_arm(mbs, relative=True), dict(at="static")),
    "radar-pid": (lambda mbs: radar.build(mbs, azimuth_ki=2e3, elevation_ki=1.5e3, derivative_filter=0.01), dict(at="static")),
    # 62 joint angles on one node: each foot spring's local matrix is cut to its own coordinate
    "radar-meshed-mast": (lambda mbs: radar.build(mbs, mast_elements=20, torsion_stiffness=5e5), dict(at="static")),
    # 3-D rigid bodies at an equilibrium, in their own coordinates (an Euler-parameter node's p^T p - 1 = 0 among
    # the constraints): computeODE2AEeigenvaluesTest.py's hinged bar and mechanism, complexEigenvaluesTest.py's
    # preloaded bar, objectFFRFreducedOrderTest.py's rotor (a CMS body on its Euler-parameter reference node, whose
    # bearings' markers have no analytic Jacobian: their LHS is differentiated) and a pendulum in a skew body frame
    "hinged-bar-ep": (lambda mbs: exudyn_models.hinged_bar(mbs), dict()),
    "hinged-bar-preloaded-rxyz": (
        lambda mbs: exudyn_models.hinged_bar(mbs, node_type=exu.NodeType.RotationRxyz, spring_offset=0.018, damping=0.05), dict(at="static")
    ),
    "mechanism-ep": (lambda mbs: exudyn_models.gravity_loaded_mechanism(mbs), dict(at="static")),
    # at one static equilibrium for both routes: the dense and the sparse static solver stop 1.7e-10 apart, where
    # the accelerations left are 1e-8 and 1e-5 (both equilibria by the tolerance)
    "mechanism-rxyz": (lambda mbs: _starting_static(mbs, exudyn_models.gravity_loaded_mechanism, node_type=exu.NodeType.RotationRxyz), dict()),
    "cms-rotor": (lambda mbs: exudyn_models.cms_rotor(mbs, exudyn_models.rotor_disc_fem()), dict()),
    "pendulum-ep-skew": (lambda mbs: physical_pendulum(mbs, node_type=exu.NodeType.RotationEulerParameters, turn=TURNS["skew"]), dict()),
    "two-oscillators": (lambda mbs: two_oscillators.build(mbs, k1=100.0, k2=120.0, coupling=5.0, damping=0.1), dict()),
    "tensioned-string": (lambda mbs: test_static.tensioned_string(mbs, **dict(test_static.STRING, n_elements=8)), dict(at="static")),
    # unstretched: off its equilibrium, its linear constraints keep the model's coordinates
    "tensioned-string-unstretched": (lambda mbs: test_static.tensioned_string(mbs, **dict(test_static.STRING, n_elements=8)), dict()),
    # at rest away from x_ref = 0.3: kp x_ref = 13.2 > 8, saturated (the linearization takes the unsaturated slope)
    "pid-saturated": (lambda mbs: _pid(mbs, ki=50.0, kd=4.8, reference=0.3, saturation=8.0), dict(at=([0.0, 0.0], [0.0, 0.0]))),
}
# the warnings both paths give on these models (not at an equilibrium, a saturated controller)
WARNINGS = {
    "chain-moving": (exumodal.NonEquilibriumWarning,),
    "pid-chain-moving": (exumodal.NonEquilibriumWarning,),
    "tensioned-string-unstretched": (exumodal.NonEquilibriumWarning,),
    "pid-saturated": (exumodal.NonEquilibriumWarning, exumodal.SaturationWarning),
}


def _pid(mbs, **options):
    """The issue's PI(D) example (m = 1, k = 100, kp = 44) with the controller ``options``."""
    handles = one_dof.build(mbs, k=100.0, force=10.0)
    exumodal.PIDController(mbs, sensor=handles.marker, kp=44.0, **options)


def _pid_on_chain(mbs, n=4, sensed=(2, 0), actuated=3, force=2.0):
    """A filtered PID with a lag on a chain (moving under ``force``), sensing one mass against another (relative
    sensing), pushing a third."""
    markers = chain.build(mbs, n=n, damping=0.3, force=force).markers
    exumodal.PIDController(mbs, sensor=tuple(markers[i] for i in sensed), actuator=markers[actuated], kp=30.0, ki=5.0, kd=1.5,
                           derivative_filter=0.01, actuator_lag=0.002)


def assert_same_shapes(expected, actual):
    """The shapes of each eigenvalue span the same space (one shape up to scale; a repeated eigenvalue's its space):
    principal angles below 1e-4 rad (a MAC of 1 - 1e-8)."""
    values = expected.eigenvalues
    start = 0
    while start < len(values):
        stop = start + 1
        while stop < len(values) and abs(values[stop] - values[start]) <= 1e-8 * abs(values[start]):
            stop += 1
        angles = scipy.linalg.subspace_angles(expected.shapes[:, start:stop], actual.shapes[:, start:stop])
        assert angles.max() <= 1e-4, f"modes {start + 1}..{stop}: principal angle {angles.max():.1e}"
        start = stop


def both_of_model(mbs, name, **kwargs):
    """Build MODELS[name] and linearize it dense and sparse, expecting its WARNINGS from each."""
    build, model_kwargs = MODELS[name]
    build(mbs)
    mbs.Assemble()
    with contextlib.ExitStack() as expected_warnings:
        for warning in WARNINGS.get(name, ()):
            expected_warnings.enter_context(pytest.warns(warning))
        return tuple(exumodal.linearize(mbs, sparse=sparse, **model_kwargs, **kwargs) for sparse in (False, True))


#: the entries of both linearizations agree to this, relative to the largest: Richardson-extrapolated (dense) against
#: fourth-order central differences (sparse) where an item has no analytic Jacobian ...
SAME_ENTRIES = 1e-10
#: ... but Exudyn's dense export differentiates a kinematic tree numerically: the meshed mast's D at rest has
#: velocity-term entries of 1.0e-10 ||D|| (exactly 0 in the per-item Jacobian: the gyroscopic terms are quadratic)
SAME_ENTRIES_OF = {
    "radar-meshed-mast": 2e-10,
    # gravity's stiffness of a body frame turned off the principal axes, by differences on both routes: 1.5e-10 of
    # the largest entry apart, within both routes' declared uncertainties (6e-10 and 1e-9)
    "pendulum-ep-skew": 1e-9,
}


def assert_same_matrices(dense, sparse, tolerance=SAME_ENTRIES):
    """M, D, K, G and the accelerations of both linearizations, the sparse one sparse."""
    assert sparse.is_sparse and not dense.is_sparse
    for field in ("M", "D", "K", "constraint_jacobian"):
        expected, actual = getattr(dense, field), getattr(sparse, field).toarray()
        assert_allclose(actual, expected, rtol=0, atol=tolerance * max(np.abs(expected).max(initial=0.0), 1.0), err_msg=field)
    # at an equilibrium the accelerations are the static solver's residual (1e-7 m/s^2 on the Rxyz mechanism, whose
    # routes differ there by 3.7e-12): round-off of the model's acceleration scale max|K| / max|M| times 1 m (2e5 there)
    scale = np.abs(dense.K).max(initial=0.0) / max(np.abs(dense.M).max(initial=0.0), np.finfo(float).tiny)
    assert_allclose(sparse.accelerations, dense.accelerations, rtol=1e-10, atol=1e-14 * max(scale, 1.0))
    assert sparse.labels == dense.labels


@pytest.mark.parametrize("name", MODELS, ids=list(MODELS))
def test_sparse_linearization_equals_the_dense_one(mbs, name):
    """M, D, K, G, multipliers and accelerations of the per-item assembly against Exudyn's dense export; the
    eigenvalues of both (dense QZ of each: the solvers are compared below) to 1e-10, shapes up to scale."""
    dense, sparse = both_of_model(mbs, name)
    assert_same_matrices(dense, sparse, SAME_ENTRIES_OF.get(name, SAME_ENTRIES))
    assert_allclose(sparse.multipliers, dense.multipliers, rtol=1e-10, atol=1e-12)
    assert sparse.is_equilibrium == dense.is_equilibrium
    assert sparse.controller_states.tolist() == dense.controller_states.tolist()
    expected, actual = exumodal.solve_modes(dense), exumodal.solve_modes(sparse, solver="dense")
    assert actual.kinds == expected.kinds
    assert_allclose(actual.eigenvalues, expected.eigenvalues, rtol=1e-10, atol=0)
    assert_same_shapes(expected, actual)
    if expected.controller_participation is not None:
        assert_allclose(actual.controller_participation, expected.controller_participation, rtol=0, atol=1e-8)


@pytest.mark.parametrize("name", ["pid-filters-lag", "state-space-mimo", "pid-chain-moving", "pid-saturated"])
def test_sparse_classical_analysis_equals_the_dense_one(mbs, name):
    """include_controllers=False: the controllers' matrices and states taken out of the sparse matrices as of the dense ones."""
    dense, sparse = both_of_model(mbs, name, include_controllers=False)
    assert_same_matrices(dense, sparse)
    states = {int(controller.states) for controller in controllers_of(mbs) if controller.states is not None}
    assert states and not sparse.controller_states.any() and not any(label.node in states for label in sparse.labels)


# models large enough for the Arnoldi solver (solve_modes solves fewer than 40 coordinates dense)
SOLVER_MODELS = {
    "chain-non-collocated": lambda mbs: chain.build(
        mbs, n=60, damping=0.3, force=0.0, controllers=[dict(sensor=0, actuator=59, kp=30.0, kd=1.5), dict(sensor=40, actuator=2, kp=20.0, kd=0.8)]
    ),
    "arm-hub": lambda mbs: flexible_arm.build(mbs, n_elements=16, tip_mass=0.1, kp=2.0, kd=0.3),
    "arm-tip-sensed": lambda mbs: flexible_arm.build(mbs, n_elements=16, kp=5.0, kd=0.5, sensor="tip"),
    "arm-clamped": lambda mbs: flexible_arm.build(mbs, n_elements=16, kp=1e3),
    # controller states (massless rows: a singular M) and relative sensing
    "chain-pid": lambda mbs: _pid_on_chain(mbs, n=60, sensed=(40, 10), actuated=50, force=0.0),
    # a dense mass matrix (a kinematic tree) on the sparse route
    "radar-meshed-mast": lambda mbs: radar.build(mbs, mast_elements=20),
}


#: how closely the two solvers' eigenvalues agree (relative), where 1e-10 is more than the lowest mode's conditioning
#: allows: about 4 kappa eps (kappa its relative condition number: a backward-stable solve with a backward error of a
#: few eps is accurate to that, whichever solver), rounded up, and at least 10x the difference seen here
SOLVER_AGREEMENT = {
    "chain-pid": 2e-9,  # kappa 1.7e6: kappa eps = 3.8e-10; seen 1.0e-11
    "arm-hub": 1e-5,  # kappa 1.1e10: 2.4e-6; seen 8.9e-7
    "arm-tip-sensed": 5e-6,  # kappa 3.9e9: 8.7e-7; seen 1.0e-7
    "arm-clamped": 2e-6,  # kappa 1.3e9: 2.9e-7; seen 8.3e-9
}


@pytest.mark.parametrize("name", SOLVER_MODELS, ids=list(SOLVER_MODELS))
def test_sparse_solver_agrees_with_the_dense_one(mbs, name):
    """Eigenvalues to 1e-10 relative, or to SOLVER_AGREEMENT where the lowest mode is worse conditioned than that
    (both within their error bounds of each other too); shapes equal up to scale; the same kinds."""
    SOLVER_MODELS[name](mbs)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    n_modes = 6
    dense = exumodal.solve_modes(lin.to_dense(), n_modes=n_modes)
    sparse = exumodal.solve_modes(lin, n_modes=n_modes, solver="arnoldi")
    assert_same_modes(sparse, dense, rtol=SOLVER_AGREEMENT.get(name, 1e-10))
    assert sparse.band is not None and dense.band is None
    assert "deflated Arnoldi" in sparse.table()
    if dense.controller_participation is not None:
        assert_allclose(sparse.controller_participation, dense.controller_participation, rtol=0, atol=1e-8)


def test_twenty_thousand_masses_against_the_closed_form(mbs):
    """A fixed-free chain of n = 20 000 masses: linearized sparse (automatically) and its 5 lowest modes by Arnoldi."""
    n, m, k = 20_000, 0.5, 2.0e4
    chain.build(mbs, n=n, mass=m, stiffness=k, force=0.0)
    mbs.Assemble()
    lin = exumodal.linearize(mbs)
    assert lin.is_sparse and lin.size == n and lin.K.nnz == 3 * n - 2
    result = exumodal.solve_modes(lin, n_modes=5)
    j = np.arange(1, 6)
    expected = 2.0 * math.sqrt(k / m) * np.sin((2 * j - 1) * math.pi / (2 * (2 * n + 1)))
    assert_allclose(result.damped_frequencies, expected, rtol=1e-9)
    assert result.kinds == ("oscillatory",) * 5
    assert np.all(result.backward_errors < 1e-12)
    assert result.band.count >= 10 and result.band.radius > expected[-1]


def test_a_repeated_eigenvalue_is_found_twice(mbs):
    """Two equal, uncoupled chains: every eigenvalue is double, of which a Krylov space holds one copy in exact
    arithmetic; the deflated check must find the second one."""
    masses, springs, dampers = [1.0] * 30, [100.0] * 30, [0.2] * 30
    add_chain(mbs, masses, springs, dampers)
    add_chain(mbs, masses, springs, dampers)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    result = exumodal.solve_modes(lin, n_modes=6)
    M, D, K = chain_matrices(masses, springs, dampers)
    single = upper_half(companion_eigenvalues(M, D, K))[np.argsort(np.abs(upper_half(companion_eigenvalues(M, D, K))))]
    assert_allclose(result.eigenvalues, np.repeat(single[:3], 2), rtol=1e-10)


def test_a_frequency_band_nearest_a_shift(mbs):
    """which='nearest' with sigma = 2 pi i f: the modes nearest 3 Hz of a 200-mass chain, as the dense solver orders them."""
    chain.build(mbs, n=200, damping=0.05, force=0.0, controllers=[dict(sensor=10, actuator=150, kp=20.0, kd=0.5)])
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    sigma = 2j * math.pi * 3.0
    sparse = exumodal.solve_modes(lin, n_modes=4, sigma=sigma, which="nearest")
    dense = exumodal.solve_modes(lin.to_dense(), n_modes=4, sigma=sigma, which="nearest")
    assert_allclose(sparse.eigenvalues, dense.eigenvalues, rtol=1e-10)
    assert sparse.band.center == sigma


def test_sparse_path_sees_an_undeclared_load_user_function(mbs):
    """A PD law as a load user function whose sensed coordinate is not declared: the dense path warns that it is left
    out, the sparse one finds what the function reads and has the closed loop (hand-assembled)."""
    import exudyn as exu

    masses, springs, dampers, kp, kd = [1.0, 0.5], [100.0, 50.0], [0.4, 0.4], 40.0, 0.5
    markers = add_chain(mbs, masses, springs, dampers)
    sensed = mbs.GetMarker(markers[0])["nodeNumber"]

    def pd(mbs_, t, load):
        x = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates)
        v = mbs_.GetNodeOutput(sensed, exu.OutputVariableType.Coordinates_t)
        return -kp * x - kd * v

    mbs.AddLoad(LoadCoordinate(markerNumber=markers[1], load=0.0, loadUserFunction=pd))
    mbs.Assemble()
    with pytest.warns(exumodal.ClosedLoopWarning, match="left out of the closed loop"):
        exumodal.linearize(mbs, sparse=False)
    lin = exumodal.linearize(mbs, sparse=True)
    M, D, K = chain_matrices(masses, springs, dampers)
    K[1, 0] += kp
    D[1, 0] += kd
    assert_allclose(lin.K.toarray(), K, rtol=1e-9, atol=1e-9)
    assert_allclose(lin.D.toarray(), D, rtol=1e-9, atol=1e-9)
    classical = exumodal.linearize(mbs, sparse=True, include_controllers=False)
    assert_allclose(classical.K.toarray(), chain_matrices(masses, springs, dampers)[2], atol=1e-9)


def test_sparse_linearized_system_interface():
    M = scipy.sparse.diags([1.0, 2.0, 3.0])
    lin = exumodal.LinearizedSystem(M=M, D=np.zeros((3, 3)), K=scipy.sparse.diags([4.0, 5.0, 6.0]))
    assert lin.is_sparse and isinstance(lin.D, scipy.sparse.csr_array) and lin.constraint_jacobian.shape == (0, 3)
    assert_allclose(lin.to_dense().K, np.diag([4.0, 5.0, 6.0]))
    assert lin.to_dense().to_sparse().is_sparse
    with pytest.raises(ValueError, match="read-only"):
        lin.K.data[0] = 1.0


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(), exumodal.ParameterError, r"the arnoldi solver finds some modes: pass n_modes="),
        (dict(n_modes=2, which="nearest"), exumodal.ParameterError, "which='nearest' needs a shift sigma"),
        (dict(n_modes=2, which="largest"), exumodal.ParameterError, r"which must be one of \('smallest', 'nearest'\), got 'largest'"),
        (dict(n_modes=2, solver="qz"), exumodal.ParameterError, "solver must be one of"),
        (dict(n_modes=2, factorization="umfpack"), exumodal.ParameterError, "factorization must be one of"),
        (dict(n_modes=2, sigma="1j"), exumodal.InputTypeError, "sigma must be a number, got '1j'"),
    ],
    ids=["no-n_modes", "nearest-without-sigma", "bad-which", "bad-solver", "bad-factorization", "sigma-string"],
)
def test_bad_input_to_the_sparse_solver(mbs, kwargs, error, message):
    chain.build(mbs, n=60, force=0.0)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    with pytest.raises(error, match=message):
        exumodal.solve_modes(lin, **kwargs)


def test_sparse_solver_refuses_rigid_modes(mbs):
    """A free chain (no spring to ground) has a rigid mode: the sparse solver says so rather than guess."""
    chain.build(mbs, n=60, stiffness=[0.0] + [100.0] * 59, force=0.0)
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    with pytest.raises(exumodal.ModelError, match="the sparse solver does not find rigid-body modes .* solve dense"):
        exumodal.solve_modes(lin, n_modes=3)
    assert exumodal.solve_modes(lin, n_modes=3, solver="dense").kinds[0] == "rigid"


def test_sparse_linearization_refuses_what_needs_independent_coordinates(mbs):
    test_constraints.add_pendulum(mbs, 2.0, 3.0, velocity=(4.0, 0.0), gravity=0.0)
    mbs.Assemble()
    with pytest.raises(exumodal.ParameterError, match="off an equilibrium a model with nonlinear constraints is linearized in independent coordinates"):
        exumodal.linearize(mbs, sparse=True)
    with pytest.raises(exumodal.ParameterError, match="sparse=True linearizes in the model's coordinates, but independent= was given"):
        exumodal.linearize(mbs, sparse=True, independent=["node0/q0"])


#: the rotation nodes the sparse route takes (the Lie-group rotation-vector node it refuses)
SPARSE_ROTATIONS = pytest.mark.parametrize(
    "node_type", [exu.NodeType.RotationEulerParameters, exu.NodeType.RotationRxyz], ids=["euler-parameters", "rxyz"]
)


@SPARSE_ROTATIONS
@pytest.mark.parametrize("turn", ["aligned", "skew"])
def test_rigid_bodies_at_an_equilibrium_are_linearized_sparse(node_type, turn):
    """3-D rigid bodies at an equilibrium, in the model's coordinates (an Euler-parameter node's own equation
    p^T p - 1 = 0 bordered with the joints'): test_rotations' physical pendulum and compound double pendulum against
    their closed forms, in any body frame (seen 3e-12)."""
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    _, omega = physical_pendulum(mbs, node_type=node_type, turn=TURNS[turn])
    mbs.Assemble()
    lin = exumodal.linearize(mbs, sparse=True)
    size = 7 if node_type == exu.NodeType.RotationEulerParameters else 6
    assert lin.is_sparse and lin.is_equilibrium and lin.size == size and lin.constraint_jacobian.shape == (size - 1, size)
    assert_allclose(exumodal.solve_modes(lin, solver="dense").eigenvalues, [1j * omega], rtol=1e-9)
    mbs = container.AddSystem()
    test_rotations.double_pendulum(mbs, node_type, TURNS[turn])
    mbs.Assemble()
    result = exumodal.solve_modes(exumodal.linearize(mbs, sparse=True), solver="dense")
    assert_allclose(result.natural_frequencies, test_rotations.compound_pendulum_frequencies((1.0, 0.7)), rtol=1e-9)


@SPARSE_ROTATIONS
def test_a_long_chain_of_rigid_bars_against_the_closed_form(mbs, node_type):
    """90 bars hinged end to end (Euler parameters: 630 coordinates, 540 constraints; Tait-Bryan angles: 540 and
    450), sparse by default: the six lowest modes by Arnoldi against the compound pendulum's closed form (seen
    4e-12). (In body-frame increments of independent coordinates, the dense route's convention away from
    equilibria, 75 bars took 168 s to linearize and came out 3.5e-5 from the closed form, within its bounds.)"""
    lengths = np.linspace(1.0, 0.5, 90)
    test_rotations.double_pendulum(mbs, node_type, TURNS["tilted"], lengths=lengths)
    mbs.Assemble()
    lin = exumodal.linearize(mbs)
    assert lin.is_sparse and lin.size > SPARSE_ABOVE
    result = exumodal.solve_modes(lin, n_modes=6)
    assert_allclose(result.natural_frequencies, test_rotations.compound_pendulum_frequencies(lengths)[:6], rtol=1e-9)
    assert "deflated Arnoldi" in result.band.check


def test_sparse_route_refuses_lie_group_nodes_and_rigid_bodies_off_an_equilibrium(monkeypatch):
    """A Lie-group node's velocities are angular velocities, not its coordinates' rates, and away from an
    equilibrium the modes depend on the coordinates (exumodal's are body-frame increments): sparse=True refuses
    both, saying why; the automatic choice linearizes such a model dense (a spinning box beside 20 masses, with
    the automatic choice's size lowered to 10 coordinates: 600 masses take a minute dense)."""
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    physical_pendulum(mbs, node_type=exu.NodeType.RotationRotationVector, turn=np.eye(3))
    mbs.Assemble()
    with pytest.raises(exumodal.ParameterError, match=r"the model has Lie-group rotation nodes \(RigidBodyRotVecLG\), whose velocities are angular velocities"):
        exumodal.linearize(mbs, sparse=True)
    mbs = container.AddSystem()
    spinning_box(mbs, node_type=exu.NodeType.RotationEulerParameters, turn=np.eye(3), axis=2)
    chain.build(mbs, n=20, force=0.0)
    mbs.Assemble()
    with pytest.raises(exumodal.ParameterError, match="off an equilibrium a model with 3-D rigid bodies is linearized in their rotation increments, a dense route"):
        exumodal.linearize(mbs, sparse=True)
    monkeypatch.setattr(sys.modules["exumodal.linearize"], "SPARSE_ABOVE", 10)
    with pytest.warns(exumodal.NonEquilibriumWarning):
        lin = exumodal.linearize(mbs)
    assert not lin.is_sparse and lin.size == 20 + 6  # the box in body-frame increments
    mbs = container.AddSystem()
    physical_pendulum(mbs, node_type=exu.NodeType.RotationEulerParameters, turn=np.eye(3))
    chain.build(mbs, n=20, force=0.0)
    mbs.Assemble()
    assert exumodal.linearize(mbs).is_sparse  # at rest, at an equilibrium: the model's coordinates, sparse


def test_first_order_items_are_linearized_dense(mbs):
    """A user's ObjectGenericODE1 (an actuator state): sparse=True names the item and the way out in one line; the
    automatic choice linearizes dense, also above SPARSE_ABOVE coordinates, with the ODE1 row (its K entry
    -df1/dx = 1 / tau, the characteristic polynomial's, see test_first_order)."""
    test_first_order.actuated_mass(mbs)
    chain.build(mbs, n=SPARSE_ABOVE, force=0.0)
    mbs.Assemble()
    with pytest.raises(exumodal.ModelError, match=r"^linearize: sparse=True does not linearize first-order \(ODE1\) items \(object 2 \(object2\)\): linearize with sparse=False$"):
        exumodal.linearize(mbs, sparse=True)
    lin = exumodal.linearize(mbs)
    assert not lin.is_sparse and lin.size == SPARSE_ABOVE + 2
    first_order = [i for i, label in enumerate(lin.labels) if str(label) == "node2/q0"]
    assert_allclose(lin.K[first_order[0], first_order[0]], 1.0 / test_first_order.TAU, rtol=1e-9)


#: the flexible arm's six lowest eigenvalues on a fine mesh (1000 or 2000 elements, Arnoldi) against a coarse one (40,
#: dense), relative: the coarse mesh's discretization error (3.2e-5 at the sixth mode, the same against 100 to 2000
#: elements) plus the fine mesh's round-off, which its lowest mode's relative condition number (1e13 at 1000 elements,
#: 4e13 at 2000) makes up to kappa eps = 2e-3 and 8e-3 (seen 4.5e-5 and 1.8e-4). Not the modes' error bounds: they
#: bound the solver's error, not the meshes' difference. A copy of a neighbouring mode would be 59 % or more off.
COARSE_MESH_AGREEMENT = 1e-2


def test_far_modes_keep_their_own_eigenvalues(mbs):
    """The flexible arm of examples/flexible_arm.py with 1000 elements (6003 coordinates, condition numbers near
    1e13): refining the modes far from the shift once turned four of its six lowest into copies of the lowest, each
    with a smaller backward error. They are the six modes of a coarse mesh (40 elements, the dense solver) to
    COARSE_MESH_AGREEMENT."""
    parameters = runpy.run_path(str(Path(__file__).parents[1] / "examples" / "flexible_arm.py"))["PARAMETERS"]
    flexible_arm.build(mbs, n_elements=1000, **parameters)
    fine = exumodal.solve_modes(exumodal.linearize(mbs), n_modes=6)
    container = exu.SystemContainer()
    coarse_model = container.AddSystem()
    flexible_arm.build(coarse_model, n_elements=40, **parameters)
    coarse = exumodal.solve_modes(exumodal.linearize(coarse_model), n_modes=6)
    assert fine.band is not None and coarse.band is None
    assert_allclose(fine.eigenvalues, coarse.eigenvalues, rtol=COARSE_MESH_AGREEMENT, atol=0)


def test_the_band_ends_below_estimates_too_ill_conditioned_to_tell_from_zero(mbs):
    """The flexible arm with 2000 elements (12 003 coordinates, P(0)'s condition near 1e14): Arnoldi's estimates
    beyond the lowest modes are poor (one 1200 1/s from any eigenvalue), and polishing draws some onto modes already
    found (copies, which keep their estimates: zero within their error bounds). The six modes asked for lie below
    them: they are returned, the band ends below those estimates (it says so) and holds only modes, none twice, and
    they are those of a coarse mesh (40 elements, the dense solver) to COARSE_MESH_AGREEMENT. Where the
    poor estimates fall depends on the rounding of BLAS and SuperLU (15 modes lay below them on one machine, 6 on an
    AMD EPYC with OpenBLAS 0.3.31, where 12 and 15 are refused); on an Intel Xeon with OpenBLAS 0.3.31 there were
    none, and the deflated run's check closed the band (18 modes in it). Either way the band holds only modes, none
    twice, the coarse mesh's; test_modes_near_a_shift_of_a_free_plate_end_the_band_below_its_rigid_modes ends a band at
    such estimates on every machine."""
    parameters = runpy.run_path(str(Path(__file__).parents[1] / "examples" / "flexible_arm.py"))["PARAMETERS"]
    flexible_arm.build(mbs, n_elements=2000, **parameters)
    fine = exumodal.solve_modes(exumodal.linearize(mbs), n_modes=6)
    check = fine.band.check
    assert "estimate(s) zero within their error bounds" in check or check.startswith("a deflated Arnoldi run's dominant eigenvalue lies outside")
    assert np.all(np.abs(fine.eigenvalues) < fine.band.radius) and "rigid" not in fine.kinds
    assert np.all(np.diff(np.abs(fine.eigenvalues)) > 1e-3 * np.abs(fine.eigenvalues[1:]))  # no mode twice
    container = exu.SystemContainer()
    coarse_model = container.AddSystem()
    flexible_arm.build(coarse_model, n_elements=40, **parameters)
    coarse = exumodal.solve_modes(exumodal.linearize(coarse_model), n_modes=6)
    assert_allclose(fine.eigenvalues, coarse.eigenvalues, rtol=COARSE_MESH_AGREEMENT, atol=0)


@pytest.mark.parametrize("sensor", ["tip_angle", "hub"])
def test_a_beam_stiff_in_shear_and_tension_has_the_bending_modes_of_a_softer_one(mbs, sensor):
    """A beam 1e9 times stiffer in shear and tension than in bending (EA = GA = 5e9, P(0)'s condition near 1e14):
    the dense solver calls its lowest modes rigid (zero within its error bounds), but the shift-invert operator,
    its second block scaled by the wanted modes' |lambda|, resolves them. They are the bending modes of the same
    beam 100 times softer in shear and tension (5e7, a well-conditioned dense solve), within the sparse solve's
    own error bounds plus the two beams' difference (their 5e5 and 5e7 versions differ by 4e-4)."""
    flexible_arm.build(mbs, n_elements=100, sensor=sensor, **dict(STIFF_BEAM, EA=5e9, GA=5e9))
    stiff = exumodal.solve_modes(exumodal.linearize(mbs), n_modes=12)
    softer_model = exu.SystemContainer().AddSystem()
    flexible_arm.build(softer_model, n_elements=100, sensor=sensor, **dict(STIFF_BEAM, EA=5e7, GA=5e7))
    softer = exumodal.solve_modes(exumodal.linearize(softer_model).to_dense(), n_modes=12)
    assert "rigid" not in softer.kinds + stiff.kinds
    assert np.all(np.abs(stiff.eigenvalues - softer.eigenvalues) <= stiff.error_bounds + 1e-3 * np.abs(softer.eigenvalues))


@pytest.mark.parametrize("sensor", ["hub", "tip_angle"])
def test_estimates_too_ill_conditioned_to_tell_from_zero_are_refused(mbs, sensor):
    """A beam 1e11 times stiffer in shear and tension than in bending (1e9 is resolved, see above), with the
    collocated hub controller (symmetric M, D, K: the left vectors are the conjugates of the right ones) and the
    controller sensing the tip's rotation (non-collocated: left vectors by inverse iteration at each eigenvalue):
    the far estimates' error bounds exceed them, as the dense solver's do, and the solve is refused with their
    condition numbers, not returned as modes."""
    flexible_arm.build(mbs, n_elements=100, sensor=sensor, **STIFF_BEAM)
    lin = exumodal.linearize(mbs)
    assert _symmetric(BorderedPencil(lin).pencil) == (sensor == "hub")  # which route the left vectors take
    dense = exumodal.solve_modes(lin.to_dense(), n_modes=2)
    assert dense.kinds == ("rigid", "rigid")  # the independent verdict: zero within the dense error bounds
    pattern = (
        r"eigenvalue\(s\) found are zero within their error bounds .* condition numbers up to [0-9]e\+1[3-9]\), .* fewer than 20 modes below "
        "them: rigid-body modes, or estimates too ill-conditioned"
    )
    with pytest.raises(exumodal.ModelError, match=pattern):
        exumodal.solve_modes(lin, n_modes=20)


@pytest.mark.parametrize("backend", ["dense", "sparse"])
@pytest.mark.parametrize("node_type", list(NODE_TYPES), ids=list(NODE_TYPES))
def test_the_constraint_stiffness_is_the_derivative_of_the_constraint_forces(mbs, backend, node_type):
    """d(C_q^T lambda)/dq with lambda fixed, as each backend computes it (the objects' reaction forces by differences;
    an Euler-parameter node's own normalization p^T p - 1 = 0 by its formula 2 lambda I), against central
    differences of C_q(q)^T lambda of Exudyn's dense constraint Jacobian, at random multipliers: at an equilibrium
    the normalization's multiplier is zero (torques are orthogonal to p), so linearizations there cannot see it.
    A pendulum on a revolute joint, its body frame skew."""
    from exumodal.linearize.dense import DenseBackend
    from exumodal.linearize.model import ExudynModel
    from exumodal.linearize.sparse import SparseBackend

    physical_pendulum(mbs, node_type=NODE_TYPES[node_type], turn=TURNS["skew"])
    model = ExudynModel(mbs)
    q0, v0, _ = model.initial_state()
    point = exumodal.OperatingPoint(q0, v0)
    multipliers = np.random.default_rng(3).uniform(-2.0, 2.0, model.info.n_constraints)
    chosen = (DenseBackend if backend == "dense" else SparseBackend)(model)
    step = 1e-6
    with model.session(point, sparse=chosen.sparse):
        stiffness = chosen.constraint_stiffness(multipliers)
        stiffness = stiffness.toarray() if scipy.sparse.issparse(stiffness) else stiffness
        columns = []
        for j in range(len(q0)):
            forces = []
            for sign in (1.0, -1.0):
                q = q0.copy()
                q[j] += sign * step
                model.set_coordinates(q)
                forces.append(model.constraint_jacobian().T @ multipliers)
            columns.append((forces[0] - forces[1]) / (2 * step))
    # central differences of step 1e-6: truncation 1e-12, round-off eps / step 1e-10 of the forces' scale (|lambda| ~ 1)
    assert_allclose(stiffness, np.array(columns).T, rtol=0, atol=1e-8)


def _cube(side, stiffness=100.0, damping=0.5, kp=44.0, kd=4.8):
    """M, D, K (dense) of a cube of side**3 unit masses joined by springs and dampers to their 6 neighbours, the face
    z = 0 held to ground by the same, and collocated PD controllers on the 4 top corners (benchmarks/modal_scaling.py's
    lattice): its symmetry makes eigenvalues repeated."""
    grid = np.arange(side**3).reshape(side, side, side)
    pairs = [(np.moveaxis(grid, axis, 0)[:-1].ravel(), np.moveaxis(grid, axis, 0)[1:].ravel()) for axis in range(3)]
    laplacian = np.zeros((side**3, side**3))
    for first, second in pairs:
        np.add.at(laplacian, (first, first), 1.0), np.add.at(laplacian, (second, second), 1.0)
        np.add.at(laplacian, (first, second), -1.0), np.add.at(laplacian, (second, first), -1.0)
    laplacian[grid[:, :, 0].ravel(), grid[:, :, 0].ravel()] += 1.0
    corners = np.zeros(side**3)
    corners[grid[[0, 0, -1, -1], [0, -1, 0, -1], -1]] = 1.0
    return np.eye(side**3), damping * laplacian + kd * np.diag(corners), stiffness * laplacian + kp * np.diag(corners)


def test_modes_found_beyond_those_asked_for_are_polished_only_where_that_could_change_the_result(monkeypatch):
    """A cube of 512 masses, 20 modes: ARPACK's band ends inside a repeated eigenvalue (|lambda| = 11.3) whose two
    copies, modes 22 and 23 of those found, the LU of P(0) refines only to backward errors of 1e-10 and 4e-14. Their
    error bounds (6e-9 and 2e-12 of |lambda|) already settle that they are neither zero nor real and lie behind mode 20: they get no LUs of their own (with
    every mode polished, as _DECIDED = 0 makes it, they took two). The 20 modes are numpy's of the state matrix, to
    backward errors of 1e-14, and the band counts the eigenvalues in its disk."""
    import exumodal.eigen.factorization as lu
    import exumodal.eigen.refinement as refinement

    M, D, K = _cube(8)
    lin = exumodal.LinearizedSystem(M=scipy.sparse.csr_array(M), D=scipy.sparse.csr_array(D), K=scipy.sparse.csr_array(K))
    factorize, factorizations = lu.factorize, []
    monkeypatch.setattr(lu, "factorize", lambda *args: factorizations.append(args) or factorize(*args))
    result = exumodal.solve_modes(lin, n_modes=20)
    assert len(factorizations) == 1
    every = companion_eigenvalues(M, D, K)
    upper = every[every.imag > 0]
    assert_allclose(result.eigenvalues, upper[np.argsort(np.abs(upper))][:20], rtol=1e-10)
    assert result.backward_errors.max() <= 1e-14
    assert result.band.count == np.count_nonzero(np.abs(every) < result.band.radius)
    monkeypatch.setattr(refinement, "_DECIDED", 0.0)
    factorizations.clear()
    assert_allclose(exumodal.solve_modes(lin, n_modes=20).eigenvalues, result.eigenvalues, rtol=1e-13)
    assert len(factorizations) == 3


def test_polishing_does_not_turn_a_poor_estimate_into_a_copy_of_another_mode():
    """Undamped diagonal M = I, K = diag(1, 4, 9, ...): eigenvalues +-i j. A poor estimate 2.3i (its vector mostly
    the mode at 2i) polishes by inverse iteration to 2i, the eigenvalue of the mode beside it: that is a copy, not a
    mode found, and it keeps its estimate and its large backward error (which then ends the band below it)."""
    from types import SimpleNamespace

    from exumodal.eigen.pencil import Pencil
    from exumodal.eigen.refinement import polished

    n = 30
    M, D, K = scipy.sparse.eye_array(n, format="csr"), scipy.sparse.csr_array((n, n)), scipy.sparse.diags_array(np.arange(1.0, n + 1) ** 2, format="csr")
    bordered = SimpleNamespace(pencil=Pencil(M, D, K), at=lambda s: s**2 * M + s * D + K, bordered=False)
    lam = np.array([1.0j, 2.0j, 2.3j])
    X = np.zeros((n, 3), dtype=complex)
    X[0, 0], X[1, 1], X[1, 2], X[2, 2] = 1.0, 1.0, 1.0, 0.3
    errors = bordered.pencil.backward_errors(lam, X)
    assert errors[:2].max() < 1e-15 < 1e-3 < errors[2]
    values, _, _ = polished(bordered, "superlu", lam.copy(), X.copy(), X.conj(), errors)
    assert_allclose(values, lam, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "lam, vectors, expected",
    [
        ([2j, 2j * (1 + 2e-6), 3j], [[1, 0, 0], [1, 0, 0], [0, 1, 0]], [True, False]),  # near, same shape: a copy
        ([2j, 2j * (1 + 2e-6), 3j], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [False, False]),  # near, another shape: a mode
        ([2j, 2j * (1 + 2e-3), 3j], [[1, 0, 0], [1, 0, 0], [0, 1, 0]], [False, False]),  # same shape, 2e-3 away
        ([2j, -2j, 3j], [[1, 0, 0], [1, 0, 0], [0, 1, 0]], [False, False]),  # a conjugate pair of a real shape
        ([2j, 2j, 3j], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [True, False]),  # the same eigenvalue
    ],
    ids=["near-same-shape", "near-other-shape", "far-same-shape", "conjugate-pair", "same-eigenvalue"],
)
def test_a_copy_is_the_same_eigenvalue_or_a_near_one_with_the_same_shape(lam, vectors, expected):
    """The copy rule of polishing (exumodal.eigen.refinement._copies) on hand-made modes: mode 1 against modes 0 and 2."""
    from exumodal.eigen.refinement import _copies

    assert _copies(np.array(lam), np.array(vectors, dtype=complex).T, 1).tolist() == expected


def test_modes_near_a_shift_of_a_free_plate_end_the_band_below_its_rigid_modes(mbs):
    """Exudyn's free ANCF thin plate (tests/exudyn_models.py, 4 x 4 elements), the 4 modes nearest 50 Hz: Arnoldi
    also finds the rigid-body modes, which are zero within their error bounds and end the band at |0 - sigma|. The
    modes are the dense solver's four nearest, and the band counts the eigenvalues of the dense solve in its disk."""
    exudyn_models.ancf_thin_plate(mbs, n_elements=4)
    lin = exumodal.linearize(mbs, sparse=True)
    sigma = 2j * math.pi * 50.0
    near = exumodal.solve_modes(lin, n_modes=4, sigma=sigma, which="nearest")
    dense = exumodal.solve_modes(lin.to_dense())
    assert "rigid" in dense.kinds and "rigid" not in near.kinds
    assert "estimate(s) zero within their error bounds" in near.band.check and near.band.radius == pytest.approx(abs(sigma), rel=1e-3)
    distance = np.abs(dense.eigenvalues - sigma)  # the dense modes have Im >= 0, nearer sigma than their conjugates
    assert_allclose(np.sort(np.abs(near.eigenvalues)), np.sort(np.abs(dense.eigenvalues[np.argsort(distance)[:4]])), rtol=1e-9)
    every = np.concatenate([dense.eigenvalues, dense.eigenvalues[dense.eigenvalues.imag != 0].conj()])
    assert near.band.count == np.count_nonzero(np.abs(every - sigma) < near.band.radius)


def test_automatic_route_is_dense_where_a_node_holds_most_coordinates(mbs):
    """Above SPARSE_ABOVE coordinates the automatic choice stays dense where one node holds them: a radar mast of 250
    elements has 502 joint angles on one NodeGenericODE2, and its kinematic tree's mass matrix is full (dense 2.6 s +
    11 s for 300 elements, sparse 83 s + 364 s before the local matrices were cut, 0.23 s + 8 s after at 100)."""
    radar.build(mbs, mast_elements=250)
    lin = exumodal.linearize(mbs)
    assert lin.size == 502 > SPARSE_ABOVE and not lin.is_sparse
    assert np.count_nonzero(lin.M) > DENSE_NODES * lin.size**2

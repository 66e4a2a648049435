"""python-control interop and the controllers' share of each mode.

The interop tests take the ``control`` fixture (conftest.py) and skip without python-control; the controllers'
share needs only numpy and scipy and runs without it.

Independent references: python-control's own ``feedback``, ``poles`` and
``ss`` of hand-built systems; the classical participation factors of the
first-order state matrix written out by hand (numpy's left and right
eigenvectors), for the share of the controller states.
"""

import exudyn as exu
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose
from helpers import add_chain
from test_controllers import A_C, B_C, C_C, D_C, DAMPERS, KD, KI, KP, K_, MASSES, M_, SPRINGS, mimo, one_mode_per_pair, plant_statespace

import exumodal
from exumodal.control import Velocity, to_statespace
from exumodal.models import one_dof


def test_open_loop_export_closes_to_the_exudyn_closed_loop(mbs, control):
    """The chain without its controller, exported (forces on both masses to x1 and v2), closed with the controller in
    python-control: the poles of the hand-built loop and the Exudyn model's closed-loop modes."""
    markers, _ = mimo(mbs)
    plant = exumodal.linearize(mbs, include_controllers=False).to_statespace(inputs=["node1/q0", "node2/q0"], outputs=["node1/q0", Velocity("node2/q0")])
    assert plant.input_labels == ["node1/q0", "node2/q0"] and plant.output_labels == ["node1/q0", "node2/q0_t"]
    hand_built = plant_statespace(control)
    assert_allclose(np.sort_complex(plant.poles()), np.sort_complex(hand_built.poles()), rtol=1e-12)
    assert_allclose(plant.dcgain(), hand_built.dcgain(), rtol=1e-12, atol=1e-15)
    loop = control.feedback(plant, control.ss(A_C, B_C, C_C, D_C), sign=-1)
    modes = exumodal.modal_analysis(mbs)
    assert_allclose(np.sort_complex(modes.eigenvalues), one_mode_per_pair(loop.poles()), rtol=1e-11)


def test_closed_loop_export_eliminates_the_controller_states(mbs, control):
    """With controller states (massless rows, no E matrix in python-control): 4 + 3 states, the same poles as the
    modes, and the frequency response of a force on mass 2 to x2 equals that of the hand-built loop."""
    mimo(mbs)
    lin = exumodal.linearize(mbs)
    system = to_statespace(lin, inputs=["node2/q0"], outputs=["node2/q0"])
    assert system.nstates == 7 and system.state_labels[-3:] == ["node3/q0", "node3/q1", "node3/q2"]
    assert_allclose(np.sort_complex(exumodal.solve_modes(lin).eigenvalues), one_mode_per_pair(system.poles()), rtol=1e-11)
    # by hand: the plant with an extra force input on mass 2, the controller closing x1, v2 onto both forces
    plant = plant_statespace(control)
    extended = control.ss(plant.A, np.hstack([plant.B, plant.B[:, [1]]]), np.vstack([plant.C, [[0, 1, 0, 0]]]), np.zeros((3, 3)))
    closed = control.interconnect(
        [control.ss(extended.A, extended.B, extended.C, extended.D, inputs=["u0", "u1", "f"], outputs=["x1", "v2", "x2"], name="plant"),
         control.ss(A_C, B_C, C_C, D_C, inputs=["e0", "e1"], outputs=["u0", "u1"], name="controller"),
         control.summing_junction(inputs=["-x1"], output="e0"), control.summing_junction(inputs=["-v2"], output="e1")],
        inputs=["f"], outputs=["x2"],
    )
    omega = np.array([0.5, 5.0, 12.0, 40.0])
    assert_allclose(system.frequency_response(omega).complex.ravel(), closed.frequency_response(omega).complex.ravel(), rtol=1e-10)


def test_a_controller_tuned_in_python_control(mbs, control):
    """A PI with a filtered derivative as a python-control transfer function, dropped into the 1-DOF model: the
    Exudyn model's closed-loop modes are the poles of control.feedback(plant, controller)."""
    s = control.tf("s")
    controller = KP + KI / s + KD * s / (1 + 0.01 * s)
    handles = one_dof.build(mbs, k=K_, force=10.0)
    added = exumodal.from_controller(mbs, controller, sensors=[handles.marker])
    assert isinstance(added, exumodal.StateSpaceController) and added.realization.n_states == 2
    plant = 1 / (M_ * s**2 + K_)
    poles = control.feedback(plant, controller).poles()
    assert_allclose(np.sort_complex(exumodal.modal_analysis(mbs, at="static").eigenvalues), one_mode_per_pair(poles), rtol=1e-10)


def test_from_controller_keeps_a_name_of_its_own(mbs, control):
    handles = one_dof.build(mbs, force=0.0)
    added = exumodal.from_controller(mbs, control.ss([[-1.0]], [[1.0]], [[2.0]], [[3.0]], name="servo"), sensors=[handles.marker])
    assert added.name == "servo"
    unnamed = exumodal.from_controller(mbs, control.ss([], [], [], [[3.0]]), sensors=[handles.marker])
    assert unnamed.name == "controller1" and unnamed.realization.n_states == 0


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda mbs, m, control: exumodal.from_controller(mbs, control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], dt=0.01), sensors=[m]), exumodal.ParameterError, "must be continuous-time"),
        (lambda mbs, m, control: exumodal.from_controller(mbs, np.eye(2), sensors=[m]), exumodal.InputTypeError, "must be a control.StateSpace"),
        (
            lambda mbs, m, control: exumodal.linearize(mbs, at="static").to_statespace(inputs=["node9/q0"], outputs=["node0/q0"]),
            exumodal.ParameterError,
            "input 'node9/q0' is not a coordinate",
        ),
        (lambda mbs, m, control: exumodal.linearize(mbs, at="static").to_statespace(inputs="node0/q0", outputs=["node0/q0"]), exumodal.InputTypeError, "must be sequences"),
    ],
    ids=["discrete", "not-a-system", "unknown-label", "string-inputs"],
)
def test_bad_interop_input(mbs, control, call, error, match):
    handles = one_dof.build(mbs, force=0.0)
    with pytest.raises(error, match=match):
        call(mbs, handles.marker, control)


def state_participation(A, mechanics):
    """The controllers' share per eigenvalue from the classical participation factors of a state matrix."""
    values, left, right = scipy.linalg.eig(A, left=True, right=True)
    shares = []
    for k in range(len(values)):
        p = left[:, k].conj() * right[:, k] / (left[:, k].conj() @ right[:, k])
        controller = p[~mechanics].sum()
        shares.append(abs(controller) / (abs(controller) + abs(1 - controller)))
    return values, np.array(shares)


def test_controller_share_against_state_space_participation_factors(mbs):
    """The PI example in states (x, v, z): the integrator mode is the controller's (share near 1), the oscillation
    the mechanics' (near 0), as the participation factors of the hand-written state matrix say (1e-9)."""
    handles = one_dof.build(mbs, k=K_, force=10.0)
    exumodal.PIDController(mbs, sensor=handles.marker, kp=KP, ki=KI, kd=KD)
    result = exumodal.modal_analysis(mbs, at="static")
    A = np.array([[0.0, 1.0, 0.0], [-(K_ + KP) / M_, -KD / M_, KI / M_], [-1.0, 0.0, 0.0]])
    values, shares = state_participation(A, mechanics=np.array([True, True, False]))
    for eigenvalue, share in zip(result.eigenvalues, result.controller_participation):
        assert share == pytest.approx(shares[np.argmin(np.abs(values - eigenvalue))], abs=1e-9)
    assert result.controller_participation[0] > 0.9 and result.controller_participation[1] < 0.1
    assert "controller" in result.table().splitlines()[0]


def test_controller_share_does_not_depend_on_the_realization():
    """The MIMO controller in states T x (T not diagonal): the same modes and the same shares."""
    T = np.array([[2.0, 1.0, 0.0], [0.0, 0.5, 0.0], [1.0, 0.0, 3.0]])
    T_inverse = np.linalg.inv(T)
    results = []
    for A, B, C in ((A_C, B_C, C_C), (T @ A_C @ T_inverse, T @ B_C, C_C @ T_inverse)):
        container = exu.SystemContainer()
        results.append(_mimo_modes(container.AddSystem(), A, B, C))
    assert_allclose(results[0].eigenvalues, results[1].eigenvalues, rtol=1e-10)
    assert_allclose(results[0].controller_participation, results[1].controller_participation, atol=1e-9)


def _mimo_modes(mbs, A, B, C):
    markers = add_chain(mbs, MASSES, SPRINGS, DAMPERS)
    exumodal.StateSpaceController(mbs, sensors=[markers[0], exumodal.Sensor(markers[1], rate=True)], actuators=markers, A=A, B=B, C=C, D=D_C)
    return exumodal.modal_analysis(mbs)

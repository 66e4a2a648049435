"""Bad input to the modal solve and to user-given linearized systems: clear errors naming the item."""

import math

import numpy as np
import pytest

import exumodal


def system(n=2):
    return exumodal.LinearizedSystem(M=np.eye(n), D=np.zeros((n, n)), K=np.diag(np.arange(1.0, n + 1)))


@pytest.mark.parametrize(
    "matrices, message",
    [
        (dict(M=np.eye(2), D=np.zeros((2, 2)), K=np.eye(3)), r"LinearizedSystem: K must have shape \(2, 2\), got \(3, 3\)"),
        (dict(M=np.ones((2, 3)), D=np.zeros((2, 2)), K=np.eye(2)), r"LinearizedSystem: M must be a square matrix, got shape \(2, 3\)"),
        (dict(M=np.eye(2), D=[[0.0, math.nan], [0.0, 0.0]], K=np.eye(2)), r"LinearizedSystem: D must be finite, got non-finite entries at \[\[0, 1\]\]"),
        (dict(M=np.eye(2), D=np.zeros((2, 2)), K=np.eye(2), coordinates=[0.0]), r"coordinates must have shape \(2,\), got \(1,\)"),
        (dict(M=np.eye(2), D=np.zeros((2, 2)), K=np.eye(2), labels=[(1, 0)]), "labels must have 2 entries, got 1"),
        (dict(M=np.eye(2), D=np.zeros((2, 2)), K=np.eye(2), constraint_jacobian=[[1.0, 0.0, 0.0]]), r"constraint_jacobian must have shape \(1, 2\)"),
    ],
    ids=["K-shape", "M-not-square", "nan-in-D", "coordinates-length", "labels-length", "constraint-shape"],
)
def test_bad_linearized_system(matrices, message):
    with pytest.raises(exumodal.ParameterError, match=message):
        exumodal.LinearizedSystem(**matrices)


def test_linearized_system_is_immutable():
    lin = system()
    with pytest.raises(ValueError, match="read-only"):
        lin.K[0, 0] = 5.0
    with pytest.raises(AttributeError):
        lin.K = np.eye(2)


@pytest.mark.parametrize(
    "n_modes, error, message",
    [
        (0, exumodal.ParameterError, "solve_modes: n_modes must be >= 1, got 0"),
        (-3, exumodal.ParameterError, "solve_modes: n_modes must be >= 1, got -3"),
        (3, exumodal.ParameterError, "solve_modes: n_modes=3 exceeds the 2 modes of this system"),
        (1.5, exumodal.InputTypeError, "solve_modes: n_modes must be an integer, got 1.5"),
    ],
    ids=["zero", "negative", "too-many", "float"],
)
def test_bad_n_modes(n_modes, error, message):
    with pytest.raises(error, match=message):
        exumodal.solve_modes(system(), n_modes=n_modes)


def test_solve_modes_needs_a_linearized_system():
    with pytest.raises(exumodal.InputTypeError, match="solve_modes: lin must be a LinearizedSystem, got ndarray"):
        exumodal.solve_modes(np.eye(2))


def test_coordinate_in_no_equation():
    """A coordinate without mass, damping or stiffness makes det P(lambda) = 0 for every lambda."""
    lin = exumodal.LinearizedSystem(M=np.diag([1.0, 0.0]), D=np.zeros((2, 2)), K=np.diag([1.0, 0.0]), labels=[(0, 0), (1, 0)])
    with pytest.raises(exumodal.ModelError, match="coordinate.* node1/q0 have no mass, damping or stiffness"):
        exumodal.solve_modes(lin)


def test_constraints_that_leave_nothing():
    lin = exumodal.LinearizedSystem(M=np.eye(1), D=np.zeros((1, 1)), K=np.eye(1), constraint_jacobian=[[1.0]])
    with pytest.raises(exumodal.ModelError, match="the constraints leave none of the 1 coordinates free: no degree of freedom"):
        exumodal.solve_modes(lin)


def test_an_empty_model_has_no_modes(mbs):
    """Issue 22: an empty model was told "the constraints leave no degree of freedom" though it has no constraints."""
    mbs.Assemble()
    with pytest.raises(exumodal.ModelError, match=r"solve_modes: the system has no coordinates \(no nodes with ODE2 coordinates\): it has no modes"):
        exumodal.modal_analysis(mbs)

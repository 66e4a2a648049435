"""Rotation parameters of Exudyn's 3-D rigid-body nodes, written as body-frame rotation increments.

A node's orientation near an operating point R0 is R = R0 exp([x]), x the
body-frame rotation increment. Each parameterization maps (x, omega, alpha)
(body-frame increment, angular velocity, angular acceleration) to the node's
rotation coordinates and their first and second time derivatives as Exudyn
stores them:

- Euler parameters (``RigidBodyEP``): p' = G^T omega / 4, p'' = G^T alpha / 4 - |p'|^2 p
  (the unit-norm constraint differentiated twice), G = ``EulerParameters2GLocal``;
- Tait-Bryan angles xyz (``RigidBodyRxyz``): p' = G^-1 omega, p'' = G^-1 (alpha - G' p');
- the rotation vector of Exudyn's Lie-group node (``RigidBodyRotVecLG``): its
  velocity coordinates *are* the body-frame angular velocity, and its Jacobians
  are taken with respect to the rotation vector.
"""

import numpy as np
from exudyn.rigidBodyUtilities import EulerParameters2GLocal, RotXYZ2GLocal, RotXYZ2GLocal_t
from scipy.spatial.transform import Rotation

#: Exudyn's rigid-body node types with 3-D rotation parameters, and the number of parameters
ROTATION_NODE_TYPES = {"RigidBodyEP": 4, "RigidBodyRxyz": 3, "RigidBodyRotVecLG": 3}
#: the rotation node types whose velocity coordinates are angular velocities, not rates of the coordinates
LIE_GROUP_NODE_TYPES = {"RigidBodyRotVecLG"}


def skew(vector):
    """The cross-product matrix [v]x of a 3-vector."""
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp_map(vector):
    """exp([v]x): the rotation matrix of a rotation vector."""
    return Rotation.from_rotvec(vector).as_matrix()


def log_map(matrix):
    """The rotation vector (|v| <= pi) of a rotation matrix."""
    return Rotation.from_matrix(matrix).as_rotvec()


def right_jacobian(vector):
    """J_r(v): omega = J_r(v) v' for R = exp([v]x), the body-frame angular velocity of a rotation vector's rate."""
    angle = np.linalg.norm(vector)
    S = skew(vector)
    if angle < 1e-4:  # series: the closed form loses digits to cancellation
        a, b = 0.5 - angle**2 / 24.0, 1.0 / 6.0 - angle**2 / 120.0
    else:
        a, b = (1.0 - np.cos(angle)) / angle**2, (angle - np.sin(angle)) / angle**3
    return np.eye(3) - a * S + b * S @ S


class RotationParameters:
    """The rotation coordinates of one Exudyn rigid-body node type (see the module docstring)."""

    def __init__(self, node_type):
        self.node_type = node_type
        self.size = ROTATION_NODE_TYPES[node_type]
        self.lie_group = node_type in LIE_GROUP_NODE_TYPES

    def matrix(self, p):
        """The rotation matrix of parameters p."""
        if self.node_type == "RigidBodyEP":
            return Rotation.from_quat([p[1], p[2], p[3], p[0]]).as_matrix()
        if self.node_type == "RigidBodyRxyz":
            return Rotation.from_euler("XYZ", p).as_matrix()
        return exp_map(p)

    def _rate_map(self, p):
        """Gamma(p): parameter rates of a body-frame angular velocity (for the Lie-group node: of the rotation vector)."""
        if self.node_type == "RigidBodyEP":
            return 0.25 * EulerParameters2GLocal(p).T
        if self.node_type == "RigidBodyRxyz":
            return np.linalg.inv(RotXYZ2GLocal(p))
        return np.linalg.inv(right_jacobian(p))

    def parameters(self, target, near):
        """The parameters of rotation matrix ``target`` on the branch of ``near`` (Newton from ``near``)."""
        p = np.array(near, dtype=float)
        for _ in range(20):
            error = log_map(self.matrix(p).T @ target)
            if np.linalg.norm(error) <= 1e-15:
                break
            p = p + self._rate_map(p) @ error
            if self.node_type == "RigidBodyEP":
                p /= np.linalg.norm(p)
        return p

    def velocity_coordinates(self, p, omega):
        """The node's rotation velocity coordinates for body-frame angular velocity omega."""
        if self.lie_group:
            return np.array(omega, dtype=float)
        return self._rate_map(p) @ omega

    def velocity_tangent(self, p):
        """d(velocity coordinates) / d omega at parameters p."""
        return np.eye(3) if self.lie_group else self._rate_map(p)

    def acceleration_coordinates(self, p, p_t, alpha):
        """The node's rotation acceleration coordinates for body-frame angular acceleration alpha."""
        if self.lie_group:
            return np.array(alpha, dtype=float)
        if self.node_type == "RigidBodyEP":
            return 0.25 * EulerParameters2GLocal(p).T @ alpha - (p_t @ p_t) * p
        return np.linalg.solve(RotXYZ2GLocal(p), alpha - RotXYZ2GLocal_t(p, p_t) @ p_t)

    def angular_velocity(self, p, p_t):
        """Body-frame angular velocity of parameters p with velocity coordinates p_t."""
        if self.lie_group:
            return np.array(p_t, dtype=float)
        if self.node_type == "RigidBodyEP":
            return EulerParameters2GLocal(p) @ p_t
        return RotXYZ2GLocal(p) @ p_t

    def angular_acceleration(self, p, p_t, p_tt):
        """Body-frame angular acceleration of parameters p with velocity and acceleration coordinates p_t, p_tt."""
        if self.lie_group:
            return np.array(p_tt, dtype=float)
        if self.node_type == "RigidBodyEP":
            return EulerParameters2GLocal(p) @ p_tt  # G'(p) p' = G(p') p' = 0 for Euler parameters
        return RotXYZ2GLocal(p) @ p_tt + RotXYZ2GLocal_t(p, p_t) @ p_t

    def position_rate(self, p, p_t):
        """dp/dt: the parameters' time derivative (differs from p_t for the Lie-group node)."""
        if self.lie_group:
            return np.linalg.inv(right_jacobian(p)) @ p_t
        return np.array(p_t, dtype=float)

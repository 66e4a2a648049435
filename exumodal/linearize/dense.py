"""The dense backend of :func:`.evaluation.evaluate`: Exudyn's dense system matrices (n x n numpy arrays).

Exudyn differentiates loads (and objects without analytic Jacobians) by
forward differences; here two step sizes are combined by Richardson
extrapolation. What Exudyn's Jacobians leave out, the stiffness of preloaded
constraints and d(M(q) a)/dq, comes from central differences of its reaction
and inertia forces.
"""

import numpy as np

from .differences import CENTRAL_4, columns, relative_steps
from .evaluation import DIFFERENCE_ACCURACY, Jacobians, changes_with_configuration
from .model import ITEM

# relative step of Exudyn's (forward-difference) numerical Jacobians of loads and of objects
# without analytic Jacobians; two steps, h and h/2, combined by Richardson extrapolation give
# O(h^2) + round-off / h: about 1e-10 relative, where Exudyn's default (1e-7, one step) gives 1e-7
_RICHARDSON_STEP = 1e-4
# relative step of the central differences of reaction and inertia forces (round-off / step: 1e-10)
_DIFFERENCE_STEP = 1e-6
# relative step of the fourth-order central differences of the forces on turning rotation parameters: truncation
# step^4 (1e-12 on a radian), round-off eps I Omega^2 / step
_FORCE_STEP = 1e-3


class DenseBackend:
    """M, D, K, G and their stiffness terms from Exudyn's dense system matrices.

    Parameters
    ----------
    model : ExudynModel
    """

    sparse = False

    def __init__(self, model):
        self.model = model

    def mass_matrix(self):
        """M(q) at the current state (in a session)."""
        return self.model.mass_matrix()

    def constraint_jacobian(self):
        """C_q at the current state (in a session)."""
        return self.model.constraint_jacobian()

    def _extrapolated(self, point):
        """K, D by Richardson extrapolation of two step sizes of Exudyn's numerical Jacobians, and their errors.

        Forward differences are O(step); two steps h, h/2 give 2 J(h/2) - J(h) = J + O(h^2). The errors
        (2-norms of D and K) estimate what is left: J(h) - J(h/2) is the first-order error at h/2, the
        remainder about that times the relative step (times 10). On turning 3-D rotations those columns
        come from :meth:`_force_columns` instead.
        """
        results = []
        for step in (_RICHARDSON_STEP, _RICHARDSON_STEP / 2):
            with self.model.session(point, numerical_step=step):
                results.append(self.model.stiffness_and_damping())
        (K1, D1), (K2, D2) = results
        K, D = 2.0 * K2 - K1, 2.0 * D2 - D1
        changes, replaced = [D1 - D2, K1 - K2], (0.0, 0.0)
        moving = self._moving_rotations(point)
        if moving.size:  # these columns by central differences instead, with their own accuracy
            K_moving, D_moving = self._force_columns(point, moving)
            K[:, moving], D[:, moving] = K_moving, D_moving
            for change in changes:
                change[:, moving] = 0.0
            replaced = (DIFFERENCE_ACCURACY * np.linalg.norm(D_moving), DIFFERENCE_ACCURACY * np.linalg.norm(K_moving))
        return K, D, tuple(10.0 * _RICHARDSON_STEP * np.linalg.norm(change) + other for change, other in zip(changes, replaced))

    def _moving_rotations(self, point):
        """The rotation coordinates of the 3-D rigid-body nodes that turn at ``point``."""
        turning = [rotation for _, rotation in self.model.info.rotation_coordinates if np.any(point.velocities[rotation] != 0.0)]
        return np.concatenate(turning) if turning else np.zeros(0, dtype=int)

    def _force_columns(self, point, indices):
        """-df/dq and -df/dq' in the columns ``indices``, by central differences of Exudyn's forces f(q, q').

        On turning rotations Exudyn's Jacobians are not enough: its analytic connector Jacobians leave out
        d(c v_marker)/dq on Euler parameters and Rxyz (c Omega s at speed), and its forward differences of a
        body's inertia forces, of size I Omega^2, lose digits to round-off over their small absolute steps
        (1e-7 relative at 1000 rad/s on Rxyz; on the Lie-group node a top's error passed its bound at 3000 rad/s).
        """
        model, n = self.model, self.model.info.n
        state = np.concatenate([point.coordinates, point.velocities])
        both = np.concatenate([indices, n + indices])
        # the rates' steps on the scale of the fastest: forces of size I Omega^2 cancel to the small ones measured
        speed = max(1.0, float(np.abs(point.velocities[indices]).max()))
        steps = np.concatenate([relative_steps(point.coordinates, indices, _FORCE_STEP), np.full(len(indices), _FORCE_STEP * speed)])

        def forces(x):
            model.set_state(x[:n], x[n:], point.time)
            return model.forces()

        with model.session(point):
            derivatives = -columns(forces, state, both, steps, CENTRAL_4)
        return derivatives[:, : len(indices)], derivatives[:, len(indices) :]

    def jacobians(self, point):
        """K, D of the closed loop at ``point`` and their open-loop parts (:class:`.evaluation.Jacobians`).

        The load user functions' part is the difference of the Jacobians with and without them (Exudyn
        differentiates them by their marker's coordinates and those declared with
        ``AddODE2LoadDependencies``); the controllers' part is their items' own matrices.
        """
        model = self.model
        K, D, errors = self._extrapolated(point)
        K_user, D_user, mechanics_errors = np.zeros_like(K), np.zeros_like(D), errors
        if model.info.feedback_loads:
            with model.without_load_user_functions(model.info.feedback_loads):
                K_passive, D_passive, mechanics_errors = self._extrapolated(point)
            K_user, D_user = K - K_passive, D - D_passive
        K_controllers, D_controllers = np.zeros_like(K), np.zeros_like(D)
        for _, ltg, stiffness, damping in model.controller_matrices():
            np.add.at(K_controllers, (ltg[:, None], ltg[None, :]), stiffness)
            np.add.at(D_controllers, (ltg[:, None], ltg[None, :]), damping)
        return Jacobians(K, D, K_controllers + K_user, D_controllers + D_user, K_user, D_user, errors, mechanics_errors)

    def _differences(self, evaluate, indices):
        """Central differences of ``evaluate()`` (at the current state) by the current coordinates ``indices``."""
        model = self.model
        q0 = model.coordinates()

        def at(q):
            model.set_coordinates(q)
            return evaluate()

        try:
            return columns(at, q0, indices, relative_steps(q0, indices, _DIFFERENCE_STEP))
        finally:
            model.set_coordinates(q0)

    def constraint_stiffness(self, multipliers):
        """d(C_q^T lambda)/dq with lambda fixed at the current state: the stiffness of preloaded constraints.

        Exudyn's Jacobians leave this term out; without it a pendulum in Cartesian coordinates has no
        lateral stiffness (omega = 0 instead of sqrt(g / L)). The objects' part by differences of their
        reaction forces, an Euler-parameter node's own normalization's (2 lambda I) by its formula.
        """
        model = self.model
        n = model.info.n
        stiffness = np.zeros((n, n))
        for ae, ltg, _ in model.euler_parameter_nodes:
            stiffness[ltg, ltg] += 2.0 * multipliers[ae]
        model.set_multipliers(multipliers)
        for item in model.constraint_objects:
            # the reaction forces act on the item's coordinates, which may repeat a global one
            ltg = model.object_coordinates(item)
            unique = np.unique(ltg)
            reaction = lambda item=item: model.compute_item(item, ITEM.ReactionForces)  # noqa: E731
            np.add.at(stiffness, (ltg[:, None], unique[None, :]), self._differences(reaction, unique))
        return stiffness

    def inertia_stiffness(self, accelerations):
        """d(M(q) a)/dq with the accelerations a fixed (zero where the mass matrix does not depend on q).

        Exudyn's Jacobians are those of the right-hand side; off an equilibrium (a != 0) the
        configuration dependence of the mass matrix adds this term to the stiffness.
        """
        model = self.model
        n = model.info.n
        if not changes_with_configuration(model, model.mass_matrix):
            return np.zeros((n, n))
        return self._differences(lambda: model.mass_matrix() @ accelerations, range(n))

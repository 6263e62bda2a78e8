"""Learned second-order models as full state derivatives, with their Jacobians.

The free-flight study (Kim & Billard 2012, Sec. 3.2, Eqs. (14)-(19)) learns only the
accelerations ``xi_ddot = f(zeta)``; filtering and prediction need the augmented
model ``zeta_dot = f_AUG(zeta)`` and its Jacobian ``F = d f_AUG / d zeta``.

* :class:`SecondOrderDynamics`: ``zeta = (xi, xi_dot)`` with ``D`` coordinates,
  ``f_AUG = (xi_dot, f(zeta))`` (the paper's form).
* :class:`RigidBodyDynamics`: the grasp point's ``zeta = (p, q, v, w)`` of
  :func:`symid.systems.second_order_data` (position, unit quaternion body-to-world,
  world velocity, body angular velocity; 13 numbers), ``p_dot = v``,
  ``q_dot = q (x) (0, w) / 2`` and ``(v_dot, w_dot) = f(zeta)`` (6 learned outputs).

``regressor`` is any fitted model with ``predict(Z) -> (n, n_out)`` and, for
:meth:`jacobian`, ``jacobian(Z) -> (n, n_out, n_state)`` (symid's baselines,
:class:`~symid.sr.MultiOutputSR`).  When the regressor was trained on outputs
normalised by a :class:`~symid.data.Normalizer` (the paper's ``[-0.5, 0.5]``), pass
it as ``output_normalizer``: predictions and Jacobians are mapped back to physical
units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from symid.estimation._compiled import RIGID_BODY, SECOND_ORDER, CompiledDynamics
from symid.expr import LinearModel

RIGID_BODY_STATE = ("gx", "gy", "gz", "gqw", "gqx", "gqy", "gqz",
                    "gvx", "gvy", "gvz", "gwx", "gwy", "gwz")
"""State layout of :class:`RigidBodyDynamics` (the columns of ``second_order_data``)."""


class JacobianUnavailable(TypeError):
    """The model has no analytic Jacobian, which the EKF needs."""


class _LearnedDynamics:
    n_state: int
    n_out: int
    kinematics = SECOND_ORDER   # what the compiled path adds to the accelerations

    if TYPE_CHECKING:  # each model's kinematic rows of the derivative and the Jacobian
        def _kinematics(self, Z, out) -> None: ...

        def _kinematics_jacobian(self, Z, F) -> None: ...

    def __init__(self, regressor, output_normalizer=None):
        if not callable(getattr(regressor, "predict", None)):
            raise TypeError(f"{type(self).__name__}: regressor must have predict(Z), got "
                            f"{type(regressor).__name__}")
        self.regressor = regressor
        self.output_normalizer = output_normalizer
        self._scale, self._offset = self._output_map()

    def _output_map(self):
        if self.output_normalizer is None:
            return np.ones(self.n_out), np.zeros(self.n_out)
        scale, centre, middle = self.output_normalizer._scale()
        if len(scale) != self.n_out:
            raise ValueError(f"{type(self).__name__}: output_normalizer has {len(scale)} "
                             f"column(s), the model {self.n_out} outputs")
        return 1.0 / scale, centre - middle / scale   # y = z / s + (c - m / s)

    # ------------------------------------------------------------------ learned part
    def _check(self, Z) -> np.ndarray:
        Z = np.asarray(Z, dtype=float)
        single = Z.ndim == 1
        Z = Z.reshape(-1, self.n_state) if single else Z
        if Z.ndim != 2 or Z.shape[1] != self.n_state:
            raise ValueError(f"{type(self).__name__}: states must have {self.n_state} "
                             f"columns, got shape {np.shape(Z)}")
        return Z

    def accelerations(self, Z) -> np.ndarray:
        """The learned outputs at states ``Z`` ``(n, n_state)``, physical units, ``(n, n_out)``.

        Rows that are not finite (a diverged integration) give NaN without reaching the
        regressor.
        """
        Z = self._check(Z)
        ok = np.all(np.isfinite(Z), axis=1)
        out = np.full((len(Z), self.n_out), np.nan)
        if ok.any():
            pred = self.regressor.predict(Z if ok.all() else Z[ok])
            out[ok] = np.asarray(pred, dtype=float).reshape(int(ok.sum()), self.n_out)
        return out * self._scale + self._offset

    def acceleration_jacobian(self, Z) -> np.ndarray:
        """``d accelerations / d zeta`` of shape ``(n, n_out, n_state)``.

        Raises
        ------
        JacobianUnavailable
            When the regressor has no ``jacobian`` method.
        """
        Z = self._check(Z)
        jac = getattr(self.regressor, "jacobian", None)
        if not callable(jac):
            raise JacobianUnavailable(
                f"{type(self.regressor).__name__} has no analytic Jacobian (jacobian(Z)); the "
                "EKF needs d f / d zeta: use a symid baseline (SVRModel, GMRModel, LWPRModel, "
                "ESNModel) or an SR model (MultiOutputSR)")
        J = np.asarray(jac(Z), dtype=float).reshape(len(Z), self.n_out, self.n_state)
        return J * self._scale[None, :, None]

    # ------------------------------------------------------------------ the whole model
    def derivative(self, Z) -> np.ndarray:
        """``zeta_dot = f_AUG(zeta)`` at states ``Z`` ``(n, n_state)`` or ``(n_state,)``.

        One state of a symbolic model runs the compiled model (the EKF's inner loop).
        """
        single = np.ndim(Z) == 1
        fast = self._compiled() if single and np.shape(Z) == (self.n_state,) else None
        if fast is not None and np.all(np.isfinite(Z)):
            return fast.derivative(Z)
        Z = self._check(Z)
        out = np.empty_like(Z)
        self._kinematics(Z, out)
        out[:, self.n_state - self.n_out:] = self.accelerations(Z)
        return out[0] if single else out

    def jacobian(self, Z) -> np.ndarray:
        """``F = d f_AUG / d zeta`` (Eq. (19)): ``(n, n_state, n_state)`` or one matrix.

        One state of a symbolic model runs its compiled derivative trees.
        """
        single = np.ndim(Z) == 1
        fast = self._compiled() if single and np.shape(Z) == (self.n_state,) else None
        if fast is not None:
            return fast.jacobian(Z)
        Z = self._check(Z)
        F = np.zeros((len(Z), self.n_state, self.n_state))
        self._kinematics_jacobian(Z, F)
        F[:, self.n_state - self.n_out:, :] = self.acceleration_jacobian(Z)
        return F[0] if single else F

    def _compiled(self):
        if self.symbolic_models() is None:
            return None
        return CompiledDynamics.from_dynamics(self)

    def normalize(self, Z) -> np.ndarray:
        """A state made valid again (no-op here; unit quaternion for the rigid body)."""
        return np.asarray(Z, dtype=float)

    def measurement_residual(self, z, Hx) -> np.ndarray:
        """``z - H x`` (the rigid body aligns the measured quaternion's sign first)."""
        return np.asarray(z, dtype=float) - Hx

    def symbolic_models(self) -> list[LinearModel] | None:
        """The regressor's per-output ``LinearModel`` s when it has them (compiled paths)."""
        models = getattr(self.regressor, "models_", None)
        if models is None or not all(isinstance(m, LinearModel) for m in models):
            return None
        if len(models) != self.n_out or any(len(m.variables) != self.n_state for m in models):
            return None
        return list(models)


class SecondOrderDynamics(_LearnedDynamics):
    """``zeta = (xi, xi_dot)``, ``f_AUG = (xi_dot, f(zeta))`` (Eqs. (14)-(16)).

    Parameters
    ----------
    regressor : fitted model
        ``f``: states ``(n, 2 D)`` -> accelerations ``(n, D)``.
    n_coordinates : int
        ``D``.
    output_normalizer : Normalizer, optional
        The normaliser of the training outputs (see the module docstring).
    """

    def __init__(self, regressor, n_coordinates: int, output_normalizer=None):
        if int(n_coordinates) < 1:
            raise ValueError(f"SecondOrderDynamics: n_coordinates must be >= 1, got "
                             f"{n_coordinates!r}")
        self.n_out = int(n_coordinates)
        self.n_state = 2 * self.n_out
        super().__init__(regressor, output_normalizer)

    def _kinematics(self, Z, out):
        out[:, :self.n_out] = Z[:, self.n_out:]

    def _kinematics_jacobian(self, Z, F):
        D = self.n_out
        F[:, np.arange(D), D + np.arange(D)] = 1.0


class RigidBodyDynamics(_LearnedDynamics):
    """The grasp point of a free-flying object: ``(p, q, v, w)``, learned ``(v_dot, w_dot)``.

    Parameters
    ----------
    regressor : fitted model
        13 states (:data:`RIGID_BODY_STATE` order) -> 6 outputs ``gax, gay, gaz`` (world)
        and ``gdwx, gdwy, gdwz`` (body), as :func:`symid.systems.second_order_data` makes.
    output_normalizer : Normalizer, optional
        The normaliser of the training outputs (see the module docstring).
    """

    n_state, n_out = 13, 6
    state_names = RIGID_BODY_STATE
    kinematics = RIGID_BODY

    def _kinematics(self, Z, out):
        q, w = Z[:, 3:7], Z[:, 10:13]
        out[:, 0:3] = Z[:, 7:10]
        out[:, 3:7] = 0.5 * quat_times_pure(q, w)

    def _kinematics_jacobian(self, Z, F):
        q, w = Z[:, 3:7], Z[:, 10:13]
        F[:, 0:3, 7:10] = np.eye(3)
        F[:, 3:7, 3:7] = 0.5 * _omega_matrix(w)
        F[:, 3:7, 10:13] = 0.5 * _xi_matrix(q)

    def normalize(self, Z) -> np.ndarray:
        """The quaternion rescaled to unit length (after an integration step or an update)."""
        Z = np.array(Z, dtype=float)
        q = Z[..., 3:7]
        Z[..., 3:7] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return Z

    def measurement_residual(self, z, Hx) -> np.ndarray:
        """``z - H x``; a measured quaternion of the other sign (same rotation) is flipped."""
        z = np.array(z, dtype=float)
        if z.shape[-1] >= 7 and np.dot(z[3:7], Hx[3:7]) < 0:
            z[3:7] = -z[3:7]
        return z - Hx


def quat_times_pure(q, w):
    """``q (x) (0, w)`` for rows ``q`` ``(n, 4)`` and ``w`` ``(n, 3)``."""
    qw, qx, qy, qz = q.T
    wx, wy, wz = w.T
    return np.column_stack([-qx * wx - qy * wy - qz * wz,
                            qw * wx + qy * wz - qz * wy,
                            qw * wy - qx * wz + qz * wx,
                            qw * wz + qx * wy - qy * wx])


def _omega_matrix(w):
    """``d (q (x) (0, w)) / d q``: ``(n, 4, 4)``."""
    wx, wy, wz = w.T
    z = np.zeros_like(wx)
    return np.stack([np.stack([z, -wx, -wy, -wz], -1),
                     np.stack([wx, z, wz, -wy], -1),
                     np.stack([wy, -wz, z, wx], -1),
                     np.stack([wz, wy, -wx, z], -1)], axis=1)


def _xi_matrix(q):
    """``d (q (x) (0, w)) / d w``: ``(n, 4, 3)``."""
    qw, qx, qy, qz = q.T
    return np.stack([np.stack([-qx, -qy, -qz], -1),
                     np.stack([qw, -qz, qy], -1),
                     np.stack([qz, qw, -qx], -1),
                     np.stack([-qy, qx, qw], -1)], axis=1)

"""Compiled trajectory integration of symbolic (SR) second-order models.

A symbolic model of every output is one flat node program (shared subtrees once,
:func:`symid.expr.compile_trees`); the RK4 loop, the kinematics and the program run
in one numba function, state by state, without Python in the loop.  This is what
makes a 1-s, 120-Hz trajectory of an SR model cost well under a millisecond.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from symid.expr import compile_trees
from symid.expr._kernels import run_program_point

SECOND_ORDER, RIGID_BODY = 0, 1


@dataclass(frozen=True)
class CompiledDynamics:
    """Arrays of a symbolic ``f_AUG`` for :func:`rk4_trajectory`."""

    kind: int
    n_state: int
    ops: np.ndarray
    arg0: np.ndarray
    arg1: np.ndarray
    constants: np.ndarray
    roots: np.ndarray      # node of each feature
    owner: np.ndarray      # output of each feature
    coef: np.ndarray       # its coefficient
    intercept: np.ndarray  # (n_out,)
    scale: np.ndarray      # output de-normalisation: y = z * scale + offset
    offset: np.ndarray

    @classmethod
    def from_dynamics(cls, dynamics) -> CompiledDynamics | None:
        """The compiled form of a dynamics object with symbolic models, else ``None``."""
        from symid.estimation._dynamics import RigidBodyDynamics

        models = dynamics.symbolic_models()
        if models is None:
            return None
        trees, owner, coef = [], [], []
        for j, m in enumerate(models):
            trees += list(m.features)
            owner += [j] * m.n_features
            coef += [float(c) for c in m.coefficients]
        variables = models[0].variables
        if any(m.variables != variables for m in models):
            return None
        program = compile_trees(trees, variables)
        kind = RIGID_BODY if isinstance(dynamics, RigidBodyDynamics) else SECOND_ORDER
        return cls(kind, dynamics.n_state, program.ops, program.arg0, program.arg1,
                   program.constants, np.asarray(program.roots, dtype=np.int64),
                   np.asarray(owner, dtype=np.int64), np.asarray(coef, dtype=float),
                   np.array([m.intercept for m in models], dtype=float),
                   np.asarray(dynamics._scale, dtype=float),
                   np.asarray(dynamics._offset, dtype=float))

    def trajectory(self, z0, dt: float, n_steps: int) -> np.ndarray:
        """RK4 from ``z0``: shape ``(n_steps + 1, n_state)``."""
        out = np.empty((int(n_steps) + 1, self.n_state))
        rk4_trajectory(self.kind, self.ops, self.arg0, self.arg1, self.constants, self.roots,
                       self.owner, self.coef, self.intercept, self.scale, self.offset,
                       np.ascontiguousarray(z0, dtype=float), float(dt), out)
        return out


@njit(cache=True, nogil=True)
def _derivative(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, z,
                values, acc, out):
    n_state = z.shape[0]
    n_out = b.shape[0]
    run_program_point(ops, a0, a1, consts, z, values)
    for j in range(n_out):
        acc[j] = b[j]
    for r in range(roots.shape[0]):
        acc[owner[r]] += coef[r] * values[roots[r]]
    first = n_state - n_out
    for j in range(n_out):
        out[first + j] = acc[j] * scale[j] + offset[j]
    if kind == SECOND_ORDER:
        for i in range(first):
            out[i] = z[first + i]
    else:
        qw, qx, qy, qz = z[3], z[4], z[5], z[6]
        wx, wy, wz = z[10], z[11], z[12]
        out[0], out[1], out[2] = z[7], z[8], z[9]
        out[3] = 0.5 * (-qx * wx - qy * wy - qz * wz)
        out[4] = 0.5 * (qw * wx + qy * wz - qz * wy)
        out[5] = 0.5 * (qw * wy - qx * wz + qz * wx)
        out[6] = 0.5 * (qw * wz + qx * wy - qy * wx)


@njit(cache=True, nogil=True)
def rk4_trajectory(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, z0, dt,
                   out):
    """Classical RK4 of ``f_AUG`` from ``z0`` into ``out`` ``(n_steps + 1, n_state)``;
    the rigid body's quaternion is renormalised after every step."""
    n = z0.shape[0]
    values = np.empty(ops.shape[0])
    acc = np.empty(b.shape[0])
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    tmp = np.empty(n)
    out[0] = z0
    for t in range(out.shape[0] - 1):
        z = out[t]
        _derivative(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, z,
                    values, acc, k1)
        for i in range(n):
            tmp[i] = z[i] + 0.5 * dt * k1[i]
        _derivative(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, tmp,
                    values, acc, k2)
        for i in range(n):
            tmp[i] = z[i] + 0.5 * dt * k2[i]
        _derivative(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, tmp,
                    values, acc, k3)
        for i in range(n):
            tmp[i] = z[i] + dt * k3[i]
        _derivative(kind, ops, a0, a1, consts, roots, owner, coef, b, scale, offset, tmp,
                    values, acc, k4)
        for i in range(n):
            out[t + 1, i] = z[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if kind == RIGID_BODY:
            norm = np.sqrt(out[t + 1, 3] ** 2 + out[t + 1, 4] ** 2 + out[t + 1, 5] ** 2
                           + out[t + 1, 6] ** 2)
            for i in range(3, 7):
                out[t + 1, i] /= norm

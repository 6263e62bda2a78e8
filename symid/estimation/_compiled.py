"""Compiled trajectory integration of symbolic (SR) second-order models.

The symbolic models of all outputs become one flat node program (shared subtrees once,
:func:`symid.expr.compile_trees`), which is written out as straight-line Python source,
one assignment per node in terms of the scalar helpers of :mod:`symid.expr.kernels`
(the evaluator's very protections), and compiled by numba together with the
kinematics.  The RK4 loop runs in numba too and calls it state by state: no Python and
no per-node dispatch in the loop, which is what makes a 1-s, 120-Hz trajectory of an SR
model cost a fraction of a millisecond.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from symid.expr import compile_trees, kernels
from symid.expr import opcodes as oc

SECOND_ORDER, RIGID_BODY = 0, 1
"""The kinematics a learned dynamics adds to its accelerations (its ``kinematics``)."""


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
    models: tuple = field(default=(), repr=False, compare=False)
    _deriv: object = field(default=None, repr=False, compare=False)
    _jac: object = field(default=None, repr=False, compare=False)

    @classmethod
    def from_dynamics(cls, dynamics) -> CompiledDynamics | None:
        """The compiled form of a dynamics object with symbolic models, else ``None``.

        Kept on ``dynamics`` while its models are the same objects (a refit replaces them).
        """
        models = dynamics.symbolic_models()
        if models is None:
            return None
        key = tuple(id(m) for m in models)
        cached = getattr(dynamics, "_compiled_cache", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        built = cls._build(dynamics, models)
        dynamics._compiled_cache = (key, built)
        return built

    @classmethod
    def _build(cls, dynamics, models) -> CompiledDynamics | None:
        trees, owner, coef = [], [], []
        for j, m in enumerate(models):
            trees += list(m.features)
            owner += [j] * m.n_features
            coef += [float(c) for c in m.coefficients]
        variables = models[0].variables
        if any(m.variables != variables for m in models):
            return None
        program = compile_trees(trees, variables)
        kind = RIGID_BODY if dynamics.kinematics == RIGID_BODY else SECOND_ORDER
        return cls(kind, dynamics.n_state, program.ops, program.arg0, program.arg1,
                   program.constants, np.asarray(program.roots, dtype=np.int64),
                   np.asarray(owner, dtype=np.int64), np.asarray(coef, dtype=float),
                   np.array([m.intercept for m in models], dtype=float),
                   np.asarray(dynamics._scale, dtype=float),
                   np.asarray(dynamics._offset, dtype=float), tuple(models))

    def source(self) -> str:
        """Python source of ``deriv(z, out)``: ``out[:] = f_AUG(z)``, one line per node."""
        lines = ["def deriv(z, out):", *_node_lines(self)]
        n_out = len(self.intercept)
        first = self.n_state - n_out
        for j in range(n_out):   # the evaluator's order: intercept, then feature by feature
            terms = [_literal(self.intercept[j])] + [
                f"{_literal(c)} * v{int(r)}" for r, o, c in zip(self.roots, self.owner,
                                                                self.coef, strict=True)
                if o == j]
            total = terms[0]
            for t in terms[1:]:
                total = f"({total} + {t})"
            lines.append(f"    out[{first + j}] = {total} * {_literal(self.scale[j])} + "
                         f"{_literal(self.offset[j])}")
        lines += _KINEMATICS[self.kind](first)
        return "\n".join(lines) + "\n"

    def jacobian_source(self) -> str:
        """Python source of ``jac(z, J)``: the non-zero entries of ``F = d f_AUG / d zeta``
        into a zeroed ``J`` (the models' exact derivative trees, shared subtrees once)."""
        n_out = len(self.intercept)
        first = self.n_state - n_out
        trees, where = [], []
        for j, m in enumerate(self.models):
            for i, tree in enumerate(m.gradient_trees()):
                trees.append(tree)
                where.append((first + j, i, self.scale[j]))
        program = compile_trees(trees, self.models[0].variables)
        lines = ["def jac(z, J):", *_node_lines(program)]
        for root, (row, col, scale) in zip(program.roots, where, strict=True):
            lines.append(f"    J[{row}, {col}] = v{int(root)} * {_literal(scale)}")
        lines += _KINEMATIC_JACOBIANS[self.kind](first)
        return "\n".join(lines) + "\n"

    def jacobian_function(self):
        """The numba-compiled ``jac(z, J)`` of :meth:`jacobian_source` (compiled once)."""
        if self._jac is None:
            object.__setattr__(self, "_jac", _compiled_source(self.jacobian_source(), "jac"))
        return self._jac

    def derivative(self, z) -> np.ndarray:
        """``f_AUG(z)`` of one state (compiled)."""
        out = np.empty(self.n_state)
        self.derivative_function()(np.ascontiguousarray(z, dtype=float), out)
        return out

    def jacobian(self, z) -> np.ndarray:
        """``F(z)`` of one state (compiled)."""
        J = np.zeros((self.n_state, self.n_state))
        self.jacobian_function()(np.ascontiguousarray(z, dtype=float), J)
        return J

    def derivative_function(self):
        """The numba-compiled ``deriv(z, out)`` of :meth:`source` (compiled once)."""
        if self._deriv is None:
            object.__setattr__(self, "_deriv", _compiled_source(self.source()))
        return self._deriv

    def trajectory(self, z0, dt: float, n_steps: int) -> np.ndarray:
        """RK4 from ``z0``: shape ``(n_steps + 1, n_state)``."""
        out = np.empty((int(n_steps) + 1, self.n_state))
        rk4_trajectory(self.derivative_function(), self.kind == RIGID_BODY,
                       np.ascontiguousarray(z0, dtype=float), float(dt), out)
        return out


def _node_lines(program) -> list[str]:
    """One assignment ``v{k} = ...`` per node of a program (``ops, arg0, arg1, constants``)."""
    lines = []
    for k, op in enumerate(program.ops):
        a, b = int(program.arg0[k]), int(program.arg1[k])
        if op == oc.VAR:
            rhs = f"z[{a}]"
        elif op == oc.CONST:
            rhs = _literal(program.constants[a])
        else:
            rhs = kernels.SCALAR_CODE[int(op)].format(f"v{a}", f"v{b}")
        lines.append(f"    v{k} = {rhs}")
    return lines


@functools.lru_cache(maxsize=64)
def _compiled_source(source: str, name: str = "deriv"):
    """numba function ``name`` of a generated source (cached: the same model compiles once,
    and so does its specialisation of :func:`rk4_trajectory`)."""
    namespace = {"np": np, "_sign": kernels._sign,
                 **{n: getattr(kernels, n) for n in
                    ("s_div", "s_sin", "s_cos", "s_exp", "s_log", "s_sqrt")}}
    # the source is generated by symid from its own node programs (opcodes and indices)
    exec(compile(source, f"<symid {name}>", "exec"), namespace)  # safe: symid-generated
    return njit(nogil=True)(namespace[name])


def _literal(x) -> str:
    x = float(x)
    if np.isfinite(x):
        return repr(x)
    return "np.nan" if np.isnan(x) else ("np.inf" if x > 0 else "-np.inf")


def _second_order_lines(first):
    return [f"    for i in range({first}):", f"        out[i] = z[{first} + i]"]


def _rigid_body_lines(first):
    return ["    out[0] = z[7]", "    out[1] = z[8]", "    out[2] = z[9]",
            "    out[3] = 0.5 * (-z[4] * z[10] - z[5] * z[11] - z[6] * z[12])",
            "    out[4] = 0.5 * (z[3] * z[10] + z[5] * z[12] - z[6] * z[11])",
            "    out[5] = 0.5 * (z[3] * z[11] - z[4] * z[12] + z[6] * z[10])",
            "    out[6] = 0.5 * (z[3] * z[12] + z[4] * z[11] - z[5] * z[10])"]


_KINEMATICS = {SECOND_ORDER: _second_order_lines, RIGID_BODY: _rigid_body_lines}


def _second_order_jacobian_lines(first):
    return [f"    for i in range({first}):", f"        J[i, {first} + i] = 1.0"]


def _rigid_body_jacobian_lines(first):
    lines = [f"    J[{i}, {7 + i}] = 1.0" for i in range(3)]
    omega = [[None, "-z[10]", "-z[11]", "-z[12]"], ["z[10]", None, "z[12]", "-z[11]"],
             ["z[11]", "-z[12]", None, "z[10]"], ["z[12]", "z[11]", "-z[10]", None]]
    xi = [["-z[4]", "-z[5]", "-z[6]"], ["z[3]", "-z[6]", "z[5]"], ["z[6]", "z[3]", "-z[4]"],
          ["-z[5]", "z[4]", "z[3]"]]
    for r in range(4):
        lines += [f"    J[{3 + r}, {3 + c}] = 0.5 * {e}" for c, e in enumerate(omega[r]) if e]
        lines += [f"    J[{3 + r}, {10 + c}] = 0.5 * {e}" for c, e in enumerate(xi[r])]
    return lines


_KINEMATIC_JACOBIANS = {SECOND_ORDER: _second_order_jacobian_lines,
                        RIGID_BODY: _rigid_body_jacobian_lines}


@njit(nogil=True)
def rk4_trajectory(deriv, rigid, z0, dt, out):
    """Classical RK4 of ``deriv`` from ``z0`` into ``out`` ``(n_steps + 1, n_state)``; the
    rigid body's quaternion (``z[3:7]``) is renormalised after every step."""
    n = z0.shape[0]
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    tmp = np.empty(n)
    out[0] = z0
    for t in range(out.shape[0] - 1):
        z = out[t]
        deriv(z, k1)
        for i in range(n):
            tmp[i] = z[i] + 0.5 * dt * k1[i]
        deriv(tmp, k2)
        for i in range(n):
            tmp[i] = z[i] + 0.5 * dt * k2[i]
        deriv(tmp, k3)
        for i in range(n):
            tmp[i] = z[i] + dt * k3[i]
        deriv(tmp, k4)
        for i in range(n):
            out[t + 1, i] = z[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if rigid:
            norm = np.sqrt(out[t + 1, 3] ** 2 + out[t + 1, 4] ** 2 + out[t + 1, 5] ** 2
                           + out[t + 1, 6] ** 2)
            for i in range(3, 7):
                out[t + 1, i] /= norm

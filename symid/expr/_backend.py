"""A model's value built from another library's operations: CasADi's symbols, JAX's arrays.

*Ours*: the features' trees are walked node by node (shared subtrees once), each function
applied through a small :class:`Backend` -- the handful of primitives the protections need
(absolute value, a branch, a minimum) beside the elementary functions.  The protections are
the ones ``predict`` computes: division by ``|b| < DIV_EPS`` is 1, ``exp`` saturates at
``EXP_MAX``, ``log`` and ``sqrt`` of ``|a|`` with ``log(0) = 0``.  Inside a protected branch
the operand is replaced by a safe one, so neither the value nor its derivatives (CasADi's
algorithmic differentiation, ``jax.grad``) see the pole.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from symid.expr._functions import DIV_EPS, EXP_MAX
from symid.expr._tree import Call, Const, Var, distinct_nodes


@dataclass(frozen=True)
class Backend:
    """The primitives of one library: ``where(cond, a, b)``, ``abs``, ``minimum`` and the
    elementary functions by symid's names (``sin``, ..., ``tanh``)."""

    where: Callable
    abs: Callable
    minimum: Callable
    functions: dict


def _protected_div(be: Backend, a, b):
    ok = be.abs(b) >= DIV_EPS
    return be.where(ok, a / be.where(ok, b, 1.0), 1.0)


def _protected_log(be: Backend, a):
    v = be.abs(a)
    ok = v != 0.0
    return be.where(ok, be.functions["log"](be.where(ok, v, 1.0)), 0.0)


def _plain(name: str):
    return lambda be, a: be.functions[name](a)


_OPS = {
    "+": lambda be, a, b: a + b, "-": lambda be, a, b: a - b, "*": lambda be, a, b: a * b,
    "/": _protected_div, "square": lambda be, a: a * a, "cube": lambda be, a: a * a * a,
    "sin": _plain("sin"), "cos": _plain("cos"), "tan": _plain("tan"), "sign": _plain("sign"),
    "tanh": _plain("tanh"), "log": _protected_log,
    "exp": lambda be, a: be.functions["exp"](be.minimum(a, EXP_MAX)),
    "sqrt": lambda be, a: be.functions["sqrt"](be.abs(a)),
}


def model_value(model, column: Callable, be: Backend):
    """``intercept + sum(b_i * feature_i)`` of a :class:`LinearModel`, each variable's value
    given by ``column(j)`` (``j`` its position in ``model.variables``), computed with
    ``be``'s operations."""
    position = {v: j for j, v in enumerate(model.variables)}
    value: dict[int, Any] = {}  # the backend's values
    for feature in model.features:
        for node in distinct_nodes(feature):
            if id(node) in value:
                continue
            if isinstance(node, Var):
                value[id(node)] = column(position[node.name])
            elif isinstance(node, Const):
                value[id(node)] = float(node.value)
            elif isinstance(node, Call):
                value[id(node)] = _OPS[node.function](be, *(value[id(a)] for a in node.args))
    out = float(model.intercept)
    for b, feature in zip(model.coefficients, model.features, strict=True):
        out = out + float(b) * value[id(feature)]
    return out


def integrate_step(field: Callable, x, model):
    """One step of a state-space model from ``x`` with the input held: ``field(x)`` is the
    stacked state models; the model's target makes it the next state, the change, or the
    vector field integrated by Euler or RK4 with the model's substeps.  Plain arithmetic,
    so ``x`` may be a CasADi column or a JAX array."""
    if model.target == "next":
        return field(x)
    if model.target == "delta":
        return x + field(x)
    substeps = int(getattr(model, "substeps", 1) or 1)
    h, out = float(model.Ts_) / substeps, x
    for _ in range(substeps):
        k1 = field(out)
        if model.integrator == "rk4":
            k2 = field(out + 0.5 * h * k1)
            k3 = field(out + 0.5 * h * k2)
            k4 = field(out + h * k3)
            out = out + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        else:
            out = out + h * k1
    return out

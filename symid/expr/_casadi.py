"""Models as CasADi expressions, for optimal control with CasADi, acados or do-mpc.

*Ours*: the features' trees are walked node by node (shared subtrees once) into CasADi's
symbolic operations, with the protections ``predict`` computes written as ``if_else``
(division by ``|b| < DIV_EPS`` is 1, ``exp`` saturates at ``EXP_MAX``, ``log`` and
``sqrt`` of ``|a|``, ``log(0) = 0``); the safe operand is substituted inside the
protected branch, so neither the value nor its derivatives see the pole.
"""

from __future__ import annotations

from symid._utils._optional import require
from symid.expr._export import identifier
from symid.expr._functions import DIV_EPS, EXP_MAX
from symid.expr._tree import Call, Const, Var, distinct_nodes


def _casadi():
    return require("casadi", "exporting a model to CasADi needs")


def _protected_div(ca, a, b):
    ok = ca.fabs(b) >= DIV_EPS
    return ca.if_else(ok, a / ca.if_else(ok, b, 1.0), 1.0)


def _protected_log(ca, a):
    v = ca.fabs(a)
    ok = v != 0.0
    return ca.if_else(ok, ca.log(ca.if_else(ok, v, 1.0)), 0.0)


_OPS = {
    "+": lambda ca, a, b: a + b, "-": lambda ca, a, b: a - b, "*": lambda ca, a, b: a * b,
    "/": _protected_div, "square": lambda ca, a: a * a, "cube": lambda ca, a: a * a * a,
    "sin": lambda ca, a: ca.sin(a), "cos": lambda ca, a: ca.cos(a),
    "tan": lambda ca, a: ca.tan(a), "sign": lambda ca, a: ca.sign(a),
    "exp": lambda ca, a: ca.exp(ca.fmin(a, EXP_MAX)), "log": _protected_log,
    "sqrt": lambda ca, a: ca.sqrt(ca.fabs(a)), "tanh": lambda ca, a: ca.tanh(a),
}


def casadi_expression(model, z):
    """The model's output as a CasADi expression of the inputs ``z``.

    Parameters
    ----------
    model : LinearModel
    z : casadi.SX or casadi.MX
        A column of ``len(model.variables)`` entries, in the model's variable order (a
        decision variable of an ``Opti`` problem, a state of an OCP).

    Returns
    -------
    casadi.SX or casadi.MX
    """
    ca = _casadi()
    if z.shape[0] * z.shape[1] != len(model.variables):
        raise ValueError(f"the model reads {len(model.variables)} variables "
                         f"({', '.join(model.variables)}), z has {z.shape[0] * z.shape[1]}")
    column = {v: j for j, v in enumerate(model.variables)}
    value: dict[int, object] = {}
    for feature in model.features:
        for node in distinct_nodes(feature):
            if id(node) in value:
                continue
            if isinstance(node, Var):
                value[id(node)] = z[column[node.name]]
            elif isinstance(node, Const):
                value[id(node)] = float(node.value)
            elif isinstance(node, Call):
                value[id(node)] = _OPS[node.function](ca, *(value[id(a)] for a in node.args))
    out = float(model.intercept)
    for b, feature in zip(model.coefficients, model.features, strict=True):
        out = out + float(b) * value[id(feature)]
    return out + 0 * z[0]                  # a CasADi expression even without features


def casadi_function(model, name: str | None = None):
    """``casadi.Function`` ``NAME(z) -> y`` of a model (``z`` a column in the model's
    variable order)."""
    ca = _casadi()
    z = ca.SX.sym("z", len(model.variables))
    return ca.Function(identifier(name or model.target), [z], [casadi_expression(model, z)],
                       ["z"], ["y"])

"""Models as CasADi expressions, for optimal control with CasADi, acados or do-mpc.

*Ours*: the trees are walked by :func:`symid.expr._backend.model_value` with CasADi's
operations (``if_else`` for the protections ``predict`` computes; see that module).
"""

from __future__ import annotations

from functools import cache

from symid._utils._optional import require
from symid.expr._backend import Backend, model_value
from symid.expr._export import identifier


def _casadi():
    return require("casadi", "exporting a model to CasADi needs")


@cache
def casadi_backend() -> Backend:
    """CasADi's operations for :func:`model_value` (they take SX and MX alike)."""
    ca = _casadi()
    names = ("sin", "cos", "tan", "sign", "tanh", "exp", "log", "sqrt")
    return Backend(where=ca.if_else, abs=ca.fabs, minimum=ca.fmin,
                   functions={n: getattr(ca, n) for n in names})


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
    if z.shape[0] * z.shape[1] != len(model.variables):
        raise ValueError(f"the model reads {len(model.variables)} variables "
                         f"({', '.join(model.variables)}), z has {z.shape[0] * z.shape[1]}")
    out = model_value(model, lambda j: z[j], casadi_backend())
    return out + 0 * z[0]                  # a CasADi expression even without features


def casadi_function(model, name: str | None = None):
    """``casadi.Function`` ``NAME(z) -> y`` of a model (``z`` a column in the model's
    variable order)."""
    ca = _casadi()
    z = ca.SX.sym("z", len(model.variables))
    return ca.Function(identifier(name or model.target), [z], [casadi_expression(model, z)],
                       ["z"], ["y"])

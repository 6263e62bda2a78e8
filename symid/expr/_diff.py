"""Symbolic differentiation of expression trees, into trees of the same function set.

The result compiles with :func:`symid.expr.compile_trees` and runs in the same
vectorised evaluator as the model itself, so a model's Jacobian costs about as much
as its prediction.  SymPy could differentiate the exported expression, but its
derivatives of ``sign`` (``DiracDelta``) and of the protected ``log`` and ``sqrt``
(through ``Abs``) do not evaluate numerically; here ``sign`` has derivative 0, and
the protected functions differentiate as their unprotected forms away from the
protection band (written here because no maintained library differentiates this
function set into a compilable tree form).
"""

from __future__ import annotations

from symid.expr._tree import Call, Const, Expr, Var

ZERO, ONE, TWO = Const(0.0), Const(1.0), Const(2.0)


def _is(e: Expr, value: float) -> bool:
    return isinstance(e, Const) and e.value == value


def add(a: Expr, b: Expr) -> Expr:
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    if isinstance(a, Const) and isinstance(b, Const):
        return Const(a.value + b.value)
    return Call("+", (a, b))


def sub(a: Expr, b: Expr) -> Expr:
    if _is(b, 0.0):
        return a
    if isinstance(a, Const) and isinstance(b, Const):
        return Const(a.value - b.value)
    return Call("-", (a, b))


def mul(a: Expr, b: Expr) -> Expr:
    if _is(a, 0.0) or _is(b, 0.0):
        return ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if isinstance(a, Const) and isinstance(b, Const):
        return Const(a.value * b.value)
    return Call("*", (a, b))


def div(a: Expr, b: Expr) -> Expr:
    if _is(a, 0.0):
        return ZERO
    if _is(b, 1.0):
        return a
    return Call("/", (a, b))


def _outer(name: str, a: Expr) -> Expr:
    """``f'(a)`` for a unary function ``f`` of the set."""
    if name == "square":
        return mul(TWO, a)
    if name == "cube":
        return mul(Const(3.0), Call("square", (a,)))
    if name == "sin":
        return Call("cos", (a,))
    if name == "cos":
        return sub(ZERO, Call("sin", (a,)))
    if name == "tan":
        return add(ONE, Call("square", (Call("tan", (a,)),)))
    if name == "sign":
        return ZERO
    if name == "exp":
        return Call("exp", (a,))
    if name == "log":       # log|a|
        return div(ONE, a)
    if name == "sqrt":      # sqrt|a|
        return div(Call("sign", (a,)), mul(TWO, Call("sqrt", (a,))))
    if name == "tanh":
        return sub(ONE, Call("square", (Call("tanh", (a,)),)))
    raise ValueError(f"no derivative rule for {name!r}")


def derivative(e: Expr, var: str) -> Expr:
    """``d e / d var`` as an expression tree (constants folded, zeros pruned).

    Examples
    --------
    >>> from symid.expr import parse
    >>> print(derivative(parse("x*sin(y) + square(x)", ["x", "y"]), "x"))
    sin(y) + 2.0 * x
    """
    if isinstance(e, Var):
        return ONE if e.name == var else ZERO
    if isinstance(e, Const):
        return ZERO
    assert isinstance(e, Call)
    if e.function in ("+", "-"):
        da, db = derivative(e.args[0], var), derivative(e.args[1], var)
        return add(da, db) if e.function == "+" else sub(da, db)
    if e.function == "*":
        a, b = e.args
        return add(mul(derivative(a, var), b), mul(a, derivative(b, var)))
    if e.function == "/":
        a, b = e.args
        da, db = derivative(a, var), derivative(b, var)
        return sub(div(da, b), div(mul(a, db), Call("square", (b,))))
    (a,) = e.args
    return mul(_outer(e.function, a), derivative(a, var))

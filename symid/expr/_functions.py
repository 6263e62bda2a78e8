"""The function set: elementary functions with protected numeric versions.

Every function has a name, an arity, an opcode understood by the compiled
evaluator (:func:`symid.expr.kernels.apply_op`), a vectorised protected numpy
implementation, a SymPy mapping that agrees with the numeric version wherever
the protection is not triggered, and symbolic partial derivatives.

Protection rules (the numeric version never raises and never returns NaN for
finite input):

=========  ===============================================================
``/``      ``a / b``; ``1`` where ``|b| < 1e-12``
``exp``    ``exp(min(a, 709))``: finite for every finite ``a``
``log``    ``log(|a|)``; ``0`` where ``a == 0``
``sqrt``   ``sqrt(|a|)``
=========  ===============================================================

Overflow to ``inf`` (``square`` of ``1e200``, say) is not NaN: the search
marks such a node invalid and never uses it as a feature.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy

from symid.expr import opcodes as oc

DIV_EPS = 1e-12
EXP_MAX = 709.0


@dataclass(frozen=True)
class Function:
    """One elementary function of the function set.

    Parameters
    ----------
    name : str
        The name used in equations, parameters and JSON files.
    arity : int
        Number of operands, 1 or 2.
    opcode : int
        Code of the operation in the compiled evaluator.
    numpy : callable
        Protected, vectorised implementation ``f(*arrays) -> array``.
    sympy : callable
        ``f(*sympy_exprs) -> sympy.Expr``; equal to ``numpy`` wherever the
        protection is not triggered.
    infix : str or None
        Operator symbol for binary operators printed in infix form.
    """

    name: str
    arity: int
    opcode: int
    numpy: Callable
    sympy: Callable
    infix: str | None = None

    def derivative(self, *args):
        """Symbolic partial derivatives with respect to each operand.

        Parameters
        ----------
        *args : sympy.Expr
            The operands, ``arity`` of them.

        Returns
        -------
        tuple of sympy.Expr
            ``d f / d args[i]`` for each operand.
        """
        symbols = sympy.symbols(f"a0:{self.arity}", real=True)
        expr = self.sympy(*symbols)
        subs = dict(zip(symbols, args, strict=True))
        return tuple(sympy.diff(expr, s).subs(subs) for s in symbols)


def _protected_div(a, b):
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    out = np.ones_like(a)
    ok = np.abs(b) >= DIV_EPS
    np.divide(a, b, out=out, where=ok)
    return out


def _protected_log(a):
    a = np.abs(np.asarray(a, float))
    out = np.zeros_like(a)
    np.log(a, out=out, where=a != 0)
    return out


def _sympy_div(a, b):
    # a constant divisor inside the protection band is what the numeric version sees too
    if isinstance(b, sympy.Number) and abs(float(b)) < DIV_EPS:
        return sympy.Integer(1)
    return a / b


def _sympy_log(a):
    if isinstance(a, sympy.Number) and a == 0:
        return sympy.Integer(0)
    return sympy.log(sympy.Abs(a))


_FUNCTIONS = (
    Function("+", 2, oc.ADD, np.add, lambda a, b: a + b, "+"),
    Function("-", 2, oc.SUB, np.subtract, lambda a, b: a - b, "-"),
    Function("*", 2, oc.MUL, np.multiply, lambda a, b: a * b, "*"),
    Function("/", 2, oc.DIV, _protected_div, _sympy_div, "/"),
    Function("square", 1, oc.SQUARE, np.square, lambda a: a**2),
    Function("cube", 1, oc.CUBE, lambda a: np.asarray(a, float) ** 3, lambda a: a**3),
    Function("sin", 1, oc.SIN, np.sin, sympy.sin),
    Function("cos", 1, oc.COS, np.cos, sympy.cos),
    Function("tan", 1, oc.TAN, np.tan, sympy.tan),
    Function("sign", 1, oc.SIGN, np.sign, sympy.sign),
    Function("exp", 1, oc.EXP, lambda a: np.exp(np.minimum(a, EXP_MAX)), sympy.exp),
    Function("log", 1, oc.LOG, _protected_log, _sympy_log),
    Function("sqrt", 1, oc.SQRT, lambda a: np.sqrt(np.abs(a)), lambda a: sympy.sqrt(sympy.Abs(a))),
    Function("tanh", 1, oc.TANH, np.tanh, sympy.tanh),
)

FUNCTIONS: dict[str, Function] = {f.name: f for f in _FUNCTIONS}
"""The registry of functions by name."""

BY_OPCODE: dict[int, Function] = {f.opcode: f for f in _FUNCTIONS}

_ALIASES = {"add": "+", "sub": "-", "mul": "*", "div": "/", "plus": "+", "minus": "-",
            "times": "*", "multiply": "*", "divide": "/", "sq": "square"}

DEFAULT_FUNCTIONS = ("+", "-", "*", "/", "sin", "cos", "sign")
"""The default function set: the papers' tail set (Plus, Minus, Multiply, Sine, Cosine),
protected division ``/`` and ``sign``, the Coulomb (dry) friction of robot joints and
wheels, which the papers add for the TurtleBot and the hopper.  Division reaches the
rational laws of physics (``x*y/(1 + 0.5*square(x))``, ``cos(theta)/v``, as Operon and
PySR include it by default); it is safe because the searches reject every feature with a
pole or a protection switch in the training box (:mod:`symid.expr._domain`).  The studies
that reproduce the papers set their own function sets explicitly."""


def get_function(name: str) -> Function:
    """Look a function up by name (or alias such as ``"mul"``).

    Raises
    ------
    ValueError
        If the name is unknown; the message lists the known names.
    """
    key = _ALIASES.get(name, name) if isinstance(name, str) else name
    try:
        return FUNCTIONS[key]
    except (KeyError, TypeError):
        known = ", ".join(FUNCTIONS)
        raise ValueError(f"unknown function {name!r}; known functions: {known}") from None


def resolve_functions(names) -> tuple[Function, ...]:
    """Turn a sequence of names (or one comma-separated string) into functions.

    Duplicates are removed, order is kept.
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    out: list[Function] = []
    for name in names:
        fn = get_function(name)
        if fn not in out:
            out.append(fn)
    if not out:
        raise ValueError("the function set is empty; give at least one function")
    return tuple(out)

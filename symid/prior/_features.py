"""Prior features: a theoretical or empirical expression placed in every model.

The expression is read by symid's expression parser (``vf*cos(phi)``, ``x**2``,
``abs(x)`` ...; :func:`symid.expr.parse_sympy`, which never evaluates text) and
converted to symid expression trees over the function set, so the SR engine can
hold it as a fixed feature whose coefficient least squares still tunes.  With
``decompose=True`` a sum becomes one feature per term, numeric factors dropped
(the drone's three tilt terms).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import sympy

from symid.expr import Call, Const, Expr, Var, check_depth, parse_sympy, plain_values

if TYPE_CHECKING:  # the classes' sympy() methods hide the module in their bodies
    from sympy import Expr as SympyExpr

_FUNCS = {sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.exp: "exp",
          sympy.tanh: "tanh", sympy.sign: "sign"}
_MAX_POWER = 64


def parse_expression(text, what: str = "expression", variables=None) -> sympy.Expr:
    """The plain SymPy expression of ``text`` (names other than ``variables`` allowed).

    Raises
    ------
    ValueError
        Naming ``what`` and the offending part of the text (see
        :func:`symid.expr.parse_sympy`).
    """
    return parse_sympy(text, variables, what=what, closed=False)


def expression_variables(text) -> set[str]:
    """Names of the free symbols of an expression (text or SymPy)."""
    expr = text if isinstance(text, sympy.Basic) else parse_expression(text)
    return {str(s) for s in expr.free_symbols}


def evaluate_expression(text, X: np.ndarray, variables, what: str = "expression"):
    """Values of ``text`` (or a SymPy expression) at rows ``X`` over ``variables``; ``(n,)``.

    The functions are the plain, unprotected ones: ``sqrt(-1)`` is NaN.
    """
    expr = text if isinstance(text, sympy.Basic) else parse_expression(text, what, variables)
    try:
        return plain_values(expr, X, variables)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


def to_tree(expr: sympy.Expr, what: str) -> Expr:
    """A SymPy expression as a symid expression tree (function set only)."""
    if expr.is_Symbol:
        return Var(str(expr))
    if expr.is_number:
        return _constant(expr, what)
    if expr.is_Add or expr.is_Mul:
        op = "+" if expr.is_Add else "*"
        args = [to_tree(a, what) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = Call(op, (out, a))
        return out
    if expr.is_Pow:
        return _power(expr, what)
    if isinstance(expr, sympy.Abs):
        return Call("sqrt", (Call("square", (to_tree(expr.args[0], what),)),))
    if isinstance(expr, sympy.log):
        return Call("log", (to_tree(expr.args[0], what),))
    for fn, name in _FUNCS.items():
        if isinstance(expr, fn):
            return Call(name, (to_tree(expr.args[0], what),))
    raise ValueError(f"{what}: {expr} uses {type(expr).__name__}, which is not in symid's "
                     "function set (+ - * / square cube sin cos tan sign exp log sqrt tanh)")


def _constant(expr, what: str) -> Const:
    try:
        value = float(expr)
    except (TypeError, ValueError):
        value = float("nan")
    if not np.isfinite(value):
        raise ValueError(f"{what}: the constant {expr} is not a finite real number")
    return Const(value)


def _power(expr, what: str) -> Expr:
    base, exp = expr.args
    b = to_tree(base, what)
    if exp.is_Number and abs(float(exp)) == 0.5:
        root = Call("sqrt", (b,))
        return root if exp > 0 else Call("/", (Const(1.0), root))
    if exp.is_Number and float(exp).is_integer() and 0 < abs(int(exp)) <= _MAX_POWER:
        n = abs(int(exp))
        out = {1: b, 2: Call("square", (b,)), 3: Call("cube", (b,))}.get(n)
        if out is None:
            out = b
            for _ in range(n - 1):
                out = Call("*", (out, b))
        return out if int(exp) > 0 else Call("/", (Const(1.0), out))
    raise ValueError(f"{what}: the power {expr} is not expressible in symid's function set "
                     f"(integer powers up to {_MAX_POWER}, square roots)")


@dataclass(frozen=True)
class PriorFeature:
    """An expression placed in every model (its coefficient still tuned).

    Parameters
    ----------
    expression : str
        An expression over the model's input names, e.g. ``"vf*cos(phi)"``: numbers,
        ``+ - * / **``, the functions of :data:`symid.expr._parse.SYMPY_FUNCTIONS`
        and ``pi``; anything else is a ``ValueError`` (the text is never evaluated).
    decompose : bool, default=False
        One feature per term of a sum (numeric factors dropped) instead of one.

    Examples
    --------
    >>> [str(f) for f in PriorFeature("vf*cos(phi)").trees(["x", "phi", "vf"])]
    ['vf * cos(phi)']
    >>> len(PriorFeature("2*x + sin(y) - 3", decompose=True).trees(["x", "y"]))
    2
    """

    expression: str
    decompose: bool = False
    _expr: sympy.Expr = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_expr", parse_expression(self.expression, "prior feature"))

    def sympy(self) -> sympy.Expr:
        """The feature's plain SymPy expression (parsed once, when it was made)."""
        return self._expr

    def terms(self) -> list[SympyExpr]:
        """The expression, or with ``decompose`` its terms without numeric factors."""
        expr = self.sympy()
        if not self.decompose:
            return [expr]
        big = [p for p in expr.atoms(sympy.Pow)
               if p.exp.is_Number and abs(float(p.exp)) > _MAX_POWER]
        if big:   # expanding would explode, and the power is no feature anyway
            raise ValueError(f"prior feature {self.expression!r}: the power {big[0]} is not "
                             f"expressible in symid's function set (integer powers up to "
                             f"{_MAX_POWER}, square roots)")
        out = []
        for term in sympy.Add.make_args(sympy.expand(expr)):
            _, rest = term.as_coeff_Mul()
            if not rest.is_number:
                out.append(rest)
        return out

    def trees(self, variables) -> list[Expr]:
        """The feature(s) as symid trees; an unknown name is an error listing the inputs."""
        what = f"prior feature {self.expression!r}"
        unknown = sorted(expression_variables(self.sympy()) - set(variables))
        if unknown:
            raise ValueError(f"{what} names unknown variable(s) {unknown}; the model's inputs "
                             f"are {list(variables)}")
        return [check_depth(to_tree(t, what), what) for t in self.terms()]

    def check_domain(self, variables, bounds, n: int = 2001, seed: int = 0) -> None:
        """Evaluate on random points of the domain; non-finite values are an error."""
        rng = np.random.default_rng(seed)
        X = np.column_stack([rng.uniform(bounds[v][0], bounds[v][1], n) for v in variables])
        for term in self.terms():
            values = evaluate_expression(term, X, variables, str(term))
            bad = ~np.isfinite(values)
            if bad.any():
                where = {v: (float(X[bad, j].min()), float(X[bad, j].max()))
                         for j, v in enumerate(variables) if v in str(term)}
                raise ValueError(f"prior feature {self.expression!r}: {term} is not finite on "
                                 f"part of the data domain (e.g. in {where})")

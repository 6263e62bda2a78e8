"""Feature trees as functions of their constants, compiled with their derivatives.

:class:`Parametrised` replaces every constant of a set of feature trees by a placeholder
variable (and, optionally, inserts a scale ``c = 1`` into the argument of ``exp``, ``sin``,
``cos``, ``tan`` and ``tanh``), and compiles, into one program, the features, their exact
derivatives with respect to every placeholder (:func:`symid.expr.derivative`) and the
arguments of the guarded operators whose branch a constant could switch.  One run of
the program on the rows, with the constants as extra columns, gives all three.
"""

from __future__ import annotations

import numpy as np

from symid.expr import DIV_EPS, EXP_MAX, Call, Const, Expr, Var, compile_trees, derivative

_GUARDED = ("/", "log", "sqrt", "sign", "exp", "tan")
SCALED = ("exp", "sin", "cos", "tan", "tanh")
"""Functions whose argument gets a tunable scale ``f(c*a)``, ``c = 1`` to start with,
with ``scale_arguments``: ``exp(-t)`` becomes ``exp(-0.73*t)``; a scale that does not
move is taken out again."""


class Parametrised:
    """Feature trees with their constants replaced by placeholder variables, compiled with
    their derivative trees and guard arguments into one program."""

    def __init__(self, features, variables, scale_arguments: bool = False,
                 max_depth: int | None = None):
        self.variables = list(variables)
        self.scale_arguments = scale_arguments
        self.max_depth = max_depth
        self.inserted: set[str] = set()
        taken = set(self.variables)
        prefix = "theta_"
        while any(v.startswith(prefix) for v in taken):
            prefix = "_" + prefix
        self.values: list[float] = []
        self.owner: list[int] = []          # feature index of each constant
        self.names: list[str] = []
        self._has_var = [bool(f.variables()) for f in features]
        self.trees = [self._lift(f, i, prefix, 1) for i, f in enumerate(features)]
        self.guards = [g for t in self.trees for g in _guard_args(t, set(self.names))]
        self.jac = [derivative(self.trees[i], name) for name, i in zip(self.names, self.owner,
                                                                       strict=True)]
        self.program = compile_trees(self.trees + [g for _, g in self.guards] + self.jac,
                                     self.variables + self.names)

    def _lift(self, e: Expr, owner: int, prefix: str, level: int) -> Expr:
        """``e`` (at depth ``level`` of the new tree) with placeholders; a scale goes into
        a function's argument only where the tree stays within ``max_depth``."""
        if isinstance(e, Const):
            return self._new(float(e.value), owner, prefix) if self._has_var[owner] else e
        if not isinstance(e, Call):
            return e
        scaled = (self.scale_arguments and e.function in SCALED and bool(e.args[0].variables())
                  and (self.max_depth is None or level + 1 + e.args[0].depth <= self.max_depth))
        scale = self._new(1.0, owner, prefix) if scaled else None
        args = tuple(self._lift(a, owner, prefix, level + 1 + scaled) for a in e.args)
        if scale is not None:
            self.inserted.add(scale.name)
            args = (Call("*", (scale, args[0])),)
        return Call(e.function, args)

    def _new(self, value: float, owner: int, prefix: str) -> Var:
        """A placeholder for a constant of feature ``owner``."""
        self.names.append(f"{prefix}{len(self.names)}")
        self.values.append(value)
        self.owner.append(owner)
        return Var(self.names[-1])

    def evaluate(self, X: np.ndarray, theta: np.ndarray):
        """``(F, guards, J)``: features ``(n, m)``, guard values ``(n, g)`` and the
        derivative of each constant's feature ``(n, k)``."""
        Xa = np.hstack([X, np.broadcast_to(theta, (X.shape[0], theta.shape[0]))])
        with np.errstate(all="ignore"):
            out = self.program.evaluate(Xa)
        m, g = len(self.trees), len(self.guards)
        return out[:m].T, out[m:m + g].T, out[m + g:].T

    def codes(self, guard_values: np.ndarray) -> np.ndarray:
        """The branch each guarded operator takes on each row (an integer code)."""
        codes = np.empty(guard_values.shape, dtype=np.int64)
        for j, (name, _) in enumerate(self.guards):
            codes[:, j] = _branch(name, guard_values[:, j])
        return codes

    def trees_at(self, theta: np.ndarray) -> tuple[Expr, ...]:
        """The feature trees with the placeholders replaced by ``theta``."""
        at = {n: Const(float(v)) for n, v in zip(self.names, theta, strict=True)}
        unmoved = {n for n in self.inserted if at[n].value == 1.0}
        return tuple(_substitute(t, at, unmoved) for t in self.trees)


def _substitute(e: Expr, at: dict, unmoved: set) -> Expr:
    if isinstance(e, Var):
        return at.get(e.name, e)
    if isinstance(e, Call):
        first = e.args[0]
        if e.function == "*" and isinstance(first, Var) and first.name in unmoved:
            return _substitute(e.args[1], at, unmoved)
        return Call(e.function, tuple(_substitute(a, at, unmoved) for a in e.args))
    return e


def _guard_args(tree: Expr, names: set) -> list[tuple[str, Expr]]:
    """``(function, argument)`` of every guarded operator whose argument holds a constant."""
    out: list[tuple[str, Expr]] = []

    def walk(e: Expr) -> bool:
        if isinstance(e, Var):
            return e.name in names
        if isinstance(e, Const):
            return False
        assert isinstance(e, Call)
        held = [walk(a) for a in e.args]
        if e.function in _GUARDED and held[-1]:
            out.append((e.function, e.args[-1]))
        return any(held)

    walk(tree)
    return out


def _branch(name: str, a: np.ndarray) -> np.ndarray:
    """Integer branch code of a guarded operator's (last) argument values."""
    if name == "/":
        return np.where(np.abs(a) < DIV_EPS, 0, np.sign(a)).astype(np.int64)
    if name == "exp":
        return (a > EXP_MAX).astype(np.int64)
    if name == "tan":
        with np.errstate(all="ignore"):
            k = np.floor(a / np.pi + 0.5)
        return np.where(np.isfinite(k), k, 0).astype(np.int64)
    return np.sign(a).astype(np.int64)      # log, sqrt (of |a|), sign

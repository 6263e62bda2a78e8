"""Expression trees over named variables, constants and the function set.

Trees are immutable and hashable.  They print in readable infix form with the
user's variable names, parse back from that text, convert to SymPy and compile
into a flat node program that the numba evaluator runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy

from symid.expr import opcodes as oc
from symid.expr._functions import BY_OPCODE, FUNCTIONS, get_function
from symid.expr.kernels import run_program

_PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2}

MAX_DEPTH = 200
"""Deepest tree (and nesting of expression text) symid reads, builds into models and prints:
well inside Python's recursion limit, far beyond any search's ``max_depth``."""


class Expr:
    """Base class of expression-tree nodes."""

    __slots__ = ()

    def __str__(self) -> str:
        return self.to_string()

    def to_string(self, precision: int | None = None) -> str:
        """Infix text; constants with ``precision`` significant digits (exact if None)."""
        return _guarded(self, "print", lambda: _format(self, precision, 0))

    def sympy(self, symbols: dict[str, sympy.Symbol] | None = None) -> sympy.Expr:
        """The SymPy expression; ``symbols`` maps variable names to symbols."""
        return _guarded(self, "convert to SymPy", lambda: _to_sympy(self, symbols or {}))

    @property
    def depth(self) -> int:
        """Number of levels of the tree (a terminal has depth 1)."""
        try:
            return _depth(self)
        except RecursionError:   # deeper than Python recurses: walk it without recursion
            return _measure(self)[0]

    @property
    def size(self) -> int:
        """Number of nodes of the tree."""
        try:
            return _size(self)
        except RecursionError:
            return _measure(self)[1]

    def variables(self) -> set[str]:
        """Names of the variables that occur in the tree."""
        return {e.name for e in distinct_nodes(self) if isinstance(e, Var)}


def _depth(e: Expr) -> int:
    return 1 + max(_depth(a) for a in e.args) if isinstance(e, Call) else 1


def _size(e: Expr) -> int:
    return 1 + sum(_size(a) for a in e.args) if isinstance(e, Call) else 1


def distinct_nodes(tree: Expr) -> list[Expr]:
    """The distinct nodes of a tree, children before parents (iterative: any depth)."""
    order: list[Expr] = []
    seen: set[int] = set()
    stack: list[tuple[Expr, bool]] = [(tree, False)]
    while stack:
        e, expanded = stack.pop()
        if expanded:
            order.append(e)
            continue
        if id(e) in seen:
            continue
        seen.add(id(e))
        stack.append((e, True))
        if isinstance(e, Call):
            stack.extend((a, False) for a in e.args)
    return order


def _measure(tree: Expr) -> tuple[int, int]:
    """``(depth, size)`` of a tree without recursion (shared subtrees counted each time)."""
    of: dict[int, tuple[int, int]] = {}
    for e in distinct_nodes(tree):
        if isinstance(e, Call):
            kids = [of[id(a)] for a in e.args]
            of[id(e)] = (1 + max(d for d, _ in kids), 1 + sum(n for _, n in kids))
        else:
            of[id(e)] = (1, 1)
    return of[id(tree)]


def check_depth(tree: Expr, what: str = "tree", limit: int | None = None) -> Expr:
    """``tree`` itself, or a ``ValueError`` when it is nested deeper than ``limit``.

    ``limit`` defaults to :data:`MAX_DEPTH`, the depth the parser reads back, so every
    tree that passes can be printed, saved and loaded again.
    """
    limit = MAX_DEPTH if limit is None else limit
    depth = tree.depth
    if depth > limit:
        raise ValueError(f"{what} is nested {depth} levels deep; at most {limit} are "
                         "supported")
    return tree


def _guarded(tree: Expr, action: str, work):
    """``work()``, with Python's recursion limit turned into a clear ``ValueError``."""
    try:
        return work()
    except RecursionError:
        raise ValueError(f"cannot {action} a tree nested {tree.depth} levels deep (too deep "
                         "for this Python's recursion limit)") from None


@dataclass(frozen=True, slots=True)
class Var(Expr):
    """A variable, by name."""

    name: str



@dataclass(frozen=True, slots=True)
class Const(Expr):
    """A numeric constant."""

    value: float



@dataclass(frozen=True, slots=True)
class Call(Expr):
    """A function of the function set applied to operand trees."""

    function: str
    args: tuple[Expr, ...]

    def __post_init__(self):
        fn = get_function(self.function)
        object.__setattr__(self, "function", fn.name)
        if len(self.args) != fn.arity:
            raise ValueError(
                f"function {fn.name!r} takes {fn.arity} operand(s), got {len(self.args)}"
            )



def _format_number(value: float, precision: int | None) -> str:
    if precision is None:
        text = repr(float(value))
    else:
        text = f"{value:.{precision}g}"
        if np.isfinite(value) and not np.isfinite(float(text)):  # rounded up past the
            text = repr(float(value))                            # largest float
    return text


def _format(e: Expr, precision: int | None, parent_prec: int, right: bool = False) -> str:
    if isinstance(e, Var):
        return e.name
    if isinstance(e, Const):
        text = _format_number(e.value, precision)
        return f"({text})" if text.startswith("-") and parent_prec else text
    assert isinstance(e, Call)
    fn = FUNCTIONS[e.function]
    if fn.infix is None:
        return f"{fn.name}({_format(e.args[0], precision, 0)})"
    prec = _PRECEDENCE[fn.infix]
    left = _format(e.args[0], precision, prec)
    rhs = _format(e.args[1], precision, prec, right=True)
    text = f"{left} {fn.infix} {rhs}"
    needs = prec < parent_prec or (right and prec == parent_prec and parent_prec > 0)
    return f"({text})" if needs else text


def _to_sympy(e: Expr, symbols: dict) -> sympy.Expr:
    if isinstance(e, Var):
        if e.name not in symbols:
            symbols[e.name] = sympy.Symbol(e.name, real=True)
        return symbols[e.name]
    if isinstance(e, Const):
        return sympy.Float(e.value)
    assert isinstance(e, Call)
    fn = FUNCTIONS[e.function]
    args = [_to_sympy(a, symbols) for a in e.args]
    if all(isinstance(a, sympy.Number) for a in args):
        # fold constant subtrees with the protected numeric version: the value the
        # engine computes, and no arbitrary-precision work on huge numbers
        with np.errstate(all="ignore"):
            value = float(fn.numpy(*(np.float64(float(a)) for a in args)))
        if np.isfinite(value):
            return sympy.Float(value)
    return fn.sympy(*args)


@dataclass(frozen=True)
class Program:
    """A flat feed-forward node program computing several trees at once.

    Shared subtrees are computed once.  ``roots[i]`` is the node holding the
    value of the ``i``-th tree.
    """

    ops: np.ndarray
    arg0: np.ndarray
    arg1: np.ndarray
    constants: np.ndarray
    roots: np.ndarray

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Values of the roots, shape ``(n_roots, n_samples)``."""
        X = np.array(X, dtype=np.float64, order="C", copy=True)
        values = np.empty((self.ops.shape[0], X.shape[0]))
        run_program(self.ops, self.arg0, self.arg1, self.constants, X, values)
        return values[self.roots]


def compile_trees(trees, variables) -> Program:
    """Compile trees over ``variables`` (the column order of X) into a :class:`Program`."""
    col = {name: i for i, name in enumerate(variables)}
    ops: list[int] = []
    a0: list[int] = []
    a1: list[int] = []
    consts: list[float] = []
    memo: dict[Expr, int] = {}

    def emit(e: Expr) -> int:
        if e in memo:
            return memo[e]
        if isinstance(e, Var):
            if e.name not in col:
                raise ValueError(f"variable {e.name!r} is not among {list(variables)}")
            node = (oc.VAR, col[e.name], 0)
        elif isinstance(e, Const):
            consts.append(float(e.value))
            node = (oc.CONST, len(consts) - 1, 0)
        else:
            assert isinstance(e, Call)
            kids = [emit(a) for a in e.args]
            fn = FUNCTIONS[e.function]
            node = (fn.opcode, kids[0], kids[1] if fn.arity == 2 else kids[0])
        ops.append(node[0])
        a0.append(node[1])
        a1.append(node[2])
        memo[e] = len(ops) - 1
        return memo[e]

    try:
        roots = [emit(t) for t in trees]
    except RecursionError:
        deepest = max(t.depth for t in trees)
        raise ValueError(f"cannot compile a tree nested {deepest} levels deep (too deep for "
                         "this Python's recursion limit)") from None
    return Program(
        np.asarray(ops, np.int64), np.asarray(a0, np.int64), np.asarray(a1, np.int64),
        np.asarray(consts, np.float64), np.asarray(roots, np.int64),
    )


def substitute(tree: Expr, mapping: dict[str, Expr]) -> Expr:
    """``tree`` with every variable named in ``mapping`` replaced by its tree.

    >>> print(substitute(Call("*", (Var("s"), Var("w"))), {"s": Call("sin", (Var("q"),))}))
    sin(q) * w
    """
    def walk(e: Expr) -> Expr:
        if isinstance(e, Var):
            return mapping.get(e.name, e)
        if isinstance(e, Call):
            return Call(e.function, tuple(walk(a) for a in e.args))
        return e

    return _guarded(tree, "substitute in", lambda: walk(tree))


def tree_from_nodes(ops, arg0, arg1, constants, variables, root) -> Expr:
    """Rebuild the tree rooted at node ``root`` of a node array (the SNGP population)."""
    memo: dict[int, Expr] = {}

    def build(k: int) -> Expr:
        if k in memo:
            return memo[k]
        op = int(ops[k])
        if op == oc.VAR:
            e: Expr = Var(variables[int(arg0[k])])
        elif op == oc.CONST:
            e = Const(float(constants[int(arg0[k])]))
        else:
            fn = BY_OPCODE[op]
            kids = (int(arg0[k]),) if fn.arity == 1 else (int(arg0[k]), int(arg1[k]))
            e = Call(fn.name, tuple(build(c) for c in kids))
        memo[k] = e
        return e

    return build(int(root))

"""The one parser of expression text: an allow-list over Python's syntax tree.

Every expression symid reads as text -- the features of a model file, prior features,
constraint bounds, the true model of a benchmark problem -- goes through this module.
``ast.parse`` turns the text into a syntax tree (parsing runs no code); each node is
checked against an allow-list and built, node by node, into a symid tree
(:func:`parse`) or a SymPy expression (:func:`parse_sympy`) with the constructors of
either.  Nothing is evaluated: no ``eval``, ``exec`` or ``sympify``.

Allowed are numbers (not booleans, not complex, finite), names of variables (the
declared ones when a list is given; never names starting with ``__``), the constants
``pi`` and ``E`` (unless declared as variables), ``+ - * /``, unary ``-`` and ``+``,
calls of known functions by name with positional operands, and for SymPy ``**``.
Everything else is an error naming the construct, its text and its column, after the
caller's label of the text (``what``): attribute access, subscripts, lambdas,
comprehensions, f-strings, strings, keywords, starred operands, comparisons, boolean
operators, ``:=`` ... and text longer than :data:`MAX_LENGTH` characters or nested
deeper than :data:`~symid.expr._tree.MAX_DEPTH` levels (the depth of the tree the text
denotes; a signed number is one level).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Iterable

import sympy

from symid.expr._functions import get_function
from symid.expr._tree import MAX_DEPTH, Call, Const, Expr, Var

MAX_LENGTH = 100_000
"""Longest expression text read, in characters."""
MAX_EXPONENT = 1000
"""Largest magnitude of a numeric exponent of ``**`` (SymPy would compute huge numbers)."""

CONSTANTS = {"pi": (math.pi, sympy.pi), "E": (math.e, sympy.E)}
"""Named constants: (float value, SymPy constant)."""

SYMPY_FUNCTIONS = {
    "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp,
    "log": sympy.log, "ln": sympy.log, "sqrt": sympy.sqrt, "tanh": sympy.tanh,
    "sinh": sympy.sinh, "cosh": sympy.cosh, "asin": sympy.asin, "acos": sympy.acos,
    "atan": sympy.atan, "arcsin": sympy.asin, "arccos": sympy.acos, "arctan": sympy.atan,
    "Abs": sympy.Abs, "abs": sympy.Abs, "sign": sympy.sign,
    "square": lambda a: a**2, "cube": lambda a: a**3,
}
"""Functions of :func:`parse_sympy` (one operand each): plain mathematics, unprotected."""

_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_COMPARE = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}
_CONSTRUCTS = {
    ast.Attribute: "attribute access", ast.Subscript: "subscript", ast.Lambda: "lambda",
    ast.ListComp: "comprehension", ast.SetComp: "comprehension",
    ast.DictComp: "comprehension", ast.GeneratorExp: "generator expression",
    ast.JoinedStr: "f-string", ast.FormattedValue: "f-string", ast.Starred: "starred operand",
    ast.Compare: "comparison", ast.BoolOp: "boolean operator", ast.NamedExpr: "assignment (:=)",
    ast.IfExp: "conditional expression", ast.Await: "await", ast.Yield: "yield",
    ast.YieldFrom: "yield", ast.Dict: "dict", ast.Set: "set", ast.List: "list",
    ast.Tuple: "tuple", ast.Slice: "slice",
}


_TOO_DEEP = f"nested too deeply (more than {MAX_DEPTH} levels)"


class _Reject(Exception):
    """A builder's refusal of one node (the walker adds what, text and column)."""


def _shown(text: str) -> str:
    return text if len(text) <= 120 else f"{text[:100]}... ({len(text)} characters)"


def _column(text: str, node: ast.expr) -> str:
    lines = text.splitlines() or [""]
    line = lines[min(node.lineno, len(lines)) - 1]
    column = len(line.encode()[:node.col_offset].decode("utf-8", "replace")) + 1
    return f"line {node.lineno} column {column}" if len(lines) > 1 else f"column {column}"


def _depth(node: ast.AST) -> int:
    """Nesting depth of the expression nodes (iterative); stops counting past the limit."""
    deepest, stack = 0, [(node, 1)]
    while stack and deepest <= MAX_DEPTH:
        item, depth = stack.pop()
        deepest = max(deepest, depth)
        signed = (isinstance(item, ast.UnaryOp) and isinstance(item.operand, ast.Constant))
        for child in ast.iter_child_nodes(item):
            counts = isinstance(child, ast.expr) and not signed
            stack.append((child, depth + 1 if counts else depth))
    return deepest


def syntax(text, what: str = "expression") -> ast.expr:
    """The syntax tree of ``text``, checked for type, length, syntax and depth only.

    Raises
    ------
    ValueError
        ``"{what} '{text}': ..."`` naming the problem.
    """
    if not isinstance(text, str):
        shown = repr(text)[:100]
        raise ValueError(f"{what} must be text (a string), got {type(text).__name__} {shown}")
    source = text.strip()
    head = f"{what} {_shown(source)!r}"
    if len(source) > MAX_LENGTH:
        raise ValueError(f"{head}: too long ({len(source)} characters; at most "
                         f"{MAX_LENGTH} are read)")
    if not source:
        raise ValueError(f"{head}: cannot parse an empty expression")
    try:
        node = ast.parse(source, mode="eval").body
    except SyntaxError as exc:
        at = f" at column {exc.offset}" if isinstance(exc.offset, int) and exc.offset > 0 else ""
        raise ValueError(f"{head}{at}: cannot parse: {exc.msg}") from None
    except (RecursionError, MemoryError):
        raise ValueError(f"{head}: {_TOO_DEEP}") from None
    except ValueError:
        raise ValueError(f"{head}: cannot parse: the text contains a null character") from None
    if _depth(node) > MAX_DEPTH:
        raise ValueError(f"{head}: {_TOO_DEEP}")
    return node


class _Walker:
    """Checks every node of a syntax tree and hands the allowed ones to a builder."""

    def __init__(self, text: str, what: str, variables, closed: bool, builder):
        self.text = text.strip()
        self.what = what
        self.variables = None if variables is None else {str(v) for v in variables}
        self.closed = closed and self.variables is not None
        self.builder = builder

    def fail(self, reason: str, node: ast.AST) -> ValueError:
        # every node the walker reaches is an expression (which has a position)
        where = f" at {_column(self.text, node)}" if isinstance(node, ast.expr) else ""
        return ValueError(f"{self.what} {_shown(self.text)!r}{where}: {reason}")

    def segment(self, node: ast.AST) -> str:
        return _shown(ast.get_source_segment(self.text, node) or type(node).__name__)

    def build(self, node: ast.AST):
        try:
            return self._build(node)
        except _Reject as exc:
            raise self.fail(str(exc), node) from None

    def _build(self, node: ast.AST):
        if isinstance(node, ast.Constant):
            return self._number(node)
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            sign = "-" if isinstance(node.op, ast.USub) else "+"
            return self.builder.unary(sign, self.build(node.operand))
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = self.build(node.left), self.build(node.right)
            return self.builder.binary(_BINARY[type(node.op)], left, right)
        if isinstance(node, ast.Call):
            return self._call(node)
        kind = _CONSTRUCTS.get(type(node), f"the construct {type(node).__name__}")
        if isinstance(node, ast.UnaryOp | ast.BinOp):
            kind = f"the operator {type(node.op).__name__}"
        raise _Reject(f"unsupported construct: {kind} {self.segment(node)!r}")

    def _number(self, node: ast.Constant):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            kind = "a complex number" if isinstance(value, complex) else type(value).__name__
            raise _Reject(f"unsupported construct: {kind} {self.segment(node)!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise _Reject(f"the number {self.segment(node)!r} is not finite")
        return self.builder.number(value)

    def _name(self, node: ast.Name):
        name = node.id
        if name.startswith("__"):
            raise _Reject(f"unsupported name {name!r} (names starting with '__' are reserved)")
        if self.variables is not None and name in self.variables:
            return self.builder.variable(name)
        if name in CONSTANTS:
            return self.builder.constant(name)
        if self.closed:
            raise _Reject(f"unknown variable {name!r}; known: {sorted(self.variables or ())}")
        return self.builder.variable(name)

    def _call(self, node: ast.Call):
        if not isinstance(node.func, ast.Name):
            inner = _CONSTRUCTS.get(type(node.func), "an expression")
            raise _Reject(f"unsupported construct: a call of {inner} "
                          f"{self.segment(node.func)!r} (functions are called by name)")
        name = node.func.id
        if name.startswith("__"):
            raise _Reject(f"unsupported name {name!r} (names starting with '__' are reserved)")
        if node.keywords:
            raise _Reject(f"unsupported construct: keyword operand "
                          f"{self.segment(node.keywords[0])!r} of {name}()")
        if name == "Piecewise" and getattr(self.builder, "piecewise", False):
            return self.builder.call_piecewise([self._piece(a) for a in node.args])
        self.builder.check_call(name, len(node.args))   # an unknown name before its operands
        return self.builder.call(name, [self.build(a) for a in node.args])

    def _piece(self, node: ast.AST):
        if not (isinstance(node, ast.Tuple) and len(node.elts) == 2):
            raise self.fail(f"a Piecewise operand is a pair (value, condition), got "
                            f"{self.segment(node)!r}", node)
        return self.build(node.elts[0]), self._condition(node.elts[1])

    def _condition(self, node: ast.AST):
        if isinstance(node, ast.Constant) and isinstance(node.value, bool):
            return sympy.true if node.value else sympy.false
        if (isinstance(node, ast.Compare) and len(node.ops) == 1
                and type(node.ops[0]) in _COMPARE):
            left, right = self.build(node.left), self.build(node.comparators[0])
            return sympy.Rel(left, right, _COMPARE[type(node.ops[0])])
        raise self.fail(f"a Piecewise condition is one comparison (< <= > >=) or True, got "
                        f"{self.segment(node)!r}", node)


POWERS = {2.0: "square", 3.0: "cube"}
"""The literal exponents a symid tree takes, as the functions they stand for (``** 0.5`` is
not ``sqrt``: symid's is the protected ``sqrt(|a|)``)."""


class _TreeBuilder:
    """Builds symid trees: the function set's names, no ``**``."""

    def number(self, value):
        try:
            return Const(float(value))
        except OverflowError:
            raise _Reject(f"the number {value:.3e} is too large for a float") from None

    def variable(self, name):
        return Var(name)

    def constant(self, name):
        return Const(CONSTANTS[name][0])

    def unary(self, sign, operand):
        if sign == "+":
            return operand
        if isinstance(operand, Const):
            return Const(-operand.value)
        return Call("*", (Const(-1.0), operand))

    def binary(self, op, left, right):
        if op == "**":
            power = POWERS.get(right.value) if isinstance(right, Const) else None
            if power is None:
                raise _Reject("unsupported construct: the power operator ** in a symid tree "
                              "other than ** 2 and ** 3 (write square(), cube() or sqrt())")
            return Call(power, (left,))
        return Call(op, (left, right))

    def check_call(self, name, n_args):
        try:
            fn = get_function(name)
        except ValueError as exc:
            raise _Reject(str(exc)) from None
        if n_args != fn.arity:
            raise _Reject(f"function {fn.name!r} takes {fn.arity} operand(s), got {n_args}")

    def call(self, name, args):
        return Call(name, tuple(args))


class _SympyBuilder:
    """Builds plain SymPy expressions with SymPy's constructors."""

    def __init__(self, piecewise: bool):
        self.piecewise = piecewise

    def number(self, value):
        return sympy.Integer(value) if isinstance(value, int) else sympy.Float(value)

    def variable(self, name):
        return sympy.Symbol(name)

    def constant(self, name):
        return CONSTANTS[name][1]

    def unary(self, sign, operand):
        return -operand if sign == "-" else operand

    def binary(self, op, left, right):
        if op == "+":
            return left + right
        if op == "-":
            return left - right
        if op == "*":
            return left * right
        if op == "/":
            return left / right
        return _power(left, right)

    def check_call(self, name, n_args):
        if name not in SYMPY_FUNCTIONS:
            known = ", ".join(SYMPY_FUNCTIONS) + (", Piecewise" if self.piecewise else "")
            raise _Reject(f"unknown function {name!r}; known functions: {known}")
        if n_args != 1:
            raise _Reject(f"function {name!r} takes 1 operand, got {n_args}")

    def call(self, name, args):
        return SYMPY_FUNCTIONS[name](args[0])

    def call_piecewise(self, pieces):
        if not pieces:
            raise _Reject("Piecewise needs at least one (value, condition) pair")
        try:
            return sympy.Piecewise(*pieces)
        except (TypeError, ValueError) as exc:
            raise _Reject(f"invalid Piecewise: {exc}") from None


def _power(base, exponent):
    """``base ** exponent``, refusing numeric powers that would make huge exact numbers."""
    if isinstance(exponent, sympy.Number):
        if abs(exponent) > MAX_EXPONENT:
            shown = exponent if isinstance(exponent, sympy.Integer) else f"{float(exponent):g}"
            raise _Reject(f"the exponent {shown} is too large (at most {MAX_EXPONENT})")
        if isinstance(base, sympy.Rational) and not isinstance(exponent, sympy.Float):
            digits = len(str(abs(base.p))) + len(str(base.q))
            if digits * abs(float(exponent)) > 20 * MAX_EXPONENT:
                raise _Reject(f"a power of a {digits}-digit number to the {exponent} is too "
                              "large a number")
    return base**exponent


def _walk(text, what, variables, closed, builder):
    node = syntax(text, what)
    walker = _Walker(text, what, variables, closed, builder)
    try:
        return walker.build(node)
    except RecursionError:
        raise ValueError(f"{what} {_shown(text.strip())!r}: {_TOO_DEEP}") from None


def parse(text: str, variables=None, what: str = "expression") -> Expr:
    """Parse infix text (as printed by :meth:`Expr.to_string`) into a symid tree.

    Parameters
    ----------
    text : str
        For example ``"vf * cos(phi) + 0.5"``.
    variables : collection of str, optional
        Allowed variable names; any other name is an error.
    what : str, default="expression"
        How messages call the text (``"prior.toml line 3: expression"``).

    Raises
    ------
    ValueError
        On a syntax error, a construct or function outside the allow-list, an unknown
        variable, or too long or too deep text; the message names ``what``, quotes the
        text and gives the column of the offending part.

    Examples
    --------
    >>> tree = parse("vf * cos(phi) + 0.5", ["vf", "phi"])
    >>> tree.function, sorted(tree.variables())
    ('+', ['phi', 'vf'])
    """
    return _walk(text, what, variables, True, _TreeBuilder())


def parse_sympy(text: str, variables: Iterable[str] | None = None, *,
                what: str = "expression", closed: bool = True,
                piecewise: bool = False) -> sympy.Expr:
    """Parse expression text into a plain SymPy expression (unprotected functions).

    Parameters
    ----------
    text : str
        For example ``"x**2 + 0.05*vf*cos(phi)"``; the functions are the keys of
        :data:`SYMPY_FUNCTIONS`, the constants ``pi`` and ``E``.
    variables : iterable of str, optional
        The declared variable names.  They win over constants (a variable may be
        called ``E``); with ``closed`` any other name is an error.
    what : str, default="expression"
        How messages call the text.
    closed : bool, default=True
        Whether names other than ``variables`` are errors (when ``variables`` is given);
        ``False`` makes them variables too.
    piecewise : bool, default=False
        Also allow ``Piecewise((value, condition), ...)`` with one comparison or
        ``True`` as each condition.

    Raises
    ------
    ValueError
        As :func:`parse`.

    Examples
    --------
    >>> parse_sympy("x**2/2 + E*cos(y)", ["x", "y"])
    x**2/2 + E*cos(y)
    """
    return _walk(text, what, variables, closed, _SympyBuilder(piecewise))

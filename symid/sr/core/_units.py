"""Physical units and dimensional analysis: unit text, Buckingham-pi groups, consistency.

A *dimension* is a tuple of seven :class:`~fractions.Fraction` exponents of the SI base
dimensions, in the order of :data:`BASE_DIMENSIONS` (length, mass, time, current,
temperature, amount, luminous intensity); ``kg*m/s**2`` is ``(1, 1, -2, 0, 0, 0, 0)``.

Unit text is parsed, never evaluated: :func:`parse_unit` reads it with symid's own parser
(:func:`symid.expr.parse_sympy`, with SymPy's automatic simplification switched off so
that ``m + m`` is seen as a sum) and walks the result.  Products, quotients, powers with
rational exponents (``m**(1/2)``, ``m**0.5``, ``m^2``) and plain numbers (dimensionless
factors) are allowed; the names are the keys of :data:`UNITS` (no SI prefixes: ``m`` would
be ambiguous).

:func:`dimensionless_groups` is Buckingham-pi analysis: a product of powers of the
variables with a target's dimension, and a basis of the dimensionless products, both as
sparse and with as small exponents as an exact search over subsets of the variables finds.
:func:`expression_dimension` gives the dimension of a SymPy expression, or None when the
expression adds, exponentiates or applies a function to quantities it must not.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction
from itertools import combinations

import sympy

from symid.expr import parse_sympy

Dimension = tuple[Fraction, ...]
"""Seven exponents of the SI base dimensions (:data:`BASE_DIMENSIONS`)."""

BASE_DIMENSIONS = ("length", "mass", "time", "current", "temperature", "amount",
                   "luminous intensity")
"""The SI base dimensions, in the order of a :data:`Dimension`'s exponents."""
BASE_UNITS = ("m", "kg", "s", "A", "K", "mol", "cd")
"""The SI base unit of each base dimension, in the same order."""

MAX_DENOMINATOR = 12
"""Largest denominator a decimal exponent (``m**0.5``) is read as."""
FLOAT_TOLERANCE = 1e-9
"""How close a decimal exponent must be to that fraction (relative to its size)."""
MAX_SUBSETS = 20_000
"""Most subsets of the variables the exact searches of :func:`dimensionless_groups` try
at one size; past it they take the basic solutions of the whole system instead."""
_MAX_POWER = 64
"""Largest integer power inside a unit's numeric exponent (``m**(2**3)``)."""
_MAX_BASE = 10**12
"""Largest number raised to a power inside a unit's numeric exponent."""


def _dim(*exponents: int) -> Dimension:
    padded = tuple(exponents) + (0,) * (len(BASE_UNITS) - len(exponents))
    return tuple(Fraction(e) for e in padded)


DIMENSIONLESS: Dimension = _dim()
"""The dimension of pure numbers (all exponents zero)."""

UNITS: dict[str, Dimension] = {
    "1": DIMENSIONLESS,
    "m": _dim(1), "kg": _dim(0, 1), "s": _dim(0, 0, 1), "A": _dim(0, 0, 0, 1),
    "K": _dim(0, 0, 0, 0, 1), "mol": _dim(0, 0, 0, 0, 0, 1), "cd": _dim(0, 0, 0, 0, 0, 0, 1),
    "N": _dim(1, 1, -2), "J": _dim(2, 1, -2), "W": _dim(2, 1, -3), "Pa": _dim(-1, 1, -2),
    "Hz": _dim(0, 0, -1), "C": _dim(0, 0, 1, 1), "V": _dim(2, 1, -3, -1),
    "T": _dim(0, 1, -2, -1), "Wb": _dim(2, 1, -2, -1), "F": _dim(-2, -1, 4, 2),
    "ohm": _dim(2, 1, -3, -2), "H": _dim(2, 1, -2, -2),
    "rad": DIMENSIONLESS, "sr": DIMENSIONLESS,
}
"""The unit names unit text may use, with their dimensions (``"1"``: dimensionless)."""


# --- dimensions: arithmetic and text -------------------------------------------------------

def _add(a: Dimension, b: Dimension) -> Dimension:
    return tuple(x + y for x, y in zip(a, b, strict=True))


def _scale(a: Dimension, k: Fraction) -> Dimension:
    return tuple(x * k for x in a)


def _power_text(unit: str, exponent: Fraction) -> str:
    if exponent == 1:
        return unit
    shown = str(exponent) if exponent.denominator == 1 else f"({exponent})"
    return f"{unit}**{shown}"


def format_dimension(dimension) -> str:
    """Unit text in SI base units for a dimension (text :func:`parse_unit` reads back).

    Parameters
    ----------
    dimension : Dimension or str
        Seven exponents, or unit text.

    Returns
    -------
    str
        For example ``"m*kg/s**2"``; ``"1"`` for a dimensionless one.

    Examples
    --------
    >>> format_dimension("N")
    'm*kg/s**2'
    >>> format_dimension("m**(1/2)/s")
    'm**(1/2)/s'
    >>> format_dimension((0, 0, 0, 0, 0, 0, 0))
    '1'
    """
    dim = parse_unit(dimension, what="dimension")
    up = [_power_text(u, e) for u, e in zip(BASE_UNITS, dim, strict=True) if e > 0]
    down = [_power_text(u, -e) for u, e in zip(BASE_UNITS, dim, strict=True) if e < 0]
    top = "*".join(up) or "1"
    if not down:
        return top
    bottom = down[0] if len(down) == 1 else f"({'*'.join(down)})"
    return f"{top}/{bottom}"


# --- numbers -------------------------------------------------------------------------------

def _float_fraction(value: float) -> Fraction | None:
    """The simple fraction (denominator at most :data:`MAX_DENOMINATOR`) a float stands
    for, or None when it is no such fraction."""
    if not math.isfinite(value):
        return None
    frac = Fraction(value).limit_denominator(MAX_DENOMINATOR)
    close = abs(float(frac) - value) <= FLOAT_TOLERANCE * max(1.0, abs(value))
    return frac if close else None


def _rational_power(base: Fraction, exponent: Fraction) -> Fraction | None:
    small = abs(base.numerator) <= _MAX_BASE and base.denominator <= _MAX_BASE
    if exponent.denominator != 1 or abs(exponent) > _MAX_POWER or not small:
        return None
    if base == 0 and exponent < 0:
        return None
    return base ** int(exponent)


def _exponent_value(expr) -> Fraction | None:
    """The exact rational value of a numeric SymPy expression, or None when it has none.

    Integers, rationals and decimals (:func:`_float_fraction`), and sums, products and
    integer powers of them; unevaluated trees (``Pow(2, -1)`` for ``1/2``) too.
    """
    if isinstance(expr, sympy.Rational):
        return Fraction(int(expr.p), int(expr.q))
    if isinstance(expr, sympy.Float):
        return _float_fraction(float(expr))
    if isinstance(expr, sympy.Add | sympy.Mul):
        found = [_exponent_value(a) for a in expr.args]
        parts = [p for p in found if p is not None]
        if len(parts) < len(found):
            return None
        if isinstance(expr, sympy.Add):
            return sum(parts, Fraction(0))
        return math.prod(parts, start=Fraction(1))
    if isinstance(expr, sympy.Pow):
        base, exponent = _exponent_value(expr.base), _exponent_value(expr.exp)
        if base is None or exponent is None:
            return None
        return _rational_power(base, exponent)
    return None


def _number(value, what: str) -> Fraction:
    """One exponent of a ready dimension as a Fraction."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{what}: an exponent must be a number, got {value!r}")
    if isinstance(value, numbers.Rational):
        return Fraction(int(value.numerator), int(value.denominator))
    frac = _float_fraction(float(value))
    if frac is None:
        raise ValueError(f"{what}: the exponent {value!r} is not a simple fraction "
                         f"(denominator at most {MAX_DENOMINATOR})")
    return frac


# --- unit text -----------------------------------------------------------------------------

def _known_units() -> str:
    return ", ".join(UNITS)


def _unit_of(node, fail) -> Dimension:
    """The dimension of one node of a unit's (unevaluated) SymPy tree."""
    if isinstance(node, sympy.Symbol):
        if node.name not in UNITS:
            raise fail(f"unknown unit {node.name!r}; known units: {_known_units()}")
        return UNITS[node.name]
    if isinstance(node, sympy.Function):
        raise fail(f"functions are not allowed in a unit ({type(node).__name__})")
    if isinstance(node, sympy.Add):
        raise fail("units cannot be added or subtracted")
    if isinstance(node, sympy.Mul):
        dim = DIMENSIONLESS
        for arg in node.args:
            dim = _add(dim, _unit_of(arg, fail))
        return dim
    if isinstance(node, sympy.Pow):
        exponent = _exponent_value(node.exp)
        if exponent is None:
            shown = str(float(node.exp)) if isinstance(node.exp, sympy.Float) else node.exp
            raise fail(f"the exponent {sympy.sstr(shown)!r} of a unit must be a rational "
                       f"number (a decimal with denominator at most {MAX_DENOMINATOR})")
        return _scale(_unit_of(node.base, fail), exponent)
    if isinstance(node, sympy.Number | sympy.NumberSymbol):
        return DIMENSIONLESS
    raise fail(f"unsupported part {sympy.sstr(node)!r} of a unit")


def _parse_text(text: str, what: str) -> Dimension:
    source = text.replace("^", "**")
    try:
        with sympy.evaluate(False):
            tree = parse_sympy(source, what=what, closed=False)
    except ValueError as exc:
        message = str(exc)
        if source != text:     # quote the text as given, not as read
            message = message.replace(repr(source.strip()), repr(text.strip()), 1)
        raise ValueError(message) from None

    def fail(reason: str) -> ValueError:
        return ValueError(f"{what} {text.strip()!r}: {reason}")

    return _unit_of(tree, fail)


def _ready_dimension(value, what: str) -> Dimension:
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{what} must be unit text or {len(BASE_UNITS)} exponents, got "
                         f"{type(value).__name__} {value!r}") from None
    if len(items) != len(BASE_UNITS):
        raise ValueError(f"{what} {items!r}: a dimension has {len(BASE_UNITS)} exponents "
                         f"({', '.join(BASE_UNITS)}), got {len(items)}")
    return tuple(_number(v, f"{what} {items!r}") for v in items)


def parse_unit(text, what: str = "unit") -> Dimension:
    """The dimension of unit text (parsed, never evaluated).

    Parameters
    ----------
    text : str or sequence of 7 numbers
        Unit text such as ``"kg*m/s**2"``, ``"m^2"`` (``^`` is read as ``**``), ``"1/s"``,
        ``"m**(1/2)"`` or ``"1"``; the names are the keys of :data:`UNITS`, plain numbers
        are dimensionless factors.  A ready dimension (seven exponents in the order of
        :data:`BASE_UNITS`) is returned as Fractions.
    what : str, default="unit"
        How messages call the text (``"unit of 'v'"``).

    Returns
    -------
    Dimension
        Seven :class:`~fractions.Fraction` exponents.

    Raises
    ------
    ValueError
        On a syntax error, an unknown unit name (the message lists the known ones), a sum,
        a function, or an exponent that is not a simple rational number; the message starts
        with ``what`` and quotes the text.

    Examples
    --------
    >>> parse_unit("kg*m/s**2") == parse_unit("N")
    True
    >>> [str(e) for e in parse_unit("m^(1/2)/s")]
    ['1/2', '0', '-1', '0', '0', '0', '0']
    >>> parse_unit("m + s")
    Traceback (most recent call last):
    ...
    ValueError: unit 'm + s': units cannot be added or subtracted
    """
    if isinstance(text, str):
        return _parse_text(text, what)
    return _ready_dimension(text, what)


def _dimension_table(dims: Mapping) -> dict[str, Dimension]:
    """Each variable's dimension (unit text or ready dimensions accepted)."""
    if not isinstance(dims, Mapping):
        raise ValueError(f"dims must be a mapping of variable names to units, got "
                         f"{type(dims).__name__}")
    return {str(name): parse_unit(unit, what=f"unit of {str(name)!r}")
            for name, unit in dims.items()}


# --- exact linear algebra over Fractions ---------------------------------------------------

def _rref(rows: list[list[Fraction]]) -> tuple[list[list[Fraction]], list[int]]:
    """Reduced row echelon form of a matrix (a copy) and its pivot columns."""
    m = [list(r) for r in rows]
    n_cols = len(m[0]) if m else 0
    pivots: list[int] = []
    row = 0
    for col in range(n_cols):
        found = next((r for r in range(row, len(m)) if m[r][col] != 0), None)
        if found is None:
            continue
        m[row], m[found] = m[found], m[row]
        lead = m[row][col]
        m[row] = [x / lead for x in m[row]]
        for r in range(len(m)):
            if r != row and m[r][col] != 0:
                factor = m[r][col]
                m[r] = [x - factor * y for x, y in zip(m[r], m[row], strict=True)]
        pivots.append(col)
        row += 1
        if row == len(m):
            break
    return m, pivots


def _matrix(columns: Sequence[Dimension]) -> list[list[Fraction]]:
    """The 7 x k matrix whose columns are the given dimensions."""
    return [[c[i] for c in columns] for i in range(len(BASE_UNITS))]


def _rank(vectors: Sequence[Sequence[Fraction]]) -> int:
    return len(_rref([list(v) for v in vectors])[1]) if vectors else 0


def _null_space(columns: Sequence[Dimension]) -> list[list[Fraction]]:
    """A basis of the exponent vectors whose product of the columns is dimensionless."""
    m, pivots = _rref(_matrix(columns))
    basis = []
    for free in (c for c in range(len(columns)) if c not in pivots):
        vec = [Fraction(0)] * len(columns)
        vec[free] = Fraction(1)
        for r, p in enumerate(pivots):
            vec[p] = -m[r][free]
        basis.append(vec)
    return basis


def _basic_solution(columns: Sequence[Dimension], target: Dimension) -> list[Fraction] | None:
    """A solution of ``columns @ x = target`` on the pivot columns, or None if none."""
    augmented = [row + [t] for row, t in zip(_matrix(columns), target, strict=True)]
    m, pivots = _rref(augmented)
    if len(columns) in pivots:
        return None
    x = [Fraction(0)] * len(columns)
    for r, p in enumerate(pivots):
        x[p] = m[r][-1]
    return x


def _unique_solution(columns: Sequence[Dimension], target: Dimension) -> list[Fraction] | None:
    """The solution of ``columns @ x = target`` if the columns are independent."""
    if _rank(_matrix(columns)) < len(columns):
        return None
    return _basic_solution(columns, target)


def _integer_vector(vec: Sequence[Fraction]) -> list[Fraction]:
    """``vec`` scaled to coprime integers with its first nonzero entry positive."""
    scale = math.lcm(*(x.denominator for x in vec))
    ints = [int(x * scale) for x in vec]
    divisor = math.gcd(*ints) or 1
    sign = -1 if next(i for i in ints if i != 0) < 0 else 1
    return [Fraction(sign * i // divisor) for i in ints]


def _simplicity(vec: Sequence[Fraction]) -> tuple:
    """Sort key: smaller exponents first, then smaller denominators."""
    return (sum(abs(x) for x in vec), max(abs(x) for x in vec),
            max(x.denominator for x in vec))


def _as_exponents(names: Sequence[str], vec: Sequence[Fraction]) -> dict[str, Fraction]:
    return {n: x for n, x in zip(names, vec, strict=True) if x != 0}


def _subsets(n: int, size: int):
    """The subsets of ``range(n)`` of one size, or None when there are too many to try."""
    if math.comb(n, size) > MAX_SUBSETS:
        return None
    return combinations(range(n), size)


# --- Buckingham pi -------------------------------------------------------------------------

def _sparsest_monomial(vectors: list[Dimension], target: Dimension) -> list[Fraction]:
    """Exponents with the fewest variables (then the smallest exponents) giving ``target``;
    the caller has checked that some exist."""
    n = len(vectors)
    for size in range(1, _rank(_matrix(vectors)) + 1):
        subsets = _subsets(n, size)
        if subsets is None:
            break
        best = None
        for subset in subsets:
            sol = _unique_solution([vectors[i] for i in subset], target)
            if sol is None or any(x == 0 for x in sol):
                continue
            if best is None or _simplicity(sol) < _simplicity(best[1]):
                best = (subset, sol)
        if best is not None:
            full = [Fraction(0)] * n
            for i, x in zip(*best, strict=True):
                full[i] = x
            return full
    return _basic_solution(vectors, target) or [Fraction(0)] * n


def _circuits(vectors: list[Dimension], size: int) -> list[list[Fraction]] | None:
    """The minimal dimensionless groups on exactly ``size`` variables, simplest first
    (None when there are too many subsets to try)."""
    subsets = _subsets(len(vectors), size)
    if subsets is None:
        return None
    found = []
    for subset in subsets:
        null = _null_space([vectors[i] for i in subset])
        if len(null) != 1 or any(x == 0 for x in null[0]):
            continue
        full = [Fraction(0)] * len(vectors)
        for i, x in zip(subset, _integer_vector(null[0]), strict=True):
            full[i] = x
        found.append(full)
    return sorted(found, key=lambda v: _simplicity([x for x in v if x != 0]))


def _keep_independent(kept: list[list[Fraction]], candidates, wanted: int) -> None:
    """Append to ``kept`` the candidates independent of those already kept."""
    for vec in candidates:
        if len(kept) == wanted:
            return
        if _rank(kept + [vec]) > len(kept):
            kept.append(vec)


def _sparse_null_basis(vectors: list[Dimension]) -> list[list[Fraction]]:
    """A basis of the dimensionless groups, sparsest groups first."""
    rank = _rank(_matrix(vectors))
    wanted = len(vectors) - rank
    kept: list[list[Fraction]] = []
    for size in range(1, rank + 2):
        if len(kept) == wanted:
            break
        circuits = _circuits(vectors, size)
        if circuits is None:
            break
        _keep_independent(kept, circuits, wanted)
    if len(kept) < wanted:
        fallback = [_integer_vector(v) for v in _null_space(vectors)]
        _keep_independent(kept, fallback, wanted)
    return kept


def dimensionless_groups(dims: Mapping, target
                         ) -> tuple[dict[str, Fraction], list[dict[str, Fraction]]]:
    """Buckingham-pi analysis: a monomial with the target's dimension and the pi groups.

    Parameters
    ----------
    dims : mapping of str to Dimension or str
        Each variable's dimension or unit text, in the order results follow.
    target : Dimension or str
        The dimension (or unit) the monomial must have.

    Returns
    -------
    monomial : dict of str to Fraction
        ``{variable: exponent}`` whose product of powers has the target's dimension, with
        as few variables and then as small exponents as possible (``{}`` for a
        dimensionless target).
    groups : list of dict of str to Fraction
        A basis of the dimensionless products ``{variable: exponent}``, with coprime
        integer exponents where the first is positive; sparse groups first (a variable
        that is dimensionless alone is its own group), then simpler exponents, then
        the variables' order.  Any dimensionless product is a product of powers of them.

    Raises
    ------
    ValueError
        When no product of powers of the variables has the target's dimension (the
        message names it), or on invalid unit text.

    Examples
    --------
    >>> mono, groups = dimensionless_groups({"l": "m", "g": "m/s**2", "mass": "kg"}, "s")
    >>> {k: str(v) for k, v in mono.items()}, groups
    ({'l': '1/2', 'g': '-1/2'}, [])
    >>> mono, groups = dimensionless_groups({"v": "m/s", "c": "m/s"}, "m/s")
    >>> {k: int(v) for k, v in mono.items()}, [{k: int(v) for k, v in g.items()} for g in groups]
    ({'v': 1}, [{'v': 1, 'c': -1}])
    """
    table = _dimension_table(dims)
    goal = parse_unit(target, what="target")
    names, vectors = list(table), list(table.values())
    if goal != DIMENSIONLESS and (not vectors or _basic_solution(vectors, goal) is None):
        raise ValueError(f"no product of powers of the variables {names} has the target "
                         f"dimension {format_dimension(goal)!r}")
    monomial = ({} if goal == DIMENSIONLESS
                else _as_exponents(names, _sparsest_monomial(vectors, goal)))
    groups = [_as_exponents(names, g) for g in _sparse_null_basis(vectors)] if vectors else []
    return monomial, groups


# --- the dimension of an expression --------------------------------------------------------

def _same(dims: Iterable[Dimension | None]) -> Dimension | None:
    """The common dimension of terms (sums, Min, Max), None if they differ."""
    found = list(dims)
    if any(d is None for d in found) or len(set(found)) != 1:
        return None
    return found[0]


def _product(dims: Iterable[Dimension | None]) -> Dimension | None:
    out = DIMENSIONLESS
    for d in dims:
        if d is None:
            return None
        out = _add(out, d)
    return out


def _power_dimension(expr: sympy.Pow, table) -> Dimension | None:
    base = _dimension_of(expr.base, table)
    if base is None or _dimension_of(expr.exp, table) != DIMENSIONLESS:
        return None
    if base == DIMENSIONLESS:
        return DIMENSIONLESS
    exponent = _exponent_value(expr.exp)
    return None if exponent is None else _scale(base, exponent)


def _function_dimension(expr, table) -> Dimension | None:
    args = [_dimension_of(a, table) for a in expr.args]
    if any(a is None for a in args):
        return None
    if isinstance(expr, sympy.Abs):
        return args[0]
    if isinstance(expr, sympy.sign):
        return DIMENSIONLESS
    if isinstance(expr, sympy.core.function.AppliedUndef):
        return None
    return DIMENSIONLESS if all(a == DIMENSIONLESS for a in args) else None


def _dimension_of(expr, table: dict[str, Dimension]) -> Dimension | None:
    if isinstance(expr, sympy.Symbol):
        return table[expr.name]
    if expr.is_number:
        return DIMENSIONLESS
    if isinstance(expr, sympy.Add | sympy.Min | sympy.Max):
        return _same(_dimension_of(a, table) for a in expr.args)
    if isinstance(expr, sympy.Mul):
        return _product(_dimension_of(a, table) for a in expr.args)
    if isinstance(expr, sympy.Pow):
        return _power_dimension(expr, table)
    if isinstance(expr, sympy.Function):
        return _function_dimension(expr, table)
    return None


def expression_dimension(expr, dims: Mapping) -> Dimension | None:
    """The dimension of an expression over variables of known dimensions, if consistent.

    Parameters
    ----------
    expr : sympy.Expr or str
        The expression (text is parsed with :func:`symid.expr.parse_sympy` over the
        variables of ``dims``).
    dims : mapping of str to Dimension or str
        Each variable's dimension or unit text.

    Returns
    -------
    Dimension or None
        The dimension, or None when the expression is inconsistent: terms of a sum with
        different dimensions (numbers count as dimensionless), a power of a dimensional
        base with a non-numeric or irrational exponent, a function other than ``Abs``,
        ``sign``, ``Min`` and ``Max`` of a dimensional argument, or a construct whose
        dimension is unknown.  Numbers, ``pi`` and ``E`` are dimensionless; ``Abs``
        keeps its argument's dimension, ``sign`` is dimensionless.

    Raises
    ------
    ValueError
        When a variable of the expression has no unit in ``dims`` (the message names it),
        or on invalid unit text.

    Examples
    --------
    >>> units = {"m": "kg", "v": "m/s", "c": "m/s"}
    >>> format_dimension(expression_dimension("m*c**2/sqrt(1 - v**2/c**2)", units))
    'm**2*kg/s**2'
    >>> expression_dimension("m + v", units) is None
    True
    >>> expression_dimension("exp(v)", units) is None
    True
    """
    table = _dimension_table(dims)
    if isinstance(expr, str):
        expr = parse_sympy(expr, list(table), what="expression")
    if not isinstance(expr, sympy.Basic):
        raise ValueError(f"expression must be a SymPy expression or text, got "
                         f"{type(expr).__name__}")
    unknown = sorted(s.name for s in expr.free_symbols
                     if isinstance(s, sympy.Symbol) and s.name not in table)
    if unknown:
        raise ValueError(f"no unit given for the variable(s) {unknown} of the expression "
                         f"{sympy.sstr(expr)!r}; units are known for {sorted(table)}")
    return _dimension_of(expr, table)

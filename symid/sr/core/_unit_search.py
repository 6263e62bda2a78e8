"""Unit-aware search: the fit in dimensionless groups, its model in the original variables.

Design (*ours*, after the dimensional analysis of AI Feynman, Udrescu and Tegmark 2020).
Given the physical unit of every input and of the target (``fit(X, y, units=...)``), the
Buckingham-pi analysis of :mod:`symid.sr.core._units` writes the target as

    y = M(x) * f(pi_1, ..., pi_k)

with ``M`` a product of powers of the inputs that has the target's unit (the *scale*) and
``pi_j`` a basis of the dimensionless products of the inputs (the *groups*).  Every law
that is dimensionally consistent has this form, with ``k`` smaller than the number of
inputs by the rank of their dimensions.  The search then fits ``y / M`` from the groups:
fewer variables, and only dimensionless ones, so every feature it builds is consistent
(a sum of lengths and times, or the sine of a mass, cannot arise).  Each model it returns,
``b0 + sum_i b_i F_i(pi)``, becomes ``b0 M + sum_i b_i M F_i(pi(x))``: features of the
original variables, whose coefficients the front (:mod:`symid.sr.core._front`) fits again
by least squares on the original target, so the errors, the held-out choice and the
equation are those of ``y`` itself.

A scale or group needs the powers of the inputs to be halves (``sqrt``) or integers; a unit
table that asks for a cube root is refused with a message.  The inputs the scale and the
groups divide by must not be zero on the data (the message names the row).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from fractions import Fraction

import numpy as np

from symid.expr import Call, Const, Expr, Var, substitute
from symid.sr.core._units import dimensionless_groups, parse_unit
from symid.sr.core._working_set import evaluate_blocks, refit_result


@dataclasses.dataclass(frozen=True)
class Reduction:
    """The dimensionless form of a problem: scale ``M`` and groups, as trees.

    Attributes
    ----------
    scale : Expr
        The product of powers of the inputs with the target's unit.
    groups : tuple of Expr
        The dimensionless groups, one per new variable.
    names : tuple of str
        The names of the groups as variables of the search.
    """

    scale: Expr
    groups: tuple[Expr, ...]
    names: tuple[str, ...]

    def describe(self) -> dict:
        """The scale and the groups as text (``dimensional_analysis_``)."""
        return {"scale": str(self.scale),
                "groups": {n: str(g) for n, g in zip(self.names, self.groups, strict=True)}}


def check_units(units, variables, target: str) -> dict[str, str]:
    """``units`` as ``{name: unit text}`` with one entry for every variable and the target."""
    if not isinstance(units, Mapping):
        raise TypeError(f"units must be a mapping of the variables and the target "
                        f"{target!r} to unit text, got {type(units).__name__}")
    wanted = [*variables, target]
    missing = [n for n in wanted if n not in units]
    extra = [str(k) for k in units if k not in wanted]
    if missing or extra:
        raise ValueError(
            "units must give the unit of every variable and of the target "
            f"{target!r}" + (f"; missing: {missing}" if missing else "")
            + (f"; not a variable or the target: {extra}" if extra else ""))
    return {str(k): units[k] for k in wanted}


def plan_reduction(units, variables, target: str) -> Reduction:
    """The scale and groups of a problem from the units of its variables and target."""
    units = check_units(units, variables, target)
    dims = {v: parse_unit(units[v], what=f"units[{v!r}]") for v in variables}
    goal = parse_unit(units[target], what=f"units[{target!r}] (the target)")
    monomial, groups = dimensionless_groups(dims, goal)
    scale = _monomial_tree(monomial, "the target's scale")
    trees = tuple(_monomial_tree(g, "a dimensionless group") for g in groups)
    names = _group_names(len(trees), set(variables) | {target})
    return Reduction(scale, trees, names)


def _group_names(k: int, taken: set[str]) -> tuple[str, ...]:
    names: list[str] = []
    i = 1
    while len(names) < k:
        name = f"pi{i}"
        if name not in taken:
            names.append(name)
        i += 1
    return tuple(names)


def _power(name: str, exponent: Fraction, what: str) -> Expr:
    """``name ** |exponent|`` as a tree (whole and half powers only)."""
    e = abs(exponent)
    if (2 * e).denominator != 1:
        raise ValueError(f"units: {what} needs {name}**{exponent}, which symid's functions "
                         "cannot write (only whole and half powers)")
    whole, half = divmod(int(2 * e), 2)
    factors: list[Expr] = [Var(name)] * whole
    if half:
        factors.append(Call("sqrt", (Var(name),)))
    return _product(factors)


def _product(factors: list[Expr]) -> Expr:
    if not factors:
        return Const(1.0)
    out = factors[0]
    for f in factors[1:]:
        out = Call("*", (out, f))
    return out


def _monomial_tree(exponents: Mapping[str, Fraction], what: str) -> Expr:
    up = [_power(v, e, what) for v, e in exponents.items() if e > 0]
    down = [_power(v, e, what) for v, e in exponents.items() if e < 0]
    if not down:
        return _product(up)
    return Call("/", (_product(up), _product(down)))


def reduce_data(reduction: Reduction, X: np.ndarray, y: np.ndarray, variables):
    """``(groups' columns, y / scale)`` on the rows of ``X``; a zero or non-finite scale or
    group (an input the unit table divides by is 0 there) is an error naming the row."""
    columns = evaluate_blocks([*reduction.groups, reduction.scale], list(variables), X)
    scale = columns[:, -1]
    for j, what in [(len(reduction.groups), f"the target's scale {reduction.scale}"),
                    *((j, f"the group {reduction.names[j]} = {g}")
                      for j, g in enumerate(reduction.groups))]:
        bad = ~np.isfinite(columns[:, j]) | ((columns[:, j] == 0) & (j == len(
            reduction.groups)))
        if bad.any():
            raise ValueError(f"units: {what} is zero or not finite in row "
                             f"{int(np.flatnonzero(bad)[0])}; the unit-aware search needs "
                             "it finite and the scale non-zero on every row")
    return np.ascontiguousarray(columns[:, :-1]), y / scale


def restore_result(reduction: Reduction, result, X: np.ndarray, y: np.ndarray, variables):
    """A search result in the groups as a result in the original variables: the scale
    times each feature (and the scale alone for the intercept), coefficients refitted by
    least squares on ``y``."""
    mapping = dict(zip(reduction.names, reduction.groups, strict=True))
    unscaled = isinstance(reduction.scale, Const)     # a dimensionless target

    def back(tree: Expr) -> Expr:
        tree = substitute(tree, mapping)
        return tree if unscaled else Call("*", (reduction.scale, tree))

    coef = np.asarray(result.coefficients, dtype=float)
    if unscaled:
        features, intercept = tuple(back(t) for t in result.features), float(result.intercept)
    else:
        features = (reduction.scale, *(back(t) for t in result.features))
        coef, intercept = np.concatenate([[float(result.intercept)], coef]), 0.0
    fields = {"features": features, "intercept": intercept, "coefficients": coef,
              "complexity": int(sum(t.size for t in features))}
    if hasattr(result, "library"):
        fields["library"] = tuple(back(t) for t in result.library)
    restored = dataclasses.replace(result, **fields)
    return refit_result(restored, X, y, variables)

"""Prior features in the SNGP search: extra input columns held in fixed feature slots.

Each prior feature's values become one more input column (named ``_prior<i>``); the
search keeps one feature slot pointing at each of them for good, evolved features may
use them as operands, and the final trees have the columns replaced by the prior
expressions again, so the model reads in the user's variables.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from symid.expr import Call, Expr, Var, compile_trees
from symid.prior import PriorFeature, evaluate_expression

PREFIX = "_prior"


def check_prior_features(value):
    """The estimators' parameter check of ``prior_features``: None when ``value`` is
    valid, else what it must be."""
    if value is None or isinstance(value, str | PriorFeature) or (
            isinstance(value, list | tuple) and all(isinstance(f, str | PriorFeature)
                                                    for f in value)):
        return None
    return "must be None, an expression, a PriorFeature or a sequence of them"


def as_prior_features(values) -> list[PriorFeature]:
    """``None``, strings or :class:`PriorFeature` -> a list of PriorFeature."""
    if values is None:
        return []
    if isinstance(values, str | PriorFeature):
        values = [values]
    return [v if isinstance(v, PriorFeature) else PriorFeature(str(v)) for v in values]


def prior_columns(features, X: np.ndarray, variables):
    """``(trees, columns, names)``: one tree, data column and column name per prior term."""
    trees: list[Expr] = []
    for feature in features:
        for term, tree in zip(feature.terms(), feature.trees(variables), strict=True):
            values = evaluate_expression(term, X, variables, f"prior feature {str(term)!r}")
            if not np.all(np.isfinite(values)):
                raise ValueError(f"prior feature {feature.expression!r}: {term} is not finite "
                                 f"on {int(np.sum(~np.isfinite(values)))} training row(s)")
            trees.append(tree)
    if not trees:
        return [], np.empty((len(X), 0)), []
    columns = compile_trees(trees, variables).evaluate(X).T
    return trees, columns, [f"{PREFIX}{i}" for i in range(len(trees))]


def substitute(tree: Expr, mapping: dict[str, Expr]) -> Expr:
    """``tree`` with every variable named in ``mapping`` replaced by its tree."""
    if isinstance(tree, Var):
        return mapping.get(tree.name, tree)
    if isinstance(tree, Call):
        return Call(tree.function, tuple(substitute(a, mapping) for a in tree.args))
    return tree


def restore(result, names, trees):
    """An engine result over ``_prior<i>`` columns, rewritten in the user's variables."""
    mapping = dict(zip(names, trees, strict=True))
    features = tuple(substitute(t, mapping) for t in result.features)
    library = tuple(substitute(t, mapping) for t in getattr(result, "library", ()))
    extra = {"library": library} if hasattr(result, "library") else {}
    return dataclasses.replace(result, features=features,
                               complexity=int(sum(t.size for t in features)), **extra)

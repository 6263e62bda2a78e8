"""``symid.expr.resolve_abs``: an Abs whose argument keeps its sign on the rows is dropped."""

from __future__ import annotations

import numpy as np
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.expr import plain_values, resolve_abs

x, y = sympy.symbols("x y", real=True)


@given(st.floats(-3, 3), st.floats(-3, 3), st.integers(0, 1000))
@settings(max_examples=60, deadline=None)
def test_the_result_equals_the_expression_on_the_rows(s1, s2, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(40, 2))
    expr = (sympy.sqrt(sympy.Abs(x + s1)) + sympy.log(sympy.Abs(y + s2))
            + sympy.Abs(sympy.Abs(x) - 2))
    out = resolve_abs(expr, X, ["x", "y"])
    with np.errstate(all="ignore"):
        before, after = plain_values(expr, X, ["x", "y"]), plain_values(out, X, ["x", "y"])
    # the terms may cancel to near 0 (1e-4 out of 3), where their rounding shows
    scale = float(np.nanmax(np.abs(before))) if np.any(np.isfinite(before)) else 1.0
    np.testing.assert_allclose(after, before, rtol=1e-12, atol=1e-12 * scale, equal_nan=True)
    assert out.count(sympy.Abs) <= expr.count(sympy.Abs)
    # an argument that changes sign on the rows keeps its Abs
    if np.min(X[:, 0] + s1) < 0 < np.max(X[:, 0] + s1):
        assert sympy.Abs(x + s1) in out.atoms(sympy.Abs)


def test_negative_arguments_flip_and_unknown_functions_are_left_alone():
    X = np.array([[1.0, 2.0], [2.0, 3.0]])
    assert resolve_abs(sympy.Abs(-x - 1), X, ["x", "y"]) == x + 1
    assert resolve_abs(sympy.Abs(sympy.gamma(x)), X, ["x", "y"]) == sympy.Abs(sympy.gamma(x))

"""Honest printing: every printed form of a fitted model evaluates to ``predict()``.

``equation_``, ``str()``, ``sympy()`` and the ``equation`` of the saved JSON, read back
with ``parse_sympy`` (parsed, never evaluated as code), agree with ``predict()`` on the
training rows within ``1e-5`` of the target's range; a term is left out only when its
contribution there is that small.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from symid import load
from symid.expr import Call, Const, LinearModel, Var, parse, parse_sympy, plan_printing
from symid.sr import SNGPRegressor

VARIABLES = ["x0", "x1"]
UNARY = ["sin", "cos", "tan", "exp", "square", "cube"]
BINARY = ["+", "-", "*"]


def _tree(depth: int):
    leaves = st.one_of(st.sampled_from([Var(v) for v in VARIABLES]),
                       st.floats(-3, 3, allow_nan=False).map(lambda c: Const(round(c, 3))))
    if depth == 0:
        return leaves
    sub = _tree(depth - 1)
    return st.one_of(
        leaves,
        st.builds(lambda f, a: Call(f, (a,)), st.sampled_from(UNARY), sub),
        st.builds(lambda f, a, b: Call(f, (a, b)), st.sampled_from(BINARY), sub, sub))


def _coefficient():
    return st.builds(lambda s, e, m: s * m * 10.0 ** e, st.sampled_from([-1.0, 1.0]),
                     st.integers(-25, 6), st.floats(1.0, 9.999))


def _rhs(text: str) -> str:
    return text.split(" = ", 1)[1] if " = " in text else text


def _values(expr: sympy.Expr, X: np.ndarray) -> np.ndarray:
    """``expr`` on the rows (lambdify of a SymPy object, never of text)."""
    symbols = [sympy.Symbol(v, real=True) for v in VARIABLES]
    with np.errstate(all="ignore"):
        out = sympy.lambdify(symbols, expr, "numpy")(*X.T)
    return np.broadcast_to(np.asarray(out, dtype=float), (X.shape[0],))


def _error(expr: sympy.Expr, X: np.ndarray, pred: np.ndarray) -> float:
    return float(np.max(np.abs(_values(expr, X) - pred)))


def _tolerance(model: LinearModel, y: np.ndarray) -> float:
    """1e-5 of the target's range (of its magnitude when constant), at least the float
    resolution of the model's terms; the plan's own tolerance must not be looser."""
    size = np.ptp(y) or np.max(np.abs(y)) or 1.0
    terms = max([abs(model.intercept), *model.printing["term_scales"], *np.abs(y)])
    tol = max(1e-5 * size, 1e-12 * terms)
    assert model.printing["tolerance"] <= tol * (1 + 1e-9)
    return tol


def _assert_honest(model: LinearModel, X: np.ndarray, y: np.ndarray, equation: str) -> None:
    pred = model.predict(X)
    tol = _tolerance(model, y)
    forms = {"equation": equation, "str": str(model)}
    for name, text in forms.items():
        err = _error(parse_sympy(_rhs(text), VARIABLES), X, pred)
        assert err <= tol, f"{name} {text!r} is off predict() by {err} > {tol}"
    err = _error(model.sympy(), X, pred)
    assert err <= tol, f"sympy() is off predict() by {err} > {tol}"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.json"
        model.save(path)
        saved = json.loads(path.read_text())
        back = load(path)
    err = _error(parse_sympy(_rhs(saved["equation"]), VARIABLES), X, pred)
    assert err <= tol, f"the JSON equation {saved['equation']!r} is off by {err} > {tol}"
    assert str(back) == str(model) and back.latex() == model.latex()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(features=st.lists(_tree(3), min_size=1, max_size=4, unique_by=str),
       data=st.data(), seed=st.integers(0, 2**31 - 1))
def test_printed_forms_of_random_models_evaluate_to_predict(features, data, seed):
    coefs = data.draw(st.lists(_coefficient(), min_size=len(features),
                               max_size=len(features)))
    intercept = data.draw(st.one_of(st.just(0.0), _coefficient()))
    model = LinearModel(intercept, coefs, features, VARIABLES)
    X = np.random.default_rng(seed).uniform(-1.5, 1.5, size=(30, 2))
    with np.errstate(all="ignore"):
        y = model.predict(X)
    assume(np.all(np.isfinite(y)) and np.max(np.abs(y)) < 1e100)
    plan = plan_printing(model, X, y)
    assert plan["verified"]
    scales = np.array(plan["term_scales"])
    assert scales[plan["omit"]].sum() <= 0.5 * _tolerance(model, y)
    _assert_honest(model, X, y, model.to_string(precision=6))


def _drone_like():
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(-0.45, 1.0, 250), rng.uniform(-1, 1, 250)])
    model = LinearModel(0.1, [0.9, 3.35e-23, 0.2],
                        ["x0", "cube(cube(tan(x0 + 2)))", "x1"], VARIABLES, target="v")
    return model, X


def test_tiny_coefficient_on_huge_feature_is_printed():
    # the case: 3.35e-23*tan(v + 2)**9 dominates predict() near the pole at -0.43
    model, X = _drone_like()
    assert "3.35e-23" in str(model)               # without a plan: nonzero terms stay
    y = model.predict(X)
    plan_printing(model, X, y)
    assert "3.35e-23*tan(x0 + 2.0)**9" in str(model)
    assert r"3.35 \cdot 10^{-23}" in model.latex()
    _assert_honest(model, X, y, model.to_string(precision=6))


def test_small_terms_are_left_out_only_below_the_tolerance():
    X = np.random.default_rng(2).uniform(-1, 1, size=(40, 2))
    model = LinearModel(2.8e-17, [1.0, 0.05, 1e-9, 3e-4], ["x0", "x1", "x1", "sin(x0)"],
                        VARIABLES)
    y = model.predict(X)
    plan_printing(model, X, y)
    assert model.printing["omit"] == [2]          # 1e-9 is far below 1e-5 of the range
    assert parse_sympy(_rhs(str(model)), VARIABLES) == parse_sympy(
        "0.05*x1 + x0 + 0.0003*sin(x0)", VARIABLES)          # no 1e-9, no 2.8e-17
    _assert_honest(model, X, y, str(model))


def test_more_digits_when_six_cannot_carry_the_model():
    # two large terms that nearly cancel: 6 significant digits are off by ~1 unit
    X = np.random.default_rng(3).uniform(0, 0.1, size=(50, 2))
    model = LinearModel(0.0, [123456.789123, -123456.7, 1.0], ["sin(x0)", "x0", "x1"],
                        VARIABLES)
    y = model.predict(X)
    plan_printing(model, X, y)
    assert model.printing["digits"] > 6
    _assert_honest(model, X, y, str(model))
    assert "123456.79" in str(model)           # 8 digits carry it, 6 do not


def test_a_hand_built_model_keeps_every_nonzero_term():
    model = LinearModel(0.0, [1.0, 1e-30], ["x0", "exp(x1)"], VARIABLES)
    assert "1.0e-30*exp(x1)" in str(model)


def test_a_bad_printing_plan_in_a_file_is_named(tmp_path):
    model, X = _drone_like()
    plan_printing(model, X)
    doc = model.to_dict()
    doc["printing"]["omit"] = [7]
    with pytest.raises(ValueError, match="printing.omit"):
        LinearModel.from_dict(doc)
    doc["printing"]["omit"], doc["printing"]["digits"] = [], 40
    with pytest.raises(ValueError, match="printing.digits"):
        LinearModel.from_dict(doc)


def test_a_noisy_sngp_fit_prints_its_predictions():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, size=(120, 2))
    y = X[:, 0] + 0.5 * np.sin(3 * X[:, 1]) * X[:, 0] + rng.normal(0, 0.05, 120)
    est = SNGPRegressor(population_size=40, n_epochs=2, epoch_length=200,
                        random_state=0).fit(X, y)
    assert est.model_.printing is not None and est.model_.printing["verified"]
    _assert_honest(est.model_, X, y, est.equation_)
    assert all(parse(f.to_string(), VARIABLES) == f for f in est.model_.features)


def test_a_deferred_plan_is_chosen_on_first_use():
    model, X = _drone_like()
    eager = plan_printing(LinearModel.from_dict(model.to_dict()), X)
    assert plan_printing(model, X, lazy=True) is None
    assert model.printing == eager and "3.35e-23" in str(model)

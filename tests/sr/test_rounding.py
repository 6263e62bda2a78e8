"""Rounding a fitted model's constants (symid.sr.core._rounding) and ``round_constants``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid import MGGPRegressor, SNGPRegressor
from symid.expr import Call, Const, Var
from symid.sr.core._final import lstsq_fit
from symid.sr.core._rounding import DIGITS, round_constants, roundings

V2 = Call("*", (Var("v"), Var("v")))
SIN = Call("sin", (Var("th"),))


def _glider(seed: int, noise: float, n: int = 300, law=(-0.05, -1.0)):
    rng = np.random.default_rng(seed)
    v, th = rng.uniform(1, 3, n), rng.uniform(-3, 3, n)
    clean = law[0] * v**2 + law[1] * np.sin(th)
    y = clean + noise * np.sqrt(np.mean(clean**2)) * rng.normal(size=n)
    return np.column_stack([v, th]), np.column_stack([v**2, np.sin(th)]), y


def _short(value: float) -> bool:
    """Whether ``value`` has at most ``DIGITS`` significant digits."""
    return value == 0.0 or float(f"{value:.{DIGITS - 1}e}") == value


def _rounded(X, F, y, features=(V2, SIN)):
    coef, b0, _ = lstsq_fit(F, y)
    return round_constants(list(features), F, y, coef, b0, 1e-10 * np.std(y), ["v", "th"], X)


@given(st.floats(-1e6, 1e6, allow_nan=False).filter(lambda v: abs(v) > 1e-6))
@settings(max_examples=200, deadline=None)
def test_roundings_are_shorter_differ_and_come_roundest_first(value):
    out = roundings(value)
    digits = [len(f"{abs(r):.{DIGITS}e}".split("e")[0].replace(".", "").rstrip("0"))
              for r in out]
    assert all(r != value for r in out)
    assert all(d <= DIGITS for d in digits)
    assert digits == sorted(digits)
    # a rounding to d digits is within half a unit of the d-th digit
    for r, d in zip(out, digits, strict=True):
        assert abs(r - value) <= 0.5 * 10 ** (math.floor(math.log10(abs(value))) - d + 1) * 1.01


def test_the_intercept_may_become_zero():
    assert roundings(0.00147, zero=True)[0] == 0.0
    assert 0.0 not in roundings(0.00147)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_noisy_fit_of_a_law_with_round_constants_reads_the_law(seed):
    X, F, y = _glider(seed, noise=0.01)
    coef0, b00, _ = lstsq_fit(F, y)
    assert not np.allclose(coef0, [-0.05, -1.0], rtol=0, atol=1e-5)   # not round as fitted
    features, coef, b0, rmse = _rounded(X, F, y)
    assert list(coef) == [-0.05, -1.0]
    assert b0 == 0.0
    assert rmse == pytest.approx(np.sqrt(np.mean((y + 0.05 * F[:, 0] + F[:, 1]) ** 2)))


def test_an_exact_fit_keeps_its_exact_constants_and_loses_its_debris():
    X, F, _ = _glider(0, noise=0.0)
    y = -0.0795775 * F[:, 0] + 2.0000000000003 * F[:, 1]
    _, coef, b0, rmse = _rounded(X, F, y)
    assert coef[0] == pytest.approx(-0.0795775, rel=1e-12)     # 1/(4 pi) stays itself
    assert coef[1] == 2.0                                      # 3e-13 of it is debris
    assert b0 == 0.0 and rmse < 1e-8


def test_a_term_the_data_do_not_support_is_dropped():
    X, F, y = _glider(9, noise=0.01)
    extra = Call("exp", (Var("th"),))
    F3 = np.column_stack([F, np.exp(X[:, 1])])
    features, coef, b0, _ = _rounded(X, F3, y, (V2, SIN, extra))
    assert features == [V2, SIN] and list(coef) == [-0.05, -1.0] and b0 == 0.0


def test_a_constant_the_data_pin_down_is_not_rounded():
    # 0.0737 +- 1e-6: a rounding to 0.07 or 0.074 is rejected
    X, F, y = _glider(3, noise=1e-6, law=(-0.0737, -1.23456))
    _, coef, _, _ = _rounded(X, F, y)
    assert coef[0] == pytest.approx(-0.0737, rel=1e-4)           # -0.0737 itself, or near
    assert coef[0] not in (-0.07, -0.074)
    assert coef[1] == pytest.approx(-1.23456, rel=1e-5)
    assert coef[1] not in (-1.0, -1.2, -1.23)


LAW = st.floats(-5, 5).filter(lambda c: abs(c) > 1e-2)


@given(st.integers(0, 10_000), st.floats(1e-4, 0.5), LAW, LAW)
@settings(max_examples=40, deadline=None)
def test_rounding_never_raises_the_information_criterion(seed, noise, a, b):
    X, F, y = _glider(seed, noise, n=100, law=(a, b))
    coef, b0, _ = lstsq_fit(F, y)
    rss0 = float(np.sum((y - b0 - F @ coef) ** 2))
    features, coef_r, b0_r, rmse = _rounded(X, F, y)
    # fixed parameters: the dropped terms and the values of at most DIGITS digits (a
    # free least-squares value is never that short)
    n_fixed = (len(coef) - len(features) + sum(_short(c) for c in coef_r) + _short(b0_r))
    n = y.shape[0]
    floor = max(n * (1e-10 * np.std(y)) ** 2, np.finfo(float).tiny)
    assert n * np.log(max(n * rmse**2, floor) / max(rss0, floor)) <= \
        n_fixed * np.log(n) + 1e-9


def test_a_constant_inside_a_feature_is_rounded_and_a_unit_scale_taken_out():
    rng = np.random.default_rng(4)
    v, th = rng.uniform(1, 3, 300), rng.uniform(-3, 3, 300)
    X = np.column_stack([v, th])
    y = -0.05 * v**2 - np.sin(th) + 0.002 * rng.normal(size=300)
    scaled = Call("sin", (Call("*", (Const(1.0013), Var("th"))),))
    F = np.column_stack([v**2, np.sin(1.0013 * th)])
    features, coef, _, _ = _rounded(X, F, y, (V2, scaled))
    assert features == [V2, SIN]
    assert list(coef) == [-0.05, -1.0]


def test_a_rounding_the_safety_test_refuses_is_not_made():
    rng = np.random.default_rng(5)
    v, th = rng.uniform(1, 3, 300), rng.uniform(-3, 3, 300)
    X = np.column_stack([v, th])
    y = -np.sin(th) + 0.002 * rng.normal(size=300)
    scaled = Call("sin", (Call("*", (Const(1.0013), Var("th"))),))
    F = np.sin(1.0013 * th)[:, None]
    coef, b0, _ = lstsq_fit(F, y)
    features, *_ = round_constants([scaled], F, y, coef, b0, 1e-10, ["v", "th"], X,
                                   safe=lambda tree: False)
    assert features == [scaled]


def test_few_rows_are_left_alone():
    X, F, y = _glider(0, noise=0.01, n=6)
    coef, b0, _ = lstsq_fit(F, y)
    _, coef_r, b0_r, _ = round_constants([V2, SIN], F, y, coef, b0, 1e-10, ["v", "th"], X)
    assert np.array_equal(coef_r, coef) and b0_r == b0


@pytest.mark.parametrize("engine", [SNGPRegressor, MGGPRegressor])
def test_round_constants_rounds_the_models_of_the_front_and_the_default_does_not(engine):
    X, _, y = _glider(6, noise=0.01, n=400)
    common = dict(functions=("+", "-", "*", "sin"), random_state=0, n_restarts=1)
    budget = ({"n_epochs": 20, "population_size": 100} if engine is SNGPRegressor
              else {"n_generations": 40, "population_size": 100})
    plain = engine(**common, **budget).fit(X, y)
    rounded = engine(**common, **budget, round_constants=True).fit(X, y)
    digits = [len(f"{abs(c):.12e}".split("e")[0].replace(".", "").rstrip("0"))
              for c in rounded.model_.coefficients]
    assert max(digits) <= DIGITS
    assert any(len(f"{abs(c):.12e}".split("e")[0].replace(".", "").rstrip("0")) > DIGITS
               for c in plain.model_.coefficients)
    # the rounded model predicts as well as the plain one, to the noise
    noise = 0.01 * np.sqrt(np.mean(y**2))
    assert np.sqrt(np.mean((rounded.predict(X) - y) ** 2)) < 1.1 * noise
    assert set(rounded.front_.columns) == set(plain.front_.columns)


def test_without_held_out_rows_the_searched_model_is_kept():
    X, _, y = _glider(7, noise=0.01, n=200)
    kw = dict(functions=("+", "-", "*", "sin"), random_state=0, n_epochs=10,
              population_size=100, validation_fraction=0.0)
    a = SNGPRegressor(**kw).fit(X, y)
    b = SNGPRegressor(**kw, round_constants=True).fit(X, y)
    assert np.array_equal(a.model_.coefficients, b.model_.coefficients)


def test_a_bad_round_constants_is_named():
    X, _, y = _glider(0, noise=0.01, n=50)
    with pytest.raises(ValueError, match="round_constants"):
        SNGPRegressor(round_constants="yes", n_epochs=1).fit(X, y)


def test_constants_after_a_unit_scale_taken_out_are_still_rounded():
    rng = np.random.default_rng(8)
    v, th = rng.uniform(1, 3, 400), rng.uniform(-3, 3, 400)
    X = np.column_stack([v, th])
    y = np.sin(th) * (v + 0.5) + 0.002 * rng.normal(size=400)
    tree = Call("*", (Call("sin", (Call("*", (Const(1.0013), Var("th"))),)),
                      Call("+", (Var("v"), Const(0.4987)))))
    F = (np.sin(1.0013 * th) * (v + 0.4987))[:, None]
    features, coef, b0, _ = _rounded(X, F, y, (tree,))
    assert features == [Call("*", (SIN, Call("+", (Var("v"), Const(0.5)))))]
    assert list(coef) == [1.0] and b0 == 0.0

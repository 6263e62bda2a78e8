"""Searches of transformed targets (symid.sr.core._transforms) and ``target_transforms``."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid import MGGPRegressor, SNGPRegressor
from symid.expr import Call, Var
from symid.sr.core._transforms import (
    TRANSFORMS,
    check_transforms,
    inner_sum,
    outer,
    sampled_safe,
    transformed_target,
)
from symid.sr.core._working_set import evaluate_blocks

X1, X2 = Var("x1"), Var("x2")
SQ1, SQ2 = Call("*", (X1, X1)), Call("*", (X2, X2))
INVERSE = {"square": np.sqrt, "inverse": lambda s: 1 / s,
           "inverse_square": lambda s: 1 / np.sqrt(s), "log": np.exp}


@given(st.lists(st.floats(0.01, 100.0), min_size=3, max_size=30), st.sampled_from(TRANSFORMS),
       st.booleans())
@settings(max_examples=100, deadline=None)
def test_a_one_signed_target_is_transformed_and_the_feature_inverts_it(values, name, negative):
    y = -np.asarray(values) if negative else np.asarray(values)
    t = transformed_target(name, y)
    if np.ptp(y) == 0:
        assert t is None
        return
    assert t is not None and np.all(np.isfinite(t))
    np.testing.assert_allclose(INVERSE[name](t), np.abs(y), rtol=1e-9)


@pytest.mark.parametrize("name", TRANSFORMS)
def test_a_target_that_changes_sign_or_nears_zero_is_not_transformed(name):
    assert transformed_target(name, np.array([1.0, -2.0, 3.0])) is None
    assert transformed_target(name, np.array([1.0, 0.0, 3.0])) is None
    assert transformed_target(name, np.array([1.0, 1e-9, 3.0])) is None


@pytest.mark.parametrize("name", TRANSFORMS)
def test_the_feature_of_a_result_is_the_inverse_of_its_sum(name):
    rng = np.random.default_rng(0)
    X = rng.uniform(1, 2, size=(50, 2))
    result = SimpleNamespace(features=(SQ1, SQ2), coefficients=np.array([0.5, 2.0]),
                             intercept=0.25)
    s = 0.25 + 0.5 * X[:, 0] ** 2 + 2.0 * X[:, 1] ** 2
    feature = outer(name, inner_sum(result))
    np.testing.assert_allclose(evaluate_blocks([feature], ["x1", "x2"], X)[:, 0],
                               INVERSE[name](s), rtol=1e-12)


def test_a_sum_that_crosses_zero_in_the_box_is_unsafe_and_one_that_keeps_its_sign_is_safe():
    rng = np.random.default_rng(1)
    X = rng.uniform(1, 2, size=(100, 2))
    # 1 - x1**2/4 > 0 on the rows (x1 < 2) but reaches 0 at x1 = 2 in a box to 2.5
    near = inner_sum(SimpleNamespace(features=(SQ1,), coefficients=np.array([-0.25]),
                                     intercept=1.0))
    box = (np.array([0.9, 0.9]), np.array([2.5, 2.1]))
    assert sampled_safe("inverse", near, ["x1", "x2"], X, None, rng)
    assert not sampled_safe("inverse", near, ["x1", "x2"], X, box, rng)
    far = inner_sum(SimpleNamespace(features=(SQ1, SQ2), coefficients=np.array([1.0, 1.0]),
                                    intercept=0.5))
    assert sampled_safe("inverse_square", far, ["x1", "x2"], X, box, rng)
    big = inner_sum(SimpleNamespace(features=(SQ1,), coefficients=np.array([400.0]),
                                    intercept=0.0))
    assert not sampled_safe("log", big, ["x1", "x2"], X, box, rng)   # exp overflows


def _lorentz(n=400, seed=0):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(1, 5, n), rng.uniform(1, 2, n), rng.uniform(3, 10, n)])
    y = X[:, 0] / np.sqrt(1 - X[:, 1] ** 2 / X[:, 2] ** 2)
    return X, y


def test_a_transformed_search_finds_a_law_the_plain_search_does_not():
    X, y = _lorentz()
    common = dict(functions=("+", "-", "*", "/", "sqrt"), random_state=0, n_epochs=15,
                  population_size=200)
    plain = SNGPRegressor(**common).fit(X, y)
    found = SNGPRegressor(**common, target_transforms=("inverse_square",)).fit(X, y)
    assert plain.rmse_ > 1e-6 * np.std(y)
    assert found.rmse_ < 1e-9 * np.std(y)
    assert found.model_.n_features == 1
    assert "sqrt" in found.equation_


def test_mggp_searches_transformed_targets_too():
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(400, 2))
    y = np.sqrt(1 + X[:, 0] ** 2 + 2 * X[:, 1] ** 2)
    common = dict(functions=("+", "-", "*", "/", "sqrt"), random_state=0, n_generations=60,
                  population_size=200)
    plain = MGGPRegressor(**common).fit(X, y)
    found = MGGPRegressor(**common, target_transforms=("square", "log")).fit(X, y)
    assert plain.rmse_ > 1e-6 * np.std(y)
    assert found.rmse_ < 1e-9 * np.std(y)


def test_a_target_that_changes_sign_gets_the_plain_fit():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(200, 2))
    y = X[:, 0] * X[:, 1] + 0.1 * np.sin(3 * X[:, 0])
    kw = dict(functions=("+", "-", "*"), random_state=0, n_epochs=5, population_size=100)
    a = SNGPRegressor(**kw).fit(X, y)
    b = SNGPRegressor(**kw, target_transforms=TRANSFORMS).fit(X, y)
    assert a.equation_ == b.equation_


def test_without_held_out_rows_no_transform_is_searched():
    X, y = _lorentz(200, seed=3)
    kw = dict(functions=("+", "-", "*", "/"), random_state=0, n_epochs=5,
              population_size=100, validation_fraction=0.0)
    a = SNGPRegressor(**kw).fit(X, y)
    b = SNGPRegressor(**kw, target_transforms=("inverse_square",)).fit(X, y)
    assert a.equation_ == b.equation_


def test_bad_transforms_and_combinations_are_named():
    X, y = _lorentz(50)
    assert check_transforms("log") is None and check_transforms(("square", "log")) is None
    assert "cube" in check_transforms(("cube",))
    assert check_transforms(3) is not None
    with pytest.raises(ValueError, match="target_transforms.*cube"):
        SNGPRegressor(target_transforms=("cube",), n_epochs=1).fit(X, y)
    with pytest.raises(ValueError, match="target_transforms cannot be combined"):
        SNGPRegressor(target_transforms=("log",), prior_features=["x0*x1"],
                      n_epochs=1).fit(X, y)

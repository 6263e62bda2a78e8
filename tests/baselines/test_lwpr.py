"""LWPRModel: locally weighted projection regression and its analytic Jacobian."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.baselines._lwpr import LWPRModel
from symid.testing import numeric_jacobian


def cross(X):
    """The classic LWPR test function: a ridge along each axis and a bump at the origin."""
    return np.maximum.reduce([np.exp(-10 * X[:, 0] ** 2), np.exp(-50 * X[:, 1] ** 2),
                              1.25 * np.exp(-5 * (X[:, 0] ** 2 + X[:, 1] ** 2))])


def data(seed=0, n=300, d=2, noise=0.01):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, d))
    Y = np.column_stack([np.sin(2 * X[:, 0]) * np.cos(X[:, -1]), X[:, 0] * X[:, -1]])
    return X, Y + noise * rng.standard_normal(Y.shape)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 100), st.integers(1, 3), st.floats(0.3, 20.0), st.booleans(),
       st.booleans())
def test_jacobian_equals_finite_differences(seed, d, init_D, update_D, normalize):
    X, Y = data(seed, n=150, d=d)
    est = LWPRModel(init_D=init_D, update_D=update_D, normalize=normalize, n_passes=2,
                    random_state=seed).fit(X * [3.0, 0.5, 1.0][:d], Y * [1.0, 10.0])
    Xq = np.random.default_rng(seed + 1).uniform(-3, 3, (7, d))
    np.testing.assert_allclose(est.jacobian(Xq), numeric_jacobian(est.predict, Xq), rtol=1e-5,
                               atol=1e-6)


def test_learns_the_cross_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (2000, 2))
    y = cross(X) + 0.05 * rng.standard_normal(len(X))
    Xt = rng.uniform(-1, 1, (2000, 2))
    est = LWPRModel(init_D=30.0, random_state=0).fit(X, y)
    assert est.score(Xt, cross(Xt)) > 0.95          # reaches about 0.98
    fixed = LWPRModel(init_D=30.0, update_D=False, random_state=0).fit(X, y)
    assert est.score(Xt, cross(Xt)) > fixed.score(Xt, cross(Xt))  # adapting D helps


def test_a_linear_map_is_learnt():
    # the incremental PLS converges towards the exact local slopes, not in one step
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (600, 3))
    A = np.array([[1.5, -2.0, 0.5], [0.0, 3.0, -1.0]])
    Y = X @ A.T + [0.3, -4.0]
    est = LWPRModel(init_D=1.0, n_passes=5, random_state=0).fit(X, Y)
    Xq = rng.uniform(-1.5, 1.5, (50, 3))
    assert est.score(Xq, Xq @ A.T + [0.3, -4.0]) > 0.9995
    error = np.abs(est.jacobian(Xq) - A)
    assert error.mean() < 0.05 and error.max() < 0.3, (error.mean(), error.max())


def test_narrower_initial_fields_make_more_fields():
    # w = exp(-(x - c)^T D (x - c) / 2): a larger init_D is a narrower field
    X, Y = data(n=400)
    counts = [LWPRModel(init_D=r, update_D=False, n_passes=1, random_state=0)
              .fit(X, Y).n_receptive_fields_ for r in (0.5, 2.0, 8.0, 32.0)]
    assert all(np.all(a < b) for a, b in zip(counts, counts[1:], strict=False)), counts


def test_fitted_attributes_are_in_input_units():
    X, Y = data(n=200)
    X = X * [10.0, 0.1]
    est = LWPRModel(init_D=2.0, update_D=False, random_state=0).fit(X, Y)
    assert est.n_receptive_fields_.shape == (2,)
    for j in range(2):
        centres, metrics = est.centers_[j], est.metrics_[j]
        assert len(centres) == len(metrics) == est.n_receptive_fields_[j]
        # every centre is a training point; D = init_D I in normalised units
        assert np.all(np.min(np.abs(centres[:, None] - X[None]).sum(axis=2), axis=1) < 1e-9)
        np.testing.assert_allclose(metrics, np.broadcast_to(np.diag(2.0 / X.std(axis=0) ** 2),
                                                            metrics.shape))
        assert np.all((est.n_projections_[j] >= 1) & (est.n_projections_[j] <= 2))
    raw = LWPRModel(init_D=[1.0, 4.0], update_D=False, normalize=False).fit(X, Y)
    np.testing.assert_allclose(raw.metrics_[0][0], np.diag([1.0, 4.0]))


def test_shapes_and_far_away_queries():
    X, Y = data()
    est = LWPRModel(init_D=5.0, random_state=0).fit(X, Y)
    assert est.predict(X).shape == (300, 2) and est.jacobian(X).shape == (300, 2, 2)
    far = np.array([[1e3, -1e3]])
    assert np.all(np.isfinite(est.predict(far))) and np.all(np.isfinite(est.jacobian(far)))
    single = LWPRModel(init_D=5.0, random_state=0).fit(X, Y[:, 0])
    assert single.predict(X).shape == (300,) and single.jacobian(X).shape == (300, 1, 2)
    assert single.n_receptive_fields_.shape == (1,)


def test_same_random_state_same_model():
    X, Y = data()
    a = LWPRModel(init_D=5.0, random_state=3).fit(X, Y)
    b = LWPRModel(init_D=5.0, random_state=3).fit(X, Y)
    c = LWPRModel(init_D=5.0, random_state=4).fit(X, Y)
    assert np.array_equal(a.predict(X), b.predict(X))
    assert np.array_equal(a.jacobian(X), b.jacobian(X))
    assert not np.array_equal(a.predict(X), c.predict(X))


def test_partial_fit_continues_learning():
    X, Y = data(n=1200, noise=0.0)
    Xt, Yt = data(seed=9, n=500, noise=0.0)
    est = LWPRModel(init_D=5.0)
    first = est.partial_fit(X[:300], Y[:300]).score(Xt, Yt)
    fields = est.n_receptive_fields_.copy()
    second = est.partial_fit(X[300:], Y[300:]).score(Xt, Yt)
    assert second >= first - 1e-3 and second > 0.9, (first, second)
    assert np.all(est.n_receptive_fields_ >= fields)
    # online: two batches are the same as their concatenation (the scaling is fixed)
    split = LWPRModel(init_D=5.0, normalize=False).partial_fit(X[:300], Y[:300])
    split.partial_fit(X[300:], Y[300:])
    whole = LWPRModel(init_D=5.0, normalize=False).partial_fit(X, Y)
    assert np.array_equal(split.predict(Xt), whole.predict(Xt))
    with pytest.raises(ValueError, match="features"):
        est.partial_fit(X[:5, :1], Y[:5])
    with pytest.raises(ValueError, match="output"):
        est.partial_fit(X[:5], Y[:5, 0])


@pytest.mark.parametrize("params, match", [
    ({"init_D": 0.0}, "init_D"), ({"init_D": -1.0}, "init_D"), ({"init_D": np.nan}, "init_D"),
    ({"init_D": [1.0, 2.0, 3.0]}, "init_D"), ({"init_D": [1.0, 0.0]}, "init_D"),
    ({"init_D": "wide"}, "init_D"),
    ({"w_gen": 0.0}, "w_gen"), ({"w_gen": 1.0}, "w_gen"), ({"w_gen": 1.5}, "w_gen"),
    ({"learning_rate": -0.1}, "learning_rate"), ({"penalty": -1e-6}, "penalty"),
    ({"n_passes": 0}, "n_passes"), ({"n_passes": 1.5}, "n_passes"),
    ({"init_lambda": 0.0}, "init_lambda"), ({"final_lambda": 1.01}, "final_lambda"),
    ({"tau_lambda": -0.5}, "tau_lambda"), ({"add_threshold": 0.0}, "add_threshold"),
    ({"update_D": "yes"}, "update_D"), ({"normalize": 1}, "normalize")])
def test_bad_parameters_are_named(params, match):
    X, Y = data(n=20)
    with pytest.raises(ValueError, match=match):
        LWPRModel(**params).fit(X, Y)
    with pytest.raises(ValueError, match=match):
        LWPRModel(**params).partial_fit(X, Y)


@parametrize_with_checks([LWPRModel(n_passes=2, random_state=0)])
def test_sklearn_contract(estimator, check):
    check(estimator)

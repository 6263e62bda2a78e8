"""GMRModel: Gaussian mixture regression and its analytic Jacobian."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.baselines import GMRModel
from symid.testing import numeric_jacobian


def data(seed=0, n=300):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    Y = np.column_stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 1], X[:, 0] * X[:, 1]])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 100), st.integers(1, 6))
def test_jacobian_equals_finite_differences(seed, k):
    X, Y = data(seed)
    est = GMRModel(n_components=k, random_state=seed).fit(X, Y)
    Xq = np.random.default_rng(seed + 1).uniform(-1.5, 1.5, (7, 2))
    np.testing.assert_allclose(est.jacobian(Xq), numeric_jacobian(est.predict, Xq), rtol=1e-4,
                               atol=1e-6)


def test_fits_a_smooth_map_and_stays_finite_far_away():
    X, Y = data()
    est = GMRModel(n_components=8, random_state=0).fit(X, Y)
    assert est.score(X, Y) > 0.9
    far = np.array([[50.0, -80.0]])
    assert np.all(np.isfinite(est.predict(far))) and np.all(np.isfinite(est.jacobian(far)))
    single = GMRModel(n_components=3, random_state=0).fit(X, Y[:, 0])
    assert single.predict(X).shape == (300,) and single.jacobian(X).shape == (300, 1, 2)


def test_bad_n_components_is_named():
    X, Y = data()
    with pytest.raises(ValueError, match="n_components"):
        GMRModel(n_components=0).fit(X, Y)


@parametrize_with_checks([GMRModel(n_components=2, random_state=0)])
def test_sklearn_contract(estimator, check):
    check(estimator)

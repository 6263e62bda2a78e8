"""SVRModel: SVR per output and its analytic Jacobian (for the EKF of the free-flight study)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.baselines import SVRModel
from symid.testing import numeric_jacobian


def data(seed=0, n=80):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    Y = np.column_stack([np.sin(2 * X[:, 0]) * X[:, 1], X[:, 2] ** 2 - X[:, 0]])
    return X, Y


@settings(max_examples=10, deadline=None)
@given(st.sampled_from(["rbf", "poly"]), st.integers(0, 100), st.floats(0.1, 3.0))
def test_jacobian_equals_finite_differences(kernel, seed, gamma):
    X, Y = data(seed)
    est = SVRModel(kernel=kernel, C=5.0, epsilon=0.01, gamma=gamma, degree=3).fit(X, Y)
    Xq = np.random.default_rng(seed + 1).uniform(-1, 1, (7, 3))
    # central differences (h = 1e-6) of a sum over support vectors whose terms exceed
    # the sum: rounding of about 1e-16 sum|a k| / h, up to ~1e-7 here
    np.testing.assert_allclose(est.jacobian(Xq), numeric_jacobian(est.predict, Xq), rtol=1e-5,
                               atol=1e-6)


def test_multi_output_shapes_and_accuracy():
    X, Y = data()
    est = SVRModel(C=20.0, epsilon=0.005).fit(X, Y)
    assert est.predict(X).shape == (80, 2) and est.jacobian(X).shape == (80, 2, 3)
    assert est.score(X, Y) > 0.95
    single = SVRModel().fit(X, Y[:, 0])
    assert single.predict(X).shape == (80,) and single.jacobian(X).shape == (80, 1, 3)


@pytest.mark.parametrize("params, match", [({"kernel": "sigmoid"}, "kernel"),
                                           ({"gamma": -1.0}, "gamma")])
def test_bad_parameters_are_named(params, match):
    X, Y = data()
    with pytest.raises(ValueError, match=match):
        SVRModel(**params).fit(X, Y)


@parametrize_with_checks([SVRModel()])
def test_sklearn_contract(estimator, check):
    check(estimator)


@pytest.mark.parametrize("kernel", ["rbf", "poly"])
def test_dense_dual_form_equals_libsvm_per_output(kernel):
    X, Y = data(3)
    est = SVRModel(kernel=kernel, C=5.0, epsilon=0.01).fit(X, Y)
    libsvm = np.column_stack([e.predict(X) for e in est.estimators_])
    np.testing.assert_allclose(est.predict(X), libsvm, rtol=1e-11, atol=1e-11)
    assert len(est.support_vectors_) <= len(X) and est.dual_coef_.shape[1] == 2

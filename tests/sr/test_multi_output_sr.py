"""MultiOutputSR: one SR model per output, exact Jacobian, per-output prior features."""

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.sr import MultiOutputSR, SNGPRegressor
from symid.testing import numeric_jacobian

FAST = {"population_size": 60, "n_epochs": 4, "epoch_length": 300, "random_state": 0}


def data(n=60, seed=0):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame(rng.uniform(-1, 1, (n, 3)), columns=["gvx", "gvy", "gvz"])
    speed = np.sqrt((X ** 2).sum(axis=1))
    Y = pd.DataFrame({"gax": -0.3 * speed * X["gvx"], "gaz": -9.81 - 0.3 * speed * X["gvz"]})
    return X, Y


def test_per_output_models_recover_a_drag_law_with_a_prior_feature():
    X, Y = data()
    prior = {"gax": ["sqrt(gvx*gvx + gvy*gvy + gvz*gvz) * gvx"],
             "gaz": ["sqrt(gvx*gvx + gvy*gvy + gvz*gvz) * gvz"]}
    est = MultiOutputSR(SNGPRegressor(**FAST), prior_features=prior).fit(X, Y)
    assert est.output_names_ == ["gax", "gaz"] and len(est.models_) == 2
    assert est.equations_[1].startswith("gaz = ")
    Xt, Yt = data(seed=1)
    assert np.max(np.abs(est.predict(Xt) - Yt.to_numpy())) < 1e-6
    J = est.jacobian(Xt.iloc[:5])

    def predict(A):
        return est.predict(pd.DataFrame(A, columns=X.columns))

    np.testing.assert_allclose(J, numeric_jacobian(predict, Xt.to_numpy()[:5]), rtol=1e-5,
                               atol=1e-7)


def test_results_do_not_depend_on_n_jobs():
    X, Y = data(40)
    one = MultiOutputSR(SNGPRegressor(**FAST), n_jobs=1).fit(X, Y).predict(X)
    two = MultiOutputSR(SNGPRegressor(**FAST), n_jobs=2).fit(X, Y).predict(X)
    np.testing.assert_array_equal(one, two)


def test_unknown_output_in_prior_features_is_named():
    X, Y = data(20)
    with pytest.raises(ValueError, match=r"unknown output\(s\) \['gay'\]"):
        MultiOutputSR(SNGPRegressor(**FAST), prior_features={"gay": ["gvy"]}).fit(X, Y)


@parametrize_with_checks([MultiOutputSR(SNGPRegressor(population_size=30, n_epochs=2,
                                                      epoch_length=100, random_state=0))])
def test_sklearn_contract(estimator, check):
    check(estimator)

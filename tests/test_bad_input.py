"""Bad data and bad parameters give clear errors; degenerate data give sensible models."""

import warnings

import numpy as np
import pandas as pd
import pytest

from symid import SNGPRegressor
from symid.expr import FUNCTIONS


def _small(**kw):
    return SNGPRegressor(**{"population_size": 30, "n_epochs": 2, "epoch_length": 100,
                            "random_state": 0, **kw})


def _data(n=20, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    return X, X[:, 0] * np.cos(X[:, 1]) + X[:, 2]


# --------------------------------------------------------------- non-finite
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_dataframe_column_is_named_with_row_count(bad):
    X, y = _data()
    df = pd.DataFrame(X, columns=["pos", "speed", "angle"])
    df.loc[[3, 7], "speed"] = bad
    with pytest.raises(ValueError, match=r"'speed' \(2 row\(s\), first row 3\)") as info:
        _small().fit(df, y)
    assert "pos" not in str(info.value) and "angle" not in str(info.value)


def test_non_finite_array_columns_are_named_x0_etc():
    X, y = _data()
    X[5, 0] = np.nan
    X[[1, 2, 9], 2] = np.inf
    with pytest.raises(ValueError, match="NaN or infinity") as info:
        _small().fit(X, y)
    msg = str(info.value)
    assert "'x0' (1 row(s), first row 5)" in msg
    assert "'x2' (3 row(s), first row 1)" in msg
    assert "'x1'" not in msg


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_target(bad):
    X, y = _data()
    y[[4, 11]] = bad
    with pytest.raises(ValueError, match=r"y contains NaN or infinity in 2 row\(s\)"):
        _small().fit(X, y)


def test_non_finite_input_to_predict():
    X, y = _data()
    df = pd.DataFrame(X, columns=["a", "b", "c"])
    est = _small().fit(df, y)
    df.loc[0, "c"] = np.nan
    with pytest.raises(ValueError, match="'c' \\(1 row"):
        est.predict(df)


# ------------------------------------------------------- degenerate data
def test_fewer_samples_than_features_warns_and_fits():
    X, y = _data(n=5)
    with pytest.warns(UserWarning, match="only 5 samples for n_features=10"):
        est = _small().fit(X, y)
    assert est.model_.n_features <= 4
    assert np.all(np.isfinite(est.predict(X)))
    assert est.score(X, y) > 0.5


def test_enough_samples_do_not_warn():
    X, y = _data(n=30)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _small(n_features=3).fit(X, y)


def test_single_sample():
    X, y = _data(n=1)
    with pytest.warns(UserWarning, match="only 1 samples"):
        est = _small().fit(X, y)
    assert est.complexity_ == 0
    np.testing.assert_array_equal(est.predict(np.zeros((3, 3))), np.full(3, y[0]))


@pytest.mark.parametrize("value", [0.0, -3.25, 1e12])
def test_constant_target_gives_constant_model(value):
    X, _ = _data()
    y = np.full(X.shape[0], value)
    est = _small().fit(X, y)
    assert est.complexity_ == 0
    assert est.model_.n_features == 0
    assert est.rmse_ == 0.0
    X_new = np.random.default_rng(1).normal(size=(7, 3))
    np.testing.assert_array_equal(est.predict(X_new), np.full(7, value))
    assert est.equation_.startswith("y = ")


# ---------------------------------------------------------- bad parameters
def test_unknown_function_lists_known_names():
    X, y = _data()
    with pytest.raises(ValueError, match="'functions'.*unknown function 'nope'") as info:
        _small(functions=("+", "nope")).fit(X, y)
    for name in FUNCTIONS:
        assert name in str(info.value)


@pytest.mark.parametrize(("param", "value"), [
    ("n_features", 0),
    ("n_features", 2.5),
    ("max_depth", -1),
    ("max_depth", 0),
    ("population_size", "a"),
    ("population_size", 0),
    ("n_epochs", 0),
    ("epoch_length", -1),
    ("n_restarts", 0),
    ("time_limit", 0.0),
    ("time_limit", -1.0),
    ("verbose", -1),
    ("constants", ["a"]),
    ("constants", [1.0, np.inf]),
    ("functions", []),
    ("functions", ""),
    ("n_features", True),
])
def test_bad_parameter_is_named(param, value):
    X, y = _data()
    with pytest.raises(ValueError, match=f"'{param}'"):
        _small(**{param: value}).fit(X, y)


def test_bad_random_state():
    X, y = _data()
    with pytest.raises(ValueError, match="random_state"):
        _small(random_state="seed").fit(X, y)


def test_non_numeric_dataframe_column_is_named():
    X, y = _data()
    df = pd.DataFrame(X, columns=["a", "b", "c"])
    df["label"] = ["left", "right"] * 10
    df["when"] = pd.date_range("2024-01-01", periods=20)
    with pytest.raises(ValueError, match="not numeric") as info:
        _small().fit(df, y)
    msg = str(info.value)
    assert "'label'" in msg and "'when'" in msg
    assert "'a'" not in msg


def test_bool_and_integer_columns_are_accepted():
    X, y = _data()
    df = pd.DataFrame({"a": X[:, 0], "flag": X[:, 1] > 0, "k": np.arange(20)})
    est = _small().fit(df, y)
    assert est.model_.variables == ("a", "flag", "k")


def test_predict_with_wrong_number_of_columns():
    X, y = _data()
    est = _small().fit(X, y)
    with pytest.raises(ValueError):
        est.predict(X[:, :2])


def test_predict_before_fit():
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        _small().predict(np.zeros((2, 3)))

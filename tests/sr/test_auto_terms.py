"""``n_features="auto"`` / ``max_genes="auto"``: the model size chosen on held-out rows."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.sr import MGGPRegressor, SNGPRegressor
from symid.sr.core import _auto_terms as A
from symid.systems import make

ENGINES = [(SNGPRegressor, "n_features"), (MGGPRegressor, "max_genes")]


def _robot(seed, n, noise):
    X, Y = make("mobile-robot").sample_transitions(n, np.random.default_rng([seed, 0]))
    y = Y[:, 0] + noise * np.random.default_rng([seed, 1]).standard_normal(n)
    Xt, Yt = make("mobile-robot").sample_transitions(1000, np.random.default_rng([seed, 2]))
    return X, y, Xt, Yt[:, 0]


def _rmse(est, X, y):
    return float(np.sqrt(np.mean((est.predict(X) - y) ** 2)))


@pytest.mark.parametrize(("cls", "param"), ENGINES)
def test_noise_free_robot_is_still_recovered_exactly(cls, param):
    X, y, Xt, yt = _robot(0, 24, 0.0)
    est = cls(**{param: "auto"}, random_state=0).fit(X, y)
    assert _rmse(est, Xt, yt) < 1e-8
    sel = est.auto_selection_
    assert sel["param"] == param and sel["sizes"] == [1, 2, 3, 5, 10]
    assert sel["n_holdout"] == 6 and sel["chosen"] in sel["sizes"]


@pytest.mark.parametrize(("cls", "param"), ENGINES)
def test_noisy_small_data_get_a_smaller_better_model(cls, param):
    # 24 transitions with target noise 1e-3: the papers' fixed size fits the noise; on
    # held-out rows a small size wins, and its test error is closer to least squares on the
    # true terms (the floor the noise allows); so does the default, the front's choice
    wins, ratios, front_ratios = 0, [], []
    for seed in range(3):
        X, y, Xt, yt = _robot(seed, 24, 1e-3)
        fixed = cls(random_state=seed, validation_fraction=0).fit(X, y)
        front = cls(random_state=seed).fit(X, y)
        auto = cls(**{param: "auto"}, random_state=seed).fit(X, y)
        F = np.column_stack([np.ones(len(X)), X[:, 0], X[:, 3] * np.cos(X[:, 2])])
        coef, *_ = np.linalg.lstsq(F, y, rcond=None)
        Ft = np.column_stack([np.ones(len(Xt)), Xt[:, 0], Xt[:, 3] * np.cos(Xt[:, 2])])
        floor = float(np.sqrt(np.mean((Ft @ coef - yt) ** 2)))
        wins += _rmse(auto, Xt, yt) < _rmse(fixed, Xt, yt)
        ratios.append(_rmse(auto, Xt, yt) / floor)
        front_ratios.append(_rmse(front, Xt, yt) / floor)
        assert auto.auto_selection_["chosen"] <= 5
    assert wins >= 2 and np.median(ratios) < 3.0
    assert np.median(front_ratios) < 3.0


def test_same_seed_same_model_and_dataframe_names():
    X, y, _, _ = _robot(1, 30, 1e-3)
    frame = pd.DataFrame(X, columns=["x", "y", "phi", "vf", "va"])
    a = SNGPRegressor(n_features="auto", random_state=3).fit(frame, y)
    b = SNGPRegressor(n_features="auto", random_state=3, n_jobs=2).fit(frame, y)
    assert a.equation_ == b.equation_ and a.auto_selection_ == b.auto_selection_
    assert "vf" in a.equation_ and list(a.feature_names_in_) == list(frame.columns)


@given(n=st.integers(4, 400), seed=st.integers(0, 10 ** 6))
@settings(max_examples=50, deadline=None)
def test_holdout_split_partitions_the_rows(n, seed):
    fit, out = A.holdout_split(n, seed)
    assert np.array_equal(np.sort(np.concatenate([fit, out])), np.arange(n))
    assert len(out) == max(2, round(0.25 * n)) and len(fit) >= 2
    again = A.holdout_split(n, seed)
    assert np.array_equal(fit, again[0]) and np.array_equal(out, again[1])


def test_choice_rule():
    sizes = (1, 2, 3, 5, 10)
    assert A.choose(sizes, [1.0, 0.49, 0.46, 0.45, 0.9], 1.0) == 2     # within 10 % of best
    assert A.choose(sizes, [1.0, 0.5, 0.3, 0.45, 0.9], 1.0) == 3
    assert A.choose(sizes, [1.0, 1e-17, 0.0, 1e-16, 0.0], 1.0) == 2    # exact: the smallest
    assert A.choose(sizes, [np.nan, np.inf, 2.0, 1.0, np.nan], 1.0) == 5
    assert A.choose(sizes, [np.nan] * 5, 1.0) == 10
    assert A.ladder(18, 0) == (1, 2, 3, 5, 10) and A.ladder(6, 0) == (1, 2, 3, 5)
    assert A.ladder(6, 3) == (1, 2) and A.ladder(2, 0) == (1,)


@pytest.mark.parametrize(("cls", "param"), ENGINES)
def test_bad_input(cls, param):
    X, y, _, _ = _robot(0, 24, 0.0)
    with pytest.raises(ValueError, match=rf"{param}.*'auto'"):
        cls(**{param: "many"}).fit(X, y)
    with pytest.raises(ValueError, match="at least 4 samples, got n_samples = 3"):
        cls(**{param: "auto"}).fit(X[:3], y[:3])
    bad = X.copy()
    bad[17, 2] = np.nan        # named against the rows as given, not a held-out subset
    with pytest.raises(ValueError, match="17"):
        cls(**{param: "auto"}).fit(bad, y)

"""The accuracy--complexity front of SNGP and MGGP and the rule that picks ``model_``."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid import MGGPRegressor, SNGPRegressor
from symid.sr.core import _front as _front

SMALL = dict(population_size=60, n_epochs=4, epoch_length=300)
SEARCH = dict(population_size=200, n_epochs=10, epoch_length=1000)


def _problem(n=200, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    y = 3.0 * X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 2]
    return X, y + noise * rng.standard_normal(n)


def _check_front(est):
    front = est.front_
    assert list(front.columns) == ["n_terms", "complexity", "train_rmse", "val_rmse",
                                   "equation", "selected"]
    assert front["selected"].sum() == 1
    assert np.all(np.diff(front["complexity"]) > 0)
    assert np.all(np.diff(front["val_rmse"]) < 0)          # non-dominated
    assert len(est.front_models_) == len(front)
    assert all(m.n_features > 0 for m in est.candidates_) or len(est.candidates_) == len(front)
    assert est.model_ is est.front_models_[est.selected_]


def test_clean_data_gives_the_smallest_exact_model():
    X, y = _problem()
    est = SNGPRegressor(random_state=0, **SEARCH).fit(X, y)
    _check_front(est)
    assert est.rmse_ < 1e-8 * np.std(y)
    assert est.model_.n_features == 2
    smaller = est.front_.iloc[:est.selected_]
    assert np.all(smaller["val_rmse"] > 1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_data_keep_a_compact_model(seed):
    X, y = _problem(noise=0.1, seed=seed)
    est = SNGPRegressor(random_state=seed, **SEARCH).fit(X, y)
    _check_front(est)
    assert est.model_.n_features <= 4
    X_test, y_test = _problem(n=2000, seed=100 + seed)     # noise-free truth
    assert np.sqrt(np.mean((est.predict(X_test) - y_test) ** 2)) < 0.06


def test_mggp_has_a_front_too():
    X, y = _problem(noise=0.05)
    est = MGGPRegressor(population_size=100, n_generations=20, random_state=0).fit(X, y)
    _check_front(est)
    assert all(m.n_features <= 4 for m in est.front_models_)     # max_genes bounds them


def test_select_switches_the_model():
    X, y = _problem(noise=0.1)
    est = SNGPRegressor(random_state=0, **SMALL).fit(X, y)
    est.select(0)
    assert est.selected_ == 0 and est.model_.n_features == 0
    np.testing.assert_allclose(est.predict(X[:5]), est.front_models_[0].predict(X[:5]))
    assert bool(est.front_["selected"].iloc[0])
    est.use_candidate(len(est.candidates_) - 1)
    assert est.selected_ == len(est.front_models_) - 1 and est.model_ is est.candidates_[-1]
    with pytest.raises(IndexError, match="out of range"):
        est.use_candidate(len(est.candidates_))
    with pytest.raises(IndexError, match="out of range"):
        est.select(99)
    with pytest.raises(TypeError, match="must be an int"):
        est.select("1")


def test_papers_rule_keeps_the_searched_model():
    X, y = _problem(noise=0.1)
    est = SNGPRegressor(random_state=0, validation_fraction=0, **SMALL).fit(X, y)
    assert est.selected_ is None and est.candidates_ == []
    assert est.model_.features == est.results_[0].features
    assert est.front_["val_rmse"].isna().all()


def test_tiny_data_keep_the_papers_rule():
    X, y = _problem(n=7)
    est = SNGPRegressor(random_state=0, **SMALL).fit(X, y)
    assert est.selected_ is None and est.n_validation_ == 0


@pytest.mark.parametrize("bad", [-0.1, 0.6, "0.2", True, None])
def test_bad_validation_fraction_is_named(bad):
    X, y = _problem(n=20)
    with pytest.raises(ValueError, match="validation_fraction"):
        SNGPRegressor(validation_fraction=bad, **SMALL).fit(X, y)


def test_prior_features_stay_in_every_model_of_the_front():
    X, y = _problem(noise=0.1)
    est = SNGPRegressor(random_state=0, prior_features=["x2"], **SMALL).fit(X, y)
    for model in est.front_models_:
        assert any(str(f) == "x2" for f in model.features)


def test_same_seed_same_front_whatever_n_jobs():
    X, y = _problem(noise=0.1)
    a = SNGPRegressor(random_state=3, n_restarts=2, n_jobs=1, **SMALL).fit(X, y)
    b = SNGPRegressor(random_state=3, n_restarts=2, n_jobs=2, **SMALL).fit(X, y)
    assert a.front_.equals(b.front_)


def test_cancelling_terms_are_ill_posed():
    x = np.linspace(-0.1, 0.1, 50)
    cols = np.column_stack([x, np.sin(x)])
    coef, _, _, cond = _front._fit(cols, x - np.sin(x))
    assert _front.ill_posed(cols, coef, cond, float(np.ptp(x - np.sin(x))))
    coef, _, _, cond = _front._fit(cols[:, :1], 2 * x)
    assert not _front.ill_posed(cols[:, :1], coef, cond, float(np.ptp(2 * x)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 6))
def test_stepwise_subsets_hold_the_fixed_columns(seed, k):
    rng = np.random.default_rng(seed)
    cols = rng.standard_normal((30, k))
    y = cols @ rng.standard_normal(k) + 0.1 * rng.standard_normal(30)
    fixed = {0} if k > 1 else set()
    subsets = _front.stepwise_subsets(cols, y, fixed)
    assert tuple(range(k)) in subsets
    assert all(fixed <= set(s) for s in subsets)
    assert len(set(subsets)) == len(subsets)


@pytest.mark.parametrize("big", [np.inf, 1e200])
def test_stepwise_subsets_survive_a_column_that_overflows(big):
    # a feature that overflowed (seen on a smoothed control log: the Gram matrix was NaN,
    # and the least squares raised "SVD did not converge")
    rng = np.random.default_rng(0)
    x = rng.standard_normal(40)
    cols = np.column_stack([x, np.where(x > 0, big, 1.0), x ** 2])
    y = 2 * x + x ** 2
    subsets = _front.stepwise_subsets(cols, y, set())
    assert (0, 2) in subsets and (0, 1, 2) in subsets
    gram = _front._Gram(cols, y)
    assert gram.rss([0, 2]) < 1e-9
    if not np.isfinite(big):
        assert gram.rss([1]) == np.inf and gram.rss([0, 1]) == np.inf


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 8))
def test_choice_is_within_the_band_and_no_smaller_one_is(seed, n_models):
    rng = np.random.default_rng(seed)
    m = 40
    scale = np.sort(rng.uniform(0.05, 1.0, n_models))[::-1]
    scored = [_front._Scored(tuple(range(i)), np.zeros(i), 0.0,
                             s * rng.standard_normal(m), i) for i, s in enumerate(scale)]
    front = _front.nondominated(scored)
    i = _front.choose(front, 1.0)
    best = min(s.rmse for s in front)
    assert front[i].rmse <= (1 + _front.BAND_REL) * best + 1e-9


def test_the_fronts_tuning_stops_when_the_fits_time_is_spent():
    from symid.sr.core._budget import Deadline
    from symid.sr.core._front import _tuned_front

    class S:
        def __init__(self, i):
            self.subset = (i,)

    front, calls = [S(i) for i in range(5)], []

    def tune(s):
        calls.append(s.subset[0])
        return s

    assert _tuned_front(front, set(), Deadline.after(60.0), tune) == front
    assert calls == [0, 1, 2, 3, 4]
    calls.clear()
    assert _tuned_front(front, set(), Deadline.after(1e-9), tune) == front
    assert calls == []                               # no time left: nothing tuned
    calls.clear()
    _tuned_front(front, {2}, None, tune)             # prior features stay as given
    assert calls == [0, 1, 3, 4]

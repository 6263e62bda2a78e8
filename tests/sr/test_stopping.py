"""The stall rule of the searches (symid.sr.core._stopping) and the engines that use it."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid import MGGPRegressor, SNGPRegressor
from symid.sr.core._stopping import FrontStall, check_patience


def test_a_better_fit_or_a_smaller_model_is_a_gain_a_larger_overfit_is_not():
    rule = FrontStall(patience=5, n_rows=400)
    assert rule.observe(0, 10, 1.0)
    assert rule.observe(1, 10, 0.9)                # 10 % better, same size
    assert rule.observe(2, 8, 0.9)                 # as good, smaller
    assert not rule.observe(3, 40, 0.88)           # 2 % better with 32 more nodes
    assert not rule.observe(4, 8, 0.9)             # the same model again
    assert not rule.observe(5, 4, float("nan"))
    assert rule.last_gain == 2


def test_on_many_rows_a_small_real_improvement_is_a_gain():
    # n log(r^2) moves by 2 n dr/r: 1 % of RMSE on 7500 rows is worth about 17 nodes
    rule = FrontStall(patience=5, n_rows=7500)
    rule.observe(0, 20, 1e-2)
    assert rule.observe(1, 25, 0.99e-2)
    assert not rule.observe(2, 60, 0.99e-2 * 0.995)


def test_an_exact_fit_is_the_last_gain():
    rule = FrontStall(patience=3, n_rows=50)
    rule.observe(0, 5, 1.0)
    assert rule.observe(1, 30, 0.0)
    assert rule.best == -math.inf
    assert not rule.observe(2, 3, 1e-300)


def test_the_search_stalls_after_patience_or_half_its_steps_without_a_gain():
    rule = FrontStall(patience=10, n_rows=100)
    rule.observe(0, 5, 1.0)
    assert not rule.stalled(9) and rule.stalled(10)
    rule.observe(30, 5, 0.5)                       # a gain at step 30: 30 more steps
    assert not rule.stalled(59) and rule.stalled(60)


def test_no_patience_never_stalls():
    rule = FrontStall(patience=None, n_rows=100)
    rule.observe(0, 5, 1.0)
    assert not rule.stalled(10 ** 6)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 60), st.floats(1e-12, 1e3)), min_size=1,
                max_size=40), st.integers(1, 20))
def test_gains_lower_the_criterion_and_the_stall_follows_the_last_gain(models, patience):
    rule = FrontStall(patience=patience, n_rows=200)
    best = math.inf
    for step, (size, rmse) in enumerate(models):
        gained = rule.observe(step, size, rmse)
        value = rule.criterion(size, rmse)
        assert gained == (value <= best - 0.5 * math.log(200))
        if gained:
            best = value
        assert rule.best == best
    g = rule.last_gain
    wait = max(patience, g)
    assert not rule.stalled(g + wait - 1) and rule.stalled(g + wait)


@pytest.mark.parametrize("value", [0, -1, 2.5, "10", True])
def test_patience_must_be_none_or_a_positive_int(value):
    assert check_patience(value) is not None
    with pytest.raises(ValueError, match="patience"):
        SNGPRegressor(patience=value).fit(np.zeros((10, 1)), np.arange(10.0))


def _noisy(seed: int, n: int = 200):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 2))
    y = X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 1] + 0.1 * rng.standard_normal(n)
    return X, y


def test_sngp_on_noisy_data_stops_when_its_front_stalls():
    X, y = _noisy(0)
    est = SNGPRegressor(population_size=60, epoch_length=200, n_epochs=400,
                        validation_fraction=0, tune_constants=False, random_state=0).fit(X, y)
    result = est.results_[0]
    assert result.stopped_by == "stalled"
    assert 10 <= len(result.history) < 400
    # noise of 0.1: the model reached it
    assert 0.08 < est.rmse_ < 0.13


def test_sngp_without_patience_runs_every_epoch():
    X, y = _noisy(1)
    est = SNGPRegressor(population_size=40, epoch_length=100, n_epochs=25, patience=None,
                        validation_fraction=0, tune_constants=False, random_state=0).fit(X, y)
    assert est.results_[0].stopped_by == "epochs"
    assert len(est.history_) == 25


def test_sngp_stops_at_an_exact_fit_before_its_patience():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(60, 2))
    y = 2.0 * X[:, 0] * X[:, 1] + X[:, 0]
    est = SNGPRegressor(population_size=60, epoch_length=300, validation_fraction=0,
                        random_state=0).fit(X, y)
    assert est.results_[0].stopped_by == "exact_fit"
    assert len(est.history_) < 20


def test_n_epochs_stays_an_upper_bound():
    X, y = _noisy(3)
    est = SNGPRegressor(population_size=40, epoch_length=100, n_epochs=4, patience=1,
                        validation_fraction=0, tune_constants=False, random_state=0).fit(X, y)
    assert len(est.history_) <= 4


def test_mggp_on_noisy_data_stops_when_its_front_stalls():
    X, y = _noisy(4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = MGGPRegressor(population_size=60, n_generations=2000, validation_fraction=0,
                            tune_constants=False, random_state=0).fit(X, y)
    result = est.results_[0]
    assert result.stopped_by == "stalled"
    assert 50 <= len(result.history) < 2000
    assert est.rmse_ < 0.2


def test_same_seed_same_stop():
    X, y = _noisy(5)
    kw = dict(population_size=50, epoch_length=150, validation_fraction=0,
              tune_constants=False, random_state=3)
    a, b = SNGPRegressor(**kw).fit(X, y), SNGPRegressor(**kw).fit(X, y)
    assert len(a.history_) == len(b.history_)
    assert a.equation_ == b.equation_

"""Time and memory limits of a fit: the budget machinery, the working subsample and the
memory check (no wall-clock assertions: the clock is faked where timing matters)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.expr import compile_trees
from symid.sr import BOSNGPRegressor, MGGPRegressor, SNGPRegressor
from symid.sr.core import _budget, _memory, _working_set
from symid.sr.core._budget import Cadence, Deadline

SMALL = {
    SNGPRegressor: {"population_size": 40, "n_epochs": 3, "epoch_length": 100},
    MGGPRegressor: {"population_size": 30, "n_generations": 5},
    BOSNGPRegressor: {"n_models": 4, "population_size": 20, "n_iterations": 5,
                      "n_generations": 2, "n_mixing_generations": 2},
}
ENGINES = list(SMALL)


def _data(n=80, seed=0, noise=0.0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    y = X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 2]
    return X, y + noise * rng.normal(size=n)


def _result(est):
    return getattr(est, "result_", None) or est.results_[0]


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    fake = FakeClock()
    monkeypatch.setattr(_budget.time, "perf_counter", fake)
    return fake


# ------------------------------------------------------------------ budget machinery
def test_deadline_shares_and_waves(clock):
    d = Deadline.after(12.0)
    assert d.remaining() == 12.0 and not d.expired()
    half = d.share(2)
    assert half.at == 106.0 and half.budget == 6.0
    waves = d.waves(5, 2)                      # 3 waves of 4 s
    assert [w.at for w in waves] == [104.0, 104.0, 108.0, 108.0, 112.0]
    clock.now = 112.5
    assert d.expired() and d.remaining() == 0.0
    unlimited = Deadline.after(None)
    assert not unlimited.limited and not unlimited.expired()
    assert [w.at for w in unlimited.waves(2)] == [None, None]


def test_cadence_adapts_to_the_unit_cost(clock):
    cadence = Cadence(Deadline.after(10.0))     # slice 0.25 s (5 % of 10 s, capped)
    assert cadence.next(1000) == 1              # first it measures one unit
    cadence.record(1, 0.001)
    assert cadence.next(1000) == 250            # 0.25 s of 1 ms units
    assert cadence.next(40) == 40               # never more than is left to do
    cadence.record(10, 0.1)                     # units got slower: 10 ms each
    assert cadence.next(1000) == 25
    clock.now += 9.995                          # 5 ms left, a unit costs 10 ms
    assert cadence.next(1000) == 0
    assert cadence.n_checks == 5


def test_cadence_keeps_the_reserve(clock):
    cadence = Cadence(Deadline.after(1.0), reserve=0.4)
    cadence.record(1, 0.01)
    assert cadence.next(100) == 5               # slice 0.05 s
    clock.now += 0.58
    assert cadence.next(100) == 2               # 20 ms left before the reserve
    clock.now += 0.03
    assert cadence.next(100) == 0


def test_cadence_run_stops_when_time_is_up(clock):
    cadence = Cadence(Deadline.after(1.0))
    done = []

    def step(k):                                # each unit costs 0.1 s of fake time
        done.append(k)
        clock.now += 0.1 * k

    assert cadence.run(100, step) < 100
    assert clock.now - 100.0 <= 1.0 + 0.1       # never more than one unit past the end
    assert done[0] == 1


# ------------------------------------------------------------------ the engines
@pytest.mark.parametrize("cls", ENGINES)
def test_a_tiny_time_limit_still_fits_a_valid_model(cls):
    X, y = _data()
    est = cls(**SMALL[cls], time_limit=1e-6, random_state=0).fit(X, y)
    assert _result(est).stopped_by == "time_limit"
    assert np.all(np.isfinite(est.predict(X)))
    assert np.isfinite(est.rmse_)


def test_a_generous_time_limit_gives_bosngp_the_model_of_none():
    """Checking the clock in chunks leaves the search's random stream untouched."""
    X, y = _data(noise=0.05)
    free = BOSNGPRegressor(**SMALL[BOSNGPRegressor], random_state=3).fit(X, y)
    timed = BOSNGPRegressor(**SMALL[BOSNGPRegressor], time_limit=1e6,
                            random_state=3).fit(X, y)
    assert timed.equation_ == free.equation_
    assert timed.rmse_ == free.rmse_
    assert _result(timed).n_clock_checks > 0 and _result(free).n_clock_checks == 0


@pytest.mark.parametrize("cls", [SNGPRegressor, MGGPRegressor])
def test_a_generous_time_limit_runs_the_restarts_of_none_then_more(cls):
    """Checking the clock in chunks leaves the search's random stream untouched: the
    restarts of a fit without a limit are run as they are; the time they leave goes to
    further restarts (symid.sr.core._stopping), which can only add candidates."""
    X, y = _data(noise=0.05)
    free = cls(**SMALL[cls], random_state=3).fit(X, y)
    timed = cls(**SMALL[cls], time_limit=1e6, random_state=3).fit(X, y)
    n = len(free.results_)
    assert [r.features for r in timed.results_[:n]] == [r.features for r in free.results_]
    assert [r.rmse for r in timed.results_[:n]] == [r.rmse for r in free.results_]
    assert len(timed.results_) > n
    assert min(r.rmse for r in timed.results_) <= min(r.rmse for r in free.results_)
    assert _result(timed).n_clock_checks > 0 and _result(free).n_clock_checks == 0


def test_restarts_and_auto_sizes_share_one_budget():
    X, y = _data(noise=0.05)
    est = SNGPRegressor(**SMALL[SNGPRegressor], n_restarts=3, time_limit=1e-6,
                        random_state=0).fit(X, y)
    assert all(r.stopped_by == "time_limit" for r in est.results_)
    auto = SNGPRegressor(**SMALL[SNGPRegressor], n_features="auto", time_limit=1e-6,
                         random_state=0).fit(X, y)
    assert auto.auto_selection_["chosen"] in auto.auto_selection_["sizes"]
    assert np.all(np.isfinite(auto.predict(X)))


# ------------------------------------------------------------------ working subsample
def test_working_rows_below_the_threshold_draw_nothing():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert _working_set.working_rows(100, 100, rng) is None
    assert _working_set.working_rows(100, None, rng) is None
    assert rng.bit_generator.state == state
    rows = _working_set.working_rows(1000, 50, rng)
    assert rows.shape == (50,) and np.all(np.diff(rows) > 0) and rows.max() < 1000


@pytest.mark.parametrize("cls", [SNGPRegressor, MGGPRegressor])
def test_a_working_subsample_recovers_a_clean_target(cls):
    X, y = _data(n=600)
    params = dict(SMALL[cls], random_state=0, max_search_samples=150)
    params.update({"n_epochs": 10, "epoch_length": 500} if cls is SNGPRegressor
                  else {"population_size": 200, "n_generations": 30})
    est = cls(**params).fit(X, y)
    assert _result(est).n_search_rows == 150
    assert est.score(X, y) > 0.999
    again = cls(**params).fit(X, y)
    assert again.equation_ == est.equation_ and again.rmse_ == est.rmse_


def test_bosngp_searches_a_working_subsample():
    X, y = _data(n=300)
    est = BOSNGPRegressor(**SMALL[BOSNGPRegressor], max_search_samples=60,
                          random_state=0).fit(X, y)
    assert est.result_.n_search_rows == 60
    assert np.all(np.isfinite(est.predict(X)))


@pytest.mark.parametrize("cls", ENGINES)
def test_max_search_samples_is_checked(cls):
    with pytest.raises(ValueError, match="max_search_samples"):
        cls(max_search_samples=1).fit(*_data())


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 4))
def test_refine_reaches_the_least_squares_fit(seed, n_cols):
    rng = np.random.default_rng(seed)
    columns = rng.normal(size=(200, n_cols)) * rng.uniform(0.1, 10, n_cols)
    y = columns @ rng.normal(size=n_cols) + 0.3 + 0.1 * rng.normal(size=200)
    design = np.column_stack([np.ones(200), columns])
    best = np.linalg.lstsq(design, y, rcond=None)[0]
    start = best[1:] + 0.01 * rng.normal(size=n_cols)
    coef, b0, rmse = _working_set.refine(columns, y, start, best[0] + 0.01)
    np.testing.assert_allclose(np.r_[b0, coef], best, rtol=1e-7, atol=1e-9)
    assert rmse == pytest.approx(np.sqrt(np.mean((y - design @ best) ** 2)), rel=1e-9)


def test_evaluate_blocks_equals_one_evaluation(monkeypatch):
    X, _ = _data(n=37)
    trees = list(SNGPRegressor(**SMALL[SNGPRegressor], random_state=0).fit(
        *_data(noise=0.1)).model_.features)
    assert trees
    whole = compile_trees(trees, ["x0", "x1", "x2"]).evaluate(X).T
    monkeypatch.setattr(_working_set, "BLOCK_ROWS", 8)
    np.testing.assert_array_equal(_working_set.evaluate_blocks(trees, ["x0", "x1", "x2"], X),
                                  whole)


# ------------------------------------------------------------------ memory check
@pytest.mark.parametrize("cls", ENGINES)
def test_a_fit_that_would_not_fit_in_memory_says_so(cls, monkeypatch):
    monkeypatch.setattr(_memory, "available_bytes", lambda: 10_000)
    with pytest.raises(MemoryError, match="max_search_samples") as info:
        cls(**SMALL[cls], random_state=0).fit(*_data())
    assert "GiB" in str(info.value) and cls.__name__ in str(info.value)
    assert isinstance(info.value, ValueError)


def test_the_memory_estimate_grows_with_the_rows():
    config = SNGPRegressor()._config(10_000, 0)
    small, _ = SNGPRegressor._search_bytes(config, 1000, 4)
    large, _ = SNGPRegressor._search_bytes(config, 20_000, 4)
    assert large == pytest.approx(20 * small)
    assert 0.05 * 2**30 < large < 0.2 * 2**30      # the documented ~0.1 GiB


def test_available_bytes_is_positive():
    assert _memory.available_bytes() > 0


@pytest.mark.parametrize("cls", [SNGPRegressor, MGGPRegressor])
def test_the_winner_of_a_subsample_search_is_refitted_on_all_rows(cls):
    X, y = _data(n=400, noise=0.1)
    est = cls(**SMALL[cls], n_restarts=2, max_search_samples=100, random_state=1).fit(X, y)
    assert all(r.n_search_rows == 100 for r in est.results_)
    all_rows = float(np.sqrt(np.mean((est.predict(X) - y) ** 2)))
    assert est.rmse_ == pytest.approx(all_rows, rel=1e-9)

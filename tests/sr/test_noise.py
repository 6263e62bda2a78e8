"""The noise floor (symid.sr.core._noise) and the restarts of a time-limited fit it drives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid import SNGPRegressor
from symid.sr.core._noise import noise_floor


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 3), st.sampled_from([0.01, 0.05, 0.2]), st.integers(0, 10**6))
def test_the_floor_finds_the_noise_on_smooth_functions(n_inputs, sigma, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(3000, n_inputs))
    f = np.sin(2 * X[:, 0]) + 0.5 * X[:, -1] ** 2
    estimate = noise_floor(X, f + sigma * rng.standard_normal(3000))
    # above the noise by at most what the function's own variation between neighbours
    # leaks in (more with more inputs: 0.017 for 0.01 in 3 inputs); in 3 inputs the
    # extrapolation to zero distance can also fall below the noise, even to 0
    assert estimate < 1.4 * sigma + 0.01 * n_inputs
    if n_inputs < 3:
        assert estimate > 0.7 * sigma


def test_clean_data_have_almost_no_floor_and_few_rows_none():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, size=(2000, 2))
    y = X[:, 0] * np.exp(X[:, 1])
    assert noise_floor(X, y) < 1e-3 * np.std(y)
    assert noise_floor(X[:10], y[:10]) is None
    assert noise_floor(np.ones((100, 2)), y[:100]) == pytest.approx(np.std(y[:100]))


def test_a_time_limited_fit_restarts_while_its_error_is_above_the_floor():
    # a search far too small for this function stalls again and again; on clean data the
    # floor says there is more to find, so the restarts go on until the time is spent
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(400, 3))
    y = np.exp(X[:, 0] * X[:, 1]) / (1.5 + np.cos(3 * X[:, 2]))
    kw = dict(population_size=8, max_depth=3, n_features=2, epoch_length=20, patience=2,
              validation_fraction=0, tune_constants=False, random_state=0)
    SNGPRegressor(**kw).fit(X[:60], y[:60])   # compile first: the limit is for the search
    clean = SNGPRegressor(time_limit=3.0, **kw).fit(X, y)
    assert len(clean.results_) > 6
    noisy_y = y + 0.2 * rng.standard_normal(400)
    noisy = SNGPRegressor(time_limit=3.0, **{**kw, "population_size": 100,
                                             "n_features": 10}).fit(X, noisy_y)
    # at the floor, the stall rule ends the restarts: two without a gain
    assert len(noisy.results_) < len(clean.results_)

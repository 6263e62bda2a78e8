"""Final model selection (Algorithm 2): low RMSE_sim among the physically plausible half."""

import json

import numpy as np
import pytest

from symid.baselines import GrayBoxRegressor
from symid.dynamics import StateSpaceModel, select_model
from symid.dynamics._selection import check_validation
from symid.prior import turtlebot_prior
from symid.systems import make


def _fit(features, data):
    est = GrayBoxRegressor(features, fit_intercept=True)
    return StateSpaceModel(est, states=["x"]).fit(data)


def test_selection_prefers_the_plausible_model_with_the_best_simulation():
    robot = make("mobile-robot")
    train = robot.collect("turtlebot", seed=0, n_sequences=1)
    val = robot.collect("turtlebot", seed=1, n_sequences=1)
    candidates = [
        _fit(["x", "vf*cos(phi)"], train),                        # the physics
        _fit(["x", "vf*cos(phi)", "y", "phi", "va", "vf"], train),  # fits more, drifts
        _fit(["x"], train),                                         # ignores the input
        _fit(["x", "vf", "cos(phi)"], train),                       # drifts at rest
    ]
    sel = select_model(candidates, val, "x", turtlebot_prior("x"))
    assert sel.index == 0
    assert sel.c_c[sel.index] <= sel.median_c_c
    # non-dominated: no other candidate is better in both
    better = (sel.rmse_sim < sel.rmse_sim[0]) & (sel.c_c < sel.c_c[0])
    assert not better.any()


def test_selection_input_errors():
    robot = make("mobile-robot")
    data = robot.collect("uniform", seed=0, n_samples=20)
    model = _fit(["x", "vf*cos(phi)"], data)
    with pytest.raises(ValueError, match="too short for RMSE_sim"):
        select_model([model], data, "x", turtlebot_prior("x"))
    with pytest.raises(ValueError, match="at least one candidate"):
        select_model([], robot.collect("random", seed=0), "x", turtlebot_prior("x"))
    assert np.isfinite(select_model([model], robot.collect("random", seed=0), "x",
                                    turtlebot_prior("x")).rmse_sim).all()


def test_selection_without_prior_is_by_rmse_sim_and_round_trips_as_json():
    robot = make("mobile-robot")
    train = robot.collect("turtlebot", seed=0, n_sequences=1)
    val = robot.collect("turtlebot", seed=1, n_sequences=1)
    candidates = [_fit(["x"], train), _fit(["x", "vf*cos(phi)"], train)]
    sel = select_model(candidates, val, "x")
    assert sel.index == 1 and np.all(sel.c_c == 0.0) and sel.median_c_c == 0.0
    back = type(sel).from_dict(json.loads(json.dumps(sel.to_dict())))
    assert back.index == sel.index
    np.testing.assert_array_equal(back.rmse_sim, sel.rmse_sim)
    inf = type(sel).from_dict({**sel.to_dict(), "rmse_sim": ["inf", 1.0]})
    assert inf.rmse_sim[0] == np.inf


def test_validation_lacking_a_column_is_refused():
    robot = make("mobile-robot")
    val = robot.collect("turtlebot", seed=1, n_sequences=1)
    with pytest.raises(ValueError, match=r"lack the column\(s\) \['z'\]"):
        check_validation(val, ["x", "z"])


def _judged(monkeypatch, rmse, cc):
    """select_model over dummy candidates whose validation RMSE_sim and C_c are given."""
    from symid.dynamics import _selection

    table = dict(enumerate(zip(rmse, cc, strict=True)))
    monkeypatch.setattr(_selection, "_rmse_sim", lambda m, data, v: table[m][0])
    monkeypatch.setattr(_selection, "_violation", lambda m, v, prior, data, seed: table[m][1])
    val = make("mobile-robot").collect("turtlebot", seed=1, n_sequences=1)
    span = float(np.ptp(val.frame["x"]))
    return select_model(list(table), val, "x", turtlebot_prior("x")), span


def test_candidates_that_simulate_worse_than_a_constant_take_no_part(monkeypatch):
    # most of the pool "diverges" inside the float range with a near-zero C_c (magman):
    # the literal median would pick the second; the one that simulates is chosen
    sel, span = _judged(monkeypatch, [0.01, 1e3, 2e3, np.inf, 3e3],
                        [4e-11, 3e-12, 1e-13, 1e-12, 2e-12])
    assert sel.index == 0
    assert sel.rmse_bound == pytest.approx(span)
    assert sel.usable.tolist() == [True, False, False, False, False]
    assert sel.median_c_c == 4e-11


def test_with_no_candidate_within_the_range_every_candidate_takes_part(monkeypatch):
    sel, _ = _judged(monkeypatch, [1e3, 2e3, np.inf], [5e-12, 1e-13, 1e-12])
    assert sel.usable.all()
    assert sel.index == 1 and sel.median_c_c == 1e-12      # Algorithm 2 as printed
    back = type(sel).from_dict(json.loads(json.dumps(sel.to_dict())))
    assert back.rmse_bound == sel.rmse_bound

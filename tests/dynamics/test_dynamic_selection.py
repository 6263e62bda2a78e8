"""Dynamic models chosen and refined on simulation: candidates, held-out tail, refinement."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, RegressorMixin

from symid.baselines import GrayBoxRegressor
from symid.data import Dataset
from symid.dynamics import NARXModel, StateSpaceModel
from symid.dynamics._holdout import split_tail
from symid.dynamics._simulation import sim_score
from symid.expr import LinearModel


class FrontRegressor(RegressorMixin, BaseEstimator):
    """Test double of a regressor with a front: least squares on each feature set, plus
    optional fixed models (features and constants given, not fitted)."""

    def __init__(self, feature_sets=(), fixed=()):
        self.feature_sets = feature_sets
        self.fixed = fixed

    def fit(self, X, y):
        names = list(X.columns)
        self.n_rows_ = len(X)
        self.candidates_ = [SimpleNamespace(model=LinearModel(b0, coef, feats, names))
                            for feats, b0, coef in self.fixed]
        for feats in self.feature_sets:
            m = GrayBoxRegressor(list(feats)).fit(X, y).model_
            self.candidates_.append(SimpleNamespace(model=m))
        return self.use_candidate(0)

    def use_candidate(self, i):
        self.model_ = self.candidates_[i].model
        return self

    def predict(self, X):
        return self.model_.predict(np.asarray(X, dtype=float))


def _first_order(n=300, seed=0, noise=0.0, n_sequences=1):
    """``y+ = 0.9 y + 0.2 sqrt(u)`` under piecewise-constant inputs, noisy measurements."""
    rng = np.random.default_rng(seed)
    frames = []
    for s in range(n_sequences):
        u = np.repeat(rng.uniform(0.1, 1.0, n // 10 + 1), 10)[:n]
        y = np.zeros(n)
        for k in range(n - 1):
            y[k + 1] = 0.9 * y[k] + 0.2 * np.sqrt(u[k])
        frames.append(pd.DataFrame({"y": y + noise * rng.normal(size=n), "u": u,
                                    "seq": s}))
    return Dataset(pd.concat(frames, ignore_index=True), outputs=["y"], inputs=["u"], Ts=1.0,
                   sequence="seq")


# ----------------------------------------------------------------- candidates
def test_narx_selection_rejects_a_diverging_candidate():
    data = _first_order()
    diverging = (("y", "sqrt(u)"), 0.0, [1.3, 0.2])      # unstable pole: blows up
    reg = FrontRegressor(feature_sets=(("y", "sqrt(u)"), ("y",)), fixed=(diverging,))
    model = NARXModel(ny=1, nu=1, regressor=reg, refine=None).fit(data)
    sel = model.selection_["y"]
    assert model.validation_source_ == "tail"
    assert not np.isfinite(sel.rmse_sim[0]) or sel.rmse_sim[0] > sel.rmse_bound
    assert not sel.usable[0]
    assert sel.index == 1                                   # the true structure
    assert np.isfinite(model.rmse_sim(data, "y"))


def test_state_space_selection_rejects_a_diverging_candidate_and_chooses_jointly():
    rng = np.random.default_rng(1)
    n = 200
    u = np.repeat(rng.uniform(-1, 1, n // 10), 10)
    x = np.zeros((n, 2))
    for k in range(n - 1):
        x[k + 1] = [0.9 * x[k, 0] + 0.1 * x[k, 1], 0.8 * x[k, 1] + 0.2 * u[k]]
    data = Dataset(pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "u": u}), states=["a", "b"],
                   inputs=["u"], Ts=1.0)
    diverging = (("a", "b"), 0.0, [1.5, 0.1])
    reg = FrontRegressor(feature_sets=(("a", "b"), ("b", "u"), ("a", "b", "u")),
                         fixed=(diverging,))
    joint = StateSpaceModel(reg, refine=None, selection_tolerance=0.0).fit(data)
    apart = StateSpaceModel(reg, refine=None, joint_selection=False,
                            selection_tolerance=0.0).fit(data)
    for model in (joint, apart):
        assert not model.selection_["a"].usable[0]
        assert model.selection_["a"].index != 0
    # the joint choice is never worse on the joint free run of the held-out tail
    _, tail = split_tail(data, 0.2)
    assert sim_score(joint, tail)[0] <= sim_score(apart, tail)[0] + 1e-12
    assert np.all(np.isfinite(joint.simulate_dataset(data)[0]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_selection_takes_the_smallest_candidate_within_the_tolerance(seed):
    data = _first_order(noise=0.01, seed=seed)
    sets = (("y", "sqrt(u)", "u", "y*u", "u*u"), ("y", "sqrt(u)"), ("y", "sqrt(u)", "u"))
    for tol in (0.0, 0.05, 0.5):
        model = NARXModel(ny=1, nu=1, regressor=FrontRegressor(feature_sets=sets),
                          refine=None, selection_tolerance=tol).fit(data)
        sel = model.selection_["y"]
        terms = np.array([len(f) for f in sets])
        best = sel.rmse_sim.min()
        within = sel.rmse_sim <= best * (1 + tol)
        assert sel.tolerance == tol and within[sel.index]
        assert terms[sel.index] == terms[within].min()
        if tol == 0.0:
            assert sel.rmse_sim[sel.index] == best            # Algorithm 2 as published
        assert model.predictors_["y"].model.n_features == terms[sel.index]
    # the true two-term structure simulates within 50 % of any larger model here
    assert sel.index == 1


def test_candidate_views_leave_the_fitted_model_as_it_is():
    from symid.dynamics._selection import candidate_views

    data = _first_order(noise=0.01)
    reg = FrontRegressor(feature_sets=(("y", "sqrt(u)"), ("y",), ("y", "u")))
    model = NARXModel(ny=1, nu=1, regressor=reg, refine=None).fit(data)
    est, before = model.models_["y"], dict(model.predictors_)
    chosen = est.model_
    views = candidate_views(model, "y")
    assert [v.predictors_["y"].model for v in views] == [c.model for c in est.candidates_]
    assert est.model_ is chosen and model.predictors_ == before
    assert all(v.predictors_ is not model.predictors_ for v in views)


def test_selection_tolerance_is_checked_and_saved(tmp_path):
    data = _first_order(n=60)
    for bad in (-0.1, 2.0, "5%", True):
        with pytest.raises(ValueError, match=r"selection_tolerance must be a number in \[0, 1\]"):
            NARXModel(selection_tolerance=bad).fit(data)
    reg = FrontRegressor(feature_sets=(("y", "sqrt(u)"), ("y",)))
    model = NARXModel(ny=1, nu=1, regressor=reg, refine=None, selection_tolerance=0.2).fit(data)
    loaded = NARXModel.from_dict(model.to_dict())
    assert loaded.selection_tolerance == 0.2
    assert loaded.selection_["y"].tolerance == 0.2


# ----------------------------------------------------------------- held-out tail
@settings(max_examples=40, deadline=None)
@given(lengths=st.lists(st.integers(1, 60), min_size=1, max_size=5),
       fraction=st.sampled_from([0.1, 0.2, 0.25, 0.5]))
def test_split_tail_follows_the_documented_rule(lengths, fraction):
    frame = pd.DataFrame({"y": np.arange(sum(lengths), dtype=float),
                          "seq": np.repeat(np.arange(len(lengths)), lengths)})
    data = Dataset(frame, outputs=["y"], Ts=1.0, sequence="seq")
    split = split_tail(data, fraction, min_tail=3, min_head=3)
    tails = [int(round(fraction * n)) for n in lengths]
    own = [t if t >= 3 and n - t >= 3 else 0 for n, t in zip(lengths, tails, strict=True)]
    n_out = max(1, int(round(fraction * len(lengths))))
    if sum(own) == 0 and (len(lengths) < 2 or min(lengths[-n_out:]) < 3):
        assert split is None
        return
    head, tail = split
    y_head, y_tail = head.frame["y"].to_numpy(), tail.frame["y"].to_numpy()
    assert sorted(np.r_[y_head, y_tail]) == list(range(sum(lengths)))   # a partition
    if sum(own):
        starts = np.cumsum([0, *lengths])
        expected = np.concatenate([np.arange(b - t, b) for b, t in zip(starts[1:], own,
                                                                        strict=True)])
        np.testing.assert_array_equal(y_tail, expected)   # the end of every long sequence
    else:                                                 # the last whole sequences
        assert tail.sequence_ids == list(range(len(lengths)))[-n_out:]


def test_fit_searches_on_the_head_and_reestimates_on_the_whole_record():
    data = _first_order(n=200)
    reg = FrontRegressor(feature_sets=(("y", "sqrt(u)"),))
    model = NARXModel(ny=1, nu=1, regressor=reg, refine=None).fit(data)
    assert model.models_["y"].n_rows_ == 160 - 1          # 160 head samples, lag 1
    assert model.validation_source_ == "tail"
    # the chosen features' constants are least squares on all 199 transitions
    full = NARXModel(ny=1, nu=1, regressor=GrayBoxRegressor(["y", "sqrt(u)"]),
                     refine=None).fit(data)
    np.testing.assert_allclose(model.predictors_["y"].model.coefficients,
                               full.predictors_["y"].model.coefficients, rtol=1e-8)
    none = NARXModel(ny=1, nu=1, regressor=reg, refine=None, validation_fraction=0).fit(data)
    assert none.validation_source_ is None and none.selection_ == {}
    assert none.models_["y"].n_rows_ == 199


# ----------------------------------------------------------------- refinement
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_narx_refinement_never_increases_the_validation_simulation_error(seed):
    train, val = _first_order(seed=seed, noise=0.02), _first_order(seed=seed + 10, noise=0.02)
    feats = ["y", "u", "u*y"]                                  # a wrong structure
    kw = dict(ny=1, nu=1, regressor=GrayBoxRegressor(feats))
    plain = NARXModel(refine=None, **kw).fit(train)
    refined = NARXModel(**kw).fit(train, validation=val)
    r = refined.refinement_
    assert r.validation_after <= r.validation_before or not r.accepted
    assert sim_score(refined, val)[0] <= sim_score(plain, val)[0] + 1e-12
    assert r.validation_before == pytest.approx(sim_score(plain, val)[0])


def test_refinement_pays_on_noisy_data_and_prints_honestly():
    """Errors in the measured output bias one-step least squares; simulation error
    fitting removes most of that bias (the test fails if refinement never helps)."""
    train = _first_order(seed=3, noise=0.05)
    val = _first_order(seed=13, noise=0.05)
    kw = dict(ny=1, nu=1, regressor=GrayBoxRegressor(["y", "sqrt(u)"]))
    plain = NARXModel(refine=None, **kw).fit(train)
    refined = NARXModel(**kw).fit(train, validation=val)
    assert refined.refinement_.accepted
    assert refined.rmse_sim(val, "y") < plain.rmse_sim(val, "y")
    m = refined.predictors_["y"].model
    assert abs(m.coefficients[0] - 0.9) < abs(plain.predictors_["y"].model.coefficients[0]
                                              - 0.9)
    X, _ = train.lagged(1, 1)
    rows = X[list(refined.predictors_["y"].columns)].to_numpy()
    printed = NARXModel.from_dict(refined.to_dict()).predictors_["y"].model
    np.testing.assert_allclose(printed.predict(rows), m.predict(rows))


@pytest.mark.parametrize("target", ["next", "delta"])
def test_state_space_refinement_never_increases_the_validation_simulation_error(target):
    rng = np.random.default_rng(4)

    def record(seed, n=150):
        r = np.random.default_rng(seed)
        u = np.repeat(r.uniform(-1, 1, n // 10), 10)
        x = np.zeros((n, 2))
        for k in range(n - 1):
            x[k + 1] = [0.9 * x[k, 0] + 0.1 * np.tanh(x[k, 1]), 0.8 * x[k, 1] + 0.2 * u[k]]
        x += 0.03 * r.normal(size=x.shape)
        return Dataset(pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "u": u}),
                       states=["a", "b"], inputs=["u"], Ts=1.0)

    train, val = record(int(rng.integers(100))), record(int(rng.integers(100, 200)))
    kw = dict(regressor=GrayBoxRegressor(["a", "b", "u"]), target=target)
    plain = StateSpaceModel(refine=None, **kw).fit(train)
    refined = StateSpaceModel(**kw).fit(train, validation=val)
    r = refined.refinement_
    assert r.n_constants == 8
    assert sim_score(refined, val)[0] <= sim_score(plain, val)[0] + 1e-12
    if r.accepted:
        assert r.validation_after < r.validation_before


def test_refinement_settings_are_checked():
    data = _first_order(n=60)
    with pytest.raises(ValueError, match="refine must be 'simulation' or None"):
        NARXModel(refine="sim").fit(data)
    with pytest.raises(ValueError, match=r"validation_fraction must be a number in \[0, 1\)"):
        StateSpaceModel(validation_fraction=1.0).fit(
            Dataset(data.frame[["y", "u"]], states=["y"], inputs=["u"], Ts=1.0))
    with pytest.raises(ValueError, match="refine_horizon must be an integer >= 1"):
        NARXModel(refine_horizon=0).fit(data)

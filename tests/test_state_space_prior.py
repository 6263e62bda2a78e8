"""``StateSpaceModel(prior=...)`` and final model selection in ``fit(data, validation)``."""

from dataclasses import dataclass

import numpy as np
import pytest
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.linear_model import LinearRegression

import symid
from symid.baselines import GrayBoxRegressor
from symid.dynamics import StateSpaceModel
from symid.prior import Invariant, PriorKnowledge, data_bounds, turtlebot_prior
from symid.systems import make

X_SETS = (
    ("x", "vf", "cos(phi)"),                     # drifts at rest
    ("x", "vf*cos(phi)", "y", "phi", "va", "vf"),  # fits more, drifts
    ("x", "vf*cos(phi)"),                        # the physics
    ("x",),                                      # ignores the input
)


@dataclass(frozen=True)
class FakeCandidate:
    model: object
    c_t: float
    c_c: float = 0.0
    phase: int = 1
    ancestor: int = 0


class CandidateRegressor(RegressorMixin, BaseEstimator):
    """Test double of BOSNGPRegressor: one gray-box candidate per feature set."""

    def __init__(self, feature_sets=X_SETS, prior=None):
        self.feature_sets = feature_sets
        self.prior = prior

    def fit(self, X, y):
        self.candidates_ = []
        for features in self.feature_sets:
            est = GrayBoxRegressor(list(features)).fit(X, y)
            rmse = float(np.sqrt(np.mean((est.predict(X) - y) ** 2)))
            self.candidates_.append(FakeCandidate(est.model_, rmse))
        return self.use_candidate(0)

    def use_candidate(self, i):
        self.model_ = self.candidates_[i].model
        return self

    def predict(self, X):
        return self.model_.predict(np.asarray(X, dtype=float))


class CandidatesOnly(CandidateRegressor):
    """Keeps candidates but takes no prior (the prior then serves selection only)."""

    def __init__(self, feature_sets=X_SETS):
        self.feature_sets = feature_sets
        self.prior = None


@pytest.fixture(scope="module")
def robot():
    system = make("mobile-robot")
    return (system.collect("turtlebot", seed=0, n_sequences=1),
            system.collect("turtlebot", seed=1, n_sequences=1))


def _brute_force(train, val, prior, seed=0):
    """Validation RMSE_sim and C_c of every candidate, from separately fitted models."""
    rmse, cc = [], []
    for features in X_SETS:
        m = StateSpaceModel(GrayBoxRegressor(list(features)), states=["x"], refine=None).fit(train)
        rmse.append(m.rmse_sim(val, "x"))
        p = m.predictors_["x"]
        cols = list(p.columns)
        samples = prior.samples(cols, data_bounds(val.frame[cols].to_numpy(), cols), seed=seed)
        cc.append(samples.violation(p.predict))
    return np.array(rmse), np.array(cc)


# the papers' prior picks the physics (2); a wrong prior ("x stays put at vf = 0.3")
# rules it out (C_c above the median) and the best plausible one (0) is chosen
PRIORS = [(turtlebot_prior("x"), 2), (PriorKnowledge([Invariant("x", {"vf": 0.3})]), 0)]


@pytest.mark.parametrize(("regressor", "prior", "chosen"), [
    (CandidateRegressor(), *PRIORS[0]), (CandidateRegressor(), *PRIORS[1]),
    (CandidatesOnly(), *PRIORS[0])])
def test_fit_installs_the_candidate_of_algorithm_2(robot, regressor, prior, chosen, tmp_path):
    train, val = robot
    model = StateSpaceModel(regressor, states=["x"], prior=prior, refine=None).fit(
        train, validation=val)
    rmse, cc = _brute_force(train, val, prior)
    plausible = np.flatnonzero(cc <= np.median(cc))
    expected = int(plausible[np.argmin(rmse[plausible])])
    sel = model.selection_["x"]
    assert sel.index == expected == chosen
    np.testing.assert_allclose(sel.rmse_sim, rmse, rtol=1e-9)
    np.testing.assert_allclose(sel.c_c, cc, rtol=1e-9, atol=1e-12)
    assert model.rmse_sim(val, "x") == pytest.approx(rmse[expected], rel=1e-9)
    assert model.models_["x"].model_ is model.models_["x"].candidates_[expected].model
    assert model.equations()["x"] == StateSpaceModel(GrayBoxRegressor(list(X_SETS[chosen])),
                                                     states=["x"], refine=None).fit(
        train).equations()["x"]
    model.save(tmp_path / "m.json")
    back = symid.load(tmp_path / "m.json")
    assert back.equations() == model.equations()
    assert back.selection_["x"].index == expected
    np.testing.assert_allclose(back.selection_["x"].c_c, sel.c_c)


def test_without_a_prior_selection_is_by_validation_rmse_sim(robot):
    train, val = robot
    model = StateSpaceModel(CandidateRegressor(), states=["x"]).fit(train, validation=val)
    sel = model.selection_["x"]
    assert np.all(sel.c_c == 0.0)
    assert sel.index == int(np.argmin(sel.rmse_sim))


def test_dict_prior_reaches_the_right_clone(robot):
    train, _ = robot
    pk_x = PriorKnowledge([Invariant("x", {"vf": 0.0, "va": 0.0})])
    sets = (("x", "y", "vf*cos(phi)", "vf*sin(phi)"),)
    model = StateSpaceModel(CandidateRegressor(sets), states=["x", "y"],
                            prior={"x": pk_x}, validation_fraction=0).fit(train)
    assert model.models_["x"].prior is pk_x
    assert model.models_["y"].prior is None
    assert model.selection_ == {}
    shared = StateSpaceModel(CandidateRegressor(sets), states=["x", "y"], prior=pk_x).fit(train)
    assert shared.models_["x"].prior is pk_x and shared.models_["y"].prior is pk_x
    own = StateSpaceModel(CandidateRegressor(sets, prior=pk_x), states=["x", "y"]).fit(train)
    assert own.models_["y"].prior is not None   # prior=None leaves the regressor's own
    assert "prior" not in model.to_dict()["params"]


def test_prior_input_errors_name_the_state_and_the_inputs(robot):
    train, val = robot
    pk = PriorKnowledge([Invariant("x", {"va": 0.0})])
    inputs = {"x": ["x", "vf", "phi"]}
    with pytest.raises(ValueError, match=r"model of 'x'.*\['va'\].*\['x', 'vf', 'phi'\]"):
        StateSpaceModel(CandidateRegressor(), model_inputs=inputs, prior=pk).fit(train)
    with pytest.raises(ValueError, match=r"\['z'\] that are not modelled.*'x', 'y', 'phi'"):
        StateSpaceModel(CandidateRegressor(), prior={"z": pk}).fit(train)
    with pytest.raises(TypeError, match=r"prior\['x'\] must be a PriorKnowledge"):
        StateSpaceModel(CandidateRegressor(), prior={"x": [pk]}).fit(train)
    with pytest.raises(ValueError, match="LinearRegression has no 'prior' parameter"):
        StateSpaceModel(LinearRegression(), prior=pk).fit(train)
    with pytest.raises(ValueError, match="CandidatesOnly has no 'prior' parameter"):
        StateSpaceModel(CandidatesOnly(), prior=pk).fit(train)
    with pytest.raises(ValueError, match="LinearRegression keeps none"):
        StateSpaceModel(LinearRegression()).fit(train, validation=val)
    with pytest.raises(ValueError, match="too short for RMSE_sim"):
        StateSpaceModel(CandidateRegressor(), states=["x"]).fit(
            train, validation=make("mobile-robot").collect("uniform", seed=0, n_samples=20))
    with pytest.raises(ValueError, match="random_state must be an integer >= 0"):
        StateSpaceModel(CandidateRegressor(), random_state=-1).fit(train)


SMALL = dict(n_models=4, population_size=30, n_iterations=5, n_generations=3,
             n_mixing_generations=2, random_state=0)


def test_bosngp_state_space_model_with_a_prior_per_state(robot):
    train, val = robot
    est = symid.BOSNGPRegressor(**SMALL)
    priors = {s: turtlebot_prior(s) for s in ("x", "phi")}
    model = StateSpaceModel(est, prior=priors, refine=None, joint_selection=False,
                            selection_tolerance=0.0).fit(train, validation=val)
    assert set(model.selection_) == {"x", "y", "phi"}
    for state, sel in model.selection_.items():
        fitted = model.models_[state]
        assert fitted.prior is priors.get(state)
        assert len(sel.rmse_sim) == len(fitted.candidates_)
        ok = sel.c_c <= sel.median_c_c
        assert ok[sel.index] and sel.rmse_sim[sel.index] == sel.rmse_sim[ok].min()
        assert fitted.candidate_index_ == sel.index
        assert model.rmse_sim(val, state) == pytest.approx(sel.rmse_sim[sel.index])
    assert np.all(model.selection_["y"].c_c == 0.0)   # no prior for y: RMSE_sim alone


def test_narx_model_takes_a_prior_and_selects_on_validation(tmp_path):
    import numpy as np
    import pandas as pd

    from symid import BOSNGPRegressor, NARXModel
    from symid.data import Dataset
    from symid.expr import load
    from symid.prior import Equality, PriorKnowledge

    def log(seed, n=80):
        rng = np.random.default_rng(seed)
        u = rng.uniform(-1, 1, n)
        y = np.zeros(n)
        for k in range(n - 1):
            y[k + 1] = 0.8 * y[k] - 0.1 * y[k - 1] * (k > 0) + 0.5 * u[k] + 1e-3 * rng.normal()
        return Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=0.1)

    prior = PriorKnowledge([Equality(0.0, at={"y": 0.0, "y_1": 0.0, "u": 0.0})])
    reg = BOSNGPRegressor(n_models=6, population_size=30, n_iterations=8, n_generations=3,
                          n_mixing_generations=2, functions=("+", "-", "*"), random_state=0)
    model = NARXModel(ny=2, nu=1, regressor=reg, prior=prior).fit(log(0), validation=log(1))
    sel = model.selection_["y"]
    assert sel.c_c[sel.index] <= sel.median_c_c
    assert model.models_["y"].prior is prior
    path = tmp_path / "narx.json"
    model.save(path)
    assert load(path).selection_["y"].index == sel.index
    bad = PriorKnowledge([Equality(0.0, at={"y_5": 0.0})])
    with pytest.raises(ValueError, match="y_5"):
        NARXModel(ny=2, nu=1, regressor=reg, prior=bad).fit(log(0))

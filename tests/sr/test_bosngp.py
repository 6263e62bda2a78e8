"""Bi-objective SNGP: linear constraint forms, domination-aware coefficients, NSGA-II, the run."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.prior import (
    Equality,
    Inequality,
    Invariant,
    Monotonic,
    PriorFeature,
    PriorKnowledge,
    Symmetric,
    data_bounds,
)
from symid.sr import BOSNGPRegressor, SNGPRegressor
from symid.sr.bosngp._config import BOConfig
from symid.sr.core import _nsga

SMALL = {"population_size": 40, "n_models": 10, "n_iterations": 10, "n_generations": 6,
         "n_mixing_generations": 4, "functions": ("+", "-", "*", "sin", "cos")}


def robot_step(n=120, noise=2e-3, seed=0):
    """``x_next = x + 0.2 v cos(phi)`` from noisy data: least squares drifts at rest."""
    rng = np.random.default_rng(seed)
    X = pd.DataFrame({"x": rng.uniform(-1, 1, n), "phi": rng.uniform(-np.pi, np.pi, n),
                      "v": rng.uniform(0.05, 0.3, n)})
    y = X.x + 0.2 * X.v * np.cos(X.phi) + noise * rng.standard_normal(n)
    return X, y.rename("x_next")


AT_REST = PriorKnowledge([Invariant("x", pinned={"v": 0.0}, n_samples=60)])


# ------------------------------------------------------------- linear constraint forms
CONSTRAINTS = [
    Invariant("a", pinned={"b": 0.0}, n_samples=7),
    Equality(0.3, at={"a": 0.1}, n_samples=3),
    Inequality("<=", 0.2, n_samples=9),
    Inequality(">", "a*b", n_samples=9),
    Monotonic("a", increasing=True, n_samples=8),
    Monotonic("b", increasing=False, n_samples=8),
    Symmetric("b", "even", n_samples=5),
    Symmetric("a", "odd", n_samples=5),
]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.sampled_from(range(len(CONSTRAINTS))), min_size=1, max_size=5),
       st.floats(-3, 3), st.floats(-3, 3), st.integers(0, 1000))
def test_linear_form_reproduces_every_violation(which, c1, c2, seed):
    pk = PriorKnowledge([CONSTRAINTS[i] for i in which])
    samples = pk.samples(["a", "b"], {"a": (-1.0, 1.0), "b": (-2.0, 2.0)}, seed=seed)

    def f(X):
        return c1 * np.sin(2 * X[:, 0]) + c2 * X[:, 1] ** 2 * X[:, 0] + 0.1

    stacked = samples.linear()
    assert stacked.n_samples == samples.n_samples
    np.testing.assert_allclose(stacked.violations(f(stacked.points)), samples.violations(f),
                               atol=1e-12)


# ------------------------------------------------------------- NSGA-II pieces
points = st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=30)


@settings(max_examples=60, deadline=None)
@given(points)
def test_fronts_match_brute_force_domination(pts):
    obj = np.array(pts, dtype=float)
    rank = _nsga.fronts(obj)

    def dom(a, b):
        return np.all(a <= b) and np.any(a < b)

    for i in range(len(obj)):
        dominators = [j for j in range(len(obj)) if dom(obj[j], obj[i])]
        # rank 0 exactly when nobody dominates; otherwise one more than the best dominator
        expected = 0 if not dominators else 1 + max(rank[j] for j in dominators)
        assert rank[i] == expected


@settings(max_examples=60, deadline=None)
@given(points, st.integers(1, 4), st.integers(1, 10))
def test_merge_keeps_size_and_ancestor_limit(pts, limit, size):
    obj = np.array(pts, dtype=float)
    rng = np.random.default_rng(len(pts))
    ancestors = rng.integers(0, 4, len(obj))
    size = min(size, len(obj))
    kept = _nsga.merge(obj, ancestors, size, limit)
    assert len(kept) == size and len(set(kept.tolist())) == size
    counts = np.bincount(ancestors[kept], minlength=4)
    available = np.bincount(ancestors, minlength=4)
    # the limit holds unless too few other lineages were left to fill the population
    if np.sum(np.minimum(available, limit)) >= size:
        assert counts.max() <= limit


def test_merge_prefers_the_front_and_its_extremes():
    obj = np.array([[0, 5], [1, 3], [2, 2], [3, 1], [5, 0], [4, 4], [6, 6]], dtype=float)
    kept = _nsga.merge(obj, np.arange(7), 5, 5)
    assert sorted(kept.tolist()) == [0, 1, 2, 3, 4]
    kept = _nsga.merge(obj, np.arange(7), 2, 5)
    assert sorted(kept.tolist()) == [0, 4]  # front ends have infinite crowding distance


# ------------------------------------------------------------- fitted estimator
@pytest.fixture(scope="module")
def fitted():
    X, y = robot_step()
    est = BOSNGPRegressor(prior=AT_REST, random_state=0, **SMALL).fit(X, y)
    return X, y, est


def test_candidates_report_their_true_objectives(fitted):
    X, y, est = fitted
    samples = est.constraint_samples_
    for cand in est.candidates_:
        pred = cand.model.predict(X.to_numpy())
        c_t = float(np.sqrt(np.mean((y.to_numpy() - pred) ** 2)))
        assert c_t == pytest.approx(cand.c_t, rel=1e-7, abs=1e-12)
        assert samples.violation(cand.model.predict) == pytest.approx(cand.c_c, rel=1e-6,
                                                                      abs=1e-12)


def test_coefficients_are_not_dominated_by_least_squares(fitted):
    X, y, est = fitted
    samples = est.constraint_samples_
    Xn = X.to_numpy()
    for cand in est.candidates_:
        if not cand.model.features:
            continue
        F = np.column_stack([np.ones(len(Xn))] + [cand.model.feature_values(Xn)[:, j]
                                                   for j in range(len(cand.model.features))])
        theta, *_ = np.linalg.lstsq(F, y.to_numpy(), rcond=None)
        ls_t = float(np.sqrt(np.mean((y.to_numpy() - F @ theta) ** 2)))

        def ls_predict(Z, theta=theta, model=cand.model):
            return theta[0] + model.feature_values(Z) @ theta[1:]

        ls_c = samples.violation(ls_predict)
        tol = 1e-9 * float(np.std(y))
        dominated = (ls_t <= cand.c_t + tol and ls_c <= cand.c_c + tol
                     and (ls_t < cand.c_t - tol or ls_c < cand.c_c - tol))
        assert not dominated, (cand.model.to_string(), ls_t, ls_c, cand.c_t, cand.c_c)


def test_pareto_front_is_the_non_dominated_set(fitted):
    _, _, est = fitted
    front = {id(c) for c in est.pareto_front_}
    obj = [(c.c_t, c.c_c) for c in est.candidates_]

    def dom(a, b):
        return a[0] <= b[0] and a[1] <= b[1] and (a[0] < b[0] or a[1] < b[1])

    for c, o in zip(est.candidates_, obj, strict=True):
        dominated = any(dom(p, o) for p in obj)
        assert (id(c) in front) == (not dominated)


def test_phases_and_ancestor_limit(fitted):
    _, _, est = fitted
    phase1 = [c for c in est.candidates_ if c.phase == 1]
    assert 1 <= len(phase1) <= SMALL["n_models"]
    counts = np.bincount([c.ancestor for c in phase1])
    assert counts.max() <= 5
    one = BOSNGPRegressor(prior=AT_REST, phases=1, random_state=0, **SMALL).fit(*fitted[:2])
    assert {c.phase for c in one.candidates_} == {1}
    assert one.result_.n_model_evaluations > 0


def test_constraint_violation_drops_by_orders_of_magnitude_against_sngp():
    X, y = robot_step(seed=3)
    bo = BOSNGPRegressor(prior=AT_REST, random_state=1,
                         **{**SMALL, "n_generations": 20, "n_iterations": 30}).fit(X, y)
    sngp = SNGPRegressor(functions=SMALL["functions"], population_size=40, n_epochs=6,
                         epoch_length=500, random_state=1).fit(X, y)
    base = bo.constraint_samples_.violation(sngp.model_.predict)
    assert bo.c_c_ < 0.1 * base
    # and the physics-consistent model is still accurate (noise std 2e-3)
    assert bo.c_t_ < 5e-3


def test_model_choice_follows_algorithm_2_on_training_error(fitted):
    _, _, est = fitted
    c_t = np.array([c.c_t for c in est.candidates_])
    c_c = np.array([c.c_c for c in est.candidates_])
    allowed = c_c <= np.median(c_c)
    assert est.c_c_ <= np.median(c_c)
    assert est.c_t_ == c_t[allowed].min()


def test_use_candidate_switches_the_prediction(fitted):
    X, _, est = fitted
    other = BOSNGPRegressor(prior=AT_REST, random_state=0, **SMALL).fit(*fitted[:2])
    i = int(np.argmax([c.c_t for c in other.candidates_]))
    other.use_candidate(i)
    np.testing.assert_array_equal(other.predict(X), other.candidates_[i].model.predict(
        X.to_numpy()))
    with pytest.raises(IndexError, match="out of range"):
        other.use_candidate(len(other.candidates_))


def test_same_seed_same_models_whatever_n_jobs():
    X, y = robot_step(n=60)
    a = BOSNGPRegressor(prior=AT_REST, random_state=7, n_jobs=1, **SMALL).fit(X, y)
    b = BOSNGPRegressor(prior=AT_REST, random_state=7, n_jobs=2, **SMALL).fit(X, y)
    assert [c.model.to_string() for c in a.candidates_] == [
        c.model.to_string() for c in b.candidates_]
    assert a.equation_ == b.equation_


def test_without_prior_every_violation_is_zero():
    X, y = robot_step(n=60)
    est = BOSNGPRegressor(random_state=0, **SMALL).fit(X, y)
    assert all(c.c_c == 0.0 for c in est.candidates_)
    assert est.constraint_samples_ is None
    assert est.score(X, y) > 0.99


def test_prior_features_are_in_every_candidate():
    X, y = robot_step(n=80)
    est = BOSNGPRegressor(prior=AT_REST, prior_features=[PriorFeature("v*cos(phi)")],
                          random_state=0, **SMALL).fit(X, y)
    for cand in est.candidates_:
        assert "v*cos(phi)" in cand.model.to_string().replace(" ", "")


def test_inequality_and_monotonic_constraints_are_honoured():
    rng = np.random.default_rng(4)
    X = pd.DataFrame({"d": rng.uniform(0.0, 0.08, 40)})
    y = (-0.001 - 0.05 * (0.08 - X.d) ** 2 + 2e-4 * rng.standard_normal(40)).rename("f")
    pk = PriorKnowledge([Monotonic("d", increasing=True, n_samples=40),
                         Inequality("<", 0.0, n_samples=40)])
    est = BOSNGPRegressor(prior=pk, random_state=0, **SMALL).fit(X, y)
    sngp = SNGPRegressor(functions=SMALL["functions"], population_size=40, n_epochs=4,
                         epoch_length=400, random_state=0,
                         validation_fraction=0).fit(X, y)   # the papers' baseline
    assert est.c_c_ <= est.constraint_samples_.violation(sngp.model_.predict) + 1e-12
    assert est.c_c_ < 1e-4


def test_time_limit_stops_the_run():
    X, y = robot_step(n=60)
    est = BOSNGPRegressor(prior=AT_REST, random_state=0, time_limit=1e-3,
                          **{**SMALL, "n_generations": 50}).fit(X, y)
    assert est.result_.stopped_by == "time_limit"
    assert est.candidates_


def test_paper_generations_by_phases():
    assert BOSNGPRegressor(phases=1)._generations() == (100, 0)
    assert BOSNGPRegressor(phases=2)._generations() == (50, 50)
    assert BOSNGPRegressor(phases=1, n_mixing_generations=9)._generations() == (100, 0)
    cfg = BOSNGPRegressor(phases=2, n_generations=3)._config(100, 0)
    assert isinstance(cfg, BOConfig) and (cfg.n_generations, cfg.n_mixing_generations) == (3, 50)


# ------------------------------------------------------------- bad input
def test_constraint_on_unknown_variable_names_it_and_lists_inputs():
    X, y = robot_step(n=30)
    pk = PriorKnowledge([Invariant("x", pinned={"vf": 0.0})])
    with pytest.raises(ValueError, match=r"\['vf'\].*\['x', 'phi', 'v'\]"):
        BOSNGPRegressor(prior=pk, **SMALL).fit(X, y)


def test_prior_must_be_prior_knowledge():
    X, y = robot_step(n=30)
    with pytest.raises(ValueError, match="prior"):
        BOSNGPRegressor(prior=[Invariant("x")], **SMALL).fit(X, y)


def test_bad_phases_and_sizes_are_named():
    X, y = robot_step(n=30)
    with pytest.raises(ValueError, match="phases"):
        BOSNGPRegressor(phases=3, **SMALL).fit(X, y)
    with pytest.raises(ValueError, match="n_models"):
        BOSNGPRegressor(**{**SMALL, "n_models": 1}).fit(X, y)


def test_prior_feature_that_cannot_be_evaluated_is_named():
    X, y = robot_step(n=30)
    with pytest.raises(ValueError, match="prior feature"):
        BOSNGPRegressor(prior_features=["log(v - 1)"], **SMALL).fit(X, y)


def test_constraint_domain_outside_data_is_sampled_where_asked():
    X, y = robot_step(n=30)
    pk = PriorKnowledge([Invariant("x", pinned={"v": 0.0})], domain={"x": (5.0, 6.0)})
    est = BOSNGPRegressor(prior=pk, **SMALL).fit(X, y)
    pts = est.constraint_samples_.samples[0]["X"]
    assert pts[:, 0].min() >= 5.0 and pts[:, 0].max() <= 6.0
    assert data_bounds(pts, ["x", "phi", "v"])["v"] == (0.0, 0.0)


def test_front_is_the_candidates_not_beaten_in_size_and_error():
    X, y = robot_step(seed=3)
    est = BOSNGPRegressor(prior=AT_REST, random_state=0, **SMALL).fit(X, y)
    front = est.front_
    assert np.all(np.diff(front["complexity"]) > 0) and np.all(np.diff(front["train_rmse"]) < 0)
    assert front["selected"].sum() <= 1
    for c in est.candidates_:     # no candidate beats a front row in both
        assert not any((c.model.complexity < r.complexity and c.c_t < r.train_rmse)
                       for r in front.itertuples())
    est.select(0)
    assert est.candidate_index_ == int(front["candidate"].iloc[0])
    with pytest.raises(IndexError, match="out of range"):
        est.select(len(front))

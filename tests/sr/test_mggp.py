"""MGGPRegressor: structure recovery, determinism, prior features, Pareto pressure, contracts."""

import warnings

import numpy as np
import pandas as pd
import pytest
import sympy
from sklearn.utils.estimator_checks import parametrize_with_checks

import symid
from symid import LinearModel
from symid.expr import compile_trees, resolve_functions
from symid.sr import FitInterrupted
from symid.sr.mggp import _layout as layout
from symid.sr.mggp._config import MGGPConfig
from symid.sr.mggp._estimator import MGGPRegressor
from symid.sr.mggp._search import _Population, gene_tree, run_mggp
from symid.systems import make
from symid.testing import check_sr_estimator

COLUMNS = ["x", "y", "phi", "vf", "va"]
STATE = ["x", "y", "phi"]
OPCODES = tuple(f.opcode for f in resolve_functions("+,-,*,sin,cos"))


def _small(**kw):
    return MGGPRegressor(**{"population_size": 60, "n_generations": 8, "random_state": 0,
                            **kw})


def _robot(n, seed):
    """``n`` noise-free transitions of the mobile robot, as DataFrames."""
    X, X_next = make("mobile-robot").sample_transitions(n, np.random.default_rng(seed))
    return pd.DataFrame(X, columns=COLUMNS), pd.DataFrame(X_next, columns=STATE)


def _rmse(est, X, y):
    return float(np.sqrt(np.mean((est.predict(X) - np.asarray(y)) ** 2)))


def _problem(seed=3, n=40, noise=0.0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    y = X[:, 0] * X[:, 1] + np.sin(2 * X[:, 2]) + noise * rng.standard_normal(n)
    return X, y


# ------------------------------------------------------------ recovery
@pytest.fixture(scope="module")
def robot_fits():
    """Default-settings fits from 24 noise-free samples, two seeds x three next states."""
    fits = {}
    for seed in (0, 1):
        (X, Y), (Xt, Yt) = _robot(24, seed), _robot(1000, 100 + seed)
        for name in STATE:
            est = MGGPRegressor(random_state=seed).fit(X, Y[name].rename(f"{name}_next"))
            fits[seed, name] = est, Xt, Yt[name]
    return fits


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("name", STATE)
def test_mobile_robot_models_are_recovered_from_24_samples(robot_fits, seed, name):
    est, Xt, yt = robot_fits[seed, name]
    assert _rmse(est, Xt, yt) < 1e-8, est.equation_
    assert est.rmse_ < 1e-10
    assert 1 <= est.model_.n_features <= est.max_genes


def test_fitted_attributes_and_export(robot_fits, tmp_path):
    est, Xt, _ = robot_fits[0, "x"]
    assert isinstance(est.model_, LinearModel) and est.model_.variables == tuple(COLUMNS)
    assert est.equation_.startswith("x_next = ") and est.model_.target == "x_next"
    assert est.complexity_ == est.model_.complexity > 0
    assert est.history_.ndim == 1 and est.history_.size == est.n_generations_ >= 1
    assert np.all(np.diff(est.history_) <= 0)
    assert est.n_features_in_ == 5
    np.testing.assert_array_equal(est.feature_names_in_, COLUMNS)
    assert est.model_.metadata["estimator"] == "MGGPRegressor"
    assert est.results_[0].stopped_by == "exact_fit"
    assert isinstance(est.sympy(), sympy.Expr) and "phi" in est.latex()
    est.save(tmp_path / "m.json")
    np.testing.assert_array_equal(symid.load(tmp_path / "m.json").predict(Xt), est.predict(Xt))


def test_symid_contract():
    check_sr_estimator(_small())


@parametrize_with_checks([_small(population_size=30, n_generations=4)])
def test_sklearn_contract(estimator, check):
    check(estimator)


# ------------------------------------------------------------ determinism
def test_same_seed_same_model():
    X, y = _problem()
    a, b = _small().fit(X, y), _small().fit(X, y)
    assert a.model_.features == b.model_.features and a.equation_ == b.equation_
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    np.testing.assert_array_equal(a.history_, b.history_)
    c = _small(random_state=np.random.default_rng(5)).fit(X, y)
    d = _small(random_state=np.random.default_rng(5)).fit(X, y)
    np.testing.assert_array_equal(c.predict(X), d.predict(X))


def test_restarts_do_not_depend_on_n_jobs():
    X, y = _problem(noise=0.05)
    # the papers' rule (no front): model_ is the best restart's model as it is
    serial = _small(n_restarts=3, n_jobs=1, random_state=7, validation_fraction=0).fit(X, y)
    threads = _small(n_restarts=3, n_jobs=2, random_state=7, validation_fraction=0).fit(X, y)
    assert serial.equation_ == threads.equation_
    np.testing.assert_array_equal(serial.predict(X), threads.predict(X))
    for a, b in zip(serial.results_, threads.results_, strict=True):
        assert a.features == b.features and a.rmse == b.rmse
    assert len({r.features for r in serial.results_}) > 1
    assert serial.rmse_ == min(r.rmse for r in serial.results_)


# ------------------------------------------------------------ engine invariants
def test_cached_columns_equal_the_compiled_trees_and_unchanged_genes_are_reused():
    X, y = _problem(noise=0.1, n=50)
    config = MGGPConfig.build(opcodes=OPCODES, population_size=80, max_depth=5)
    pop = _Population(X, y, config)
    rng = np.random.default_rng(1)
    pop.reset(rng)
    for _ in range(5):
        pop.generation(rng)
    trees, rows = [], []
    for p in range(config.population_size):
        for ops, args, row in pop.genes(p):
            trees.append(gene_tree(ops, args, config.space.constants, ["a", "b", "c"]))
            rows.append(row)
            assert trees[-1].depth <= config.space.max_depth and trees[-1].size == len(ops)
    expected = compile_trees(trees, ["a", "b", "c"]).evaluate(X)
    np.testing.assert_array_equal(pop.cache[0][rows], expected)   # bit for bit
    assert np.all(pop.cache[1][rows, layout.OK] == 1.0)  # no constant or non-finite gene kept
    assert len(set(trees)) == len(set(rows))         # one cache row per distinct gene
    # a child differs from its parents in one gene at most: only those are evaluated
    misses, hits = pop.counters[layout.N_MISSES], pop.counters[layout.N_HITS]
    pop.generation(rng)
    assert pop.counters[layout.N_MISSES] - misses <= config.population_size - pop.n_elite
    assert pop.counters[layout.N_HITS] > hits


@pytest.mark.parametrize("operator, rates", [
    ("high-level crossover", {"p_crossover": 1.0, "p_high_level": 1.0}),
    ("low-level crossover", {"p_crossover": 1.0, "p_high_level": 0.0}),
    ("subtree mutation", {"p_crossover": 0.0, "p_subtree": 1.0}),
    ("point mutation", {"p_crossover": 0.0, "p_subtree": 0.0})])
def test_each_operator_changes_at_most_what_it_should(operator, rates):
    X, y = _problem(noise=0.1)
    config = MGGPConfig.build(opcodes=OPCODES, population_size=60, max_genes=3, **rates)
    pop = _Population(X, y, config)
    rng = np.random.default_rng(2)
    pop.reset(rng)
    pop.generation(rng)
    before = {gene_tree(o, a, config.space.constants, "abc") for p in range(60)
              for o, a, _ in pop.genes(p)}
    pop.breed(rng)
    child = pop.pops[1]
    changed = child[1][:, layout.LEN + 3:layout.LEN + 6] < 0            # genes waiting for a column
    changed &= np.arange(3) < child[1][:, [layout.NGEN]]
    assert child[1][:, layout.NGEN].max() <= 3
    if operator == "high-level crossover":                     # whole genes move, none change
        assert not changed.any()
    else:                                                      # one gene per child at most
        assert changed.sum(axis=1).max() == 1 and changed.any()
    pop.settle(child)
    pop.pops.reverse()
    after = {gene_tree(o, a, config.space.constants, "abc") for p in range(60)
             for o, a, _ in pop.genes(p)}
    assert (after <= before) == (operator == "high-level crossover")
    assert all(t.depth <= config.space.max_depth for t in after)


def test_max_depth_and_max_genes_are_respected():
    X, y = _problem(noise=0.1)
    for depth, genes in ((1, 2), (3, 3)):
        est = _small(max_depth=depth, max_genes=genes).fit(X, y)
        assert est.model_.n_features <= genes
        assert all(f.depth <= depth for f in est.model_.features), est.equation_


def test_pareto_tournament_gives_smaller_models_on_noisy_data():
    X, y = _problem(seed=42, n=80, noise=0.3)
    sizes = {}
    for p in (0.0, 0.7):
        fits = [MGGPRegressor(population_size=200, n_generations=30, p_pareto=p,
                              random_state=s, validation_fraction=0).fit(X, y)
                for s in range(4)]
        sizes[p] = np.mean([f.complexity_ for f in fits])
        assert max(f.rmse_ for f in fits) < 0.33          # the noise std is 0.3
    assert sizes[0.7] < 0.85 * sizes[0.0], sizes


# ------------------------------------------------------------ prior features
def test_prior_feature_is_in_every_model_in_the_users_variables():
    X, Y = _robot(24, 0)
    y = Y["x"]
    est = MGGPRegressor(random_state=0, max_genes=1, prior_features=["vf*cos(phi)"]).fit(X, y)
    assert "vf*cos(phi)" in est.equation_.replace(" ", "")
    assert "_prior" not in est.equation_ and est.model_.variables == tuple(COLUMNS)
    Xt, Yt = _robot(200, 1)
    assert _rmse(est, Xt, Yt["x"]) < 1e-8
    junk = _small(prior_features="sin(3*phi)*x").fit(X, y)
    assert any("sin(3.0 * phi)" in str(f) for f in junk.model_.features), junk.model_.features
    with pytest.raises(ValueError, match="prior_features"):
        _small(prior_features=3.0).fit(X, y)


# ------------------------------------------------------------ bad input, edge cases
@pytest.mark.parametrize("name, value", [
    ("functions", ["sin", "nope"]), ("functions", []), ("max_genes", 0),
    ("max_depth", 0), ("max_depth", 11), ("population_size", 1), ("n_generations", 0),
    ("tournament_size", 0), ("p_pareto", 1.5), ("elite_fraction", -0.1),
    ("p_crossover", "high"), ("p_high_level", 2), ("constants", [1.0, np.nan]),
    ("n_restarts", 0), ("n_jobs", 0), ("time_limit", 0.0), ("verbose", -1),
    ("max_genes", 2.5)])
def test_bad_parameters_name_the_parameter(name, value):
    X, y = _problem()
    with pytest.raises(ValueError, match=rf"MGGPRegressor: parameter '{name}'"):
        _small(**{name: value}).fit(X, y)


def test_constant_target_and_tiny_data():
    X, _ = _problem(n=10)
    est = _small().fit(X, np.full(10, 2.5))
    assert est.complexity_ == 0 and np.all(est.predict(X) == 2.5)
    assert est.results_[0].stopped_by == "constant_target"
    with pytest.warns(UserWarning, match="max_genes"):
        tiny = _small().fit(X[:3], np.array([0.0, 1.0, 3.0]))
    assert tiny.model_.n_features <= 2 and np.all(np.isfinite(tiny.predict(X)))


def test_interrupt_keeps_the_best_model_so_far(monkeypatch):
    X, y = _problem(noise=0.1)
    calls = []

    def progress(gen, n_gen, rmse):
        calls.append(rmse)
        if gen == 3:
            raise KeyboardInterrupt

    config = MGGPConfig.build(opcodes=OPCODES, population_size=60, n_generations=20)
    result = run_mggp(X, y, ["a", "b", "c"], config, np.random.default_rng(0), progress)
    assert result.stopped_by == "interrupted" and len(result.history) == len(calls) == 3
    assert result.rmse <= result.history[-1] * (1 + 1e-9) + 1e-12 < np.std(y)

    original, count = _Population.generation, [0]

    def generation(self, rng):                 # Ctrl-C during the fourth generation
        count[0] += 1
        if count[0] == 4:
            raise KeyboardInterrupt
        original(self, rng)

    monkeypatch.setattr(_Population, "generation", generation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        est = _small(n_generations=20).fit(X, y)
    assert any(issubclass(w.category, FitInterrupted) for w in caught)
    assert est.results_[0].stopped_by == "interrupted" and est.n_generations_ == 3
    assert est.score(X, y) > 0.5

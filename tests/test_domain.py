"""Models safe on their whole domain (symid.expr._domain and the searches' domain check)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symid import MGGPRegressor, SNGPRegressor
from symid.expr import (
    DEFAULT_FUNCTIONS,
    FUNCTIONS,
    Call,
    Const,
    Var,
    compile_trees,
    feature_safe,
    model_safe,
    parse,
    training_box,
)
from symid.sr import BOSNGPRegressor
from symid.studies.bosngp import DRONE_FUNCTIONS
from symid.testing import box_grid, sampled_violation

VARS = ["a", "b"]
RISKY = ("/", "tan", "log", "sqrt", "exp")


def _trees(depth):
    leaf = st.one_of(st.sampled_from([Var("a"), Var("b")]),
                     st.sampled_from([0.0, 0.5, 1.0, 2.0, -1.5]).map(Const))
    if depth <= 1:
        return leaf
    sub = _trees(depth - 1)
    names = sorted(FUNCTIONS)
    return st.one_of(leaf, st.sampled_from(names).flatmap(
        lambda n: st.tuples(*[sub] * FUNCTIONS[n].arity).map(lambda args, n=n: Call(n, args))))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tree=_trees(4), lo=st.floats(-3, 3), width=st.floats(0.01, 4), lo2=st.floats(-3, 3),
       width2=st.floats(0.01, 4))
def test_a_safe_feature_is_finite_and_never_switches_on_a_dense_grid(tree, lo, width, lo2,
                                                                     width2):
    lower, upper = np.array([lo, lo2]), np.array([lo + width, lo2 + width2])
    if feature_safe(tree, VARS, lower, upper):
        assert sampled_violation(tree, VARS, box_grid(lower, upper)) is None, str(tree)


@pytest.mark.parametrize("text, safe", [
    ("tan(a + 2)", False),       # the quadcopter's pole at a = pi/2 - 2 = -0.43
    ("tan(a)", True), ("a/b", True), ("b/a", False), ("log(b)", True), ("log(a)", False),
    ("sqrt(a)", False), ("sqrt(b)", True), ("exp(b)", True), ("exp(exp(exp(10*b)))", False),
    ("cos(b)/a", False), ("a*b/(1 + 0.5*square(a))", True), ("b/(1 + a)", False),
    ("a/(1 + b)", True),
    ("1/sin(b)", True), ("1/cos(b + 1)", False), ("sign(a)", True), ("a/(a - a)", False),
])
def test_known_features(text, safe):
    # a in [-1, 1] (crosses zero), b in [0.5, 2] (positive)
    assert feature_safe(parse(text, VARS), VARS, [-1.0, 0.5], [1.0, 2.0]) is safe


def test_training_box_adds_the_margin_and_keeps_a_sign():
    X = np.array([[-1.0, 0.1, -4.0], [1.0, 2.1, -0.1]])
    lower, upper = training_box(X)
    np.testing.assert_allclose(lower, [-1.2, 0.05, -4.39])   # 0.1 - 0.2 stops at 0.05
    np.testing.assert_allclose(upper, [1.2, 2.3, -0.05])     # -0.1 + 0.39 stops at -0.05
    np.testing.assert_allclose(training_box(X, 0.0)[0], X.min(axis=0))


@pytest.mark.parametrize("X, match", [(np.ones(3), "2-D"), (np.array([[0.0, np.nan]]),
                                                             "column 1"), ])
def test_training_box_names_bad_input(X, match):
    with pytest.raises(ValueError, match=match):
        training_box(X)
    with pytest.raises(ValueError, match="margin"):
        training_box(np.ones((2, 2)), -0.1)


def _assert_safe_everywhere(model, X):
    lower, upper = training_box(X)
    assert model_safe(model, lower, upper), str(model)
    grid = box_grid(lower, upper, 61 if X.shape[1] == 2 else 15)
    for feature in model.features:
        assert sampled_violation(feature, list(model.variables), grid) is None, str(feature)
    assert np.all(np.isfinite(model.predict(grid)))


RISKY_SET = ("+", "-", "*", "/", "tan", "log", "sqrt", "exp", "sin")


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), target=_trees(3))
def test_a_fitted_sngp_model_is_safe_on_its_training_box(seed, target):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-2, 2, 40), rng.uniform(0.2, 3, 40)])
    with np.errstate(all="ignore"):
        y = compile_trees([target], VARS).evaluate(X)[0]
    y = np.where(np.isfinite(y), y, 0.0) + rng.normal(0, 0.1, 40)
    est = SNGPRegressor(functions=RISKY_SET, population_size=60, n_epochs=3, epoch_length=300,
                        random_state=seed).fit(X, y)
    _assert_safe_everywhere(est.model_, X)


@pytest.mark.parametrize("make", [
    lambda: MGGPRegressor(functions=RISKY_SET, population_size=60, n_generations=8,
                          random_state=3),
    lambda: BOSNGPRegressor(functions=RISKY_SET, population_size=40, n_models=4,
                            n_generations=3, n_mixing_generations=2, n_iterations=20,
                            random_state=3),
], ids=["mggp", "bosngp"])
def test_mggp_and_bosngp_models_are_safe_on_their_training_box(make):
    rng = np.random.default_rng(7)
    X = np.column_stack([rng.uniform(-2, 2, 50), rng.uniform(0.2, 3, 50)])
    y = X[:, 1] / (X[:, 0] + 0.5) + np.tan(X[:, 0]) + rng.normal(0, 0.05, 50)  # poles inside
    est = make().fit(X, y)
    _assert_safe_everywhere(est.model_, X)
    for candidate in getattr(est, "candidates_", []):
        assert model_safe(getattr(candidate, "model", candidate), *training_box(X))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_quadcopter_velocity_model_has_no_tan_pole_in_its_training_box(seed):
    # the real log: next velocity from pitch and velocity, the drone function set
    # with tan, default 10 features; one model held tan(v + 2), a pole at v = -0.43
    rng = np.random.default_rng(seed)
    n = 250
    v = np.cumsum(rng.normal(0, 0.08, n)).clip(-1.5, 1.5)
    pitch = 0.25 * np.sin(np.linspace(0, 9, n)) + rng.normal(0, 0.02, n)
    y = v + 0.05 * (9.81 * np.tan(pitch) - 0.4 * v) + rng.normal(0, 0.01, n)
    X = np.column_stack([pitch, v])
    est = SNGPRegressor(functions=DRONE_FUNCTIONS, population_size=100, n_epochs=4,
                        epoch_length=500, random_state=seed).fit(X, y)
    _assert_safe_everywhere(est.model_, X)


def test_the_check_can_be_turned_off_and_then_poles_are_found():
    # the search with the check off: the fit uses a feature with a pole in the box
    from symid.sr import SNGPConfig, run_sngp

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (60, 1))
    y = 1.0 / X[:, 0]
    codes = tuple(FUNCTIONS[n].opcode for n in ("+", "/"))
    box = training_box(X)
    unsafe = []
    for margin in (None, 0.1):
        config = SNGPConfig.build(opcodes=codes, population_size=60, n_epochs=4, epoch_length=400,
                            domain_margin=margin)
        result = run_sngp(X, y, ["a"], config, np.random.default_rng(1))
        unsafe.append(any(not feature_safe(t, ["a"], *box) for t in result.features))
    assert unsafe == [True, False]


def test_default_functions_include_protected_division():
    assert "/" in DEFAULT_FUNCTIONS


@pytest.mark.parametrize("cls", [SNGPRegressor, MGGPRegressor, BOSNGPRegressor])
def test_domain_margin_is_a_checked_parameter(cls):
    X, y = np.random.default_rng(0).uniform(-1, 1, (20, 2)), np.arange(20.0)
    assert cls().get_params()["domain_margin"] == 0.1
    with pytest.raises(ValueError, match="domain_margin"):
        cls(domain_margin=-0.5).fit(X, y)


def test_a_timed_fit_starts_from_unsafe_random_features():
    # the random first model often holds unsafe (nan) columns; the timed run's clock
    # schedule measures a least-squares fit on them and must not fail on the nans
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (40, 2))
    y = X[:, 0] / (X[:, 1] + 2.0)
    for seed in range(5):
        est = SNGPRegressor(population_size=60, n_epochs=2, epoch_length=200, time_limit=5.0,
                            random_state=seed).fit(X, y)
        assert model_safe(est.model_, *training_box(X))

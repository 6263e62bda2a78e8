"""Constants tuned inside features (variable projection): recovery, never worse, guards."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symid.expr import Const, LinearModel, distinct_nodes, load, parse
from symid.sr import MGGPRegressor, SNGPRegressor, tune_constants, tune_model


def _constants(tree):
    return sorted(c.value for c in distinct_nodes(tree) if isinstance(c, Const))


def _decay(noise=0.0, seed=0, n=80):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 4.0, n))
    y = 1.5 + 2.0 * np.exp(-0.73 * t) + noise * rng.standard_normal(n)
    return t[:, None], y


def test_recovers_a_decay_rate_exactly_on_clean_data():
    t, y = _decay()
    out = tune_constants(["exp(-(0.5*t))"], t, y, ["t"])
    assert out.accepted and out.reason == "improved"
    (before, after), = out.constants
    assert before == 0.5 and abs(after - 0.73) < 1e-6
    assert abs(out.coefficients[0] - 2.0) < 1e-6 and abs(out.intercept - 1.5) < 1e-6
    assert out.rmse < 1e-9 < out.rmse_before


def test_decay_rate_on_noisy_data_is_within_its_standard_error():
    sigma = 0.02
    t, y = _decay(noise=sigma, seed=1, n=200)
    out = tune_constants(["exp(-(0.5*t))"], t, y, ["t"])
    c = out.constants[0][1]
    # the rate's standard error from the Jacobian of the true model (Gauss-Newton)
    J = np.column_stack([np.ones_like(t[:, 0]), np.exp(-0.73 * t[:, 0]),
                         -2.0 * t[:, 0] * np.exp(-0.73 * t[:, 0])])
    se = sigma * np.sqrt(np.linalg.inv(J.T @ J)[2, 2])
    assert abs(c - 0.73) < 4 * se
    assert abs(out.rmse - sigma) < 0.3 * sigma


@pytest.mark.parametrize("feature, truth, start, value", [
    ("x/cube(square(x) + 2)", lambda x: 3 * x / (x**2 + 1.75) ** 3, 2.0, 1.75),
    ("sqrt(x - 1)", lambda x: np.sqrt(x - 0.8), 1.0, 0.8),
])
def test_reachability_forms(feature, truth, start, value):
    rng = np.random.default_rng(2)
    x = rng.uniform(1.0, 3.0, (150, 1))
    out = tune_constants([feature], x, truth(x[:, 0]), ["x"])
    assert out.accepted
    assert out.constants == ((start, pytest.approx(value, abs=1e-6)),)


def test_redundant_constant_stays_and_identifiable_one_moves():
    rng = np.random.default_rng(3)
    X = rng.uniform(-2, 2, (200, 2))
    y = X[:, 0] * X[:, 1] / (1 + 0.37 * X[:, 0] ** 2)
    out = tune_constants(["x*y/(1 + 0.5*square(x))"], X, y, ["x", "y"])
    assert _constants(out.features[0]) == pytest.approx([0.37, 1.0])
    assert out.rmse < 1e-10


def test_argument_scale_is_inserted_and_removed_when_unmoved():
    t, y = _decay()
    out = tune_constants(["exp(0 - t)", "t"], t, y, ["t"])
    assert out.accepted and "0.73" in out.features[0].to_string(precision=6)
    assert out.features[1] == parse("t", ["t"])
    plain = tune_constants(["exp(0 - t)"], t, y, ["t"], scale_arguments=False)
    assert plain.reason == "no constants" and not plain.accepted


def test_a_tuning_that_would_switch_a_protected_branch_is_not_taken():
    x = np.linspace(1.0, 3.0, 100)[:, None]
    y = np.sqrt(x[:, 0] - 0.8)
    out = tune_constants(["sqrt(x - 2)"], x, y, ["x"])
    # moving 2 towards 0.8 crosses rows with x < 2: |x - c| would change branch there
    c = out.constants[0][1] if out.accepted else 2.0
    assert c >= 2.0 - 1e-12 or np.all(x[:, 0] - c < 0) or np.all(x[:, 0] - c > 0)
    assert np.array_equal(np.sign(x[:, 0] - c), np.sign(x[:, 0] - 2.0))


def test_no_constants_and_exact_models_come_back_unchanged():
    X = np.linspace(-1, 1, 30)[:, None]
    out = tune_constants(["x"], X, 3 * X[:, 0] + 1, ["x"])
    assert not out.accepted and out.features == (parse("x", ["x"]),)
    out = tune_constants(["x*cos(x)"], X, X[:, 0] * np.cos(X[:, 0]), ["x"])
    assert not out.accepted and out.rmse < 1e-12


def _model(draw_consts):
    a, b = draw_consts
    return [f"sin({a}*x + y)", f"x/(square(y) + {abs(b) + 0.1})", f"exp({b}*x)"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), st.tuples(st.floats(-2, 2),
       st.floats(-2, 2)), st.integers(0, 2**16), st.floats(0.0, 0.5))
def test_tuning_is_never_worse_and_keeps_every_guard(start, truth, seed, noise):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.5, 1.5, (60, 2))
    features = [parse(f, ["x", "y"]) for f in _model(start)]
    target = LinearModel(0.3, [1.0, -0.5, 0.7], _model(truth), ["x", "y"])
    y = target.predict(X) + noise * rng.standard_normal(60)
    out = tune_constants(features, X, y, ["x", "y"], max_evaluations=20)
    assert out.rmse <= out.rmse_before
    tuned = LinearModel(out.intercept, out.coefficients, out.features, ["x", "y"])
    pred = tuned.predict(X)
    assert np.all(np.isfinite(pred))
    assert np.sqrt(np.mean((y - pred) ** 2)) == pytest.approx(out.rmse, rel=1e-6, abs=1e-12)
    # the denominator keeps its sign on every row
    den = [f.args[1] for f in out.features if getattr(f, "function", "") == "/"]
    if den:
        from symid.expr import compile_trees
        values = compile_trees(den, ["x", "y"]).evaluate(X)[0]
        assert np.all(values > 0)


def test_a_feature_constant_to_rounding_gets_no_coefficient():
    # exp(2e-16*x) varies by rounding only; fitting it made -4.4e13*exp(1e-15*x) + 4.4e13,
    # whose predictions differ from the reported fit by 6e-4
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.5, 1.5, (60, 2))
    features = [parse(f, ["x", "y"]) for f in _model((0.0, 2.220446049250313e-16))]
    y = LinearModel(0.3, [1.0, -0.5, 0.7], _model((0.0, 0.0)), ["x", "y"]).predict(X)
    y = y + 0.5 * rng.standard_normal(60)
    out = tune_constants(features, X, y, ["x", "y"], max_evaluations=20)
    tuned = LinearModel(out.intercept, out.coefficients, out.features, ["x", "y"])
    assert np.sqrt(np.mean((y - tuned.predict(X)) ** 2)) == pytest.approx(out.rmse, rel=1e-9)
    assert np.max(np.abs(out.coefficients)) < 1e3 and abs(out.intercept) < 1e3


def test_bad_input_is_named():
    X = np.zeros((5, 1))
    with pytest.raises(ValueError, match=r"X must have shape \(n_samples, 2\)"):
        tune_constants(["x"], X, np.zeros(5), ["x", "y"])
    with pytest.raises(ValueError, match=r"y must have shape \(5,\)"):
        tune_constants(["x"], X, np.zeros(4), ["x"])
    X[3, 0] = np.nan
    with pytest.raises(ValueError, match="X has a non-finite value at row 3, column 'x'"):
        tune_constants(["x"], X, np.zeros(5), ["x"])
    with pytest.raises(ValueError, match="not one"):
        tune_constants("x", np.zeros((5, 1)), np.zeros(5), ["x"])
    with pytest.raises(ValueError, match="max_evaluations"):
        tune_constants(["x"], np.zeros((5, 1)), np.zeros(5), ["x"], max_evaluations=0)
    with pytest.raises(ValueError, match="unknown|not among|variable"):
        tune_constants(["z + 1"], np.zeros((5, 1)), np.zeros(5), ["x"])
    with pytest.raises(ValueError, match="must be a LinearModel"):
        tune_model("y = x", np.zeros((5, 1)), np.zeros(5))
    with pytest.raises(ValueError, match="tune_constants"):
        SNGPRegressor(tune_constants="yes").fit(np.zeros((5, 1)), np.arange(5.0))


def test_tuned_model_round_trips_through_json(tmp_path):
    t, y = _decay(noise=0.01, seed=4)
    model = LinearModel(0.0, [1.0], ["exp(-(0.5*t))"], ["t"], target="q")
    tuned = tune_model(model, t, y)
    assert tuned is not model and tuned.metadata["constants_tuned"]["rmse_after"] < 0.02
    tuned.save(tmp_path / "m.json")
    back = load(tmp_path / "m.json")
    assert np.allclose(back.predict(t), tuned.predict(t), rtol=0, atol=1e-12)
    assert back.to_string() == tuned.to_string()
    same = tune_model(tuned, t, y)          # nothing left to gain: the model itself
    assert same is tuned or same.metadata["constants_tuned"]["rmse_after"] <= \
        tuned.metadata["constants_tuned"]["rmse_after"]


@pytest.mark.parametrize("cls, kw", [
    (SNGPRegressor, {"population_size": 60, "n_epochs": 4, "epoch_length": 200}),
    (MGGPRegressor, {"population_size": 60, "n_generations": 15}),
])
def test_estimators_tune_and_are_never_worse_than_without(cls, kw):
    t, y = _decay(noise=0.0, seed=5, n=60)
    kw = {**kw, "functions": "+,-,*,exp", "random_state": 0, "validation_fraction": 0}
    off = cls(tune_constants=False, **kw).fit(t, y)
    on = cls(tune_constants=True, **kw).fit(t, y)
    assert off.results_[0].tuning is None
    info = on.results_[0].tuning
    assert info["n_tuned"] >= 1 and info["rmse_after"] <= info["rmse_before"]
    assert on.rmse_ <= off.rmse_ * (1 + 1e-9)

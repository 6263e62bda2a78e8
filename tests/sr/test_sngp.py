"""SNGPRegressor: scikit-learn contract, determinism, structure recovery, export."""

import re

import numpy as np
import pandas as pd
import pytest
import sympy

import symid
from symid import LinearModel, SNGPRegressor
from symid.expr import resolve_functions
from symid.sr import SNGPConfig, run_sngp

TS = 0.05
STATE = ["x", "y", "phi"]
COLUMNS = ["x", "y", "phi", "vf", "va"]


def _small(**kw):
    return SNGPRegressor(**{"population_size": 40, "n_epochs": 2, "epoch_length": 200,
                            "random_state": 0, **kw})


# ------------------------------------------------------------ unicycle robot
def unicycle_samples(rng, n):
    return pd.DataFrame({
        "x": rng.uniform(-1, 1, n),
        "y": rng.uniform(-1, 1, n),
        "phi": rng.uniform(-np.pi, np.pi, n),
        "vf": rng.uniform(-1, 1, n),
        "va": rng.uniform(-np.pi / 2, np.pi / 2, n),
    })


def unicycle_next(frame, name):
    """The discrete-time unicycle: x' = x + Ts vf cos(phi), y' = y + Ts vf sin(phi), ..."""
    if name == "x":
        out = frame.x + TS * frame.vf * np.cos(frame.phi)
    elif name == "y":
        out = frame.y + TS * frame.vf * np.sin(frame.phi)
    else:
        out = frame.phi + TS * frame.va
    return out.rename(f"{name}_next")


EXPECTED_VARIABLES = {"x": {"x", "vf", "phi"}, "y": {"y", "vf", "phi"}, "phi": {"phi", "va"}}


@pytest.fixture(scope="module")
def unicycle_fits():
    """Default-settings fits from 24 noise-free samples: 3 seeds x 3 state variables."""
    fits = {}
    for seed in (0, 1, 2):
        rng = np.random.default_rng(seed)
        train = unicycle_samples(rng, 24)
        test = unicycle_samples(rng, 1000)
        for name in STATE:
            est = SNGPRegressor(random_state=seed).fit(train, unicycle_next(train, name))
            fits[seed, name] = (est, train, test)
    return fits


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("name", STATE)
def test_unicycle_structure_is_recovered(unicycle_fits, seed, name):
    est, _, test = unicycle_fits[seed, name]
    rmse = float(np.sqrt(np.mean((est.predict(test) - unicycle_next(test, name)) ** 2)))
    assert rmse < 1e-8, est.equation_
    used = {str(s) for s in est.sympy().free_symbols}
    assert used == EXPECTED_VARIABLES[name], est.equation_


@pytest.mark.parametrize("name", STATE)
def test_fitted_attributes(unicycle_fits, name):
    est, train, _ = unicycle_fits[0, name]
    assert isinstance(est.model_, LinearModel)
    assert est.model_.variables == tuple(COLUMNS)
    assert est.model_.target == f"{name}_next"
    assert isinstance(est.equation_, str) and est.equation_.startswith(f"{name}_next = ")
    for var in EXPECTED_VARIABLES[name]:
        assert re.search(rf"\b{var}\b", est.equation_), est.equation_
    assert est.complexity_ == est.model_.complexity > 0
    assert est.history_.ndim == 1 and est.history_.size >= 1
    assert np.all(np.diff(est.history_) <= 0)
    assert est.n_features_in_ == 5
    np.testing.assert_array_equal(est.feature_names_in_, COLUMNS)
    assert est.rmse_ < 1e-10
    assert len(est.results_) == 1
    assert est.model_.metadata["n_samples"] == len(train)


@pytest.mark.parametrize("name", STATE)
def test_export_sympy_latex_save_load(unicycle_fits, name, tmp_path):
    est, _, test = unicycle_fits[1, name]
    predicted = est.predict(test)
    expr = est.sympy()
    assert isinstance(expr, sympy.Expr)
    symbols = [sympy.Symbol(c, real=True) for c in COLUMNS]
    lam = sympy.lambdify(symbols, expr, modules="numpy")
    from_sympy = np.broadcast_to(np.asarray(lam(*test[COLUMNS].to_numpy().T), float),
                                 predicted.shape)
    np.testing.assert_allclose(predicted, from_sympy, rtol=1e-12, atol=1e-12)
    tex = est.latex()
    assert isinstance(tex, str) and "phi" in tex
    path = tmp_path / f"{name}.json"
    est.save(path)
    loaded = symid.load(path)
    assert isinstance(loaded, LinearModel)
    np.testing.assert_array_equal(loaded.predict(test), predicted)
    np.testing.assert_array_equal(loaded.predict(test.to_numpy()), predicted)
    assert loaded.to_string() == est.model_.to_string()


def test_array_input_names_variables_x0_etc():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (30, 2))
    y = 3.0 * X[:, 0] * np.cos(X[:, 1])
    est = SNGPRegressor(population_size=100, random_state=0).fit(X, y)
    assert est.model_.variables == ("x0", "x1")
    assert not hasattr(est, "feature_names_in_")
    assert "x0" in est.equation_ and est.equation_.startswith("y = ")
    assert est.score(X, y) > 0.999999


# --------------------------------------------------------------- determinism
def _problem(seed=3, n=30):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    y = np.sin(X[:, 0]) * X[:, 1] + 0.3 * X[:, 2] ** 2 + 0.1 * np.cos(3 * X[:, 2])
    return X, y


def test_same_seed_same_model():
    X, y = _problem()
    a = _small(n_epochs=4).fit(X, y)
    b = _small(n_epochs=4).fit(X, y)
    assert a.equation_ == b.equation_
    assert a.model_.features == b.model_.features
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    np.testing.assert_array_equal(a.history_, b.history_)
    c = _small(n_epochs=4, random_state=np.random.default_rng(0)).fit(X, y)
    d = _small(n_epochs=4, random_state=np.random.default_rng(0)).fit(X, y)
    np.testing.assert_array_equal(c.predict(X), d.predict(X))


def test_different_seeds_explore_differently():
    X, y = _problem()
    fits = [_small(random_state=s).fit(X, y) for s in range(4)]
    assert len({f.n_evaluations_ for f in fits}) > 1 or len({f.equation_ for f in fits}) > 1


def test_restarts_do_not_depend_on_n_jobs():
    X, y = _problem()
    # the papers' rule (no front): model_ is the best restart's model as it is
    serial = _small(n_restarts=3, n_jobs=1, random_state=7, validation_fraction=0).fit(X, y)
    threads = _small(n_restarts=3, n_jobs=2, random_state=7, validation_fraction=0).fit(X, y)
    assert serial.equation_ == threads.equation_
    np.testing.assert_array_equal(serial.predict(X), threads.predict(X))
    assert len(serial.results_) == len(threads.results_) == 3
    for a, b in zip(serial.results_, threads.results_, strict=True):
        assert a.features == b.features and a.rmse == b.rmse
    assert serial.rmse_ == min(r.rmse for r in serial.results_)


def test_restarts_pick_the_best_run():
    X, y = _problem()
    est = _small(n_restarts=3, random_state=1, validation_fraction=0).fit(X, y)
    best = min(est.results_, key=lambda r: (r.rmse, r.complexity))
    assert est.rmse_ <= best.rmse + 1e-10 * np.std(y)


def test_max_depth_one_means_no_nonlinear_features():
    X, y = _problem()
    try:
        est = _small(max_depth=1).fit(X, y)
    except ValueError as exc:      # rejecting max_depth=1 would be fine too
        assert "max_depth" in str(exc)
        return
    assert all(f.depth <= 1 for f in est.model_.features), est.equation_


def test_max_depth_is_respected():
    X, y = _problem()
    for depth in (2, 3):
        est = _small(max_depth=depth, n_epochs=3).fit(X, y)
        assert all(f.depth <= depth for f in est.model_.features), est.equation_


def test_saved_model_predicts_on_training_frame_with_unusual_column_names(tmp_path):
    rng = np.random.default_rng(0)
    frame = pd.DataFrame(rng.uniform(-1, 1, (30, 3)), columns=["pos x", "sin", "2nd"])
    y = frame["pos x"] * np.cos(frame["sin"])
    est = SNGPRegressor(population_size=50, random_state=0).fit(frame, y)
    expected = est.predict(frame)
    est.save(tmp_path / "m.json")
    np.testing.assert_array_equal(symid.load(tmp_path / "m.json").predict(frame), expected)


def test_unusual_column_names_become_valid_variables():
    rng = np.random.default_rng(0)
    frame = pd.DataFrame(rng.uniform(-1, 1, (30, 3)), columns=["pos x", "sin", "2nd"])
    y = frame["pos x"] * np.cos(frame["sin"])
    est = SNGPRegressor(population_size=50, random_state=0).fit(frame, y)
    assert len(set(est.model_.variables)) == 3
    assert all(v.isidentifier() for v in est.model_.variables)
    np.testing.assert_allclose(est.predict(frame), y, atol=1e-9)
    np.testing.assert_array_equal(est.model_.predict(frame.to_numpy()), est.predict(frame))


def test_interrupt_keeps_the_best_model_so_far():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, size=(60, 2))
    y = np.sin(3 * X[:, 0]) * np.exp(X[:, 1]) + 0.01 * rng.standard_normal(60)
    calls = []

    def progress(epoch, n_epochs, rmse):
        calls.append(rmse)
        if epoch == 2:
            raise KeyboardInterrupt

    config = SNGPConfig.build(opcodes=tuple(f.opcode for f in resolve_functions("+,-,*,sin,cos")),
                        population_size=60, n_epochs=10, epoch_length=300)
    result = run_sngp(X, y, ["a", "b"], config, np.random.default_rng(0), progress)
    assert result.stopped_by == "interrupted"
    assert len(result.history) == 2 and len(calls) == 2
    assert result.rmse <= result.history[-1] * (1 + 1e-9) + 1e-12
    assert result.rmse < np.std(y)


# ------------------------------------------------------------------ prior features
def _robot_frame(n, seed, noise=0.0):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame(rng.uniform(-1, 1, size=(n, 3)), columns=["x", "phi", "vf"])
    y = X.x + 0.05 * X.vf * np.cos(X.phi) + noise * rng.standard_normal(n)
    return X, y


def test_prior_feature_is_in_every_model_and_written_in_the_users_variables():
    X, y = _robot_frame(24, 0)
    est = SNGPRegressor(random_state=0, n_features=1, n_epochs=5,
                        prior_features=["vf*cos(phi)"]).fit(X, y)
    assert "vf*cos(phi)" in est.equation_.replace(" ", "")
    assert "_prior" not in est.equation_ and est.model_.variables == ("x", "phi", "vf")
    Xt, yt = _robot_frame(200, 1)
    assert np.sqrt(np.mean((est.predict(Xt) - yt) ** 2)) < 1e-8
    # a useless prior feature stays, with its (here negligible) least-squares coefficient
    junk = SNGPRegressor(random_state=0, n_epochs=3, prior_features="sin(3*phi)*x").fit(X, y)
    assert any("sin(3.0 * phi)" in str(f) for f in junk.model_.features), junk.model_.features


def test_prior_features_are_checked_and_deterministic():
    X, y = _robot_frame(24, 0)
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['va'\]"):
        SNGPRegressor(prior_features=["va*x"], n_epochs=1).fit(X, y)
    with pytest.raises(ValueError, match="not finite"):
        SNGPRegressor(prior_features=["sqrt(x - 2)"], n_epochs=1).fit(X, y)
    with pytest.raises(ValueError, match="prior_features"):
        SNGPRegressor(prior_features=3.0, n_epochs=1).fit(X, y)
    a = SNGPRegressor(random_state=4, n_epochs=2, prior_features=["vf*cos(phi)"]).fit(X, y)
    b = SNGPRegressor(random_state=4, n_epochs=2, prior_features=["vf*cos(phi)"]).fit(X, y)
    assert a.equation_ == b.equation_

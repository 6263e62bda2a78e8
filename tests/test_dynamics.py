"""State-space and NARX models: recovery, Eq. (4), simulation, Jacobians, bad input."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression

import symid
from symid.data import Dataset
from symid.dynamics import NARXModel, StateSpaceModel
from symid.integrate import SimulationDiverged
from symid.systems import MobileRobot


def _linear_data(seed=0, n_seq=2, n=40, a=0.9, b=0.5):
    rng = np.random.default_rng(seed)
    frames = []
    for s in range(n_seq):
        u = rng.uniform(-1, 1, n)
        x = np.zeros(n)
        x[0] = rng.uniform(-1, 1)
        for k in range(n - 1):
            x[k + 1] = a * x[k] + b * u[k]
        frames.append(pd.DataFrame({"sequence": s, "x": x, "u": u}))
    return Dataset(pd.concat(frames), states=["x"], inputs=["u"], Ts=0.1, sequence="sequence")


ENGINES = {"sngp": symid.SNGPRegressor, "mggp": symid.MGGPRegressor}


@pytest.mark.parametrize("engine", sorted(ENGINES))
@pytest.mark.parametrize("target", ["next", "delta", "derivative"])
def test_mobile_robot_structure_recovered_from_a_short_log(target, engine):
    data = MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)
    model = StateSpaceModel(ENGINES[engine](random_state=1), target=target).fit(data)
    fresh = MobileRobot().collect("random", seed=99, n_sequences=2, n_steps=50)
    # Euler data: the next/delta models are exact; the derivative model integrated by
    # Euler reproduces the same map
    for var, err in model.rmse_step(fresh).items():
        assert err < 1e-8, (var, model.equations()[var])
    assert max(model.rmse_sim_full(fresh).values()) < 1e-6


def test_rmse_sim_feeds_back_only_the_modelled_variable():
    # a model that is off by 0.1 in x every step: RMSE_sim accumulates, one-step does not
    frame = pd.DataFrame({"x": np.zeros(5), "y": np.arange(5.0), "u": np.zeros(5)})
    data = Dataset(frame, states=["x", "y"], inputs=["u"], Ts=1.0)

    class Biased:
        def fit(self, X, y):
            return self

        def predict(self, X):
            return np.asarray(X)[:, 0] + (0.1 if X.columns[0] == "x" else 1.0)

        def get_params(self, deep=True):
            return {}

    model = StateSpaceModel(Biased(), model_inputs={"x": ["x", "u"], "y": ["y", "u"]})
    model.fit(data)
    assert np.isclose(model.rmse_step(data)["x"], 0.1)
    expected = np.sqrt(np.mean((0.1 * np.arange(1, 5)) ** 2))
    assert np.isclose(model.rmse_sim(data, "x"), expected)
    assert np.isclose(model.rmse_sim(data, "y"), 0.0)  # y = y + 1 is exact


def test_rmse_sim_wraps_angle_errors():
    phi = (np.arange(20) * 0.4 + np.pi) % (2 * np.pi) - np.pi
    frame = pd.DataFrame({"phi": phi, "va": np.full(20, 8.0)})
    data = Dataset(frame, states=["phi"], inputs=["va"], Ts=0.05, angles=["phi"])
    model = StateSpaceModel(LinearRegression()).fit(data)
    assert model.rmse_sim(data, "phi") < 1e-9
    sim = model.simulate([phi[0]], np.full((19, 1), 8.0))
    assert np.all((sim >= -np.pi) & (sim < np.pi))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 15))
def test_simulate_is_repeated_predict_step(seed, n_steps):
    model = StateSpaceModel(LinearRegression(), target="delta").fit(_linear_data(seed % 100))
    rng = np.random.default_rng(seed)
    U = rng.uniform(-1, 1, (n_steps, 1))
    sim = model.simulate([0.3], U)
    x = np.array([0.3])
    for k in range(n_steps):
        x = model.predict_step(x, U[k])
        assert np.allclose(sim[k + 1], x, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_narx_recovers_a_second_order_linear_system(engine):
    rng = np.random.default_rng(0)
    n = 200
    u = rng.uniform(-1, 1, n)
    y = np.zeros(n)
    for k in range(1, n - 1):
        y[k + 1] = 1.5 * y[k] - 0.7 * y[k - 1] + 0.3 * u[k] + 0.1 * u[k - 1]
    data = Dataset(pd.DataFrame({"h": y, "u": u}), outputs=["h"], inputs=["u"], Ts=0.02)
    model = NARXModel(ny=2, nu=2, regressor=ENGINES[engine](random_state=0)).fit(data)
    assert model.regressor_names_ == ("h", "h_1", "u", "u_1")
    assert model.rmse_sim(data, "h") < 1e-8
    assert model.rmse_sim(data, "h", horizon=50) < 1e-8
    sim = model.simulate(y[:2, None], u[:-1, None])
    assert np.allclose(sim[:, 0], y, atol=1e-8)


def test_narx_horizon_restarts_from_data():
    data = _linear_data(0, n_seq=1, n=60)
    frame = data.to_frame().rename(columns={"x": "h"})
    out = Dataset(frame, outputs=["h"], inputs=["u"], Ts=0.1, time="t", sequence="sequence")

    class Zero:
        def fit(self, X, y):
            return self

        def predict(self, X):
            return np.zeros(len(X))

        def get_params(self, deep=True):
            return {}

    model = NARXModel(ny=1, nu=1, regressor=Zero(), target="delta").fit(out)
    # the model holds y constant: a horizon of one step is the one-step error
    assert np.isclose(model.rmse_sim(out, "h", horizon=1), model.rmse_step(out)["h"])
    assert model.rmse_sim(out, "h") > model.rmse_sim(out, "h", horizon=1)


def test_diverging_simulation_names_step_and_variable():
    data = _linear_data(0, a=3.0, b=0.0)
    model = StateSpaceModel(LinearRegression()).fit(data)
    with pytest.raises(SimulationDiverged, match=r"step \d+: 'x'"), np.errstate(all="ignore"):
        model.simulate([1.0], np.zeros((2000, 1)))


def test_bad_input_messages():
    data = _linear_data(0)
    with pytest.raises(TypeError, match="Dataset"):
        StateSpaceModel(LinearRegression()).fit(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="target must be one of"):
        StateSpaceModel(LinearRegression(), target="future").fit(data)
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['z'\]"):
        StateSpaceModel(LinearRegression(), states=["z"]).fit(data)
    with pytest.raises(ValueError, match="integrator"):
        StateSpaceModel(LinearRegression(), integrator="leapfrog").fit(data)
    model = StateSpaceModel(LinearRegression()).fit(data)
    with pytest.raises(ValueError, match="width"):
        model.predict_step(np.zeros((3, 2)), np.zeros((3, 1)))
    with pytest.raises(AttributeError, match="not fitted"):
        StateSpaceModel().equations()
    with pytest.raises(TypeError, match="no pickle"):
        model.save("never-written.json")
    with pytest.raises(ValueError, match="ny must be"):
        NARXModel(ny=0).fit(data)
    with pytest.raises(ValueError, match="has 3 sample"):
        NARXModel(ny=3, nu=1, regressor=LinearRegression()).fit(_linear_data(0, n=3))


def test_partial_model_cannot_simulate_the_whole_state():
    data = MobileRobot().collect("random", seed=0)
    model = StateSpaceModel(LinearRegression(), states=["phi"],
                            model_inputs={"phi": ["phi", "va"]}).fit(data)
    assert model.rmse_sim(data, "phi") < 1e-9
    assert model.predictors_["phi"].columns == ("phi", "va")
    with pytest.raises(ValueError, match="no model"):
        model.simulate([0, 0, 0], [[0.1, 0.1]])


def test_saved_dynamic_model_loads_and_shows(tmp_path):
    data = MobileRobot().collect("random", seed=0)
    model = StateSpaceModel(symid.SNGPRegressor(random_state=0, n_epochs=3)).fit(data)
    path = tmp_path / "robot.json"
    model.save(path)
    loaded = symid.load(path)
    assert isinstance(loaded, StateSpaceModel)
    assert loaded.equations() == model.equations()
    assert loaded.rmse_sim(data) == model.rmse_sim(data)
    A1, B1 = model.jacobian([[0.1, 0.2, 0.3]], [[0.4, 0.5]])
    A2, B2 = loaded.jacobian([[0.1, 0.2, 0.3]], [[0.4, 0.5]])
    assert np.array_equal(A1, A2) and np.array_equal(B1, B2)


def test_divergence_error_survives_pickling():
    import pickle

    err = pickle.loads(pickle.dumps(SimulationDiverged(7, "omega", "model")))
    assert (err.step, err.variable) == (7, "omega") and "step 7" in str(err)


def test_jacobian_of_a_model_with_sign_and_protected_functions():
    from symid.systems import make

    data = make("pendulum").collect("random-5s", seed=0)
    est = symid.SNGPRegressor(functions="+,-,*,sin,cos,sign,log,sqrt,/", random_state=0,
                              n_epochs=4)
    model = StateSpaceModel(est, target="derivative", integrator="rk4", substeps=2).fit(data)
    X = np.array([[0.3, 1.5], [-1.0, -2.0], [2.0, 0.7], [-0.2, 4.0]])
    U = np.array([[0.5], [-1.0], [1.5], [0.0]])
    A, B = model.jacobian(X, U)
    assert np.all(np.isfinite(A)) and np.all(np.isfinite(B))
    def fd(h):
        return (model.predict_step(X + [h, 0], U) - model.predict_step(X - [h, 0], U)) / (2 * h)

    # compare where the model is smooth around the point (two step sizes agree); a sign
    # or protected-division kink inside the step makes finite differences meaningless
    smooth = np.all(np.isclose(fd(1e-5), fd(1e-6), rtol=1e-4, atol=1e-7), axis=1)
    assert smooth.any()
    assert np.allclose(A[smooth, :, 0], fd(1e-6)[smooth], rtol=1e-3, atol=1e-5)


# ------------------------------------------------------------ angles as sine and cosine
def _encoded_robot(target="derivative", **kw):
    data = MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)
    est = symid.SNGPRegressor(random_state=1, n_epochs=4)
    return data, StateSpaceModel(est, target=target, angle_encoding="sincos", **kw).fit(data)


@pytest.mark.parametrize("target", ["delta", "derivative"])
def test_encoded_angles_give_models_periodic_in_the_angle(target):
    data, model = _encoded_robot(target)
    for name, p in model.predictors_.items():
        assert p.is_symbolic and p.columns == ("x", "y", "phi", "vf", "va")
        assert p.model.variables == p.columns, name      # rewritten in phi itself
        assert "sin_phi" not in model.equations()[name]
    X = np.array([[0.1, -0.2, 3.0], [0.3, 0.4, -2.5]])
    U = np.array([[0.5, 0.2], [-0.3, 0.4]])
    turned = X + np.array([0.0, 0.0, 2 * np.pi])
    np.testing.assert_allclose(model.predict_step(turned, U), model.predict_step(X, U),
                               atol=1e-12)
    A, B = model.jacobian(X, U)
    A2, B2 = model.jacobian(turned, U)
    np.testing.assert_allclose(A2, A, atol=1e-9)
    fresh = MobileRobot().collect("random", seed=99, n_sequences=2, n_steps=50)
    assert max(model.rmse_step(fresh).values()) < 1e-3


def test_encoded_model_with_midpoint_differences_saves_and_loads(tmp_path):
    data, model = _encoded_robot(derivative="midpoint", integrator="rk4")
    path = tmp_path / "robot.json"
    model.save(path)
    loaded = symid.load(path)
    assert loaded.equations() == model.equations()
    X, U = np.array([[0.1, 0.2, 3.1]]), np.array([[0.5, 0.3]])
    np.testing.assert_array_equal(loaded.predict_step(X, U), model.predict_step(X, U))


def test_angle_encoding_settings_are_checked():
    data = MobileRobot().collect("random", seed=3, n_sequences=1, n_steps=20)
    with pytest.raises(ValueError, match="angle_encoding='sincos' needs target"):
        StateSpaceModel(angle_encoding="sincos").fit(data)
    with pytest.raises(ValueError, match="angle_encoding"):
        StateSpaceModel(angle_encoding="polar", target="delta").fit(data)
    with pytest.raises(TypeError, match="needs a symbolic regressor"):
        StateSpaceModel(LinearRegression(), target="delta", angle_encoding="sincos").fit(data)
    # a dataset without angles: the setting changes nothing
    lin = _linear_data()
    plain = StateSpaceModel(symid.SNGPRegressor(random_state=0, n_epochs=2), target="delta")
    coded = StateSpaceModel(symid.SNGPRegressor(random_state=0, n_epochs=2), target="delta",
                            angle_encoding="sincos")
    assert plain.fit(lin).equations() == coded.fit(lin).equations()


def test_an_autonomous_model_simulates_without_inputs():
    # a harmonic oscillator logged with no input: the exact linear map is recovered and
    # the free run follows the log; a missing input array is refused with the shape to use
    t = np.arange(200) * 0.05
    data = Dataset.from_arrays(np.c_[np.cos(t), -np.sin(t)], Ts=0.05, states=["a", "b"])
    model = StateSpaceModel(LinearRegression()).fit(data)
    run = model.simulate([1.0, 0.0], np.zeros((50, 0)))
    np.testing.assert_allclose(run[:, 0], np.cos(t[:51]), atol=1e-9)
    assert max(model.rmse_sim_full(data).values()) < 1e-9
    with pytest.raises(ValueError, match=r"no inputs.*\(n_steps, 0\)"):
        model.simulate([1.0, 0.0], 10)

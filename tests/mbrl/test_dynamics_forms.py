"""symid.mbrl's model forms: discrete, continuous, and the choice between them on the log."""

import numpy as np
import pytest
from sklearn.dummy import DummyRegressor

from symid.dynamics import StateSpaceModel
from symid.mbrl import DYNAMICS, dynamic_model, fit_dynamics, form_score
from symid.sr import SNGPRegressor
from symid.systems import CartPole, MobileRobot


def small_sngp(seed=0):
    return SNGPRegressor(population_size=100, n_epochs=4, epoch_length=300, random_state=seed)


def test_form_score_is_zero_when_exact_and_one_for_no_change():
    data = MobileRobot().collect("random", seed=0, n_sequences=2, n_steps=30)
    still = StateSpaceModel(DummyRegressor(strategy="constant", constant=0.0),
                            target="delta").fit(data)
    assert form_score(still, data) == pytest.approx(1.0)
    exact = StateSpaceModel(small_sngp(), target="next").fit(data)   # Euler data: exact
    assert form_score(exact, data) < 1e-6


def test_auto_keeps_the_discrete_form_of_a_discrete_map():
    data = MobileRobot().collect("random", seed=1, n_sequences=2, n_steps=30)
    model, form, scores = fit_dynamics("auto", small_sngp(), 0, data)
    assert set(scores) == set(DYNAMICS)
    assert form == "discrete" and model.target == "next"


@pytest.mark.parametrize("ratio, kept", [(0.5, "continuous"), (0.74, "continuous"),
                                         (0.76, "discrete"), (1.2, "discrete")])
def test_auto_keeps_the_discrete_form_unless_the_continuous_is_clearly_better(
        monkeypatch, ratio, kept):
    import symid.mbrl._dynamics as forms

    monkeypatch.setattr(forms, "form_score", lambda model, data: (
        ratio * 0.2 if model.target == "derivative" else 0.2))
    data = MobileRobot().collect("random", seed=1, n_sequences=1, n_steps=20)
    tiny = SNGPRegressor(population_size=30, n_epochs=1, epoch_length=50, random_state=0)
    assert forms.PREFER_MARGIN == 0.75
    assert fit_dynamics("auto", tiny, 0, data)[1] == kept


def test_auto_takes_the_continuous_form_of_a_coarsely_sampled_cart_pole():
    # PILCO's cart-pole at 0.1 s: no map of a few terms is close, the RK4-integrated
    # field from midpoint differences is
    data = CartPole().collect("random", seed=2, n_sequences=4, n_steps=40)
    model, form, scores = fit_dynamics("auto", small_sngp(), 0, data)
    assert form == "continuous", scores
    assert scores["continuous"] < 0.7 * scores["discrete"]
    fresh = CartPole().collect("random", seed=7, n_sequences=4, n_steps=40)
    assert form_score(model, fresh) < 0.5
    assert model.target == "derivative" and model.angle_encoding == "sincos"


def test_a_regressor_that_is_not_symbolic_sees_the_angles_as_they_are():
    model = dynamic_model("continuous", DummyRegressor(), 0)
    assert model.angle_encoding == "raw" and model.derivative == "midpoint"
    with pytest.raises(ValueError, match="one form"):
        dynamic_model("auto", None, 0)
    with pytest.raises(ValueError, match="unknown dynamics"):
        fit_dynamics("chaotic", None, 0, None)


def test_form_score_integrates_the_whole_field_over_the_step():
    # per-state one-step errors (the other states from the log) would hold theta_dot still
    # while theta moves; the planner's prediction moves every state
    data = CartPole().collect("random", seed=2, n_sequences=2, n_steps=30)
    model = dynamic_model("continuous", small_sngp(), 0).fit(data)
    X, Y = data.transitions("next")
    pred = model.predict_step(X[list(data.states)].to_numpy(), X[["u"]].to_numpy())
    change = Y.to_numpy() - X[list(data.states)].to_numpy()
    err = pred - Y.to_numpy()
    err[:, 2] = (err[:, 2] + np.pi) % (2 * np.pi) - np.pi
    change[:, 2] = (change[:, 2] + np.pi) % (2 * np.pi) - np.pi
    expected = np.mean(np.sqrt((err ** 2).mean(0)) / np.sqrt((change ** 2).mean(0)))
    assert form_score(model, data) == pytest.approx(expected)

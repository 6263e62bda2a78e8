"""The pendulum simulator: purity, integration order, energy, friction, protocols."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from symid.systems._base import describe_params
from symid.systems._pendulum import (
    PHYSICAL_FEATURES,
    Pendulum,
    PendulumParams,
    advance,
    dynamics,
    physical_features,
)
from symid.systems._registry import system_class

PARAMS = PendulumParams()
FRICTIONLESS = PendulumParams(b=0.0, c=0.0, K=0.0)   # K = 0: no back-EMF damping either


def _states(n):
    return arrays(float, (n, 2), elements=st.floats(-1, 1)).map(lambda a: a * [np.pi, 30.0])


def _inputs(n):
    return arrays(float, (n, 1), elements=st.floats(-2, 2))


# ------------------------------------------------------------------ dynamics
@settings(max_examples=40, deadline=None)
@given(_states(6), _inputs(6))
def test_batch_equals_per_sample(X, U):
    batch = dynamics(X, U, PARAMS)
    single = np.array([dynamics(x, u, PARAMS) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    grid = dynamics(X.reshape(2, 3, 2), U.reshape(2, 3, 1), PARAMS)
    np.testing.assert_allclose(grid.reshape(6, 2), batch, rtol=1e-12, atol=1e-12)
    stepped = advance(X, U, PARAMS, 10)
    one_by_one = np.array([advance(x, u, PARAMS, 10) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(stepped, one_by_one, rtol=1e-12, atol=1e-12)


def test_dynamics_and_step_are_pure():
    X = np.array([[0.3, -2.0], [2.5, 0.0], [-1.0, 7.0]])
    U = np.array([[1.0], [-2.0], [0.5]])
    X0, U0 = X.copy(), U.copy()
    first, stepped = dynamics(X, U, PARAMS), Pendulum().step(X, U)
    assert np.array_equal(first, dynamics(X, U, PARAMS))
    assert np.array_equal(stepped, Pendulum().step(X, U))
    assert np.array_equal(X, X0) and np.array_equal(U, U0)


def test_the_papers_equation():
    x, u = np.array([0.7, 3.0]), np.array([1.5])
    p = PARAMS
    expected = (p.K / p.R * 1.5 - p.m * p.g * p.l * np.sin(0.7) - p.b * 3.0
                - p.K ** 2 / p.R * 3.0 - p.c) / p.J
    np.testing.assert_allclose(dynamics(x, u, p), [3.0, expected], rtol=1e-14)


def test_constants_documented_and_registered():
    assert system_class("pendulum") is Pendulum
    rows = describe_params(PARAMS)
    assert [r[0] for r in rows] == ["Ts", "J", "K", "R", "m", "g", "l", "b", "c"]
    assert all(unit and source for _, _, unit, source in rows)
    assert Pendulum(c=0.0).params.c == 0.0 and Pendulum().params.c == 8.5e-4


def test_rk4_converges_at_fourth_order_without_coulomb_friction():
    params = PendulumParams(c=0.0)
    x, u = np.array([[2.0, 5.0], [-0.5, -12.0], [3.0, 20.0]]), np.array([[1.5], [-2.0], [0.0]])
    ref = advance(x, u, params, 1024)
    errors = [np.abs(advance(x, u, params, n) - ref).max() for n in (2, 4, 8)]
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def test_velocity_reversals_keep_fourth_order_with_coulomb_friction():
    # each of these stops or turns within one sampling period
    x, u = np.array([[0.3, 0.4], [1.0, -0.2], [-0.6, 1.0]]), np.array([[0.0], [0.0], [-1.0]])
    ref = advance(x, u, PARAMS, 2048)
    errors = [np.abs(advance(x, u, PARAMS, n) - ref).max() for n in (4, 8, 16)]
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 3.5), orders


def test_a_slow_pendulum_sticks_instead_of_creeping():
    # plain RK4 across sign(omega) holds omega at a spurious constant here
    X = Pendulum().simulate([0.0, 0.03], np.zeros((20, 1)))
    assert np.all(X[1:, 1] == 0.0) and np.all(X[1:, 0] == X[1, 0])


# ------------------------------------------------------------------ physics
@settings(max_examples=25, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-20, 20))
def test_energy_is_conserved_without_friction_and_input(alpha, omega):
    pendulum = Pendulum(FRICTIONLESS)
    X = pendulum.simulate([alpha, omega], np.zeros((100, 1)))
    energy = pendulum.energy(X)
    assert np.abs(energy - energy[0]).max() <= 1e-5 * max(energy[0], 1e-6)


@settings(max_examples=25, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-20, 20))
def test_friction_only_dissipates(alpha, omega):
    pendulum = Pendulum()
    energy = pendulum.energy(pendulum.simulate([alpha, omega], np.zeros((60, 1))))
    assert np.all(np.diff(energy) <= 1e-12)


def test_hanging_at_rest_is_an_equilibrium():
    pendulum = Pendulum()
    assert np.array_equal(dynamics([0.0, 0.0], [0.0], PARAMS), [0.0, 0.0])
    assert np.array_equal(pendulum.simulate([0.0, 0.0], np.zeros((200, 1))), np.zeros((201, 2)))


def test_a_swing_comes_to_rest_near_the_bottom():
    X = Pendulum().simulate([1.0, 0.0], np.zeros((200, 1)))   # 10 s
    c = PARAMS.c / (PARAMS.m * PARAMS.g * PARAMS.l)
    assert X[-1, 1] == 0.0 and abs(X[-1, 0]) <= np.arcsin(c)


def test_static_friction_holds_a_weak_motor():
    weakest = PARAMS.c * PARAMS.R / PARAMS.K                  # 0.15 V
    pendulum = Pendulum()
    held = pendulum.simulate([0.0, 0.0], np.full((100, 1), 0.9 * weakest))
    assert np.array_equal(held, np.zeros((101, 2)))
    moved = pendulum.simulate([0.0, 0.0], np.full((100, 1), 1.1 * weakest))
    assert moved[-1, 0] > 0.0


@pytest.mark.parametrize("u", [2.0, -2.0])
def test_max_voltage_cannot_swing_up_at_once(u):
    assert 2.0 * PARAMS.K / PARAMS.R < PARAMS.m * PARAMS.g * PARAMS.l
    X = Pendulum().simulate([0.0, 0.0], np.full((400, 1), u))
    assert np.abs(X[:, 0]).max() < np.pi / 2
    # the check is not vacuous: a motor 2.5 times stronger does go over the top
    strong = Pendulum(K=2.5 * PARAMS.K).simulate([0.0, 0.0], np.full((400, 1), u))
    assert np.abs(np.unwrap(strong[:, 0])).max() > np.pi


def test_true_equations_and_structure_match_the_dynamics():
    pendulum = Pendulum()
    rng = np.random.default_rng(0)
    X = rng.uniform([-np.pi, -30.0], [np.pi, 30.0], size=(50, 2))
    U = rng.uniform(-2, 2, size=(50, 1))
    text = pendulum.true_equations()["omega"]
    names = {"sin": np.sin, "sign": np.sign, "alpha": X[:, 0], "omega": X[:, 1], "u": U[:, 0]}
    np.testing.assert_allclose(eval(text, names), dynamics(X, U, PARAMS)[:, 1], rtol=1e-5)
    structure = pendulum.true_structure()
    coef = np.array([structure["omega"][f] for f in PHYSICAL_FEATURES])
    euler = X + PARAMS.Ts * dynamics(X, U, PARAMS)
    np.testing.assert_allclose(physical_features(X, U) @ coef, euler[:, 1], rtol=1e-12)
    alpha = structure["alpha"]["alpha"] * X[:, 0] + structure["alpha"]["omega"] * X[:, 1]
    np.testing.assert_allclose(alpha, euler[:, 0], rtol=1e-12)


# ------------------------------------------------------------------ protocols
def test_paper_protocol_shape_and_bounds():
    data = Pendulum().collect(seed=0)
    frame = data.frame
    assert data.n_samples == 101 and data.sequence_ids == [0] and data.Ts == 0.05
    X, Y = data.transitions()
    assert len(X) == len(Y) == 100
    assert data.states == ("alpha", "omega") and data.inputs == ("u",)
    assert data.angles == ("alpha",)
    assert frame["alpha"].between(-np.pi, np.pi, inclusive="left").all()
    assert frame["omega"].abs().max() <= 30.0
    assert frame["u"].abs().max() <= 2.0
    assert frame[["alpha", "omega"]].iloc[0].tolist() == [0.0, 0.0]     # hanging at rest
    assert frame["alpha"].abs().max() > 0.5                           # and it swings


@pytest.mark.parametrize("protocol", ["random-5s", "random"])
def test_protocols_are_seeded(protocol):
    pendulum = Pendulum()
    first = pendulum.collect(protocol, seed=3)
    assert first.frame.equals(pendulum.collect(protocol, seed=3).frame)
    assert not first.frame.equals(pendulum.collect(protocol, seed=4).frame)


def test_random_protocol_options():
    pendulum = Pendulum()
    data = pendulum.collect("random", seed=1, duration=2.0, n_sequences=3, start="uniform")
    assert data.n_samples == 3 * 41 and data.sequence_ids == [0, 1, 2]
    starts = data.frame.groupby("sequence")["omega"].first()
    assert starts.nunique() == 3
    held = pendulum.collect("random", seed=1, hold=10).frame["u"].to_numpy()
    assert len(np.unique(held)) == 10


def test_measurement_noise():
    pendulum = Pendulum()
    clean = pendulum.collect(seed=5).frame
    noisy = pendulum.collect(seed=5, noise_std=[0.01, 0.1]).frame
    assert np.array_equal(clean["u"], noisy["u"])                    # same run, noisy record
    error = noisy[["alpha", "omega"]].to_numpy() - clean[["alpha", "omega"]].to_numpy()
    error[:, 0] = (error[:, 0] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(error.std(axis=0), [0.01, 0.1], rtol=0.3)
    assert noisy["alpha"].between(-np.pi, np.pi, inclusive="left").all()


@pytest.mark.parametrize("options, message", [
    ({"duration": -1.0}, "duration"), ({"n_sequences": 0}, "n_sequences"),
    ({"start": "upright"}, "start"), ({"noise_std": -0.1}, "noise_std"),
])
def test_bad_protocol_options_are_named(options, message):
    with pytest.raises(ValueError, match=message):
        Pendulum().collect("random", seed=0, **options)


def test_unknown_option_is_refused():
    with pytest.raises(TypeError, match="duration"):
        Pendulum().collect("random-5s", seed=0, duration=10.0)

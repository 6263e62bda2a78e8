"""The Bebop 2 drone simulator: physics, purity, integration order, protocols, tracking."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from symid import integrate
from symid.systems._drone import (
    MAX_TILT,
    Drone,
    DroneParams,
    dynamics,
    figure8_reference,
    gray_box_features,
    square_reference,
)
from symid.systems._registry import make

PARAMS = DroneParams()
TILT = st.floats(-MAX_TILT, MAX_TILT)
PROTOCOL_LENGTHS = {"figure8": 160, "square": 250, "test-pitch": 200, "test-roll": 150}


def _states(n):
    lows = np.array([-3, -3, -1, -MAX_TILT, -MAX_TILT, -np.pi])
    return arrays(float, (n, 6), elements=st.floats(-1, 1)).map(lambda a: a * np.abs(lows))


def _inputs(n):
    highs = np.array([MAX_TILT, MAX_TILT, 1.0, 1.0])
    return arrays(float, (n, 4), elements=st.floats(-1, 1)).map(lambda a: a * highs)


# ------------------------------------------------------------------ dynamics
@settings(max_examples=40, deadline=None)
@given(_states(7), _inputs(7))
def test_batch_equals_per_sample(X, U):
    batch = dynamics(X, U, PARAMS)
    single = np.array([dynamics(x, u, PARAMS) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    grid = dynamics(X.reshape(7, 1, 6), U.reshape(7, 1, 4), PARAMS)
    assert grid.shape == (7, 1, 6)
    np.testing.assert_allclose(grid[:, 0], batch, rtol=1e-12, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(_states(1), _inputs(1))
def test_translational_dynamics_are_the_papers_equations(X, U):
    vx, vy, _, th, ph, ps = X[0]
    g, k = PARAMS.g, PARAMS.k_D
    vx_dot = g * np.cos(ps) * np.tan(th) / np.cos(ph) + g * np.sin(ps) * np.tan(ph) - k * vx
    vy_dot = g * np.sin(ps) * np.tan(th) / np.cos(ph) - g * np.cos(ps) * np.tan(ph) - k * vy
    rate = dynamics(X[0], U[0], PARAMS)
    np.testing.assert_allclose(rate[:2], [vx_dot, vy_dot], rtol=1e-12, atol=1e-12)


def test_dynamics_is_pure():
    X = np.array([[0.5, -0.2, 0.1, 0.1, -0.05, 1.0]])
    U = np.array([[0.1, 0.0, 0.3, -0.2]])
    X0, U0 = X.copy(), U.copy()
    first = dynamics(X, U, PARAMS)
    assert np.array_equal(first, dynamics(X, U, PARAMS))
    assert np.array_equal(X, X0) and np.array_equal(U, U0)
    drone = Drone()
    drone.step(X[0], U[0])
    assert np.array_equal(X, X0) and drone.params == PARAMS


def test_one_input_broadcasts_over_states():
    X = np.zeros((5, 6))
    out = dynamics(X, np.array([0.0, 0.0, 0.7, 0.0]), PARAMS)
    assert out.shape == (5, 6)
    assert np.all(out[:, 5] == 0.7)


def test_hover_keeps_zero_velocity_and_drag_decays_at_k_D():
    drone = Drone()
    hover = drone.simulate(np.zeros(6), np.zeros((20, 4)))
    assert np.all(hover == 0.0)
    x0 = np.array([1.0, -0.5, 0.0, 0.0, 0.0, 0.3])
    X = drone.simulate(x0, np.tile([0.0, 0.0, 0.0, 0.0], (40, 1)))
    t = 40 * drone.Ts
    decay = np.exp(-PARAMS.k_D * t)
    np.testing.assert_allclose(X[-1, :2], x0[:2] * decay, rtol=1e-8)
    np.testing.assert_allclose(X[:, 3:5], 0.0, atol=0.0)


@settings(max_examples=60, deadline=None)
@given(TILT, st.sampled_from([0.0, np.pi, -np.pi]))
def test_pitch_only_moves_along_x_when_heading_along_x(theta, psi):
    # prior knowledge b) of Sec. 5.2.3: 0 = f^vy(0, theta, 0, 0) = f^vy(0, theta, 0, pi)
    rate = dynamics([0.0, 0.0, 0.0, theta, 0.0, psi], [theta, 0, 0, 0], PARAMS)
    assert abs(rate[1]) < 1e-12
    expected = np.cos(psi) * PARAMS.g * np.tan(theta)
    assert rate[0] == pytest.approx(expected, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(TILT, st.sampled_from([0.0, np.pi]), st.sampled_from([np.pi / 2, -np.pi / 2]))
def test_prior_knowledge_invariants_hold(angle, psi_x, psi_y):
    # a) roll only: 0 = f^vx(0, 0, phi, 0 | pi), 0 = f^vy(0, 0, phi, +-pi/2)
    assert abs(dynamics([0, 0, 0, 0, angle, psi_x], np.zeros(4), PARAMS)[0]) < 1e-12
    assert abs(dynamics([0, 0, 0, 0, angle, psi_y], np.zeros(4), PARAMS)[1]) < 1e-12
    # b) pitch only: 0 = f^vx(0, theta, 0, +-pi/2)
    assert abs(dynamics([0, 0, 0, angle, 0, psi_y], np.zeros(4), PARAMS)[0]) < 1e-12


def test_attitude_and_climb_follow_their_commands():
    drone = Drone(tau_theta=0.1, tau_phi=0.2, tau_vz=0.4)     # one time constant each: 63 %
    for k, j, tau in ((2, 3, 0.1), (4, 4, 0.2), (8, 2, 0.4)):
        X = drone.simulate(np.zeros(6), np.tile([0.1, -0.1, 0.2, 0.5], (k, 1)))
        target = [0.5, 0.1, -0.1][[2, 3, 4].index(j)]
        assert X[-1, j] == pytest.approx(target * (1 - np.exp(-k * drone.Ts / tau)), rel=1e-5)
    X = drone.simulate(np.zeros(6), np.tile([0.1, -0.1, 0.2, 0.5], (100, 1)))
    np.testing.assert_allclose(X[-1, [3, 4, 2]], [0.1, -0.1, 0.5], atol=1e-5)
    assert X[-1, 5] == pytest.approx(0.2 * 100 * drone.Ts)


def test_gray_box_features_reproduce_the_drone_with_euler():
    rng = np.random.default_rng(3)
    X = Drone().initial_state(rng)[None].repeat(4, axis=0) * [1, 1, 1, 0.5, 0.5, 1]
    feats = gray_box_features(X)
    rates = dynamics(X, np.zeros(4), PARAMS)
    np.testing.assert_allclose(feats["vx"] @ [-PARAMS.k_D, 1.0], rates[:, 0], atol=1e-12)
    np.testing.assert_allclose(feats["vy"] @ [-PARAMS.k_D, 1.0], rates[:, 1], atol=1e-12)


def test_rk4_converges_at_fourth_order():
    drone = Drone()
    x0 = np.array([0.3, -0.2, 0.1, 0.15, -0.1, 0.4])
    u = np.array([-0.1, 0.15, 0.5, -0.3])
    horizon = 1.0

    def run(n):
        return integrate.step(drone.dynamics, x0, u, horizon, "rk4", n)

    exact = run(4096)
    errors = [np.max(np.abs(run(n) - exact)) for n in (16, 32, 64)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.6) & (orders < 4.4)), orders


def test_overrides_and_registry():
    assert make("drone").Ts == 0.05
    slow = Drone(k_D=0.5)
    assert slow.params.k_D == 0.5 and Drone().params.k_D == 0.28
    with pytest.raises(ValueError, match="no parameter"):
        Drone(k_d=0.3)
    assert "tan(theta)" in Drone().true_equations()["vx"]


# ------------------------------------------------------------------ protocols
@pytest.mark.parametrize("protocol", sorted(PROTOCOL_LENGTHS))
def test_protocol_lengths_columns_and_bounds(protocol):
    drone = Drone()
    data = drone.collect(protocol, seed=1)
    assert len(data) == PROTOCOL_LENGTHS[protocol]
    assert data.states == drone.state_names and data.inputs == drone.input_names
    assert set(data.angles) == {"theta", "phi", "psi"}
    assert data.Ts == drone.Ts
    frame = data.frame
    for name, (low, high) in zip(drone.input_names, drone.input_bounds, strict=True):
        assert frame[name].between(low - 1e-12, high + 1e-12).all(), name
    for name, (low, high) in zip(drone.state_names, drone.state_bounds, strict=True):
        assert frame[name].between(low - 1e-9, high + 1e-9).all(), name


@pytest.mark.parametrize("protocol", sorted(PROTOCOL_LENGTHS))
def test_same_seed_same_frame(protocol):
    drone = Drone()
    a = drone.collect(protocol, seed=5, noise_std=0.01).frame
    b = drone.collect(protocol, seed=5, noise_std=0.01).frame
    assert a.equals(b)
    c = drone.collect(protocol, seed=6, noise_std=0.01).frame
    assert not np.allclose(a[list(drone.state_names)], c[list(drone.state_names)])


@pytest.mark.parametrize("protocol", ["figure8", "square"])
def test_tracked_flights_differ_between_seeds_without_noise(protocol):
    drone = Drone()
    a, b = (drone.collect(protocol, seed=s).frame for s in (0, 1))
    assert not np.allclose(a["vx"], b["vx"])


def test_switching_tests_are_deterministic_without_noise():
    drone = Drone()
    a, b = (drone.collect("test-roll", seed=s).frame for s in (0, 1))
    assert a.equals(b)


def test_figure8_sequences_and_noise():
    drone = Drone()
    two = drone.collect("figure8", seed=0, n_sequences=2)
    assert len(two.sequence_ids) == 2 and len(two) == 320
    clean = drone.collect("figure8", seed=3).frame
    noisy = drone.collect("figure8", seed=3, noise_std=0.02).frame
    residual = (noisy["vx"] - clean["vx"]).to_numpy()
    assert 0.01 < residual.std() < 0.03
    assert np.array_equal(noisy["theta_c"], clean["theta_c"])


def test_pitch_test_moves_along_x_only_and_switches_every_30_steps():
    data = Drone().collect("test-pitch")
    frame = data.frame
    theta_c = frame["theta_c"].to_numpy()
    switches = np.flatnonzero(np.diff(theta_c) != 0) + 1
    assert list(switches[:3]) == [30, 60, 90]
    assert set(np.round(theta_c, 12)) == {round(MAX_TILT, 12), round(-MAX_TILT, 12)}
    assert np.all(frame["phi_c"] == 0) and np.all(frame["vy"] == 0)
    assert frame["vx"].abs().max() > 1.0


def test_roll_test_moves_along_y_only():
    frame = Drone().collect("test-roll").frame
    assert np.all(frame["theta_c"] == 0) and np.all(frame["vx"] == 0)
    # positive roll command pushes the drone towards -y when heading along +x
    first = frame.iloc[:30]
    assert first["phi_c"].gt(0).all() and first["vy"].iloc[-1] < -0.5


@settings(max_examples=5, deadline=None)
@given(st.floats(0.0, 2 * np.pi), st.floats(-0.5, 0.5))
def test_figure8_controller_tracks_the_path(phase, heading):
    drone = Drone()
    rng = np.random.default_rng(0)

    def reference(t):
        return figure8_reference(t, (1.5, 0.5), 8.0, phase)

    x0, pos0 = drone.start_on_path(reference, rng, heading)
    X, _, P = drone.fly(x0, pos0, reference, 320, heading)
    ref = np.array([reference(k * drone.Ts)[0] for k in range(len(P))])
    error = np.linalg.norm(P[:, :2] - ref[:, :2], axis=1)
    assert error.max() < 0.25           # a 3 m x 1 m eight
    assert np.abs(X[:, 5] - heading).max() < 0.06
    assert np.abs(P[:, 2] - 1.0).max() < 0.05


def test_square_controller_stays_near_the_square():
    drone = Drone()

    def reference(t):
        return square_reference(t, 2.0, 12.5, 0.0)

    _, _, P = drone.fly(np.zeros(6), reference(0.0)[0], reference, 250)
    ref = np.array([reference(k * drone.Ts)[0] for k in range(len(P))])
    error = np.linalg.norm(P[:, :2] - ref[:, :2], axis=1)
    assert error.max() < 0.5            # corners are cut; the path stays square-ish
    assert np.ptp(P[:, 0]) > 1.6 and np.ptp(P[:, 1]) > 1.6

"""The magman simulator: force law, purity, integration order, settling, training rule."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from symid import integrate
from symid.systems._magman import Magman, MagmanParams, coil_gains, dynamics, training_indices
from symid.systems._registry import make

PARAMS = MagmanParams()
COIL = st.integers(1, 4)


def _states(n):
    return arrays(float, (n, 2), elements=st.floats(0, 1)).map(
        lambda a: a * [0.125, 1.0] - [0.0, 0.5])


def _currents(n):
    return arrays(float, (n, 4), elements=st.floats(0, 0.6))


# ------------------------------------------------------------------ dynamics
@settings(max_examples=40, deadline=None)
@given(_states(6), _currents(6))
def test_batch_equals_per_sample(X, U):
    batch = dynamics(X, U, PARAMS)
    single = np.array([dynamics(x, u, PARAMS) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    grid = dynamics(X.reshape(2, 3, 2), U.reshape(2, 3, 4), PARAMS)
    np.testing.assert_allclose(grid.reshape(6, 2), batch, rtol=1e-12, atol=1e-12)


def test_dynamics_is_pure():
    X = np.array([[0.06, 0.1], [0.08, -0.2]])
    U = np.array([[0.0, 0.0, 0.6, 0.0], [0.6, 0.0, 0.0, 0.3]])
    X0, U0 = X.copy(), U.copy()
    first = dynamics(X, U, PARAMS)
    assert np.array_equal(first, dynamics(X, U, PARAMS))
    assert np.array_equal(X, X0) and np.array_equal(U, U0)


def test_force_law_and_its_magnitude():
    coil3 = 3 * PARAMS.spacing
    d = np.array([-0.01, 0.0, 0.01])
    gains = coil_gains(coil3 + d, PARAMS)[:, 2]
    expected = -PARAMS.c1 * d / (d**2 + PARAMS.c2) ** 3
    np.testing.assert_allclose(gains, expected)
    assert gains[0] > 0 > gains[2] and gains[1] == 0       # pulls towards the coil
    # strongest pull at |d| = sqrt(c2 / 5): a few m/s^2 at 0.6 A, physically sensible
    peak = 0.6 * np.max(np.abs(coil_gains(coil3 + np.linspace(0, 0.03, 3001), PARAMS)[:, 2]))
    assert 3.0 < peak / PARAMS.m < 10.0
    far = 0.6 * abs(coil_gains(coil3 + 0.05, PARAMS)[2]) / PARAMS.m
    assert far < 0.05


@pytest.mark.parametrize("coil", [1, 2, 3, 4])
def test_equilibrium_above_the_active_coil(coil):
    magman = Magman()
    u = np.zeros(4)
    u[coil - 1] = 0.6
    x = [magman.coil_position(coil), 0.0]
    assert np.all(dynamics(x, u, PARAMS) == 0.0)
    np.testing.assert_allclose(magman.simulate(x, np.tile(u, (50, 1)))[-1], x, atol=1e-15)


def test_no_current_only_friction():
    X = Magman().simulate([0.05, 0.2], np.zeros((25, 4)))
    t = 25 * PARAMS.Ts
    assert X[-1, 1] == pytest.approx(0.2 * np.exp(-PARAMS.b / PARAMS.m * t), rel=1e-9)


def test_rk4_converges_at_fourth_order():
    magman = Magman()
    x0 = np.array([0.07, 0.05])          # a swing through the coil's steep region
    u = np.array([0.0, 0.0, 0.6, 0.0])

    def run(n):
        return integrate.step(magman.dynamics, x0, u, 0.1, "rk4", n)

    exact = run(8192)
    errors = [np.max(np.abs(run(n) - exact)) for n in (16, 32, 64)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.6) & (orders < 4.4)), orders


def test_registry_overrides_and_equations():
    assert make("magman").Ts == 0.02
    assert Magman(b=0.02).params.b == 0.02
    with pytest.raises(ValueError, match="coil"):
        Magman().coil_position(5)
    assert set(Magman().true_equations()) == {"x", "v"}


# ------------------------------------------------------------------ settle protocol
@settings(max_examples=8, deadline=None)
@given(COIL, st.floats(-0.025, -0.01))
def test_ball_settles_above_the_active_coil(coil, release):
    data = Magman().collect("settle", coil=coil, release=release)
    y, v = data.frame["y"].to_numpy(), data.frame["v"].to_numpy()
    assert y[0] == pytest.approx(release)
    # light damping (b / m = 0.5 1/s): after ~8.5 s the swing is down to ~1-2 mm
    assert np.abs(y[-50:]).max() < 0.15 * abs(release) and np.abs(v[-50:]).max() < 0.1
    assert np.abs(y).max() <= abs(release) + 1e-12      # damped: never further than released


@pytest.mark.parametrize(("coil", "n"), [(1, 421), (2, 421), (3, 425), (4, 421)])
def test_settle_lengths_columns_and_bounds(coil, n):
    magman = Magman()
    data = magman.collect("settle", coil=coil, seed=0)
    assert len(data) == n and data.states == ("y", "v")
    assert data.inputs == magman.input_names
    assert data.Ts == 0.02
    x = data.frame["y"] + magman.coil_position(coil)
    (low, high), (vlow, vhigh) = magman.state_bounds
    assert x.between(low, high).all() and data.frame["v"].between(vlow, vhigh).all()


def test_settle_records_the_constant_current():
    magman = Magman()
    data = magman.collect("settle", coil=2, seed=0, n_samples=50)
    assert np.all(data.frame["u2"] == 0.6)
    assert np.all(data.frame[["u1", "u3", "u4"]].to_numpy() == 0.0)
    bare = magman.collect("settle", coil=2, seed=0, n_samples=50, inputs=False)
    assert bare.inputs == () and bare.frame["y"].equals(data.frame["y"])
    absolute = magman.collect("settle", coil=2, seed=0, n_samples=50, relative=False)
    assert absolute.states == ("x", "v")
    np.testing.assert_allclose(absolute.frame["x"] - 0.05, data.frame["y"], atol=1e-15)


def test_settle_is_seeded():
    magman = Magman()
    a, b = (magman.collect("settle", seed=4).frame for _ in range(2))
    assert a.equals(b)
    c = magman.collect("settle", seed=5).frame
    assert not np.allclose(a["y"], c["y"])
    two = magman.collect("settle", seed=4, n_sequences=2)
    assert len(two.sequence_ids) == 2


def test_settle_noise():
    clean = Magman().collect("settle", seed=2).frame
    noisy = Magman().collect("settle", seed=2, noise_std=[1e-4, 0.0]).frame
    assert 5e-5 < (noisy["y"] - clean["y"]).std() < 2e-4
    assert np.array_equal(noisy["v"], clean["v"])


# ------------------------------------------------------------------ training rule
@settings(max_examples=30, deadline=None)
@given(arrays(float, 400, elements=st.floats(-0.4, 0.4)), st.integers(0, 2**32 - 1))
def test_training_rule_keeps_only_fast_samples(v, seed):
    kept = training_indices(v, np.random.default_rng(seed))
    assert np.all(v[kept] >= 0.1)
    assert np.all(np.diff(kept) > 0)


def test_training_rule_keeps_about_half():
    v = np.full(20000, 0.2)
    v[::4] = 0.05
    kept = training_indices(v, np.random.default_rng(0))
    assert np.all(v[kept] >= 0.1)
    assert kept.size / 15000 == pytest.approx(0.5, abs=0.02)


def test_training_protocol_gives_true_transitions():
    magman = Magman()
    data = magman.collect("training", seed=1)
    source = magman.collect("settle", seed=1).frame     # same seed: same release
    n_candidates = int((source["v"].to_numpy()[:-1] >= 0.1).sum())
    assert 0.3 * n_candidates < len(data.sequence_ids) < 0.7 * n_candidates
    assert 25 <= len(data.sequence_ids) <= 70                # the paper: 52
    X, Y = data.transitions("next")
    assert len(X) == len(data.sequence_ids)                   # one per 2-row sequence
    assert np.all(X["v"] >= 0.1)
    # every target is the simulator's next state of its own sample
    coil = magman.coil_position(3)
    states = np.column_stack([X["y"] + coil, X["v"]])
    nxt = magman.step(states, [0.0, 0.0, 0.6, 0.0])
    np.testing.assert_allclose(nxt - [coil, 0.0], Y[["y", "v"]].to_numpy(), atol=1e-12)


def test_training_protocol_is_seeded():
    magman = Magman()
    a, b = (magman.collect("training", seed=7).frame for _ in range(2))
    assert a.equals(b)
    assert not a.equals(magman.collect("training", seed=8).frame)
    with pytest.raises(ValueError, match="no transition"):
        magman.collect("training", seed=0, v_min=5.0)

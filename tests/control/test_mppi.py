"""Sampling MPC (MPPI): regulation, determinism, the action box, blown-up models, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.control import MPPI, DiscreteMPPI, rollout

DT = 0.1


def double_integrator(X, U):
    """Position and velocity under a force, exact discretisation."""
    p, v = X[:, 0], X[:, 1]
    u = U[:, 0]
    return np.column_stack([p + DT * v + 0.5 * DT**2 * u, v + DT * u])


def regulate(X, U, Xn):
    return -(Xn[:, 0] ** 2 + 0.1 * Xn[:, 1] ** 2) - 0.01 * U[:, 0] ** 2


@settings(max_examples=5, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_it_brings_a_double_integrator_to_rest(p0, v0):
    mpc = MPPI(double_integrator, regulate, [(-1.0, 1.0)], horizon=20, n_samples=128,
               random_state=0)
    run = rollout(double_integrator, mpc, [p0, v0], 80, regulate)
    assert np.all(np.abs(run.X[-1]) < 0.1)
    assert np.all(np.abs(run.U) <= 1.0)


def test_the_same_seed_gives_the_same_actions():
    runs = [rollout(double_integrator,
                    MPPI(double_integrator, regulate, [(-1.0, 1.0)], horizon=10,
                         n_samples=32, random_state=3), [0.5, 0.0], 15, regulate)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0].U, runs[1].U)


def test_a_model_that_blows_up_gives_an_action_in_the_box():
    def explode(X, U):
        return X * 1e200 + U       # finite, then inf, then nan along the horizon

    mpc = MPPI(explode, regulate, [(-2.0, 3.0)], horizon=8, n_samples=16, random_state=0)
    with np.errstate(all="ignore"):
        u = mpc(np.array([1.0, 1.0]))
    assert u.shape == (1, 1) and -2.0 <= u[0, 0] <= 3.0


def test_the_plan_is_a_candidate_and_is_shifted():
    mpc = MPPI(double_integrator, regulate, [(-1.0, 1.0)], horizon=5, n_samples=8,
               random_state=0)
    mpc.plan[:] = np.linspace(-0.5, 0.5, 5)[:, None]
    V = mpc._candidates()
    np.testing.assert_array_equal(V[0], mpc.plan)
    mpc(np.zeros(2))
    np.testing.assert_array_equal(mpc.plan[-1], mpc.plan[-2])     # shifted, last repeated


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"action_bounds": [(1.0, -1.0)]}, "high must exceed"),
    ({"action_bounds": [(0.0, np.inf)]}, "finite"),
    ({"action_bounds": [1.0]}, "pairs"),
    ({"horizon": 0}, "horizon"),
    ({"horizon": 2.5}, "horizon"),
    ({"n_samples": -1}, "n_samples"),
    ({"noise_std": 0.0}, "noise_std"),
    ({"temperature": np.nan}, "temperature"),
    ({"gamma": 1.5}, "gamma"),
])
def test_bad_settings_are_named(kwargs, message):
    args = {"action_bounds": [(-1.0, 1.0)], **kwargs}
    with pytest.raises(ValueError, match=message):
        MPPI(double_integrator, regulate, **args)


def test_a_transition_must_be_callable():
    with pytest.raises(TypeError, match="callables"):
        MPPI("model", regulate, [(-1.0, 1.0)])


# ------------------------------------------------------------------ termination
def test_a_candidate_earns_nothing_after_its_terminal_step():
    step = lambda X, U: X + U                                        # noqa: E731
    reward = lambda X, U, Xn: np.ones(len(X))                        # noqa: E731
    mpc = MPPI(step, reward, [(-1.0, 1.0)], horizon=5, terminal=lambda Xn: Xn[:, 0] > 1.5,
               random_state=0)
    V = np.array([[[1.0]] * 5, [[0.0]] * 5, [[0.5]] * 5])           # falls at 2, never, at 4
    np.testing.assert_array_equal(mpc.returns([0.0], V), [2.0, 5.0, 4.0])


def test_terminal_must_be_callable():
    with pytest.raises(TypeError, match="terminal"):
        MPPI(double_integrator, regulate, [(-1.0, 1.0)], terminal=0.5)


# ------------------------------------------------------------------ finite action sets
def test_discrete_mppi_balances_a_falling_integrator_with_two_actions():
    """An unstable x' = 1.1 x + 0.1 (2u - 1): only pushing back in time keeps it alive."""
    step = lambda X, U: 1.1 * X + 0.1 * (2.0 * U - 1.0)              # noqa: E731
    alive = lambda X, U, Xn: np.ones(len(X))                         # noqa: E731
    fell = lambda Xn: np.abs(Xn[:, 0]) > 1.0                         # noqa: E731
    mpc = DiscreteMPPI(step, alive, [0.0, 1.0], horizon=15, n_samples=64, terminal=fell,
                       random_state=0)
    run = rollout(step, mpc, [0.3], 200, alive)
    assert np.all(np.abs(run.X) <= 1.0)
    assert set(np.unique(run.U)) <= {0.0, 1.0}


def test_discrete_mppi_same_seed_same_actions_and_bad_sets():
    step = lambda X, U: X + 0.1 * (U - 1.0)                           # noqa: E731
    reward = lambda X, U, Xn: -np.abs(Xn[:, 0])                       # noqa: E731
    runs = [rollout(step, DiscreteMPPI(step, reward, [[0.0], [1.0], [2.0]], horizon=8,
                                       n_samples=16, random_state=5), [1.0], 20, reward)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0].U, runs[1].U)
    assert abs(runs[0].X[-1, 0]) < 0.15
    with pytest.raises(ValueError, match="non-empty finite set"):
        DiscreteMPPI(step, reward, [])
    with pytest.raises(ValueError, match="switch_prob"):
        DiscreteMPPI(step, reward, [0.0, 1.0], switch_prob=0.0)

"""iLQR: the exact finite-horizon LQR plan on linear-quadratic problems, swing-ups, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.control import ILQR, rollout

A = np.array([[1.0, 0.1], [0.0, 1.0]])
B = np.array([[0.005], [0.1]])
Q = np.diag([1.0, 0.1])
R = np.array([[0.01]])


def linear(X, U):
    return X @ A.T + U @ B.T


def quadratic(X, U, Xn):
    return -(np.einsum("ni,ij,nj->n", Xn, Q, Xn) + np.einsum("ni,ij,nj->n", U, R, U))


def optimal_plan(x0, horizon):
    """The minimiser of sum_k x_{k+1}' Q x_{k+1} + u_k' R u_k, solved as one least squares."""
    # x_{k+1} = A^{k+1} x0 + sum_{j<=k} A^{k-j} B u_j
    n, m = B.shape
    G = np.zeros((horizon * n, horizon * m))
    c = np.zeros(horizon * n)
    for k in range(horizon):
        c[k * n:(k + 1) * n] = np.linalg.matrix_power(A, k + 1) @ x0
        for j in range(k + 1):
            G[k * n:(k + 1) * n, j * m:(j + 1) * m] = np.linalg.matrix_power(A, k - j) @ B
    Qb = np.kron(np.eye(horizon), Q)
    Rb = np.kron(np.eye(horizon), R)
    return np.linalg.solve(G.T @ Qb @ G + Rb, -G.T @ Qb @ c).reshape(horizon, m)


@settings(max_examples=10, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1))
def test_one_iteration_is_the_exact_lqr_plan(p0, v0):
    x0 = np.array([p0, v0])
    mpc = ILQR(linear, quadratic, [(-1e3, 1e3)], horizon=15, iterations=1,
               regularization=1e-9, random_state=0)
    mpc.improve(x0)
    np.testing.assert_allclose(mpc.plan, optimal_plan(x0, 15), rtol=1e-4, atol=1e-5)


def test_exact_jacobians_are_used_when_given():
    calls = []

    def jacobian(X, U):
        calls.append(len(X))
        return np.broadcast_to(A, (len(X), 2, 2)), np.broadcast_to(B, (len(X), 2, 1))

    mpc = ILQR(linear, quadratic, [(-1.0, 1.0)], jacobian=jacobian, horizon=10,
               random_state=0)
    run = rollout(linear, mpc, [1.0, 0.0], 60, quadratic)
    assert calls and calls[-1] == 10 and max(calls) == 10    # shorter only in the cold start
    assert np.all(np.abs(run.X[-1]) < 0.05) and np.all(np.abs(run.U) <= 1.0)


def test_pendulum_swing_up_with_the_true_model():
    """A torque-limited pendulum (the task of Pendulum-v1) swings up from hanging."""
    dt, g, length, m = 0.05, 10.0, 1.0, 1.0

    def pendulum(X, U):
        th, w = X[:, 0], X[:, 1]
        w_next = np.clip(w + (3 * g / (2 * length) * np.sin(th) + 3.0 / (m * length ** 2) * U[:, 0])
                         * dt, -8, 8)
        th_next = (th + w_next * dt + np.pi) % (2 * np.pi) - np.pi
        return np.column_stack([th_next, w_next])

    def reward(X, U, Xn):
        return -(((X[:, 0] + np.pi) % (2 * np.pi) - np.pi) ** 2 + 0.1 * X[:, 1] ** 2
                 + 0.001 * U[:, 0] ** 2)

    mpc = ILQR(pendulum, reward, [(-2.0, 2.0)], horizon=40, iterations=4,
               angles=[True, False], random_state=0)
    run = rollout(pendulum, mpc, [np.pi, 0.0], 200, reward)
    assert np.all(np.abs(run.X[-40:, 0]) < 0.2)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"horizon": 0}, ValueError, "horizon"),
    ({"iterations": 0}, ValueError, "iterations"),
    ({"regularization": -1.0}, ValueError, "regularization"),
])
def test_bad_settings_are_named(kwargs, error, match):
    with pytest.raises(error, match=match):
        ILQR(linear, quadratic, [(-1.0, 1.0)], **kwargs)
    with pytest.raises(TypeError, match="callables"):
        ILQR(None, quadratic, [(-1.0, 1.0)])


def test_a_model_that_blows_up_keeps_the_plan_finite():
    blow = lambda X, U: np.exp(50 * X) + U                            # noqa: E731
    mpc = ILQR(blow, quadratic, [(-1.0, 1.0)], horizon=8, random_state=0)
    u = mpc(np.array([3.0, 3.0]))
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)


def test_a_model_that_blows_up_off_the_plan_keeps_the_actions_finite():
    """Smooth near the plan, overflowing away from it: the warm plan's closed-loop rollout
    from a far start meets infinities, and the actions must stay finite."""
    def cliff(X, U):
        far = np.abs(X) > 2.0
        return X + 0.1 * U + np.where(far, np.sign(X) * np.exp(50 * np.abs(X) * far), 0.0)

    mpc = ILQR(cliff, quadratic, [(-1.0, 1.0)], horizon=8, random_state=0)
    for x in ([0.5, -0.5], [0.4, -0.4], [3.0, -3.0], [0.3, -0.3]):  # cold, then warm steps
        with np.errstate(all="ignore"):
            u = mpc(np.array(x))
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)
        assert np.all(np.isfinite(mpc.plan))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 5), st.integers(0, 2**31 - 1))
def test_the_stage_hessian_is_made_positive_semidefinite(n, seed):
    from symid.control._ilqr import _convex

    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    G = M + M.T
    C = _convex(G)
    assert np.linalg.eigvalsh(C).min() >= -1e-9 * max(1.0, np.abs(G).max())
    psd = M @ M.T
    np.testing.assert_allclose(_convex(psd), psd, atol=1e-9 * max(1.0, np.abs(psd).max()))


def test_a_cold_start_refines_the_plan_over_growing_horizons():
    from symid.control._ilqr import COLD_ITERATIONS, COLD_STAGES

    mpc = ILQR(linear, quadratic, [(-5.0, 5.0)], horizon=12, iterations=2, random_state=0)
    horizons = []
    improve = mpc.improve
    mpc.improve = lambda x0: horizons.append((mpc.horizon, len(mpc.plan))) or improve(x0)
    x = np.array([1.0, 0.0])
    mpc(x)
    cold = [h for h, _ in horizons[:COLD_STAGES * COLD_ITERATIONS]]
    assert all(h == n for h, n in horizons)                      # the plan fits the horizon
    assert cold == sorted(cold) and cold[0] < 12 and cold[-1] == 12
    assert len(horizons) == COLD_STAGES * COLD_ITERATIONS + 2
    assert mpc.horizon == 12 and mpc.plan.shape == (12, 1)
    mpc(x)                                                         # warm: no cold start
    assert len(horizons) == COLD_STAGES * COLD_ITERATIONS + 4
    mpc.reset()
    mpc(x)
    assert len(horizons) == 2 * COLD_STAGES * COLD_ITERATIONS + 6


def test_a_linear_model_of_a_fast_unstable_system_keeps_it_balanced():
    """The warm plan is rolled out under the last feedback gains: open loop, the shifted
    plan of a fast unstable linear model diverges to angles of tens of radians by the end
    of the horizon, where a periodic reward's derivatives mean nothing (the open-loop
    warm start lets this pendulum fall within 100 steps)."""
    dt, g = 0.05, 150.0
    A, B = np.array([[1.0, dt], [g * dt, 1.0]]), np.array([[0.0], [dt * g / 2]])
    linear_model = lambda X, U: X @ A.T + U @ B.T                        # noqa: E731

    def pendulum(X, U):
        omega = X[:, 1] + dt * g * (np.sin(X[:, 0]) + U[:, 0] / 2)
        return np.column_stack([X[:, 0] + dt * omega, omega])

    reward = lambda X, U, Xn: np.cos(Xn[:, 0]) - 1e-3 * Xn[:, 1] ** 2   # noqa: E731
    mpc = ILQR(linear_model, reward, [(-1.0, 1.0)], horizon=30, angles=[True, False],
               random_state=0)
    x, worst = np.array([[0.05, 0.0]]), 0.0
    for _ in range(100):
        x = pendulum(x, mpc(x))
        worst = max(worst, abs(float(x[0, 0])))
    assert worst < 0.2


def test_the_double_pendulum_is_balanced_on_its_true_dynamics():
    """MuJoCo's own dynamics as the model: what the planner alone achieves (without the
    cold start over growing horizons this run falls: iLQR settles around a fall of the
    second pole)."""
    pytest.importorskip("mujoco")
    gym = pytest.importorskip("gymnasium")
    import mujoco
    from mujoco import rollout as mj_rollout

    from symid.control._gym_adapters import ADAPTERS
    from symid.control._gym_tasks import ENV_TASKS

    env = gym.make("InvertedDoublePendulum-v5")
    model, frames = env.unwrapped.model, env.unwrapped.frame_skip
    data = [mujoco.MjData(model)]
    size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)

    def true_step(X, U):
        S = np.zeros((len(X), size))
        S[:, 1:7] = X                                  # time, qpos (3), qvel (3), ...
        ctrl = np.repeat(np.clip(U, -1, 1)[:, None, :], frames, axis=1)
        states, _ = mj_rollout.rollout(model, data, S, ctrl, nstep=frames)
        return states[:, -1, 1:7].copy()

    task, adapter = ENV_TASKS["InvertedDoublePendulum-v5"], ADAPTERS["InvertedDoublePendulum-v5"]
    mpc = ILQR(true_step, task.reward, [(-1.0, 1.0)], horizon=30,
               angles=[False, True, True, False, False, False], random_state=1)
    obs, _ = env.reset(seed=0)
    total = 0.0
    for _ in range(30):
        obs, r, terminated, truncated, _ = env.step(mpc(adapter(obs)).reshape(-1))
        total += r
        assert not terminated
    assert total > 30 * 9.0
    assert np.abs(adapter(obs)[[1, 2, 4, 5]]).max() < 0.2        # upright and nearly still

"""The mobile robot's goal reaching and the hopper's keep-hopping task, and their mechanics.

Both follow the seed's scheme (Derner et al., "Model-Based RL Scheme"): a model is
learned from a small data set, value iteration on a grid gives a V-function, and the
greedy policy of the learned model runs on the *true* simulator.  The studies that
repeat this over seeds are in :mod:`symid.studies.control._robots`.

The hopper's state is not measured -- only its body height ``h`` -- so its model is a
NARX model and value iteration acts on the NARX state: the lagged heights and inputs
(:class:`symid.control.NARXLags`).  Its grid coordinates are the height, its successive differences
and the past inputs -- the regressor vector under an invertible linear map, chosen
because ``h_k`` and ``h_{k-1}`` differ by at most 6 cm: a grid over the raw lags would
spend nearly all of its points on pairs that never occur.
"""


from __future__ import annotations

import numpy as np

from symid.control import Grid, NARXLags, NARXTask, Rollout, Task
from symid.dynamics import wrap_angle
from symid.systems import Hopper, MobileRobot


# ------------------------------------------------------------------ mobile robot
def reached_and_stayed(X, goal, tolerance: float = 0.1, heading_tolerance: float = 0.25,
                       steps: int = 20) -> bool:
    """Whether the last ``steps`` poses of ``X`` (shape ``(T + 1, 3)``) are all at ``goal``.

    At the goal means within ``tolerance`` m of its position and ``heading_tolerance``
    rad of its heading.
    """
    X = np.asarray(X, dtype=float)
    if len(X) < steps:
        return False
    tail = X[-steps:]
    near = np.hypot(tail[:, 0] - goal[0], tail[:, 1] - goal[1]) <= tolerance
    aligned = np.abs(wrap_angle(tail[:, 2] - goal[2])) <= heading_tolerance
    return bool(np.all(near & aligned))


def mobile_robot_goal(goal=(0.0, 0.0, 0.0), n_points=(21, 21, 24), n_vf: int = 3,
                      n_va: int = 3, start=(0.8, 0.8, np.pi), heading_weight: float = 0.1,
                      input_cost: float = 0.01, gamma: float = 0.95, duration: float = 10.0,
                      tolerance: float = 0.1, heading_tolerance: float = 0.25) -> Task:
    """Drive the unicycle to a goal pose and stop there.

    The grid spans the robot's sampling ranges (``x, y in [-1, 1]`` m, the data of the
    ``uniform`` protocol) and ``phi`` periodic; the actions are ``n_vf x n_va`` evenly
    spaced pairs over the input bounds (``vf in [-1, 1]`` m/s, ``va in [-pi/2, pi/2]``
    rad/s; odd counts include standing still).  The reward on the next pose is
    ``-(d + heading_weight |phi - phi_goal|) - input_cost (|vf| / 1 + |va| / (pi/2))``
    with ``d`` the distance to the goal position: the position dominates, the heading
    is put right once there, and the input cost makes stopping at the goal optimal.
    Success: the last second of the episode is within ``tolerance`` m and
    ``heading_tolerance`` rad of the goal.

    Parameters
    ----------
    goal : (float, float, float)
        ``(x, y, phi)``.
    n_points : int or (int, int, int)
        Grid points in ``x``, ``y`` and ``phi``.
    n_vf, n_va : int
        Action levels of the forward and angular velocity.
    start : (float, float, float)
        Initial pose of an evaluation episode.
    heading_weight, input_cost : float
        Reward weights (see above).
    gamma : float
    duration : float
        Length of an episode in seconds (``Ts = 0.05`` s).
    tolerance, heading_tolerance : float
        Of the success test.

    Examples
    --------
    >>> task = mobile_robot_goal()
    >>> task.grid, task.actions.shape, task.horizon
    (Grid(x[-1, 1]x21, y[-1, 1]x21, phi~[-3.14159, 3.14159]x24), (9, 2), 200)
    """
    robot = MobileRobot()
    for name, value in (("n_vf", n_vf), ("n_va", n_va)):
        if not (isinstance(value, int | np.integer) and value >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    goal = _pose(goal, "goal")
    grid = Grid(robot.state_bounds, n_points, periodic=(False, False, True),
                names=robot.state_names)
    (vf_lo, vf_hi), (va_lo, va_hi) = robot.input_bounds
    vf, va = np.meshgrid(np.linspace(vf_lo, vf_hi, n_vf), np.linspace(va_lo, va_hi, n_va),
                         indexing="ij")
    actions = np.column_stack([vf.ravel(), va.ravel()])

    def reward(X, U, Xn):
        d = np.hypot(Xn[:, 0] - goal[0], Xn[:, 1] - goal[1])
        heading = np.abs(wrap_angle(Xn[:, 2] - goal[2]))
        effort = np.abs(U[:, 0]) / vf_hi + np.abs(U[:, 1]) / va_hi
        return -(d + heading_weight * heading) - input_cost * effort

    steps = int(round(1.0 / robot.Ts))
    return Task(name="mobile-robot-goal", reward=reward, actions=actions, grid=grid,
                gamma=gamma, horizon=int(round(duration / robot.Ts)),
                start=_pose(start, "start"),
                success=lambda X: reached_and_stayed(X, goal, tolerance, heading_tolerance,
                                                     steps))


def _pose(value, name: str) -> np.ndarray:
    pose = np.asarray(value, dtype=float).reshape(-1)
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"{name} must be a finite pose (x, y, phi), got {value!r}")
    return pose


#: Initial poses of the mobile-robot study: one in each quadrant, facing every way.
MOBILE_ROBOT_STARTS = ((0.8, 0.8, np.pi), (-0.8, 0.5, 0.0), (0.7, -0.7, np.pi / 2),
                       (-0.6, -0.8, -2.5))




def hopper_keep_hopping(ny: int = 2, nu: int = 2, h_target: float = 0.35,
                        n_points=(53, 29), n_actions: int = 5, h_range=(0.15, 0.8),
                        dh_max: float = 0.07, gamma: float = 0.98, duration: float = 5.0,
                        min_hops: int = 4, drop: float = 0.1) -> NARXTask:
    """Keep the hopper hopping, from a drop, on the NARX state of its body height.

    The reward on the next state, ``-max(h_target - h_{k+1}, 0)``, charges every
    sample the body spends below the target height: the longer and higher the flights
    the better, and an uncontrolled robot, whose hops die out, pays more and more.
    Success: at least ``min_hops`` apexes above ``h_target`` in the second half of the
    episode.  Default ``ny = nu = 2``: the body is a second-order system, so two
    heights give its position and velocity, and a sampled input held over each step
    enters the exact discretisation of such a system at two lags
    (``y_{k+1} = g(y_k, y_{k-1}, u_k, u_{k-1})``).

    Parameters
    ----------
    ny, nu : int
        Lags of the NARX state (``ny >= 2``: the height's change tells up from down).
    h_target : float
        Target apex height in m (rest length 0.3 m; the uncontrolled hops from the
        default drop stay above 0.35 m for three hops only).
    n_points : (int, int)
        Grid points in ``h`` and in each height difference; each past input gets
        ``n_actions`` points, which the actions hit exactly.
    n_actions : int
        Evenly spaced stiffness changes in the input bounds ``[-300, 300]`` N/m.
    h_range : (float, float)
        Grid range of the height, m.
    dh_max : float
        Grid range ``[-dh_max, dh_max]`` of the height differences (m per sample).
    gamma : float
    duration : float
        Length of an episode in seconds (``Ts = 0.02`` s).
    min_hops : int
    drop : float
        The episode starts with the foot ``drop`` m above the ground, the body at rest
        on the relaxed spring.

    Examples
    --------
    >>> task = hopper_keep_hopping()
    >>> task.grid, task.start.tolist(), task.horizon
    (Grid(h[0.15, 0.8]x53, dh[-0.07, 0.07]x29, u_1[-300, 300]x5), [0.4, 0.0, 0.0], 250)
    """
    lags = NARXLags(ny, nu, "h", "u")
    if ny < 2:
        raise ValueError(f"hopper_keep_hopping needs ny >= 2 (the change of the height "
                         f"tells whether the body rises), got ny={ny}")
    if not (isinstance(n_actions, int | np.integer) and n_actions >= 2):
        raise ValueError(f"n_actions must be an integer >= 2, got {n_actions!r}")
    hopper = Hopper()
    (u_lo, u_hi), = hopper.input_bounds
    n_h, n_dh = np.broadcast_to(np.asarray(n_points), (2,))
    bounds = [tuple(h_range)] + [(-dh_max, dh_max)] * (ny - 1) + [(u_lo, u_hi)] * (nu - 1)
    sizes = [n_h] + [n_dh] * (ny - 1) + [n_actions] * (nu - 1)
    grid = Grid(bounds, sizes, names=lags.names)
    x0 = np.array([drop + hopper.params.L0, drop, 0.0, 0.0])

    def reward(X, U, Xn):
        return -np.maximum(h_target - Xn[:, 0], 0.0)

    half = int(round(duration / hopper.Ts)) // 2
    return NARXTask(name="hopper-keep-hopping", reward=reward,
                    actions=np.linspace(u_lo, u_hi, n_actions).reshape(-1, 1), grid=grid,
                    gamma=gamma, horizon=int(round(duration / hopper.Ts)),
                    start=lags.initial(x0[0]),
                    success=lambda X: len(hopper.apexes(np.asarray(X)[half:, 0], h_target))
                    >= min_hops,
                    lags=lags, system_start=x0)


def hopper_rollout(policy, task: NARXTask, hopper: Hopper | None = None, x0=None,
                   n_steps: int | None = None, noise_std: float = 0.0, rng=None) -> Rollout:
    """Run ``policy`` on the true hopper, fed the NARX state of the measured heights.

    Parameters
    ----------
    policy : callable
        ``policy(Z) -> U`` on the task's NARX state.
    task : NARXTask
    hopper : Hopper, optional
        The simulator (default parameters when omitted).
    x0 : array_like of shape (4,), optional
        Initial true state (default ``task.system_start``).
    n_steps : int, optional
        Default ``task.horizon``.
    noise_std : float, default=0
        Gaussian noise (m) on the measured height.
    rng : numpy.random.Generator, optional
        For the noise (needed when ``noise_std > 0``).

    Returns
    -------
    Rollout
        ``X`` holds the NARX states (built from the measurements; before the start the
        robot rested at its first measured height under ``u = 0``), the rewards are
        the task's on them.
    """
    if not isinstance(task, NARXTask) or task.lags is None or task.system_start is None:
        raise TypeError("hopper_rollout needs a NARXTask with lags and system_start, e.g. "
                        f"hopper_keep_hopping(); got {type(task).__name__}")
    if noise_std > 0 and rng is None:
        raise ValueError(f"noise_std={noise_std} needs a random generator rng")
    hopper = Hopper() if hopper is None else hopper
    lags = task.lags
    x = np.asarray(task.system_start if x0 is None else x0, dtype=float)
    n_steps = task.horizon if n_steps is None else int(n_steps)

    def measure(state):
        h = float(hopper.outputs(state)[0])
        return h + noise_std * rng.standard_normal() if noise_std > 0 else h

    z = lags.initial(measure(x))
    Z, U, R = [z], [], []
    for _ in range(n_steps):
        u = np.asarray(policy(z[None, :]), dtype=float).reshape(1)
        x = hopper.step(x, u)
        z_next = lags.shift(z[None, :], u[None, :], measure(x))[0]
        R.append(float(task.reward(z[None, :], u[None, :], z_next[None, :])[0]))
        U.append(u)
        Z.append(z_next)
        z = z_next
    rewards = np.asarray(R)
    disc = float(np.sum(rewards * task.gamma ** np.arange(len(rewards))))
    return Rollout(np.asarray(Z), np.asarray(U).reshape(n_steps, 1), rewards, disc)

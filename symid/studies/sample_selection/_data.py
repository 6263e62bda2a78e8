"""The data of the sample-selection study: the robots' buffers and test sets.

The mobile robot's repetitive task (laps of :func:`lap_inputs` with random inputs mixed
in, :func:`repetitive_task`), the drone's simulated teleoperation (:func:`teleoperation`),
and :func:`problem_data`, which turns a problem of
:mod:`symid.studies.sample_selection` into the buffer and test transitions as
DataFrames (angles' targets unwrapped as in ``Dataset.transitions``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from symid.data import wrap_angle
from symid.systems import TrackingGains, make, track


# ------------------------------------------------------------------ the mobile robot
def lap_inputs(straight: int = 20, turn: int = 20, vf: float = 0.5, vf_turn: float = 0.2,
               va: float = np.pi / 2, Ts: float = 0.05) -> np.ndarray:
    """One lap of the repetitive task: a rounded square, four (straight, quarter turn).

    With ``Ts = 0.05`` s a turn of ``turn`` steps at ``va`` turns by ``pi/2`` rad; the lap
    (160 steps, 8 s) closes.  Returns ``(n_steps, 2)`` inputs ``(vf, va)``.
    """
    if not np.isclose(turn * Ts * va, np.pi / 2):
        raise ValueError(f"a turn of {turn} steps at va={va:g} rad/s turns by "
                         f"{turn * Ts * va:g} rad, not pi/2: the lap would not close")
    side = np.vstack([np.tile([vf, 0.0], (straight, 1)), np.tile([vf_turn, va], (turn, 1))])
    return np.tile(side, (4, 1))


def repetitive_task(system, rng, n_samples: int = 500, random_fraction: float = 0.2,
                    start=(-0.35, -0.45, 0.0), noise_std: float = 0.0):
    """The mobile robot repeating :func:`lap_inputs`, each input replaced with probability
    ``random_fraction`` by one drawn uniformly in the input bounds.

    ``noise_std`` adds Gaussian measurement noise to the recorded poses (each pose is
    measured once, so it is the same in the transition it ends and the one it starts;
    angles wrapped again).  The default is noise-free, as in the seed's simulation.

    Returns
    -------
    X : ndarray of shape (n_samples + 1, 3)
    U : ndarray of shape (n_samples, 2)
    """
    lap = lap_inputs(Ts=system.Ts)
    U = np.tile(lap, (-(-n_samples // len(lap)), 1))[:n_samples]
    swap = rng.random(n_samples) < random_fraction
    U[swap] = system.random_inputs(int(swap.sum()), rng)
    X = system.simulate(np.asarray(start, float), U)
    if noise_std > 0:
        X = system.wrap(X + noise_std * rng.standard_normal(X.shape))
    return X, U


# ------------------------------------------------------------------ the drone
def teleoperation(system, rng, n_samples: int = 1000, hold=(1.0, 3.0), speed: float = 1.5,
                  climb: float = 0.5, jitter=(0.01, 0.01, 0.05, 0.05), noise_std=0.0):
    """A simulated teleoperated flight (ours; the seed's buffer is a real one).

    The pilot holds an intent for a random time in ``hold`` (s): a horizontal velocity
    uniform in ``[-speed, speed]`` (hover with probability 0.25), a climb rate uniform in
    ``[-climb, climb]`` (0 with probability 0.5) and a heading (turned by up to
    ``pi/2`` with probability 0.5).  The drone's own tracking law turns the intent into
    stick commands (:func:`symid.systems.track` with velocity feedback only),
    plus Gaussian stick jitter of ``jitter`` per channel; commands are clipped.

    ``noise_std`` (scalar or one per state) adds Gaussian measurement noise to the
    recorded states after the flight (the pilot's law sees the true state, like an
    on-board estimator far better than the logged one); angles are wrapped again.

    Returns
    -------
    X : ndarray of shape (n_samples + 1, 6)
    U : ndarray of shape (n_samples, 4)
    """
    gains = TrackingGains(kp=0.0, kd=1.0, kz=0.0, k_yaw=1.5)
    bounds = np.asarray(system.input_bounds, float)
    X = np.zeros((n_samples + 1, system.n_states))
    X[0, 5] = rng.uniform(-np.pi, np.pi)
    U = np.zeros((n_samples, system.n_inputs))
    heading, intent, switch = X[0, 5], np.zeros(3), 0
    for k in range(n_samples):
        if k == switch:
            intent, heading = _intent(rng, speed, climb, heading)
            switch = k + max(1, int(rng.uniform(*hold) / system.Ts))
        ref = (np.zeros(3), intent, np.zeros(3))
        u = track(X[k], np.zeros(3), ref, heading, system.params, bounds, gains)
        U[k] = np.clip(u + rng.normal(0.0, jitter), bounds[:, 0], bounds[:, 1])
        X[k + 1] = system.step(X[k], U[k])
    std = np.broadcast_to(np.asarray(noise_std, dtype=float), (system.n_states,))
    if np.any(std < 0):
        raise ValueError(f"noise_std must be >= 0 for every state, got {noise_std!r}")
    if np.any(std > 0):
        X = system.wrap(X + std * rng.standard_normal(X.shape))
    return X, U


def _intent(rng, speed, climb, heading):
    v = rng.uniform(-speed, speed, 2) * (rng.random() >= 0.25)
    vz = rng.uniform(-climb, climb) * (rng.random() < 0.5)
    if rng.random() < 0.5:
        heading = float(wrap_angle(heading + rng.uniform(-np.pi / 2, np.pi / 2)))
    return np.array([v[0], v[1], vz]), heading


# ------------------------------------------------------------------ transitions
def _frames(system, S, U, S_next):
    """Transitions ``(x_k, u_k) -> x_{k+1}`` as DataFrames; an angle's target is ``x_k``
    plus the wrapped change (continuous in ``x_k``, like ``Dataset.transitions``)."""
    S, nxt = np.asarray(S, float), np.asarray(S_next, float).copy()
    for name in system.angles:
        j = system.state_names.index(name)
        nxt[:, j] = S[:, j] + wrap_angle(nxt[:, j] - S[:, j])
    inputs = pd.DataFrame(np.hstack([S, U]),
                          columns=list(system.state_names + system.input_names))
    return inputs, pd.DataFrame(nxt, columns=list(system.state_names))


def _run_frames(system, X, U):
    return _frames(system, X[:-1], U, X[1:])


def problem_data(problem, seed: int = 0):
    """``(buffer_X, buffer_Y, test_X, test_Y)`` of a problem.

    Mobile robot: the buffer is :func:`repetitive_task`; the test set holds states and
    inputs drawn uniformly in the buffer's range (its operating range), one step each.
    Drone: the buffer and the test set are two :func:`teleoperation` flights (a
    ``noise_std`` option makes the buffer's states noisy; the test flight stays exact).

    Parameters
    ----------
    problem : SelectionProblem
        A problem of :mod:`symid.studies.sample_selection` (its ``name``, ``system``,
        ``n_buffer``, ``n_test``, ``data_seed`` and ``options`` are read).
    seed : int, default=0
        Seeds the data when the problem has no ``data_seed``.
    """
    system = make(problem.system)
    seed = seed if problem.data_seed is None else problem.data_seed
    rng = np.random.default_rng(seed)
    if problem.system == "mobile-robot":
        bX, bY = _run_frames(system, *repetitive_task(system, rng, problem.n_buffer,
                                                      **problem.options))
        lo, hi = bX.min().to_numpy(), bX.max().to_numpy()
        Z = np.random.default_rng(seed + 1000).uniform(lo, hi, (problem.n_test, len(lo)))
        S, U = Z[:, :system.n_states], Z[:, system.n_states:]
        return (bX, bY, *_frames(system, S, U, system.step(S, U)))
    if problem.system == "drone":
        bX, bY = _run_frames(system, *teleoperation(system, rng, problem.n_buffer,
                                                    **problem.options))
        clean = {k: v for k, v in problem.options.items() if k != "noise_std"}
        test = teleoperation(system, np.random.default_rng(seed + 1000), problem.n_test,
                             **clean)
        return (bX, bY, *_run_frames(system, *test))
    raise ValueError(f"problem {problem.name!r}: no data builder for system "
                     f"{problem.system!r}; known: 'mobile-robot', 'drone'")

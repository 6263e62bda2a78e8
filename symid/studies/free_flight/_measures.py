"""The free-flight study's measures: accelerations, prediction, EKF tracking, time."""

from __future__ import annotations

import time

import numpy as np

from symid.data import Normalizer
from symid.estimation import (
    ExtendedKalmanFilter,
    FilterDiverged,
    predict_trajectory,
    quat_times_pure,
)
from symid.studies.free_flight._protocol import (
    ESN_HISTORY,
    HORIZONS,
    PRECISION,
    RATES,
    SR_METHODS,
    throw_lengths,
)


def _orientation_error_deg(q, q_ref):
    dot = np.clip(np.abs(np.sum(q * q_ref, axis=-1)), 0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dot))


def _rms(a, axis=None):
    return float(np.sqrt(np.nanmean(np.square(a), axis=axis)))


def acceleration_errors(learner, method, data, test) -> dict:
    """Tables 7-8: RMSE of predicted accelerations on the test throws."""
    X, Y = data["X"], data["Y"]
    rows = X.index.get_level_values("sequence").isin(test)
    Xt, Yt = X[rows], Y[rows]
    kwargs = {"sequence_lengths": throw_lengths(Xt.index)} if method == "esn" else {}
    P = np.asarray(learner.predict(Xt if method in SR_METHODS else Xt.to_numpy(), **kwargs))
    err = P - Yt.to_numpy()
    seq = Xt.index.get_level_values("sequence").to_numpy()
    k = Xt.index.get_level_values("k").to_numpy()
    true_err = P - data["true_Y"][seq, k]
    keep = np.ones(len(P), bool)
    if method == "esn":      # the ESN's first frames of every throw are its history
        keep = k >= ESN_HISTORY
    scale = Normalizer().fit(Y[~X.index.get_level_values("sequence").isin(test)])._scale()[0]
    return {"acc_nrmse": _rms(err[keep] * scale),            # Fig. 4: outputs in [-0.5, 0.5]
            "acc_true_nrmse": _rms(true_err[keep] * scale),
            "acc_rmse_trans": _rms(err[keep, :3]),
            "acc_rmse_rot_deg": float(np.degrees(_rms(err[keep, 3:]))),
            "acc_true_rmse_trans": _rms(true_err[keep, :3]),
            "acc_true_rmse_rot_deg": float(np.degrees(_rms(true_err[keep, 3:])))}


def _throw_states(data, throw):
    X = data["X"]
    rows = X.index.get_level_values("sequence") == throw
    return X[rows].to_numpy(), X[rows].index.get_level_values("k").to_numpy()


def _predict_many(dynamics, learner, method, starts, history, n_steps, dt):
    """Final states after ``n_steps[i]`` steps from ``starts[i]`` (one shared integration)."""
    longest = int(np.max(n_steps))
    if method == "esn":
        paths = _esn_paths(dynamics, learner, starts, history, longest, dt)
    else:
        paths = predict_trajectory(dynamics, starts, longest, dt)
    return paths[np.arange(len(starts)), n_steps]


def _esn_paths(dynamics, learner, starts, history, n_steps, dt):
    """The ESN integrated recursively: its reservoir steps once per frame on the predicted
    state (after ``ESN_HISTORY`` measured frames); semi-implicit Euler (ours)."""
    esn = learner.regressor
    state = np.stack([esn.initial_state(learner._x(h)) for h in history])
    z = np.array(starts, float)
    out = np.empty((len(z), n_steps + 1, z.shape[1]))
    out[:, 0] = z
    for t in range(n_steps):
        state, y = esn.step(state, learner._x(z))
        acc = learner.normalizer_.inverse_transform(np.asarray(y).reshape(len(z), -1))
        z = z.copy()
        z[:, 7:10] += dt * acc[:, :3]
        z[:, 10:13] += dt * acc[:, 3:]
        z[:, :3] += dt * z[:, 7:10]
        z[:, 3:7] += dt * 0.5 * quat_times_pure(z[:, 3:7], z[:, 10:13])
        z = dynamics.normalize(z)
        out[:, t + 1] = z
    return out


def prediction_errors(dynamics, learner, method, data, test) -> dict:
    """Fig. 5 and Table 9: errors of predictions made 0.01 .. 1.0 s before the throw's end."""
    dt = data["Ts"]
    pos: dict[float, list[float]] = {h: [] for h in HORIZONS}
    ori: dict[float, list[float]] = {h: [] for h in HORIZONS}
    early_pos, early_ori = [], []
    for throw in test:
        Z, k = _throw_states(data, throw)
        end = len(Z) - 1
        steps = np.arange(1, min(int(round(1.0 / dt)), end - ESN_HISTORY) + 1)
        starts = Z[end - steps]
        history = [Z[end - s - ESN_HISTORY:end - s] for s in steps]
        final = _predict_many(dynamics, learner, method, starts, history, steps, dt)
        true_end = data["truth"][throw, k[end]]
        e_pos = 100.0 * np.linalg.norm(final[:, :3] - true_end[:3], axis=1)
        e_ori = _orientation_error_deg(final[:, 3:7], true_end[3:7])
        for h in HORIZONS:
            i = int(round(h / dt)) - 1
            if i < len(steps):
                pos[h].append(e_pos[i])
                ori[h].append(e_ori[i])
        early_pos.append(_reach(e_pos, PRECISION[0], dt))
        early_ori.append(_reach(e_ori, PRECISION[1], dt))
    out = {f"pred_pos_cm@{h}": float(np.mean(v)) for h, v in pos.items() if v}
    out.update({f"pred_ori_deg@{h}": float(np.mean(v)) for h, v in ori.items() if v})
    out["early_pos_s"], out["early_ori_s"] = float(np.mean(early_pos)), float(np.mean(early_ori))
    return out


def _reach(errors, limit, dt) -> float:
    """How far ahead (s, 0.01-s resolution) every shorter prediction is within ``limit``."""
    grid = np.arange(1, int(round(1.0 / 0.01)) + 1)
    idx = np.minimum(np.round(grid * 0.01 / dt).astype(int), len(errors)) - 1
    ok = errors[idx] <= limit
    return float(0.01 * (np.argmin(ok) if not ok.all() else len(ok)))


def tracking_errors(dynamics, data, test, pos_std: float) -> dict:
    """Tables 10-11: EKF RMS errors over the last 50 frames at 120, 60 and 30 Hz."""
    out, steps, diverged = {}, {}, 0
    for rate in RATES:
        stride = int(round(120 / rate))
        dt = data["Ts"] * stride
        ekf = ExtendedKalmanFilter(dynamics, process_noise=[0.0] * 7 + [1.0] * 3 + [10.0] * 3,
                                   measurement_noise=[pos_std ** 2] * 3 + [(2 * pos_std) ** 2] * 4,
                                   n_substeps=max(1, stride // 2))
        e_pos, e_ori, e_meas = [], [], []
        for throw in test:
            Zm = data["measured"][throw, ::stride]
            truth = data["truth"][throw, ::stride]
            try:
                res = ekf.filter(Zm, dt)
            except FilterDiverged:
                diverged += 1
                continue
            last = slice(-50, None)
            e_pos.append(100.0 * np.linalg.norm(res.states[last, :3] - truth[last, :3], axis=1))
            e_ori.append(_orientation_error_deg(res.states[last, 3:7], truth[last, 3:7]))
            e_meas.append(100.0 * np.linalg.norm(Zm[last, :3] - truth[last, :3], axis=1))
            steps[rate] = res.step_seconds
        if e_pos:   # a diverged throw has no error (counted in ekf_diverged)
            out[f"ekf_pos_cm@{rate}"] = _rms(np.concatenate(e_pos))
            out[f"ekf_ori_deg@{rate}"] = _rms(np.concatenate(e_ori))
            out[f"meas_pos_cm@{rate}"] = _rms(np.concatenate(e_meas))
    out["ekf_diverged"] = float(diverged)
    if steps:
        out["ekf_step_ms"] = 1e3 * float(np.median(list(steps.values())))
    return out


def trajectory_time_ms(dynamics, learner, method, data, test, repeats: int = 20) -> float:
    """Table 12: median time (ms) to predict a 1-s trajectory at 120 Hz from one state
    (``repeats`` runs, fewer when they take more than a second together, at least 3)."""
    Z, _ = _throw_states(data, test[0])
    z0, n = Z[ESN_HISTORY], int(round(1.0 / data["Ts"]))
    history = [Z[:ESN_HISTORY]]
    run = ((lambda: _esn_paths(dynamics, learner, z0[None], history, n, data["Ts"]))
           if method == "esn" else (lambda: predict_trajectory(dynamics, z0, n, data["Ts"])))
    run()                                   # compile / warm caches
    times: list[float] = []
    while len(times) < repeats and (len(times) < 3 or sum(times) < 1.0):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))

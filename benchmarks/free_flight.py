"""Benchmark of the free-flight study's real-time parts: trajectory prediction and EKF steps.

Run from the repository root::

    python benchmarks/free_flight.py                     # hammer, fold 0, all methods
    python benchmarks/free_flight.py --object ball --methods sr,svr-rbf

For each method fitted on 18 throws of the object (Table-6 parameters, as in
``symid reproduce free-flight``), it prints

- the time to predict a 1-s trajectory at 120 Hz from one state (Table 12; the paper
  reports 0.6-7 ms on 2012 hardware; the target for a compiled SR model is < 0.5 ms);
  for SR also the same model through the compiled node interpreter
  (``run_program_point``) and through the numpy path, measured side by side;
- the mean time of one EKF step (predict + update) at 30 Hz;
- the model size (SR: nodes of all six models).

The machine is shared and noisy: the figures are medians of repeats, ratios come from
the same run.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
from numba import njit
from rich.console import Console
from rich.table import Table

from symid.estimation import ExtendedKalmanFilter, RigidBodyDynamics, predict_trajectory
from symid.estimation._compiled import CompiledDynamics
from symid.expr.kernels import run_program_point
from symid.studies.free_flight import ESN_HISTORY, fit_method, folds, make_method, object_data
from symid.studies.free_flight._measures import _esn_paths

console = Console(width=None if sys.stdout.isatty() else 140)


def median_ms(fn, repeats: int = 30, budget: float = 2.0) -> float:
    fn()
    times = []
    while len(times) < repeats and (len(times) < 3 or sum(times) < budget):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


@njit(cache=True, nogil=True)
def _interpreted_rk4(ops, a0, a1, consts, roots, owner, coef, b, z0, dt, out):
    """The same RK4 with the node interpreter instead of generated code (reference)."""
    n = z0.shape[0]
    values = np.empty(ops.shape[0])
    k = np.empty((4, n))
    tmp = np.empty(n)
    out[0] = z0
    for t in range(out.shape[0] - 1):
        z = out[t]
        for s in range(4):
            if s == 0:
                tmp[:] = z
            else:
                f = 0.5 if s < 3 else 1.0
                for i in range(n):
                    tmp[i] = z[i] + f * dt * k[s - 1, i]
            run_program_point(ops, a0, a1, consts, tmp, values)
            for j in range(6):
                k[s, 7 + j] = b[j]
            for r in range(roots.shape[0]):
                k[s, 7 + owner[r]] += coef[r] * values[roots[r]]
            k[s, 0:3] = tmp[7:10]
            qw, qx, qy, qz, wx, wy, wz = tmp[3], tmp[4], tmp[5], tmp[6], tmp[10], tmp[11], \
                tmp[12]
            k[s, 3] = 0.5 * (-qx * wx - qy * wy - qz * wz)
            k[s, 4] = 0.5 * (qw * wx + qy * wz - qz * wy)
            k[s, 5] = 0.5 * (qw * wy - qx * wz + qz * wx)
            k[s, 6] = 0.5 * (qw * wz + qx * wy - qy * wx)
        for i in range(n):
            out[t + 1, i] = z[i] + dt / 6.0 * (k[0, i] + 2 * k[1, i] + 2 * k[2, i] + k[3, i])
        norm = np.sqrt(np.sum(out[t + 1, 3:7] ** 2))
        out[t + 1, 3:7] /= norm


def bench_method(method, obj, data, test, train):
    X, Y = data["X"], data["Y"]
    learner = make_method(method, obj, 0)
    t = time.perf_counter()
    fit_method(learner, method, X[train], Y[train])
    fit_s = time.perf_counter() - t
    dyn = RigidBodyDynamics(learner)
    rows = X.index.get_level_values("sequence") == test[0]
    Z = X[rows].to_numpy()
    z0, n, dt = Z[ESN_HISTORY], 120, data["Ts"]
    row = {"method": method, "fit_s": fit_s}
    if method == "esn":
        row["traj_ms"] = median_ms(lambda: _esn_paths(dyn, learner, z0[None], [Z[:ESN_HISTORY]],
                                                       n, dt))
    else:
        row["traj_ms"] = median_ms(lambda: predict_trajectory(dyn, z0, n, dt))
    if method == "sr":
        fast = CompiledDynamics.from_dynamics(dyn)
        out = np.empty((n + 1, 13))
        args = (fast.ops, fast.arg0, fast.arg1, fast.constants, fast.roots, fast.owner,
                fast.coef, fast.intercept, z0, dt, out)
        row["interp_ms"] = median_ms(lambda: _interpreted_rk4(*args))
        row["numpy_ms"] = median_ms(lambda: predict_trajectory(dyn, z0, n, dt,
                                                               compiled=False), repeats=5)
        row["nodes"] = int(sum(m.complexity for m in learner.models_))
        row["program_nodes"] = int(len(fast.ops))
        ref = predict_trajectory(dyn, z0, n, dt, compiled=False)
        row["max_diff"] = float(np.nanmax(np.abs(fast.trajectory(z0, dt, n) - ref)))
    if method != "esn":
        ekf = ExtendedKalmanFilter(dyn, [0.0] * 7 + [1.0] * 3 + [10.0] * 3,
                                   [1e-8] * 3 + [4e-8] * 4, n_substeps=2)
        try:
            row["ekf_step_ms"] = 1e3 * ekf.filter(data["measured"][test[0], ::4],
                                                  4 * dt).step_seconds
        except Exception as exc:  # noqa: BLE001 -- a diverging model is a figure too
            row["ekf_step_ms"] = float("nan")
            row["note"] = type(exc).__name__
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--object", default="hammer")
    parser.add_argument("--methods", default="sr,svr-rbf,svr-poly,gmr,esn,lwpr")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="X does not have valid feature names")
    data = object_data(args.object)
    test = folds()[0]
    train = ~data["X"].index.get_level_values("sequence").isin(test)
    table = Table(title=f"free flight, {args.object}: 1-s trajectory at 120 Hz and EKF step")
    for col in ("method", "fit (s)", "1-s trajectory (ms)", "EKF step (ms)", "notes"):
        table.add_column(col)
    for method in args.methods.split(","):
        r = bench_method(method, args.object, data, test, train)
        notes = ""
        if method == "sr":
            notes = (f"{r['nodes']} nodes ({r['program_nodes']} shared); interpreter "
                     f"{r['interp_ms']:.3f} ms ({r['interp_ms'] / r['traj_ms']:.1f}x), numpy "
                     f"{r['numpy_ms']:.1f} ms ({r['numpy_ms'] / r['traj_ms']:.0f}x); "
                     f"max |diff| {r['max_diff']:.1e}")
        notes += r.get("note", "")
        table.add_row(method, f"{r['fit_s']:.1f}", f"{r['traj_ms']:.3f}",
                      "–" if "ekf_step_ms" not in r else f"{r['ekf_step_ms']:.2f}", notes)
        console.print(f"done {method}")
    console.print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

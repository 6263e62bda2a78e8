"""The free-flight study's report: Tables 7-12 and the Fig.-5 plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments import new_figure, save_figure
from symid.studies.free_flight._protocol import HORIZONS, OBJECTS, RATES


def cell(values, digits=3, stat: str = "mean", diverged: bool = False) -> str:
    """``mean ± std`` (the paper's form) or ``median [q1, q3]`` over the finite values.

    With ``diverged`` (predictions: every run measures them), a value that is not finite
    is an integration that blew up and is counted, ``(k/n finite)``; otherwise NaN means
    not measured (the ESN in the EKF) and is left out.
    """
    v = np.asarray(values, float)
    if not diverged:
        v = v[~np.isnan(v)]
    n = v.size
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "–" if n == 0 else f"diverged ({n}/{n})"
    if stat == "median":
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        text = f"{med:.{digits}g} [{q1:.{digits}g}, {q3:.{digits}g}]"
    else:
        text = f"{np.mean(v):.{digits}f} ± {np.std(v):.{digits}f}"
    return text if v.size == n else f"{text} ({v.size}/{n} finite)"


def _table(frame, column, objects, methods, digits=3, stat="mean") -> str:
    header = "| method | " + " | ".join(objects) + " |\n|---|" + "---|" * len(objects) + "\n"
    rows = []
    for m in methods:
        cells = []
        for o in objects:
            sel = frame[(frame["problem"] == o) & (frame["method"] == m)]
            cells.append(cell(sel[column], digits, stat, diverged=column.startswith("pred_"))
                         if column in sel else "–")
        rows.append(f"| {m} | " + " | ".join(cells) + " |")
    return header + "\n".join(rows) + "\n"


def _measured_row(frame, column, objects) -> str:
    """The measurement's own error (the same for every method): one row."""
    cells = [cell(frame.loc[frame["problem"] == o, column], 4) if column in frame else "–"
             for o in objects]
    return "| measurement | " + " | ".join(cells) + " |\n"


def free_flight_markdown(frame: pd.DataFrame) -> str:
    """Tables 7-12 (mean ± std over folds) from the runner's frame."""
    frame = frame[frame["status"] == "done"]
    objects = [o for o in OBJECTS if o in set(frame["problem"])]
    methods = [m for m in dict.fromkeys(frame["method"])]
    parts = ["# Free-flying objects (Kim & Billard 2012) on symid's simulated objects\n",
             f"Mean ± std over folds ({frame.groupby(['problem', 'method']).size().max()} "
             "at most per cell); errors against the simulator's true states.\n",
             "## Fig. 4 / Table 6 metric: RMSE of all outputs normalised to [-0.5, 0.5]\n",
             "\nAgainst the pipeline's targets:\n",
             _table(frame, "acc_nrmse", objects, methods, 4),
             "\nAgainst the true accelerations:\n",
             _table(frame, "acc_true_nrmse", objects, methods, 4),
             "\n## Table 7: translational acceleration RMSE (m/s^2), pipeline targets\n",
             _table(frame, "acc_rmse_trans", objects, methods),
             "\nAgainst the true accelerations:\n",
             _table(frame, "acc_true_rmse_trans", objects, methods),
             "\n## Table 8: rotational acceleration RMSE (deg/s^2), pipeline targets\n",
             _table(frame, "acc_rmse_rot_deg", objects[1:] if "ball" in objects else objects,
                    methods, 1),
             "\n## Fig. 5: prediction error at the end of the throw (1.0 s / 0.5 s ahead)\n"]
    parts.append("\nMedian [quartiles] over folds (integrations that blow up are counted as "
                 "not finite).\n")
    for h in (1.0, 0.5):
        parts += [f"\nPosition (cm), {h} s ahead:\n",
                  _table(frame, f"pred_pos_cm@{h}", objects, methods, 3, "median"),
                  f"\nOrientation (deg), {h} s ahead:\n",
                  _table(frame, f"pred_ori_deg@{h}", objects, methods, 3, "median")]
    parts += ["\n## Table 9: how far ahead (s) the prediction is within 1 cm / 1 deg\n",
              "\nPosition:\n", _table(frame, "early_pos_s", objects, methods, 2),
              "\nOrientation:\n", _table(frame, "early_ori_s", objects, methods, 2)]
    for rate in RATES:
        parts += [f"\n## Tables 10-11: EKF tracking error, last 50 frames, {rate} Hz\n",
                  "\nPosition (cm):\n", _table(frame, f"ekf_pos_cm@{rate}", objects, methods),
                  "\nOrientation (deg):\n",
                  _table(frame, f"ekf_ori_deg@{rate}", objects, methods),
                  "\nThe measured positions themselves (cm):\n",
                  "| | " + " | ".join(objects) + " |\n|---|" + "---|" * len(objects) + "\n",
                  _measured_row(frame, f"meas_pos_cm@{rate}", objects)]
    parts += ["\n## Table 12: time to predict a 1-s trajectory at 120 Hz (ms)\n",
              _table(frame, "traj_ms", objects, methods, 3),
              "\nEKF step (ms):\n", _table(frame, "ekf_step_ms", objects, methods, 3)]
    return "".join(parts)


def plot_prediction_errors(frame: pd.DataFrame, out_dir) -> list:
    """Fig. 5: median prediction error against the look-ahead, per object and method."""
    frame = frame[frame["status"] == "done"]
    paths = []
    for obj in [o for o in OBJECTS if o in set(frame["problem"])]:
        fig = new_figure(10.0, 3.6)
        axes = fig.subplots(1, 2)
        for m, sel in frame[frame["problem"] == obj].groupby("method", sort=False):
            for ax, kind in zip(axes, ("pos", "ori"), strict=True):
                cols = [f"pred_{kind}_{'cm' if kind == 'pos' else 'deg'}@{h}" for h in HORIZONS]
                have = [c for c in cols if c in sel]
                if have:
                    ax.plot(HORIZONS[:len(have)], sel[have].median().to_numpy(), marker="o",
                            label=m)
        # blown-up integrations are off the scale (the tables count them)
        axes[0].set(xlabel="look-ahead (s)", ylabel="position error (cm)", yscale="log",
                    title=f"{obj}: position", ylim=(None, 1e3))
        axes[1].set(xlabel="look-ahead (s)", ylabel="orientation error (deg)", yscale="log",
                    title=f"{obj}: orientation", ylim=(None, 180.0))
        axes[0].legend(fontsize=8)
        paths.append(save_figure(fig, Path(out_dir) / f"prediction-{obj}.png"))
    return paths


def free_flight_report(store, experiment, out_dir, frame=None) -> list:
    """Write ``free-flight.md`` (Tables 7-12) and the Fig.-5 plots."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    if frame.empty or "acc_rmse_trans" not in frame:
        return []
    path = out_dir / "free-flight.md"
    path.write_text(free_flight_markdown(frame))
    return [path, *plot_prediction_errors(frame, out_dir)]

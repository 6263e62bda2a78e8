"""Simulation traces of the models closest to the median (Fig. 9 of Kubalik et al. 2021).

For every problem and variable, the stored model of each method whose RMSE_sim on the
first simulated test set is closest to the method's median is loaded, the test data
of its seed are rebuilt (runs are pure functions of their seed), and the fed-back
simulation of Eq. (4) is drawn over the measured values of the first sequence.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symid.dynamics import NARXModel, StateSpaceModel
from symid.experiments._execute import make_data
from symid.experiments._plots import plot_traces, slug


def _sim_metric(frame) -> str | None:
    """The first ``*_rmse_sim`` column with values in ``frame``."""
    names = [c for c in frame.columns
             if str(c).endswith("_rmse_sim") and frame[c].notna().any()]
    return names[0] if names else None


def _closest_to_median(runs, metric: str):
    values = runs[metric].to_numpy(dtype=float)
    finite = np.isfinite(values)
    if not finite.any():
        return None
    med = np.median(values[finite])
    return runs.iloc[int(np.argmin(np.where(finite, np.abs(values - med), np.inf)))]


def _trace(record, problem, metric: str):
    """``(t, measured, simulated)`` of the first sequence of the run's test set."""
    model = model_from_doc(record.model)
    test_name = metric[:-len("_rmse_sim")]
    _, tests = make_data(problem, record.seed)
    data = tests[test_name]
    kw = {"horizon": problem.model["horizon"]} if "horizon" in problem.model else {}
    preds, truths = model.feedback_runs(data, record.variable, **kw)
    t = np.arange(len(truths[0])) * data.Ts
    return t, truths[0], preds[0]


def model_from_doc(doc: dict):
    cls = NARXModel if "ny" in doc.get("params", {}) else StateSpaceModel
    return cls.from_dict(doc)


def trace_plots(store, experiment, out_dir, max_plots: int = 60) -> list[Path]:
    """One PNG per (problem, variable): measured vs each method's median model.

    Parameters
    ----------
    store : RunStore
    experiment : Experiment
        The spec the runs came from (to rebuild their test data).
    out_dir : path
    max_plots : int
        Stop after this many figures.
    """
    frame = store.frame(experiment.name)
    frame = frame[frame["status"] == "done"]
    problems = {p.name: p for p in experiment.problems}
    paths: list[Path] = []
    for (problem, variable), group in frame.groupby(["problem", "variable"], sort=False):
        metric = _sim_metric(group)
        if problem not in problems or metric is None or len(paths) >= max_plots:
            continue
        traces: dict[str, tuple] = {}
        for method, runs in group.groupby("method", sort=False):
            row = _closest_to_median(runs.dropna(subset=[metric]), metric)
            record = store.get(row["key"]) if row is not None else None
            if record is None or record.model is None:
                continue
            t, measured, simulated = _trace(record, problems[problem], metric)
            traces.setdefault("measured", (t, measured))
            traces[f"{method} (seed {record.seed})"] = (t, simulated)
        if len(traces) > 1:
            path = Path(out_dir) / "traces" / (slug(f"{problem}_{variable}") + ".png")
            paths.append(plot_traces(traces, path, ylabel=variable,
                                     title=f"{problem}: {variable}, fed back ({metric})"))
    return paths

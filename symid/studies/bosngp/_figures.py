"""The figures of the BOSNGP study: Figs. 8-10 of Kubalik, Derner & Babuska (2021).

Fig. 8, the pools of final models in the (validation RMSE_sim, validation ``C_c``)
plane (:func:`pool_plots`); Figs. 9 and 10, fed-back simulations of the runs closest to
a median, rebuilt from the stored models and the runs' data (:func:`trace_figures`);
and box plots of the settle offsets (:func:`offset_plots`).  The tables and the report
that embeds these figures are in :mod:`symid.studies.bosngp._report`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments import (
    done_runs,
    make_data,
    model_from_doc,
    plot_distributions,
    plot_pool_scatter,
    plot_trace_grid,
    slug,
)
from symid.integrate import SimulationDiverged
from symid.studies.bosngp._pools import ONE_PHASE, TWO_PHASE, pool_frame


def pool_plots(frame, out_dir, one: str = ONE_PHASE, two: str = TWO_PHASE) -> list[Path]:
    """Fig. 8 per problem and variable: the BOSNGP-1p pool and the phase-II pool of -2p."""
    pools = pool_frame(frame)
    paths = []
    for (problem, variable), group in pools.groupby(["problem", "variable"], sort=False):
        first = group[group["method"] == one]
        second = group[(group["method"] == two) & (group["phase"] == 2)]
        shown = {f"{one}": (first["rmse_sim"], first["c_c"]),
                 f"{two} phase II": (second["rmse_sim"], second["c_c"])}
        shown = {k: v for k, v in shown.items() if len(v[0]) and v[0].notna().any()}
        if not shown:
            continue
        path = Path(out_dir) / "figures" / slug(f"fig8_{problem}_{variable}.png")
        paths.append(plot_pool_scatter(shown, path,
                                       title=f"{problem}, {variable}: final models of all runs"))
    return paths


def _closest(runs, metric: str):
    values = pd.to_numeric(runs[metric], errors="coerce").to_numpy(float)
    finite = np.isfinite(values)
    if not finite.any():
        return None
    med = np.median(values[finite])
    return runs.iloc[int(np.argmin(np.where(finite, np.abs(values - med), np.inf)))]


def _fed_back(record, problem, variable: str, set_name: str):
    """``(t, measured, simulated)`` of the first sequence of a run's data set, or None."""
    model = model_from_doc(record.model)
    _, tests = make_data(problem, record.seed)
    data = tests[set_name]
    try:
        with np.errstate(all="ignore"):
            preds, truths = model.feedback_runs(data, variable)
    except SimulationDiverged:
        return None
    t = np.arange(len(truths[0])) * data.Ts
    return t, truths[0], preds[0]


def _panels(store, problem, group, variable, sets, pick, methods) -> dict:
    """Trace panels ``(variable, set) -> {label: (t, y)}``; ``pick(set)`` names the metric
    whose median chooses each method's run."""
    panels = {}
    for set_name in sets:
        metric = pick(set_name)
        if metric not in group.columns:
            continue
        traces: dict[str, tuple] = {}
        for method in [m for m in methods if m in set(group["method"])]:
            runs = group[(group["method"] == method) & group[metric].notna()]
            row = _closest(runs, metric) if len(runs) else None
            record = store.get(row["key"]) if row is not None else None
            if record is None or record.model is None:
                continue
            trace = _fed_back(record, problem, variable, set_name)
            if trace is None:
                continue
            t, measured, simulated = trace
            traces.setdefault("measured", (t, measured))
            traces[f"{method} (seed {record.seed})"] = (t, simulated)
        if len(traces) > 1:
            panels[variable, set_name] = traces
    return panels


def trace_figures(store, experiment, frame, out_dir, methods, tests: dict) -> list[Path]:
    """Fig. 9 per problem (test RMSE_sim medians) and Fig. 10 for the magman."""
    problems = {p.name: p for p in experiment.problems}
    done = done_runs(frame)
    paths = []
    out = Path(out_dir) / "figures"
    for name, group in done.groupby("problem", sort=False):
        problem = problems.get(name)
        sets = tests.get(name, [])
        if problem is None or not sets:
            continue
        panels = {}
        for variable, rows in group.groupby("variable", sort=False):
            panels.update(_panels(store, problem, rows, variable, sets,
                                  lambda s: f"{s}_rmse_sim", methods))
        if panels:
            paths.append(plot_trace_grid(
                panels, out / slug(f"fig9_{name}.png"),
                title=f"{name}: fed-back simulations, models closest to the median test "
                      "RMSE_sim"))
        settles = [s for s in problem.tests if "offset" in problem.tests[s].get("metrics", ())]
        if not settles:
            continue
        for label, shown in (("tests", sets), ("settle", settles)):
            panels = {}
            for variable, rows in group.groupby("variable", sort=False):
                panels.update(_panels(store, problem, rows, variable, shown,
                                      lambda s: "validation_rmse_sim", methods))
            if panels:
                paths.append(plot_trace_grid(
                    panels, out / slug(f"fig10_{name}_{label}.png"), last=1.5, hline=0.0,
                    widen=20.0,
                    title=f"{name}: last 1.5 s of the simulations ({label}), models closest "
                          "to the median validation RMSE_sim"))
    return paths


def offset_plots(frame, out_dir, offsets) -> list[Path]:
    """Box plots of the settle offsets per method (one per offset metric and variable)."""
    done = done_runs(frame)
    paths = []
    for (problem, variable), group in done.groupby(["problem", "variable"], sort=False):
        for metric in offsets:
            if metric in group.columns and group[metric].notna().any():
                path = Path(out_dir) / "figures" / slug(f"offset_{problem}_{variable}_"
                                                         f"{metric}.png")
                paths.append(plot_distributions(group[group[metric].notna()], metric, path,
                                                by_value=f"{problem}, {variable}"))
    return paths

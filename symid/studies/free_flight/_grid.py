"""Table 6 of the free-flight study: the grid search of every method's parameters."""

from __future__ import annotations

import itertools
from pathlib import Path

import pandas as pd

from symid.studies.free_flight._protocol import EXTRA_GRID, GRID, LABELS, TABLE6
from symid.studies.free_flight._report import cell


def grid_points(method: str) -> list[dict]:
    """Every parameter combination of :data:`GRID` (or :data:`EXTRA_GRID`) for ``method``."""
    grids = {**GRID, **EXTRA_GRID}
    if method not in grids:
        raise ValueError(f"no grid for free-flight method {method!r}; known: {sorted(grids)}")
    grid = grids[method]
    keys = sorted(grid)
    return [dict(zip(keys, values, strict=True))
            for values in itertools.product(*(grid[k] for k in keys))]


def point_name(method: str, params: dict) -> str:
    """``SVR-RBF/C=3,gamma=0.16``: the method label and its grid point."""
    return f"{LABELS[method]}/" + ",".join(f"{k}={v:g}" for k, v in sorted(params.items()))


def grid_markdown(frame: pd.DataFrame) -> str:
    """Table 6 from a grid-search frame: mean cross-validated normalised RMSE per point,
    the best point per object and method, and the paper's optimum beside it."""
    frame = frame[frame["status"] == "done"].copy()
    frame["family"] = frame["method"].str.split("/").str[0]
    frame["point"] = frame["method"].str.split("/").str[1]
    parts = ["# Table 6: grid search, 10-fold cross-validation over throws\n",
             "Mean normalised RMSE of the accelerations (outputs in [-0.5, 0.5], Fig. 4) "
             "over the folds run; best point per object and method.\n\n",
             "| method | object | folds | best point | CV error | paper's optimum |\n"
             "|---|---|---|---|---|---|\n"]
    by_label = {v: k for k, v in LABELS.items()}
    for (family, obj), sel in frame.groupby(["family", "problem"], sort=False):
        means = sel.groupby("point")["acc_nrmse"].mean()
        best = means.idxmin()
        paper = TABLE6[by_label[family]].get(obj)
        paper_text = ", ".join(f"{k}={v:g}" for k, v in sorted(paper.items())) if paper else "–"
        parts.append(f"| {family} | {obj} | {sel['seed'].nunique()} | {best} | "
                     f"{means[best]:.4f} | {paper_text} |\n")
    parts.append("\n## Every point\n\n| method | object | point | CV error |\n|---|---|---|---|\n")
    for (family, obj, point), sel in frame.groupby(["family", "problem", "point"], sort=False):
        parts.append(f"| {family} | {obj} | {point} | {cell(sel['acc_nrmse'], 4)} |\n")
    return "".join(parts)


def grid_report(store, experiment, out_dir, frame=None) -> list:
    """Write ``grid-search.md`` (Table 6)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    if frame.empty or "acc_nrmse" not in frame:
        return []
    path = out_dir / "grid-search.md"
    path.write_text(grid_markdown(frame))
    return [path]

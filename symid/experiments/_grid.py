"""Summaries of a metric over a grid of two parameters: pivot tables and heat maps.

The feature-size study of Derner et al. reads as one table per system and variable:
the median test error for every (number of features, training-set size).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments._plots import plot_heatmap, slug
from symid.experiments._report import markdown_table, quartiles


def pivot(frame: pd.DataFrame, x: str, y: str, metric: str) -> pd.DataFrame:
    """Median of ``metric`` over the done runs for every ``(y, x)`` cell (rows ``y``)."""
    done = frame[(frame["status"] == "done") & frame[metric].notna()]
    med = done.groupby([y, x])[metric].apply(lambda v: quartiles(v.to_numpy())[1])
    return med.unstack(x).sort_index().sort_index(axis=1)


def _text(value) -> str:
    if not np.isfinite(value):
        return "diverged" if value == np.inf else "-"
    return f"{value:.3g}"


def grid_report(frame: pd.DataFrame, out_dir, specs) -> tuple[str, list[Path]]:
    """Markdown pivot tables and heat-map PNGs, per system and variable.

    Parameters
    ----------
    frame : DataFrame
        Runs (the store's ``frame``); the system is the problem name's first part.
    out_dir : path
    specs : sequence of (x, y, metric)
        Parameter columns (e.g. ``"param:n_features"``) and the metric.

    Returns
    -------
    markdown : str
    paths : list of Path
        The heat maps written.
    """
    out_dir = Path(out_dir)
    parts, paths = [], []
    systems = frame["problem"].astype(str).str.split("/").str[0]
    for (system, variable), group in frame.groupby([systems, "variable"], sort=False):
        for x, y, metric in specs:
            if metric not in group or group[metric].isna().all():
                continue
            table = pivot(group, x, y, metric)
            shown = table.map(_text)
            shown.insert(0, f"{y} \\ {x}", table.index.astype(str))
            parts.append(f"### {system}, {variable}: median {metric}\n\n"
                         + markdown_table(shown.reset_index(drop=True)))
            name = slug(f"heatmap_{system}_{variable}_{metric}") + ".png"
            paths.append(plot_heatmap(group, x, y, metric, out_dir / name,
                                      title=f"{system}, {variable}: {metric}"))
    return "\n\n".join(parts), paths

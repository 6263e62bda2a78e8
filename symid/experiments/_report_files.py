"""A stored experiment's report written to disk: Markdown, CSV and the distribution plots."""

from __future__ import annotations

from pathlib import Path

from symid.experiments._plots import distribution_plots, require_matplotlib
from symid.experiments._report import check_columns, markdown_report, summary_table


def write_report(frame, out_dir, metrics=None, by=("problem", "variable"), alpha: float = 0.05,
                 title: str | None = None, plots: bool = True) -> list[Path]:
    """Write ``report.md``, ``summary.csv`` and the distribution plots to ``out_dir``.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
    out_dir : str or Path
        Created when missing.
    metrics, by, alpha, title
        As in :func:`markdown_report`.
    plots : bool, default=True
        Also write one PNG per group and metric to ``out_dir/plots`` (needs
        matplotlib: ``pip install "symid[plot]"``), linked from ``report.md``.

    Returns
    -------
    list of Path
        ``report.md``, ``summary.csv``, then the plots.
    """
    by, metrics = check_columns(frame, by, metrics)
    if plots:
        require_matplotlib()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = distribution_plots(frame, by, metrics, out_dir / "plots") if plots else []
    text = markdown_report(frame, metrics, by, alpha, title)
    if written:
        text += "\n## Plots\n\n" + "\n\n".join(
            f"![{label}](plots/{path.name})" for label, path in written) + "\n"
    report, summary = out_dir / "report.md", out_dir / "summary.csv"
    report.write_text(text, encoding="utf-8")
    summary_table(frame, metrics, by, alpha).to_csv(summary, index=False)
    return [report, summary, *(path for _, path in written)]

"""``symid reproduce``, ``symid report`` and ``symid runs``: experiments at scale."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from symid.cli._common import UserError, out

Opt = typer.Option
DEFAULT_DB = Path("symid-runs.db")


def _open_store(path: Path, create: bool):
    from symid.experiments import RunStore, StoreError

    try:
        return RunStore(path, create=create)
    except StoreError as exc:
        raise UserError(str(exc)) from None


def _list() -> None:
    from symid.experiments import get_experiment, list_experiments

    table = Table(title="Experiments (symid reproduce NAME)")
    for col in ("name", "runs", "problems", "methods", "description"):
        table.add_column(col)
    for name in list_experiments():
        exp = get_experiment(name)
        n = len(exp.run_specs(1))
        table.add_row(name, f"{exp.runs} x {n}", str(len(exp.problems)), str(len(exp.methods)),
                      exp.description)
    out.print(table)


def reproduce(
    name: Annotated[str | None, typer.Argument(help="A shipped experiment or a .toml spec.")]
    = None,
    runs: Annotated[int | None, Opt(help="Seeds per problem, method and variable.")] = None,
    jobs: Annotated[int, Opt(help="Local worker processes.")] = 2,
    scheduler: Annotated[str | None, Opt(help="Address of a Dask scheduler.")] = None,
    dask_local: Annotated[int | None, Opt(help="Start a Dask LocalCluster with N workers.")]
    = None,
    db: Annotated[Path, Opt(help="SQLite run store.")] = DEFAULT_DB,
    out_dir: Annotated[Path | None, Opt("--out", help="Write the report here.")] = None,
    smoke: Annotated[bool, Opt(help="The small profile of the experiment.")] = False,
    quiet: Annotated[bool, Opt("--quiet", "-q", help="No progress bar.")] = False,
    list_: Annotated[bool, Opt("--list", help="List the shipped experiments.")] = False,
    problem: Annotated[list[str] | None, Opt(
        "--problem", help="Only this problem of the experiment (repeatable), e.g. "
                          "--problem drone.")] = None,
    method: Annotated[list[str] | None, Opt(
        "--method", help="Only this method of the experiment (repeatable), e.g. "
                         "--method PERMIT.")] = None,
):
    """Run an experiment (resumable: stored runs are skipped), then report it."""
    from symid.experiments import get_experiment, run_experiment

    if list_:
        _list()
        return
    if name is None:
        raise UserError("give an experiment NAME (symid reproduce --list shows them)")
    for flag, value in (("--runs", runs), ("--jobs", jobs), ("--dask-local", dask_local)):
        if value is not None and value < 1:
            raise UserError(f"{flag} must be at least 1, got {value}")
    exp = get_experiment(name)
    if smoke:
        exp = exp.smoke_profile()
    exp = exp.select(problem, method)
    with _open_store(db, create=True) as store:
        summary = run_experiment(exp, store, runs=runs, jobs=jobs, scheduler=scheduler,
                                 dask_local=dask_local, quiet=quiet)
        others = f", {summary.by_others} by other runners" if summary.by_others else ""
        out.print(f"{exp.name}: {summary.done} done, {summary.failed} failed{others}, "
                  f"{summary.skipped} already stored, of {summary.total} runs "
                  f"({summary.seconds:.1f} s){' -- interrupted' if summary.interrupted else ''}"
                  f"; store: {db}")
        if summary.failed:
            out.print("[yellow]failed runs are tried again on the next invocation; "
                      f"symid runs {db} --failed shows their errors[/yellow]")
        if out_dir is not None and not summary.interrupted:
            _write_report(store, exp.name, out_dir, exp.report, exp,
                          selected=bool(problem or method))
    if summary.interrupted:
        raise typer.Exit(130)


def _write_report(store, experiment: str, out_dir: Path, hints: dict, spec=None,
                  selected: bool = False) -> None:
    from symid.experiments import grid_report, write_report

    frame = store.frame(experiment)
    if selected:  # --problem / --method: the report covers the chosen ones
        frame = frame[frame["problem"].isin([p.name for p in spec.problems])
                      & frame["method"].isin([m.name for m in spec.methods])]
    metrics = hints.get("metrics")
    if metrics is not None:  # a study's metrics that these runs have
        metrics = [m for m in metrics if m in frame.columns]
    paths = write_report(frame, out_dir, metrics=metrics, title=experiment)
    if hints.get("heatmaps"):
        text, maps = grid_report(frame, out_dir, hints["heatmaps"])
        grid = out_dir / "grid.md"
        grid.write_text(f"# {experiment}: medians over the parameter grid\n\n{text}\n")
        paths += [grid, *maps]
    if spec is not None:
        from symid.experiments import trace_plots

        paths += trace_plots(store, spec, out_dir)
        if hints.get("study"):
            from symid.experiments import study_report

            paths += study_report(hints["study"])(store, spec, out_dir, frame=frame)
    out.print(f"report: {len(paths)} file(s) in {out_dir}")


def report(
    db: Annotated[Path, typer.Argument(help="SQLite run store.")] = DEFAULT_DB,
    out_dir: Annotated[Path, Opt("--out", help="Directory for the report.")] = Path("report"),
    experiment: Annotated[str | None, Opt(help="Only this experiment.")] = None,
):
    """Write Markdown tables (median, IQR, Wilcoxon rank-sum tests) and plots of stored runs."""
    from symid.experiments import studies

    known = studies()
    with _open_store(db, create=False) as store:
        names = [experiment] if experiment else store.experiments()
        if not names:
            raise UserError(f"{db}: no runs stored yet")
        for name in names:
            spec = known[name].experiment() if name in known else None
            _write_report(store, name, out_dir / name if len(names) > 1 else out_dir,
                          spec.report if spec is not None else {}, spec)


def runs(
    db: Annotated[Path, typer.Argument(help="SQLite run store.")] = DEFAULT_DB,
    failed: Annotated[bool, Opt(help="Show the errors of failed runs.")] = False,
    export: Annotated[Path | None, Opt(help="Export every run to CSV or Parquet.")] = None,
):
    """List the status counts of stored runs (and the failures' errors)."""
    with _open_store(db, create=False) as store:
        counts = store.status_counts()
        table = Table(title=f"Runs in {db}")
        for col in counts.columns:
            table.add_column(str(col))
        for row in counts.itertuples(index=False):
            table.add_row(*[str(v) for v in row])
        out.print(table)
        if failed:
            for rec in store.records(status="failed"):
                last = (rec.error or "").strip().splitlines()[-1:] or ["?"]
                out.print(f"[red]{rec.key}[/red]: {last[0]}")
        if export is not None:
            store.export(export)
            out.print(f"exported to {export}")

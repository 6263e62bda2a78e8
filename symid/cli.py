"""The ``symid`` command: a thin shell over the library.

``main(argv) -> int`` runs one command in-process (the tests call it); user
errors print one line on stderr and give exit code 2, never a traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

import symid

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="symid: analytic models of robot dynamics from small data sets.")
out = Console(highlight=False, soft_wrap=True)


class UserError(Exception):
    """A mistake in the command line or the data; reported without a traceback."""


def _version(value: bool):
    if value:
        out.print(f"symid {symid.__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                help="Print the version and exit.")] = False):
    """symid: analytic models of robot dynamics from small data sets."""


def _read_csv(path: Path):
    import pandas as pd

    if not path.exists():
        raise UserError(f"no such file: {path}")
    try:
        return pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read as CSV: {exc}") from None


def _select_columns(frame, target: str, inputs: str | None, path: Path):
    import pandas as pd

    columns = [str(c) for c in frame.columns]
    if target not in columns:
        raise UserError(f"{path}: no target column {target!r}; columns are {columns}")
    if inputs:
        names = [c.strip() for c in inputs.split(",") if c.strip()]
        missing = [c for c in names if c not in columns]
        if missing:
            raise UserError(f"{path}: no input column(s) {missing}; columns are {columns}")
    else:
        names = [c for c in columns if c != target]
    if not names:
        raise UserError(f"{path}: no input columns besides the target {target!r}")
    for col in [*names, target]:
        if not pd.api.types.is_numeric_dtype(frame[col]):
            bad = frame[col][~frame[col].map(_is_number)]
            row = int(bad.index[0]) + 2 if len(bad) else "?"
            raise UserError(f"{path}: column {col!r} is not numeric "
                            f"(line {row}: {bad.iloc[0]!r})" if len(bad) else
                            f"{path}: column {col!r} is not numeric")
    return frame[names], frame[target]


def _is_number(value) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


def _rmse(est, X, y) -> float:
    return float(np.sqrt(np.mean((est.predict(X) - np.asarray(y, float)) ** 2)))


@app.command()
def fit(
    data: Annotated[Path, typer.Argument(help="CSV file, one row per sample.")],
    target: Annotated[str, typer.Option("--target", "-t", help="Column to model.")],
    inputs: Annotated[str | None, typer.Option(help="Comma-separated input columns "
                                               "(default: all others).")] = None,
    functions: Annotated[str, typer.Option(help="Comma-separated function set.")] = "+,-,*,sin,cos",
    n_features: Annotated[int, typer.Option(help="Maximum number of features.")] = 10,
    max_depth: Annotated[int, typer.Option(help="Maximum feature depth.")] = 7,
    population_size: Annotated[int, typer.Option(help="SNGP population size.")] = 400,
    n_epochs: Annotated[int, typer.Option(help="Number of epochs.")] = 30,
    epoch_length: Annotated[int, typer.Option(help="Generations per epoch.")] = 1000,
    n_restarts: Annotated[int, typer.Option(help="Independent runs; the best is kept.")] = 1,
    n_jobs: Annotated[int | None, typer.Option(help="Parallel threads for restarts.")] = None,
    validation: Annotated[float, typer.Option(help="Fraction of rows held out for "
                                              "validation (0 keeps all).")] = 0.0,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    out_path: Annotated[Path | None, typer.Option("--out", "-o",
                                                  help="Save the model as JSON.")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
):
    """Learn a model of TARGET from the other columns of a CSV file."""
    frame = _read_csv(data)
    X, y = _select_columns(frame, target, inputs, data)
    if not 0.0 <= validation < 1.0:
        raise UserError(f"--validation must be in [0, 1), got {validation}")
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(y))
    n_val = int(round(validation * len(y)))
    val, train = order[:n_val], order[n_val:]
    est = symid.SNGPRegressor(
        functions=functions, n_features=n_features, max_depth=max_depth,
        population_size=population_size, n_epochs=n_epochs, epoch_length=epoch_length,
        n_restarts=n_restarts, n_jobs=n_jobs, random_state=seed, verbose=0 if quiet else 1)
    est.fit(X.iloc[train], y.iloc[train])
    out.print(f"[bold]{est.equation_}[/bold]")
    out.print(f"training RMSE   {_rmse(est, X.iloc[train], y.iloc[train]):.6g}"
              f"  ({len(train)} rows)")
    if n_val:
        out.print(f"validation RMSE {_rmse(est, X.iloc[val], y.iloc[val]):.6g}  ({n_val} rows)")
    else:
        out.print("validation RMSE -  (no rows held out; --validation 0.2 holds out a fifth)")
    out.print(f"complexity {est.complexity_}, {est.model_.n_features} feature(s)")
    if out_path is not None:
        est.save(out_path)
        out.print(f"saved to {out_path}")


@app.command()
def show(
    path: Annotated[Path, typer.Argument(help="A model saved as JSON.")],
    latex: Annotated[bool, typer.Option(help="Also print LaTeX.")] = False,
):
    """Print a saved model."""
    model = symid.load(path)
    out.print(f"[bold]{model.to_string(precision=6)}[/bold]")
    out.print(f"variables: {', '.join(model.variables)}")
    meta = getattr(model, "metadata", {}) or {}
    for key in ("train_rmse", "n_samples", "generations", "seconds"):
        if key in meta:
            out.print(f"{key.replace('_', ' ')}: {meta[key]:.6g}")
    if latex:
        out.print(model.latex())


@app.command()
def demo(
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    n_train: Annotated[int, typer.Option(help="Training transitions.")] = 24,
    n_jobs: Annotated[int | None, typer.Option(help="Parallel threads.")] = None,
):
    """Learn the unicycle mobile robot from 24 random transitions (the main job)."""
    from symid.experiments import run_demo

    out.print(f"Unicycle mobile robot, Euler, Ts = 0.05 s: learning x, y, phi at the next "
              f"step from {n_train} random transitions (SNGP, default settings) ...")
    if not _kernels_cached():
        out.print("First run: compiling the SNGP engine (about half a minute, once) ...")
    result = run_demo(n_train=n_train, seed=seed, n_jobs=n_jobs)
    table = Table(title=f"Next-state models (test RMSE on {result.n_test} fresh transitions)")
    for col in ("target", "learned model", "true model", "test RMSE", "time (s)"):
        table.add_column(col)
    for r in result.rows:
        table.add_row(r.target, r.learned, r.true, f"{r.test_rmse:.2e}", f"{r.seconds:.2f}")
    out.print(table)
    verdict = "all three models recovered" if result.recovered else "not every model recovered"
    out.print(f"{verdict} (criterion: test RMSE < 1e-8)")


def _kernels_cached() -> bool:
    import symid.sr

    return any((Path(symid.sr.__file__).parent / "__pycache__").glob("*.nbi"))


def main(argv: list[str] | None = None) -> int:
    """Run the command line in-process; returns the exit code."""
    try:
        app(args=argv, prog_name="symid")
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except (UserError, ValueError, FileNotFoundError) as exc:
        Console(stderr=True, highlight=False, soft_wrap=True).print(f"[red]error:[/red] {exc}")
        return 2
    return 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())

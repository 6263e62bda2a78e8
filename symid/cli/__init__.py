"""The ``symid`` command: a thin shell over the library.

``main(argv) -> int`` runs one command in-process (the tests call it).  Exit codes:
0 success, 2 a user error (one line on stderr, never a traceback), 70 an unexpected
exception, i.e. a bug in symid (one line saying so and naming the log file that holds
the traceback; ``symid --debug`` or ``SYMID_DEBUG=1`` prints the traceback instead),
130 an interrupted ``symid reproduce``.

The commands import the layers only they use (the experiments and studies, the MBRL
loops, gymnasium, matplotlib) inside the command: importing them all costs about 0.3 s
more of the 2.3 s that ``symid --help`` takes to start (measured, 2 cores).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape

import symid
from symid.cli import _crash
from symid.cli._common import UserError, make_regressor, os_error_message, out, terms
from symid.cli._control import control
from symid.cli._csv import read_csv
from symid.cli._demo import demo
from symid.cli._experiments import report, reproduce, runs
from symid.cli._show import show
from symid.cli._simulate import simulate
from symid.expr import DEFAULT_FUNCTIONS

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="symid: analytic models of robot dynamics from small data sets.",
                  epilog="Exit codes: 0 done, 2 a mistake in the input or the options (one "
                         "line on stderr), 70 an internal error (a bug in symid; the "
                         "traceback goes to a log file), 130 interrupted.")
app.command()(simulate)
app.command()(show)
app.command()(demo)
app.command()(reproduce)
app.command()(report)
app.command()(runs)
app.command()(control)

__all__ = ["EXIT_BUG", "EXIT_USAGE", "UserError", "app", "main", "run"]
EXIT_BUG, EXIT_USAGE = _crash.EXIT_BUG, _crash.EXIT_USAGE
_state = {"debug": False}


def _version(value: bool):
    if value:
        out.print(f"symid {symid.__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                help="Print the version and exit.")] = False,
          debug: Annotated[bool, typer.Option(
              "--debug", help="Show the Python traceback of an internal error (also: "
                              f"environment variable {_crash.DEBUG_ENV}=1).")] = False):
    """symid: analytic models of robot dynamics from small data sets."""
    if debug:
        _state["debug"] = True


Opt = typer.Option


@app.command()
def fit(
    data: Annotated[Path, typer.Argument(help="CSV or Parquet file, one row per sample, or a "
                                         "robot log (.mcap, .bag, a ROS 2 bag folder).")],
    target: Annotated[str | None, Opt("--target", "-t", help="Column to model (a table); with "
                      "--states/--outputs the kind of target: next, delta or derivative.")] = None,
    states: Annotated[str | None, Opt(help="Comma-separated state columns: fit a "
                                      "state-space model.")] = None,
    outputs: Annotated[str | None, Opt(help="Comma-separated output columns (NARX).")] = None,
    inputs: Annotated[str | None, Opt(help="Comma-separated input columns (a table: default "
                                      "all others).")] = None,
    narx: Annotated[str | None, Opt(help="'ny,nu': fit a NARX model with these lags.")] = None,
    angles: Annotated[str | None, Opt(help="Comma-separated angle columns (wrapped).")] = None,
    time: Annotated[str | None, Opt(help="Time column (default: a column named t or "
                                  "time); for a robot log the clock: log or header.")] = None,
    sequence: Annotated[str | None, Opt(help="Sequence-id (run) column (default: a column "
                                        "named sequence, run, episode, traj or "
                                        "trajectory).")] = None,
    ts: Annotated[float | None, Opt("--ts", help="Sampling period (s), when there is no time "
                                    "column; for a robot log the resampling grid (default: "
                                    "the slowest topic's median period).")] = None,
    drop_nan: Annotated[bool, Opt(help="Drop rows with NaN, infinite or empty cells "
                                  "(counted) instead of refusing them.")] = False,
    validation: Annotated[str | None, Opt(help="A fraction held out (rows of a table, whole "
                                          "sequences of a trajectory log) or a CSV file; with "
                                          "--method bosngp and --states it also selects the "
                                          "final model (Algorithm 2).")] = None,
    method: Annotated[str, Opt(help="Learner: sngp, bosngp (bi-objective: accuracy and "
                               "the constraints of --prior) or mggp (multi-gene "
                               "GP).")] = "sngp",
    prior: Annotated[Path | None, Opt(help="Prior-knowledge TOML file: constraints (need "
                                      "--method bosngp; 'target' picks a state) and "
                                      "[[feature]] entries.")] = None,
    functions: Annotated[str, Opt(help="Comma-separated function set.")] = ",".join(
        DEFAULT_FUNCTIONS),
    n_features: Annotated[str, Opt(help="Most features (sngp, bosngp): an int, or 'auto' "
                                   "(sngp: sizes 1-10 each searched).")] = "10",
    max_genes: Annotated[str, Opt(help="Most genes (mggp): an int or 'auto'.")] = "4",
    holdout: Annotated[float | None, Opt(help="Share of the rows the learner holds out to "
                                         "choose its model from the accuracy-complexity "
                                         "front (sngp, mggp; default 0.25; 0: the papers' "
                                         "rule, all features).")] = None,
    max_depth: Annotated[int | None, Opt(help="Maximum feature or gene depth (default: 7, "
                                         "mggp 4).")] = None,
    population_size: Annotated[int | None, Opt(help="Population size (default: 400, mggp "
                                               "500).")] = None,
    n_epochs: Annotated[int, Opt(help="Most SNGP epochs (a run stops earlier when it "
                                 "stalls: --patience).")] = 1000,
    patience: Annotated[int | None, Opt(help="Epochs (MGGP: generations) without an "
                                        "improvement that end a run (default: 10, mggp "
                                        "50; 0: run them all, the papers' rule).")] = None,
    epoch_length: Annotated[int, Opt(help="SNGP generations per epoch.")] = 1000,
    n_restarts: Annotated[int, Opt(help="Independent runs; the best is kept (sngp, "
                                   "mggp).")] = 1,
    n_jobs: Annotated[int | None, Opt(help="Parallel threads (SNGP and MGGP restarts, "
                                      "BOSNGP children).")] = None,
    time_limit: Annotated[float | None, Opt(help="Wall-time budget (s) of a learner's fit "
                                            "(a dynamic model has one learner per "
                                            "variable); default: none.")] = None,
    phases: Annotated[int, Opt(help="BOSNGP phases: 1 or 2 (feature mixing).")] = 2,
    n_models: Annotated[int, Opt(help="BOSNGP models in the population.")] = 50,
    n_iterations: Annotated[int, Opt(help="BOSNGP mutations tried per child.")] = 50,
    n_generations: Annotated[int | None, Opt(help="Generations: of BOSNGP's phase I "
                                             "(default: the paper's) or the most of "
                                             "MGGP (default 1000).")] = None,
    n_mixing_generations: Annotated[int | None, Opt(help="BOSNGP generations of phase II "
                                                    "(default: the paper's).")] = None,
    seed: Annotated[int, Opt(help="Random seed.")] = 0,
    out_path: Annotated[Path | None, Opt("--out", "-o", help="Save the model as JSON.")] = None,
    quiet: Annotated[bool, Opt("--quiet", "-q", help="No progress bar.")] = False,
):
    """Learn a model: one column of a table, or a dynamic model of logged trajectories."""
    frame = read_csv(data)
    est = make_regressor(
        method, dict(functions=functions, max_depth=max_depth, population_size=population_size,
                     n_jobs=n_jobs, time_limit=time_limit, random_state=seed,
                     verbose=0 if quiet else 1),
        dict(sngp=dict(n_features=terms("--n-features", n_features), n_epochs=n_epochs,
                       epoch_length=epoch_length, n_restarts=n_restarts,
                       validation_fraction=holdout),
             bosngp=dict(n_features=terms("--n-features", n_features),
                         phases=phases, n_models=n_models,
                         n_iterations=n_iterations, n_generations=n_generations,
                         n_mixing_generations=n_mixing_generations),
             mggp=dict(max_genes=terms("--max-genes", max_genes),
                       n_generations=n_generations, n_restarts=n_restarts,
                       validation_fraction=holdout)))
    if patience is not None:
        if patience < 0:
            raise UserError(f"--patience must be >= 0, got {patience}")
        if "patience" in est.get_params():
            est.set_params(patience=None if patience == 0 else patience)
    if states or outputs or narx:
        from symid.cli._dynamic import fit_dynamic

        fit_dynamic(frame, data, states=states, inputs=inputs, outputs=outputs, narx=narx,
                    target=target or "next", validation=validation, time=time,
                    sequence=sequence, ts=ts, angles=angles, drop_nan=drop_nan, estimator=est,
                    seed=seed, out_path=out_path, prior=prior)
        return
    if target is None:
        raise UserError("give --target COLUMN (a table) or --states x,y,... (a dynamic model)")
    from symid.cli._table import fit_table

    fit_table(frame, data, target, inputs, validation, est, seed, out_path, prior, drop_nan)


def _error(text: str) -> None:
    Console(stderr=True, highlight=False, soft_wrap=True).print(f"[red]error:[/red] {escape(text)}")


def _warning_line(message, category, filename, lineno, line=None) -> str:
    """A warning as the user sees it: one line, without symid's source code."""
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Run the command line in-process; returns the exit code (see the module docstring)."""
    _state["debug"] = _crash.debug_from_env()
    shown = warnings.formatwarning
    if not _state["debug"]:
        warnings.formatwarning = _warning_line
    try:
        return _main(argv)
    finally:
        warnings.formatwarning = shown


def _main(argv: list[str] | None) -> int:
    from symid.integrate import SimulationDiverged

    try:
        app(args=argv, prog_name="symid")
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except (UserError, ValueError, FileNotFoundError, SimulationDiverged) as exc:
        _error(str(exc))
        return EXIT_USAGE
    except OSError as exc:  # the file system said no: a directory, no permission, disk full
        _error(os_error_message(exc))
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 -- the last line of defence: a bug in symid
        if _state["debug"]:
            raise
        _error(_crash.bug_message(exc, _crash.write_log(exc, argv)))
        return EXIT_BUG
    return 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())

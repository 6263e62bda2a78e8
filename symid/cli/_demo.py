"""``symid demo``: the main job on its embedded default."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from symid.cli._common import out
from symid.cli._progress import compile_notice, stages


def demo(
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    n_train: Annotated[int, typer.Option(help="Training transitions.")] = 24,
    n_jobs: Annotated[int | None, typer.Option(help="Parallel threads.")] = None,
    quick: Annotated[bool, typer.Option(help="Coarser value-iteration grid (CI).")] = False,
    out_dir: Annotated[Path, typer.Option("--out", help="Directory of the plots.")] = Path(
        "symid-demo"),
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
):
    """Learn the mobile robot from 24 transitions, the pendulum from 5 s, and swing it up."""
    _robot(seed, n_train, n_jobs, quiet)
    _pendulum(seed, n_jobs, quiet)
    _swing_up(seed, n_jobs, quick, out_dir, quiet)


def _robot(seed: int, n_train: int, n_jobs, quiet: bool) -> None:
    from symid.studies.demos import run_demo

    out.print(f"Unicycle mobile robot, Euler, Ts = 0.05 s: learning x, y, phi at the next "
              f"step from {n_train} random transitions (SNGP, default settings) ...")
    compile_notice("SNGP", quiet)
    with stages(quiet) as stage:
        def on_target(target, j, n):
            stage(f"mobile robot: learning {target} ({j + 1}/{n})")

        result = run_demo(n_train=n_train, seed=seed, n_jobs=n_jobs, on_target=on_target)
    table = Table(title=f"Next-state models (test RMSE on {result.n_test} fresh transitions)")
    for col in ("target", "learned model", "true model", "test RMSE", "time (s)"):
        table.add_column(col)
    for r in result.rows:
        table.add_row(r.target, r.learned, r.true, f"{r.test_rmse:.2e}", f"{r.seconds:.2f}")
    out.print(table)
    verdict = "all three models recovered" if result.recovered else "not every model recovered"
    out.print(f"{verdict} (criterion: test RMSE < 1e-8)")


def _pendulum(seed: int, n_jobs, quiet: bool) -> None:
    from symid.studies.demos import run_pendulum_demo

    out.print("\nLab pendulum (DC motor, Coulomb friction, Ts = 0.05 s): learning alpha and "
              "omega at the next step from 5 s of random input (100 samples) ...")
    with stages(quiet) as stage:
        stage("pendulum: learning alpha and omega (2 SNGP fits)")
        result = run_pendulum_demo(seed=seed, n_jobs=n_jobs)
    table = Table(title=f"Pendulum models, errors on a fresh 5-s random-input log "
                        f"({result.n_test} steps)")
    for col in ("state", "one-step RMSE", "5-s RMSE_sim", "5-s full sim", "time (s)"):
        table.add_column(col)
    for r in result.rows:
        table.add_row(r.variable, f"{r.test_rmse:.2e}", f"{r.rmse_sim:.2e}",
                      f"{result.full_sim[r.variable]:.2e}", f"{r.seconds:.2f}")
    for r in result.rows:
        out.print(f"[bold]{r.equation}[/bold]")
    out.print(table)
    out.print("RMSE_sim (Eq. 4 of Kubalik et al. 2021) feeds back only the modelled state; "
              "the full simulation feeds back both (alpha in rad, omega in rad/s).")


def _swing_up(seed: int, n_jobs, quick: bool, out_dir: Path, quiet: bool) -> None:
    from symid.studies.demos import run_swing_up_demo

    out.print("\nSwing-up: value iteration on the learned model (reward -(0.5|pi - |alpha|| "
              "+ 0.01|omega|) - 0.05|u|, gamma = 0.95), the greedy policy run on the true "
              "pendulum ...")
    with stages(quiet) as stage:
        stage("swing-up: learning the model, value iteration on it and on the true "
              "simulator, running both policies")
        r = run_swing_up_demo(seed=seed, quick=quick, out_dir=out_dir, n_jobs=n_jobs)
    out.print(f"The model the policy is computed on ({r.settings}):")
    for equation in r.equations.values():
        out.print(f"[bold]{equation}[/bold]")
    table = Table(title=f"Swing-up from hanging down, 10 s ({r.grid})")
    for col in ("policy computed on", "swung up", "discounted return"):
        table.add_column(col)
    table.add_row("model learned from 5 s", "yes" if r.success else "no",
                  f"{r.learned_return:.3f}")
    table.add_row("true simulator", "yes" if r.true_success else "no", f"{r.true_return:.3f}")
    out.print(table)
    up = f"upright after {r.swing_up_time:.2f} s; " if r.swing_up_time is not None else ""
    out.print(f"{up}value iteration {r.vi_seconds:.2f} s ({r.sweeps} sweeps), model fit "
              f"{r.fit_seconds:.2f} s; return ratio true/learned {r.ratio:.3f} (1 = as good "
              "as the policy computed on the true model)")
    for path in r.plots:
        out.print(f"plot: {path}")


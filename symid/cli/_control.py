"""``symid control gym:ENV``: learn models of a gymnasium env from random actions, control it."""

from __future__ import annotations

import time
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from symid.cli._common import UserError, out
from symid.cli._progress import compile_notice, stages, warnings_as_lines

PREFIX = "gym:"

QUICK = {"grid": 21, "actions": 5, "episodes": 3}
"""Settings of ``--quick`` (a smoke run in a few seconds), unless given explicitly."""

DEFAULTS = {"grid": 41, "actions": 11, "episodes": 10}


def _env_id(env: str) -> str:
    if not env.startswith(PREFIX) or not env[len(PREFIX):].strip():
        raise UserError(f"ENV must be gym:ID, a gymnasium environment id (e.g. "
                        f"gym:Pendulum-v1), got {env!r}")
    return env[len(PREFIX):].strip()


LEARNERS = ("sngp", "mggp")
QUICK_LEARNER = {"sngp": {"population_size": 100, "n_epochs": 3, "epoch_length": 200},
                 "mggp": {"population_size": 100, "n_generations": 20}}
"""The small budgets of ``--quick``."""


def _regressor(method: str, seed: int, quick: bool):
    """The SR learner of the models: SNGP or MGGP, at their defaults or a small budget."""
    from symid.learners import make_learner
    from symid.mbrl import default_regressor

    if method not in LEARNERS:
        raise UserError(f"--method must be one of {list(LEARNERS)}, got {method!r}")
    if method == "sngp" and not quick:
        return default_regressor(seed)
    return make_learner(method, seed=seed, allowed=LEARNERS, **(QUICK_LEARNER[method]
                                                                if quick else {}))


def _settings(quick: bool, **given) -> dict:
    base = QUICK if quick else DEFAULTS
    return {k: base[k] if v is None else v for k, v in given.items()}


def control(
    env: Annotated[str, typer.Argument(help="gym:ID, a gymnasium environment with Box "
                                       "observation and action spaces (e.g. "
                                       "gym:Pendulum-v1).")],
    samples: Annotated[int, typer.Option(help="Random-action transitions to learn "
                                         "from.")] = 200,
    episodes: Annotated[int | None, typer.Option(help="Evaluation episodes on the real env "
                                                 "(default 10; 3 with --quick).")] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    grid: Annotated[int | None, typer.Option(help="Grid points per state dimension "
                                             "(default 41; 21 with --quick).")] = None,
    actions: Annotated[int | None, typer.Option(help="Actions per action dimension "
                                                "(default 11; 5 with --quick).")] = None,
    gamma: Annotated[float, typer.Option(help="Discount factor of value iteration.")] = 0.98,
    quick: Annotated[bool, typer.Option("--quick", help="Small SR budget, grid and "
                                        "evaluation (a smoke run).")] = False,
    method: Annotated[str, typer.Option(help="SR engine of the models: sngp or "
                                        "mggp.")] = "sngp",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display (the "
                                        "warnings are still shown).")] = False,
):
    """Learn models of a gymnasium env from random actions, then control the real env.

    Symptoms of a policy that cannot work (the data showed no reward signal, the env
    terminates episodes, the policy did worse than random actions) are shown as
    ``warning:`` lines on stderr.
    """
    from symid.control import ControlWarning

    env_id = _env_id(env)
    regressor = _regressor(method, seed, quick)
    opts = _settings(quick, grid=grid, actions=actions, episodes=episodes)
    for option, value, least in (("--samples", samples, 10), ("--episodes", opts["episodes"], 1),
                                 ("--actions", opts["actions"], 1)):
        if value < least:
            raise UserError(f"{option} must be >= {least}, got {value}")
    start = time.perf_counter()
    with warnings_as_lines(ControlWarning):
        result, evaluation = _learn_and_evaluate(env_id, samples, seed, opts, regressor,
                                                 gamma, method, quiet)
    _report(result, evaluation, time.perf_counter() - start, method)


def _learn_and_evaluate(env_id: str, samples: int, seed: int, opts: dict, regressor,
                        gamma: float, method: str, quiet: bool):
    """The learned policy and its evaluation, with the stages shown on stderr."""
    from symid.control import evaluate_env_policy, make_env
    from symid.mbrl import learn_env_policy

    environment = make_env(env_id)
    try:
        compile_notice(method.upper(), quiet)
        with stages(quiet) as show:
            def stage(text):
                show(f"{env_id}: {text}")

            result = learn_env_policy(environment, n_samples=samples, seed=seed,
                                      grid_points=opts["grid"], n_actions=opts["actions"],
                                      regressor=regressor, gamma=gamma, on_stage=stage)
            stage(f"running {opts['episodes']} episodes of the policy and of random actions")
            evaluation = evaluate_env_policy(environment, result.policy, opts["episodes"],
                                             seed=seed)
    finally:
        environment.close()
    return result, evaluation


def _report(result, evaluation, seconds: float, method: str = "sngp") -> None:
    data = result.data
    adapter = result.policy.adapter
    out.print(f"{result.env_id}: {len(result.rewards)} random-action transitions "
              f"({len(data.sequence_ids)} episode(s)); state: {adapter.description}")
    table = Table(title=f"Learned models ({method.upper()})")
    for col in ("variable", "equation"):
        table.add_column(col)
    for name, eq in result.equations(4).items():
        table.add_row(escape(name), escape(eq))
    out.print(table)
    out.print(f"reward model: training RMSE {result.reward_rmse():.3g}")
    vi = result.value_iteration
    t = result.timings
    sweeps = f"{vi.n_sweeps} sweep" + ("" if vi.n_sweeps == 1 else "s")
    out.print(f"value iteration: {vi.grid}, {len(vi.actions)} actions, gamma {vi.gamma:g}: "
              f"{sweeps} in {t['value_iteration']:.2f} s "
              f"({'converged' if vi.converged else 'not converged'}; "
              f"{vi.n_clipped} model transitions left the grid)")
    out.print(f"time: collecting {t['collect']:.2f} s, models {t['model']:.2f} s, "
              f"reward {t['reward']:.2f} s")
    table = Table(title=f"Episode return on the real {result.env_id} "
                        f"({len(evaluation.returns)} episodes, same initial states)")
    for col in ("policy", "mean return", "std"):
        table.add_column(col)
    table.add_row("learned (value iteration on the models)", f"{evaluation.mean:.1f}",
                  f"{evaluation.std:.1f}")
    table.add_row("random actions", f"{evaluation.random_mean:.1f}",
                  f"{evaluation.random_std:.1f}")
    out.print(table)
    out.print(f"total {seconds:.1f} s")

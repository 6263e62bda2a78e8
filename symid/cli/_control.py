"""``symid control gym:ENV``: learn models of a gymnasium env and control it.

From ``--samples`` random-action transitions, or episode by episode up to ``--steps``
training transitions with the planner in the loop (:func:`symid.mbrl.learn_episodic`).
"""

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


def _bounds(given: list[str]) -> dict | None:
    """``--bound NAME=LOW:HIGH`` options as termination bounds (an empty side is open)."""
    if not given:
        return None
    bounds = {}
    for text in given:
        name, sep, rest = text.partition("=")
        lo, sep2, hi = rest.partition(":")
        try:
            if not (sep and sep2 and name.strip()):
                raise ValueError
            bounds[name.strip()] = (float(lo) if lo.strip() else None,
                                    float(hi) if hi.strip() else None)
        except ValueError:
            raise UserError(f"--bound must be STATE=LOW:HIGH (e.g. theta=-0.2:0.2), got "
                            f"{text!r}") from None
    return bounds


def control(
    env: Annotated[str, typer.Argument(help="gym:ID, a gymnasium environment with a Box "
                                       "observation space and a Box or Discrete action "
                                       "space (e.g. gym:Pendulum-v1).")],
    samples: Annotated[int, typer.Option(help="Random-action transitions to learn "
                                         "from first.")] = 200,
    steps: Annotated[int | None, typer.Option(help="Training budget in env steps: above "
                                              "--samples, learn episode by episode with "
                                              "the planner in the loop.")] = None,
    planner: Annotated[str, typer.Option(help="auto (a registered task's planner, else "
                                         "value iteration up to 2 states, else MPPI), "
                                         "value-iteration, mppi or ilqr.")] = "auto",
    episodes: Annotated[int | None, typer.Option(help="Evaluation episodes on the real env "
                                                 "(default 10; 3 with --quick).")] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    grid: Annotated[int | None, typer.Option(help="Value iteration: grid points per state "
                                             "dimension (default 41; 21 with "
                                             "--quick).")] = None,
    actions: Annotated[int | None, typer.Option(help="Value iteration: actions per action "
                                                "dimension (default 11; 5 with "
                                                "--quick).")] = None,
    gamma: Annotated[float, typer.Option(help="Discount factor of value iteration.")] = 0.98,
    horizon: Annotated[int | None, typer.Option(help="MPPI: planning horizon in steps "
                                                "(default the task's, else 1.5 s).")] = None,
    reward: Annotated[str | None, typer.Option(help="The reward as an expression over the "
                                               "states, inputs and STATE_next, or 'learn' "
                                               "(default: the registered task's, else "
                                               "learned).")] = None,
    bound: Annotated[list[str] | None, typer.Option(help="STATE=LOW:HIGH: an episode ends "
                                                    "outside (repeatable; default the "
                                                    "task's, else learned).")] = None,
    dynamics: Annotated[str, typer.Option(help="Form of the state models: discrete "
                                          "(x_next = f(x, u)), continuous (dx/dt = f(x, u) "
                                          "from midpoint differences, RK4, angles as "
                                          "sin/cos) or auto (both; the field when it "
                                          "predicts the log clearly better).")] = "auto",
    observer: Annotated[str, typer.Option(help="What the planner acts on: none (the "
                                          "observed state) or ekf (an extended Kalman "
                                          "filter on the learned models, its noise "
                                          "estimated from the log; for noisy "
                                          "sensors).")] = "none",
    plot: Annotated[str | None, typer.Option(help="Save the learning curve to this image "
                                             "file (with --steps).")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Small SR budget, grid and "
                                        "evaluation (a smoke run).")] = False,
    method: Annotated[str, typer.Option(help="SR engine of the models: sngp or "
                                        "mggp.")] = "sngp",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display (the "
                                        "warnings are still shown).")] = False,
):
    """Learn models of a gymnasium env, plan on them, and control the real env.

    Symptoms of a policy that cannot work (the data showed no reward signal, the
    termination was learned from too few examples, the policy did worse than random
    actions) are shown as ``warning:`` lines on stderr.
    """
    from symid.control import ControlWarning
    from symid.mbrl import DYNAMICS, OBSERVERS, PLANNERS, PlannerSettings

    env_id = _env_id(env)
    regressor = _regressor(method, seed, quick)
    opts = _settings(quick, grid=grid, actions=actions, episodes=episodes)
    for option, value, least in (("--samples", samples, 10), ("--episodes", opts["episodes"], 1),
                                 ("--actions", opts["actions"], 1)):
        if value < least:
            raise UserError(f"{option} must be >= {least}, got {value}")
    if steps is not None and steps < samples:
        raise UserError(f"--steps ({steps}) must be at least --samples ({samples})")
    if planner not in PLANNERS:
        raise UserError(f"--planner must be one of {list(PLANNERS)}, got {planner!r}")
    if dynamics not in ("auto", *DYNAMICS):
        raise UserError(f"--dynamics must be one of {['auto', *DYNAMICS]}, got {dynamics!r}")
    if observer not in OBSERVERS:
        raise UserError(f"--observer must be one of {list(OBSERVERS)}, got {observer!r}")
    settings = PlannerSettings(planner, opts["grid"], opts["actions"], gamma, horizon)
    job = {"samples": samples, "steps": steps, "seed": seed, "settings": settings,
           "regressor": regressor, "reward": reward, "terminal": _bounds(bound or []),
           "episodes": opts["episodes"], "dynamics": dynamics, "observer": observer}
    start = time.perf_counter()
    with warnings_as_lines(ControlWarning):
        result, curve, evaluation = _learn_and_evaluate(env_id, job, method, quiet)
    _report(result, evaluation, time.perf_counter() - start, method, curve)
    if plot and curve is not None:
        _save_plot(curve, plot)


def _learn_and_evaluate(env_id: str, job: dict, method: str, quiet: bool):
    """The learned policy, the episodic run (or None) and the policy's evaluation."""
    from symid.control import evaluate_env_policy, make_env
    from symid.mbrl import learn_env_policy, learn_episodic

    environment = make_env(env_id)
    curve = None
    try:
        compile_notice(method.upper(), quiet)
        with stages(quiet) as show:
            def stage(text):
                show(f"{env_id}: {text}")

            common = {"seed": job["seed"], "planner": job["settings"],
                      "regressor": job["regressor"], "reward": job["reward"],
                      "terminal": job["terminal"], "on_stage": stage,
                      "dynamics": job["dynamics"], "observer": job["observer"]}
            if job["steps"] is not None and job["steps"] > job["samples"]:
                curve = learn_episodic(environment, max_steps=job["steps"],
                                       n_random=job["samples"], **common)
                result = curve.final
            else:
                result = learn_env_policy(environment, n_samples=job["samples"], **common)
            stage(f"running {job['episodes']} episodes of the policy and of random actions")
            evaluation = evaluate_env_policy(environment, result.policy, job["episodes"],
                                             seed=job["seed"])
    finally:
        environment.close()
    return result, curve, evaluation


def _save_plot(curve, path: str) -> None:
    from symid._utils._optional import require
    from symid.mbrl import plot_learning_curve

    matplotlib = require("matplotlib", "--plot needs")
    matplotlib.use("Agg")
    ax = plot_learning_curve(curve)
    ax.figure.tight_layout()
    ax.figure.savefig(path, dpi=120)
    out.print(f"learning curve saved to {escape(path)}")


def _report(result, evaluation, seconds: float, method: str = "sngp", curve=None) -> None:
    from symid.control import env_task

    data = result.data
    adapter = result.policy.adapter
    out.print(f"{result.env_id}: {len(result.rewards)} training transitions "
              f"({len(data.sequence_ids)} episode(s)); state: {adapter.description}")
    table = Table(title=f"Learned models ({method.upper()})")
    for col in ("variable", "equation"):
        table.add_column(col)
    for name, eq in result.equations(4).items():
        table.add_row(escape(name), escape(eq))
    out.print(table)
    out.print(f"model form: {_form(result)}")
    observer = getattr(result.policy, "observer", None)
    if observer is not None:
        noise = ", ".join(f"{name} {m:.3g}/{q:.3g}" for name, m, q in zip(
            result.data.states, observer.measurement_std, observer.process_std, strict=True))
        out.print(f"observer: extended Kalman filter on the models; noise std estimated "
                  f"from the log (measurement/process): {noise}")
    rmse = f" (RMSE {result.reward_rmse():.3g} on the logged rewards)"
    out.print(f"reward: {result.reward.source}, {escape(result.reward.equation)}{rmse}")
    out.print(f"termination: {escape(result.termination_source)}")
    if hasattr(result.termination, "rules"):
        out.print(escape(result.termination.rules()))
    _report_planner(result)
    if curve is not None:
        _report_curve(curve)
    task = env_task(result.env_id)
    table = Table(title=f"Episode return on the real {result.env_id} "
                        f"({len(evaluation.returns)} episodes, same initial states)")
    for col in ("policy", "mean return", "std"):
        table.add_column(col)
    table.add_row(f"learned ({result.planner} on the models)", f"{evaluation.mean:.1f}",
                  f"{evaluation.std:.1f}")
    table.add_row("random actions", f"{evaluation.random_mean:.1f}",
                  f"{evaluation.random_std:.1f}")
    if task is not None:
        table.add_row("solved score (reference)", f"{task.solved:.1f}", "")
    out.print(table)
    out.print(f"total {seconds:.1f} s")


def _form(result) -> str:
    """The model form, with the one-step scores when both forms were fitted."""
    text = {"discrete": "discrete: x_next = f(x, u)",
            "continuous": "continuous: dx/dt = f(x, u), RK4"}.get(result.dynamics,
                                                                 result.dynamics)
    if len(result.form_scores) > 1:
        scores = ", ".join(f"{k} {v:.3g}" for k, v in result.form_scores.items())
        from symid.mbrl import PREFER_MARGIN

        text += (f"; chosen by one-step error relative to the change (the field when "
                 f"below {PREFER_MARGIN:g} of the map's): {scores}")
    return text


def _report_planner(result) -> None:
    t = result.timings
    vi = result.value_iteration
    if vi is not None:
        sweeps = f"{vi.n_sweeps} sweep" + ("" if vi.n_sweeps == 1 else "s")
        out.print(f"value iteration: {vi.grid}, {len(vi.actions)} actions, gamma {vi.gamma:g}: "
                  f"{sweeps} in {t['planning']:.2f} s "
                  f"({'converged' if vi.converged else 'not converged'}; "
                  f"{vi.n_clipped} model transitions left the grid)")
    elif result.planner == "ilqr":
        mpc = result.policy.planner
        out.print(f"iLQR: horizon {mpc.horizon} steps, {mpc.iterations} iterations per "
                  "control step on the models' exact Jacobians")
    else:
        mpc = result.policy.planner
        out.print(f"MPPI: horizon {mpc.horizon} steps, {mpc.n_samples} candidate sequences "
                  "per control step")
    collect = f"collecting {t['collect']:.2f} s, " if "collect" in t else ""
    out.print(f"time: {collect}models {t['model']:.2f} s, reward {t['reward']:.2f} s")


def _report_curve(curve) -> None:
    table = Table(title=f"Learning curve ({curve.env_id})")
    # short headers: the table must fit an 80-column terminal
    for col in ("training steps", "return", "model form", "fit s", "ms/step", "first ms"):
        table.add_column(col)
    for p in curve.curve:
        table.add_row(str(p.steps), f"{p.mean:.1f}", p.dynamics, f"{p.fit_seconds:.1f}",
                      f"{p.plan_ms:.2f}", f"{p.first_ms:.1f}")
    out.print(table)
    solved = curve.steps_to_solve
    out.print(f"solved (return >= {curve.solved:g}) after {solved} training steps"
              if solved is not None else
              "not solved within the budget" if curve.solved is not None else
              "no solved score is known for this env: the whole budget was used")

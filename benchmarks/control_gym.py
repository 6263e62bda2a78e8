"""Benchmark of episodic model-based control on gymnasium tasks (issue 21's targets).

Run from the repository root::

    python benchmarks/control_gym.py                          # every task, 5 seeds
    python benchmarks/control_gym.py --tasks CartPole-v1 --seeds 2
    python benchmarks/control_gym.py --out runs.jsonl         # resumable: done runs are kept
    python benchmarks/control_gym.py --tasks InvertedPendulum-v5 --noise 0.01 --observer ekf

Per task and seed, :func:`symid.mbrl.learn_episodic` with symid's defaults (SNGP models in
the form that predicts the log better, discrete or continuous,
the registered reward and termination, the registered planner or the one the state
dimension gives):
``n_random`` random steps, then fit, evaluate (not counted), and one training episode with
exploration, until the evaluation return reaches the task's solved score or the training
budget is spent.  Printed per task: the runs solved, the median training steps to the
solved score (over the solved runs, with the unsolved counted as the budget), the median
final return, the median wall time, and the planning time per control step beside the
control period (the policy's own time, the first step of an episode -- iLQR's cold start,
before the first action -- apart).

The anchors are the published sample counts of the methods the issue names, as far as
they are stated here (see ``benchmarks/README.md`` for the sources); the targets are the
issue's.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.control import ControlWarning, env_task, make_env
from symid.mbrl import learn_episodic
from symid.systems import sampling_period

TASKS = {
    # env id: (training budget, random steps, longest training episode, evaluation episodes)
    "Pendulum-v1": (200, 200, 200, 5),
    "MountainCarContinuous-v0": (2000, 200, 999, 1),
    "CartPole-v1": (1000, 200, 200, 1),
    "Acrobot-v1": (1000, 200, 200, 1),
    "InvertedPendulum-v5": (1000, 200, 200, 1),
    "InvertedDoublePendulum-v5": (10000, 300, 300, 1),
    "symid/CartPoleSwingUp-v0": (200, 40, 40, 1),
}

TARGETS = {
    "Pendulum-v1": ">= -150 from <= 200 steps",
    "MountainCarContinuous-v0": ">= 90 within 2,000 steps",
    "CartPole-v1": "475 within 1,000 steps",
    "Acrobot-v1": ">= -100 within 1,000 steps",
    "InvertedPendulum-v5": "1,000 within 1,000 steps",
    "InvertedDoublePendulum-v5": ">= 9,000 within 10,000 steps",
    "symid/CartPoleSwingUp-v0": "solved within 20 s (200 steps)",
}

ANCHORS = {
    "symid/CartPoleSwingUp-v0": "PILCO: about 17.5 s",
    "InvertedPendulum-v5": "PETS / MBPO: thousands of steps",
    "InvertedDoublePendulum-v5": "PETS / MBPO: thousands of steps",
}


def noisy(env_id: str, std: float, seed: int):
    """The env with Gaussian noise of standard deviation ``std`` added to every observed
    component (gymnasium's ``TransformObservation``; the noise seeded by ``seed``)."""
    env = make_env(env_id)
    if std <= 0:
        return env
    from gymnasium.wrappers import TransformObservation

    rng = np.random.default_rng(10_000 + seed)
    return TransformObservation(
        env, lambda obs: obs + std * rng.standard_normal(np.shape(obs)), env.observation_space)


def run_one(env_id: str, seed: int, noise: float = 0.0, observer: str = "none") -> dict:
    """One episodic run: its curve, steps to solve, final return, times."""
    budget, n_random, episode_steps, eval_episodes = TASKS[env_id]
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ControlWarning)
        result = learn_episodic(noisy(env_id, noise, seed), max_steps=budget,
                                n_random=n_random, seed=seed, episode_steps=episode_steps,
                                eval_episodes=eval_episodes, observer=observer)
    env = make_env(env_id)
    return {"env": env_id, "seed": seed, "noise": noise, "observer": observer,
            "planner": result.final.planner,
            "steps_to_solve": result.steps_to_solve, "final_return": result.final_return,
            "curve": [[p.steps, p.mean] for p in result.curve],
            "forms": [p.dynamics for p in result.curve],
            "plan_ms": max(p.plan_ms for p in result.curve),
            "first_ms": max(p.first_ms for p in result.curve),
            "fit_s": float(sum(p.fit_seconds for p in result.curve)),
            "period_ms": _period_ms(env), "seconds": time.perf_counter() - start,
            "equations": result.final.equations(4)}


def _period_ms(env) -> float | None:
    """The env's control period in milliseconds (``None``: it tells none)."""
    try:
        return 1e3 * sampling_period(env)
    except ValueError:
        tau = getattr(env.unwrapped, "tau", None)            # CartPole-v1's step length
        return None if tau is None else 1e3 * float(tau)


def _load(path: Path | None) -> list[dict]:
    if path is None or not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _median_steps(runs: list[dict], budget: int) -> str:
    steps = [r["steps_to_solve"] if r["steps_to_solve"] is not None else np.inf for r in runs]
    med = float(np.median(steps))
    return f"{med:.0f}" if np.isfinite(med) else f"> {budget}"


def _first_ms(runs: list[dict]) -> str:
    """The longest first step of an episode (a cold start), or ``-`` for runs recorded
    before it was measured apart."""
    first = [r["first_ms"] for r in runs if "first_ms" in r]
    return f"{max(first):.0f}" if first else "-"


def _setting(run: dict) -> tuple:
    """What a run was measured under: env, observation noise, observer."""
    return run["env"], run.get("noise", 0.0), run.get("observer", "none")


def _table(runs: list[dict]) -> Table:
    table = Table(title="Episodic model-based control (median over seeds)")
    for col in ("task", "obs noise", "observer", "planner", "model form (last fit)", "solved",
                "steps to solve", "final return", "target",
                "wall s", "plan ms/step (max)", "first step ms (max)", "period ms", "anchor"):
        table.add_column(col)
    settings = sorted({_setting(r) for r in runs}, key=lambda k: (list(TASKS).index(k[0]),
                                                                  k[1], k[2]))
    for key in settings:
        env_id = key[0]
        mine = [r for r in runs if _setting(r) == key]
        solved = sum(r["steps_to_solve"] is not None for r in mine)
        forms = [r.get("forms", ["discrete"])[-1] for r in mine]
        form = ", ".join(f"{f} {forms.count(f)}/{len(forms)}" for f in sorted(set(forms)))
        table.add_row(env_id, f"{key[1]:g}", key[2], mine[0]["planner"], form,
                      f"{solved}/{len(mine)}",
                      _median_steps(mine, TASKS[env_id][0]),
                      f"{np.median([r['final_return'] for r in mine]):.1f}", TARGETS[env_id],
                      f"{np.median([r['seconds'] for r in mine]):.0f}",
                      f"{max(r['plan_ms'] for r in mine):.1f}", _first_ms(mine),
                      "-" if mine[0]["period_ms"] is None else f"{mine[0]['period_ms']:.0f}",
                      ANCHORS.get(env_id, ""))
    return table


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="*", default=list(TASKS), choices=list(TASKS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0,
                        help="seeds first-seed .. first-seed + seeds - 1 (to split a run)")
    parser.add_argument("--out", type=Path, default=None,
                        help="JSON-lines file of runs; runs already in it are not repeated")
    parser.add_argument("--noise", type=float, default=0.0,
                        help="standard deviation of Gaussian noise on every observed component")
    parser.add_argument("--observer", default="none", choices=["none", "ekf"],
                        help="what the planner acts on (symid.mbrl.OBSERVERS)")
    args = parser.parse_args(argv)
    console = Console(width=220)   # the table is wide: no squeeze in a log file
    runs = _load(args.out)
    done = {(*_setting(r), r["seed"]) for r in runs}
    for env_id in args.tasks:
        if env_task(env_id) is None:
            raise SystemExit(f"{env_id} is not a registered task")
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            if (env_id, args.noise, args.observer, seed) in done:
                continue
            run = run_one(env_id, seed, args.noise, args.observer)
            runs.append(run)
            if args.out is not None:
                with args.out.open("a") as fh:
                    fh.write(json.dumps(run) + "\n")
            console.print(f"{env_id} seed {seed}: solved at {run['steps_to_solve']}, final "
                          f"{run['final_return']:.1f}, {run['seconds']:.0f} s, planning "
                          f"{run['plan_ms']:.1f} ms/step")
    console.print(_table([r for r in runs if r["env"] in args.tasks
                          and r["seed"] < args.first_seed + args.seeds]))
    # the table shows every (noise, observer) setting in the file, e.g. the clean runs
    # beside the noisy ones


if __name__ == "__main__":
    main()

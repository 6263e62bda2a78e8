"""Planning time of iLQR per control step on learned models: compiled steps against
``predict_step``, warm-started steps against a cold start.

Run from the repository root::

    python benchmarks/ilqr_speed.py                    # InvertedDoublePendulum-v5
    python benchmarks/ilqr_speed.py --samples 200 --repeats 5

The models are symid's (SNGP) from ``--samples`` random steps of the env, in both forms
(the discrete map and the RK4 vector field); the planner is :class:`symid.control.ILQR`
with the registered task's reward, horizon 30.  Printed per form: the cold start (the first
call after a reset, :meth:`~symid.control.ILQR.cold_start`) and the mean warm-started step,
compiled and through ``predict_step``, their ratio, and the env's control period.  The
first compiled call is made once before timing (numba's compilation is cached on disk).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.control import ADAPTERS, ENV_TASKS, ILQR, ControlWarning, make_env
from symid.mbrl import learn_env_policy
from symid.systems import sampling_period


def time_planner(model, task, x, compiled: bool, repeats: int) -> tuple[float, float]:
    """Seconds of the cold start and mean seconds of a warm-started step."""
    mpc = ILQR(model.predict_step, task.objective, [(-1.0, 1.0)], horizon=30, random_state=0,
               compiled=compiled)
    t0 = time.perf_counter()
    mpc(x)
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(repeats):
        mpc(x)
    return cold, (time.perf_counter() - t0) / repeats


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="InvertedDoublePendulum-v5", choices=sorted(ENV_TASKS))
    parser.add_argument("--samples", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args(argv)
    env = make_env(args.env)
    task, adapter = ENV_TASKS[args.env], ADAPTERS[args.env]
    x = adapter(env.reset(seed=0)[0])
    table = Table(title=f"iLQR per control step on models of {args.env} "
                        f"(period {1e3 * sampling_period(env):.0f} ms)")
    for col in ("model form", "cold start ms (compiled)", "cold start ms (predict_step)",
                "warm ms/step (compiled)", "warm ms/step (predict_step)", "ratio"):
        table.add_column(col)
    for form in ("discrete", "continuous"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ControlWarning)
            model = learn_env_policy(env, n_samples=args.samples, seed=0, dynamics=form,
                                     planner="ilqr").model
        time_planner(model, task, x, True, 1)                     # compile once
        cc, cw = time_planner(model, task, x, True, args.repeats)
        pc, pw = time_planner(model, task, x, False, args.repeats)
        table.add_row(form, f"{1e3 * cc:.0f}", f"{1e3 * pc:.0f}", f"{1e3 * cw:.1f}",
                      f"{1e3 * pw:.1f}", f"{pw / cw:.1f}x")
    Console(width=160).print(table)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()

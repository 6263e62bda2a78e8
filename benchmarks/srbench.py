"""SRBench's ground-truth track: the Feynman equations and ODE-Strogatz at four noise levels.

Run from the repository root::

    python benchmarks/srbench.py --quick                       # smoke run, about 2 minutes
    python benchmarks/srbench.py                               # everything, 60 s per run
    python benchmarks/srbench.py --family feynman --noise 0 --jobs 2
    python benchmarks/srbench.py --peer symid-srbench operon-srbench sindy --family strogatz
    python benchmarks/srbench.py --sample 20 --budget 20       # 20 Feynman equations

Problems (``benchmarks/peers``):

* ``feynman`` -- the 100 equations of ``FeynmanEquations.csv`` (``feynman.py``): 10,000
  rows drawn uniformly from the variables' ranges, 7,500 for training and 2,500 for the
  test, as SRBench's data sets.
* ``strogatz`` -- the 14 ODE-Strogatz targets (``problems.py``): the derivatives of the
  seven two-state systems, simulated by symid (RK4) from random starts, labelled with
  the exact derivatives at the sampled states (400 rows for training, 400 for the test).

Each problem is run at every noise level of ``--noise`` (default 0, 0.001, 0.01, 0.1):
SRBench's target noise, Gaussian with a standard deviation of that fraction of the
training target's RMS, added to the training targets only.  ``--sample N`` keeps N
Feynman equations spread evenly over the table (every ``100/N``-th), for runs that
cannot afford all 100.

Every (problem, noise, peer, seed) is one run of the peer harness (``peers/run.py``) with
the budget ``--budget`` (default 60 s; each fit single-threaded, ``--jobs`` of them at
once), in a forked child killed after ``1.5 B + 10`` s.  Finished runs are recorded at
once in ``OUT/srbench.sqlite`` (symid's run store): an interrupted benchmark resumes where
it stopped when started again with the same ``--out``.

Printed, and written to ``OUT/srbench.md`` with the runs in ``OUT/srbench.csv``: the
table of SRBench's ground-truth figures -- per data group, noise level and peer, the
symbolic-solution rate (:func:`symid.metrics.symbolic_solution`: the model equals the
truth up to an additive constant or a non-zero factor, constants rounded to 3
significant digits; a Feynman variable whose range is above 0 is a positive symbol, from 0
up a nonnegative one, so ``sqrt(Abs(a))*sqrt(Abs(b))`` is ``sqrt(a*b)``; the symid peers'
models drop an ``Abs`` whose argument keeps its sign on the training rows,
:func:`symid.expr.resolve_abs`; the rate over real symbols,
SRBench's own, is the next column), the accuracy-solution rate (test R^2 > 0.999), the
median test R^2,
the median model size (SymPy nodes, the same count for every peer) and the median time
to solution (the wall time of the runs that found the symbolic solution).
"""

from __future__ import annotations

import argparse
import multiprocessing
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent / "peers"))

import feynman as feynman_module  # noqa: E402
import problems as problem_module  # noqa: E402
import run as harness  # noqa: E402

from symid.experiments import RunStore  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "runs" / "srbench"
EXPERIMENT = "srbench"
STORE_NAME = "srbench.sqlite"
NOISE_LEVELS = (0.0, 0.001, 0.01, 0.1)
FAMILIES = ("feynman", "strogatz")
DEFAULT_PEERS = ("symid-srbench", "operon-srbench", "sindy")
DEFAULT_BUDGET = 60.0
QUICK = {"budget": 5.0, "sample": 4, "noise": (0.0, 0.01), "strogatz": ("strogatz/glider",)}
TABLE_COLUMNS = ("data", "noise", "peer", "runs", "solution rate",
                 "solution rate, real symbols", "accuracy rate",
                 "median R2", "median size", "median time to solution s", "median wall s",
                 "not ok")


def base_problems(seed: int, families, sample: int | None = None,
                  names=None) -> list:
    """The noise-free problems of ``families`` for ``seed`` (``sample``: that many Feynman
    equations, evenly spread; ``names``: only those names or prefixes)."""
    out = []
    if "feynman" in families:
        found = feynman_module.feynman_problems(seed)
        if sample is not None and sample < len(found):
            found = [found[i] for i in np.linspace(0, len(found) - 1, sample).round()
                     .astype(int)]
        out += found
    if "strogatz" in families:
        wanted = [n for n in names or () if n.startswith("strogatz")] or None
        out += problem_module.make_problems(seed, wanted or ["strogatz"])
    if names:
        out = [p for p in out if any(p.name == n or p.name.startswith(n.rstrip("/") + "/")
                                     or n in FAMILIES and p.family == n for n in names)]
    return out


def noisy_problems(problems, noise_levels, seed: int) -> list:
    """Every problem at every noise level (the name gains ``/noise=...``)."""
    return [feynman_module.with_noise(p, float(noise), seed) for noise in noise_levels
            for p in problems]


def table(frame: pd.DataFrame) -> pd.DataFrame:
    """SRBench's ground-truth table: one row per data group, noise level and peer."""
    frame = frame.assign(data=frame["family"].map({"feynman": "Feynman",
                                                   "strogatz": "Strogatz"}),
                         noise=frame["problem"].str.extract(r"noise=([0-9.e-]+)$")[0])
    rows = []
    for (data, noise, peer), g in frame.groupby(["data", "noise", "peer"], sort=False):
        rows.append({"data": data, "noise": noise, "peer": peer, "runs": len(g),
                     "solution rate": _percent(g["exact"]),
                     "solution rate, real symbols": _percent(g["exact_real"]),
                     "accuracy rate": _percent(g["accuracy"]),
                     "median R2": harness._median(g["r2"], ".4f"),
                     "median size": harness._median(g["size"], ".0f"),
                     "median time to solution s": harness._median(g["time_to_solution"],
                                                                  ".1f"),
                     "median wall s": harness._median(g["wall_s"], ".1f"),
                     "not ok": ", ".join(f"{n} {s}" for s, n in
                                         g["status"].value_counts().items() if s != "ok")
                     or "-"})
    out = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    return out.sort_values(["data", "noise", "peer"], kind="stable").reset_index(drop=True)


def _percent(values) -> str:
    v = [bool(x) for x in values if x is not None and not (isinstance(x, float)
                                                            and np.isnan(x))]
    return f"{100 * np.mean(v):.1f} % ({sum(v)}/{len(v)})" if v else "-"


def write_report(frame: pd.DataFrame, out: Path, settings: dict, skipped=()) -> Path:
    """``srbench.csv`` (the runs) and ``srbench.md`` (the table, then per problem)."""
    out.mkdir(parents=True, exist_ok=True)
    frame.reindex(columns=list(harness.COLUMNS)).to_csv(out / "srbench.csv", index=False)
    lines = ["# SRBench ground-truth problems", "",
             ", ".join(f"{k}: {v}" for k, v in settings.items()), "",
             "Versions: " + ", ".join(f"{k} {v}" for k, v in harness.versions().items()), ""]
    lines += [f"- skipped {name}: {why}" for name, why in skipped]
    lines += ["", "Solution = SRBench's symbolic solution (the model equals the truth up to "
              "an additive constant or a non-zero factor, 3 significant digits); accuracy = "
              "test R^2 > 0.999; size = SymPy nodes; time to solution = median wall time of "
              "the runs that found the symbolic solution.", "",
              harness.markdown_table(table(frame)), "", "## Per problem", "",
              harness.markdown_table(harness.summarize(frame, ("problem", "peer"))), ""]
    path = out / "srbench.md"
    path.write_text("\n".join(lines))
    return path


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: 4 Feynman equations and the glider, noise 0 and 0.01, "
                         "5-s budget")
    ap.add_argument("--family", nargs="+", choices=FAMILIES, default=list(FAMILIES))
    ap.add_argument("--noise", nargs="+", type=float, default=None,
                    help="target noise levels (default 0 0.001 0.01 0.1)")
    ap.add_argument("--sample", type=int, default=None,
                    help="run N Feynman equations spread evenly over the table")
    ap.add_argument("--problem", nargs="+", default=None,
                    help="problem names or prefixes (e.g. feynman/I.6.2a strogatz/glider)")
    ap.add_argument("--peer", nargs="+", default=None,
                    help=f"peers (default {' '.join(DEFAULT_PEERS)})")
    ap.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1 (default 1)")
    ap.add_argument("--budget", type=float, default=None,
                    help=f"wall-time budget per run in s (default {DEFAULT_BUDGET:g})")
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs at once, one core each (default 1)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help="output folder (default runs/srbench, git-ignored)")
    ap.add_argument("--rerun", action="store_true",
                    help="run every selected run again (default: resume from the store)")
    args = ap.parse_args(argv)
    args.quick_strogatz = None
    if args.quick:
        args.budget = args.budget or QUICK["budget"]
        args.sample = args.sample or QUICK["sample"]
        args.noise = args.noise or list(QUICK["noise"])
        if args.problem is None and "strogatz" in args.family:
            args.quick_strogatz = list(QUICK["strogatz"])
    args.budget = args.budget or DEFAULT_BUDGET
    args.noise = list(NOISE_LEVELS) if args.noise is None else args.noise
    if any(n < 0 for n in args.noise):
        ap.error("--noise: levels must be >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    names, skipped = harness.select_peers(args.peer or list(DEFAULT_PEERS))
    tasks = []
    for seed in range(args.seeds):
        problems = base_problems(seed, args.family, args.sample, args.problem)
        if args.quick_strogatz:
            problems = [p for p in problems if p.family != "strogatz"
                        or any(p.name.startswith(q) for q in args.quick_strogatz)]
        tasks += [(p, name, seed) for p in noisy_problems(problems, args.noise, seed)
                  for name in names]
    print(f"{len(tasks)} runs: {len(names)} peer(s), noise {args.noise}, {args.seeds} "
          f"seed(s), budget {args.budget:g} s, {args.jobs} job(s)", flush=True)
    with RunStore(args.out / STORE_NAME) as store:
        frame = harness.run_all(tasks, store, budget=args.budget, jobs=args.jobs,
                                isolate=True, grace=10.0, rerun=args.rerun,
                                experiment=EXPERIMENT, label="srbench runs")
    settings = {"budget per run": f"{args.budget:g} s", "jobs": args.jobs,
                "seeds": args.seeds, "Feynman sample": args.sample or "all",
                "machine": f"{platform.machine()}, {multiprocessing.cpu_count()} cores",
                "python": platform.python_version(),
                "total": f"{time.perf_counter() - start:.0f} s"}
    path = write_report(frame, args.out, settings, skipped)
    print(harness.markdown_table(table(frame)))
    print(f"wrote {path} and {args.out / 'srbench.csv'} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Real-data benchmark: symid's NARX models on four measured records, beside linear ARX.

Run from the repository root::

    python benchmarks/real_data.py                    # default: ~15 min on 2 cores
    python benchmarks/real_data.py --quick            # 1 seed, 2 lag choices (~2 min)
    python benchmarks/real_data.py --seeds 5 --out results.md --data DIR

The records are those of ``../shared/data/sysid/`` (relative to the repository root;
``--data DIR`` or the environment variable ``SYMID_SYSID_DATA`` point elsewhere); its
README gives each record's protocol and the published results.  Protocol, per record:

- **Split.**  Cascaded tanks: the estimation record ``uEst/yEst`` trains, the test record
  ``uVal/yVal`` is used only for the final test figure (never for any choice).  DaISy
  records: chronological split, the first part estimates, the rest tests (ball-and-beam
  750/250, robot arm 768/256, exchanger 3000/1000, the deepSI defaults).
- **Choices on training data only.**  The last 25 % of the estimation record is a
  validation part; every order or lag choice is the one with the smallest free-run RMSE
  there (fitted on the first 75 %).  The chosen model is then refitted on the whole
  estimation record and simulated on the test part.
- **Linear ARX** (fitted in the same run): least squares of ``y[k+1]`` on
  ``y[k] .. y[k-ny+1]``, ``u[k] .. u[k-nu+1]`` and a constant, ``ny, nu`` in 1..8.
- **symid**: ``NARXModel(ny, nu, SNGPRegressor(...))`` with default settings, the function
  set the data's README suggests (``sqrt`` for the tanks) or symid's default otherwise,
  over ``--seeds`` seeds (SNGP seed = seed).  Its lag choices are screened by the linear
  model: the three ARX orders with the smallest validation free-run RMSE (two with
  ``--quick``), a training-data-only choice as in system identification practice.
- **Free run** (simulation): started from the first ``max(ny, nu)`` measured outputs of the
  test part, driven by the measured input alone; the RMSE is over the samples after those
  (at most 8 of 1024 for the tanks; the technical note averages all 1024, the official
  loader skips the first 5 or 50, which changes the figure by well under 0.01 V here).
  A free run that raises ``SimulationDiverged`` or goes non-finite counts as diverged and
  is left out of the median (the count is printed).
- **Terms** are the features of an equation, the constant not counted (ARX: ``ny + nu``).

The published cascaded-tanks numbers are those of the README's table (free-run RMSE on
the test record, V); the DaISy records have no published free-run figures.

**Noisy project protocols** (``--protocols``, default all; ``--protocol-seeds``, default
10): the TurtleBot, pendulum, hopper-NARX, drone and magman protocols of
``benchmarks/dynamic_models.py`` (shared through ``benchmarks/_protocols.py``) with
measurement noise, learned by ``SNGPRegressor`` with default settings and the paper's
function set.  Beside each: least squares on the true structure
(``symid.baselines.GrayBoxRegressor`` on the true features, the same model class and
data; for the hopper, which has no closed form, linear ARX).  Reported per variable:
the median number of terms against the true term count, and the median test RMSE_sim
against that of the least-squares fit (see ``benchmarks/_noisy_protocols.py``).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import fmt, load_average, median  # noqa: E402
from _noisy_protocols import PROTOCOLS, run_protocol  # noqa: E402
from _sysid_records import (  # noqa: E402, F401  (the loaders are re-exported for the tests)
    ARX_ORDERS,
    DEFAULT_DATA,
    RECORDS,
    SCREENED_LAGS,
    Record,
    arx_benchmark,
    arx_step,
    chronological_split,
    data_dir,
    fit_arx,
    free_run,
    load_record,
    load_tanks,
    regressors,
    screened_lags,
    sim_rmse,
    splits,
    validation_split,
)


# ------------------------------------------------------------------------ symid
def dataset(u, y, Ts):
    from symid.data import Dataset

    return Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=Ts)


def narx_rmse(model, data) -> float:
    """Free-run RMSE of ``model`` on ``data``; inf when the run diverges."""
    from symid.integrate import SimulationDiverged

    try:
        with np.errstate(all="ignore"):
            value = model.rmse_sim(data, "y")
    except (SimulationDiverged, FloatingPointError, OverflowError):
        return float("inf")
    return float(value) if np.isfinite(value) else float("inf")


def fit_narx(u, y, Ts, ny, nu, functions, seed):
    import symid
    from symid.dynamics import NARXModel

    kw = {} if functions is None else {"functions": functions}
    est = symid.SNGPRegressor(random_state=seed, n_jobs=1, **kw)
    return NARXModel(ny=ny, nu=nu, regressor=est).fit(dataset(u, y, Ts))


def symid_seed(rec: Record, est, test, lags, seed: int) -> dict:
    """One seed: lags chosen on the validation part, refit on all, free run on the test."""
    (u, y), (ut, yt) = est, test
    fit, val = validation_split(len(y))
    t0 = time.perf_counter()
    scores = {}
    for ny, nu in lags:
        model = fit_narx(u[fit], y[fit], rec.Ts, ny, nu, rec.functions, seed)
        scores[(ny, nu)] = narx_rmse(model, dataset(u[val], y[val], rec.Ts))
    ny, nu = min(scores, key=scores.get)
    model = fit_narx(u, y, rec.Ts, ny, nu, rec.functions, seed)
    test_rmse = narx_rmse(model, dataset(ut, yt, rec.Ts))
    return {"seed": seed, "ny": ny, "nu": nu, "val": scores[(ny, nu)], "test": test_rmse,
            "terms": int(model.predictors_["y"].model.n_features),
            "equation": model.equations()["y"], "seconds": time.perf_counter() - t0}


@dataclass
class Result:
    """Everything measured on one record."""

    key: str
    arx: dict
    runs: list = field(default_factory=list)

    @property
    def finite(self):
        return [r["test"] for r in self.runs if np.isfinite(r["test"])]

    def summary(self) -> dict:
        tests, terms = self.finite, [r["terms"] for r in self.runs]
        return {"record": RECORDS[self.key].name, "seeds": len(self.runs),
                "symid median": median(tests),
                "symid min": min(tests) if tests else float("nan"),
                "symid max": max(tests) if tests else float("nan"),
                "diverged": len(self.runs) - len(tests),
                "symid terms": float(np.median(terms)) if terms else float("nan"),
                "ARX test": self.arx["test"], "ARX terms": self.arx["terms"],
                "symid/ARX": median(tests) / self.arx["test"]}


def run_record(folder, key: str, n_seeds: int, quick: bool, jobs: int) -> Result:
    rec = RECORDS[key]
    parts = splits(folder, key)
    result = Result(key, arx_benchmark(parts["est"], parts["test"]))
    lags = screened_lags(result.arx, 2 if quick else SCREENED_LAGS)
    result.runs = Parallel(n_jobs=jobs)(
        delayed(symid_seed)(rec, parts["est"], parts["test"], lags, s) for s in range(n_seeds))
    return result


# ------------------------------------------------------------------------ reporting
def record_lines(result: Result) -> list[dict]:
    """One row per method (ARX, each symid seed) of a record's table."""
    a = result.arx
    rows = [{"method": "linear ARX (least squares)", "lags": f"ny={a['ny']}, nu={a['nu']}",
             "val RMSE": a["val"], "test RMSE": a["test"], "terms": a["terms"], "equation": ""}]
    for r in result.runs:
        rows.append({"method": f"symid SNGP, seed {r['seed']}",
                     "lags": f"ny={r['ny']}, nu={r['nu']}", "val RMSE": r["val"],
                     "test RMSE": r["test"], "terms": r["terms"], "fit s": r["seconds"],
                     "equation": r["equation"]})
    return rows


def cell(value) -> str:
    if isinstance(value, str):
        return value
    if value is None:
        return "-"
    return "diverged" if np.isinf(value) else fmt(value, ".3g")


def print_table(console, title, rows, columns, notes="") -> None:
    from rich.table import Table

    t = Table(title=title)
    for c in columns:
        t.add_column(c, justify="left" if c in ("method", "record", "lags", "protocol", "variable")
                     else "right")
    for row in rows:
        t.add_row(*[cell(row.get(c)) for c in columns])
    console.print(t)
    if notes:
        console.print(notes)


def report_record(console, result: Result) -> None:
    rec = RECORDS[result.key]
    s = result.summary()
    notes = (f"symid test RMSE over {s['seeds']} seeds: median {cell(s['symid median'])} "
             f"(min {cell(s['symid min'])}, max {cell(s['symid max'])}), "
             f"{s['diverged']} diverged; {rec.notes}")
    if rec.published:
        notes += "\nPublished free-run test RMSE (V): " + "; ".join(
            f"{m}: {v}" for m, v in rec.published)
    best = min(result.runs, key=lambda r: r["test"])
    notes += f"\nBest symid model: {best['equation']}"
    print_table(console, f"{rec.name}: free-run RMSE (validation = last 25 % of the "
                "estimation part; test as in the protocol)", record_lines(result),
                RECORD_COLUMNS, notes)


RECORD_COLUMNS = ["method", "lags", "val RMSE", "test RMSE", "terms", "fit s"]


SUMMARY_COLUMNS = ["record", "seeds", "symid median", "symid min", "symid max", "diverged",
                   "symid terms", "ARX test", "ARX terms", "symid/ARX"]


def write_out(path: Path, results: list[Result], protocol_rows: list[dict]) -> None:
    """CSV (one row per method and seed, then the protocol rows) or Markdown (the tables),
    by the file's suffix."""
    rows = [{"record": RECORDS[r.key].name, **line} for r in results for line in
            record_lines(r)]
    if path.suffix.lower() == ".csv":
        pd.DataFrame(rows + protocol_rows).to_csv(path, index=False)
        return
    text = ["# Real-data benchmark", "",
            markdown([r.summary() for r in results], SUMMARY_COLUMNS), ""]
    for r in results:
        text += [f"## {RECORDS[r.key].name}", "",
                 markdown(record_lines(r), [*RECORD_COLUMNS, "equation"]), ""]
    if protocol_rows:
        text += ["## Noisy project protocols", "", markdown(protocol_rows, PROTOCOL_COLUMNS), ""]
    path.write_text("\n".join(text))


def markdown(rows: list[dict], columns: list[str]) -> str:
    """A Markdown table of ``rows`` (numbers to three significant digits)."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(row.get(c)).replace("|", "\\|") for c in columns) + " |"
              for row in rows]
    return "\n".join(lines)


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", default=None, help="folder of the records (default: "
                   "../shared/data/sysid relative to the repository root)")
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds per record (default 5)")
    p.add_argument("--quick", action="store_true", help="1 seed, 2 lag choices")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--only", default=None, help=f"comma-separated of {sorted(RECORDS)}")
    p.add_argument("--protocols", default="all",
                   help=f"noisy project protocols: 'all', 'none' or a comma-separated list of "
                   f"{sorted(PROTOCOLS)}")
    p.add_argument("--protocol-seeds", type=int, default=10,
                   help="seeds per noisy protocol (default 10)")
    p.add_argument("--out", default=None, help="write the results to a .csv or .md file")
    return p.parse_args(argv)


def chosen_keys(text, known, what: str) -> list[str]:
    """The keys of a comma-separated option (``all``/``none`` allowed); ValueError if unknown."""
    if text in (None, "all"):
        return list(known)
    if text == "none":
        return []
    keys = [k.strip() for k in text.split(",") if k.strip()]
    unknown = [k for k in keys if k not in known]
    if unknown:
        raise ValueError(f"unknown {what}(s) {unknown}; known: {sorted(known)}")
    return keys


def run_records(console, folder, keys, args) -> list[Result]:
    results = []
    for key in keys:
        n = 1 if args.quick else (args.seeds or RECORDS[key].seeds)
        t = time.perf_counter()
        results.append(run_record(folder, key, n, args.quick, args.jobs))
        report_record(console, results[-1])
        console.print(f"[dim]{key}: {time.perf_counter() - t:.1f} s[/dim]\n")
    if results:
        print_table(console, "Summary: free-run test RMSE, symid (median over seeds) vs linear "
                    "ARX of the same run", [r.summary() for r in results], SUMMARY_COLUMNS)
    return results


def run_protocols(console, keys, args) -> list[dict]:
    rows, t = [], time.perf_counter()
    n = 1 if args.quick else args.protocol_seeds
    for key in keys:
        rows += run_protocol(key, n, args.jobs)
    if rows:
        notes = "\n".join(f"{PROTOCOLS[k].name}: {PROTOCOLS[k].noise}" for k in keys)
        print_table(console, "Noisy project protocols: symid (SNGP defaults, the paper's "
                    "function set) vs least squares on the true structure; medians over seeds",
                    rows, PROTOCOL_COLUMNS, notes + "\nsize ratio = symid terms / true terms; "
                    "error ratio = symid RMSE_sim / LS-true RMSE_sim (medians; diverged runs "
                    "left out of symid's median and counted)")
        console.print(f"[dim]protocols: {time.perf_counter() - t:.1f} s[/dim]\n")
    return rows


PROTOCOL_COLUMNS = ["protocol", "variable", "seeds", "true terms", "symid terms", "size ratio",
                    "symid RMSE_sim", "LS-true RMSE_sim", "error ratio", "diverged", "fit s"]


def main(argv=None) -> int:
    from rich.console import Console

    console = Console(width=None if sys.stdout.isatty() else 160)
    args = parse_args(argv)
    try:
        folder = data_dir(args.data)
        records = chosen_keys(args.only, RECORDS, "record")
        protocols = chosen_keys(args.protocols, PROTOCOLS, "protocol")
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    results = run_records(console, folder, records, args)
    rows = run_protocols(console, protocols, args)
    if args.out:
        write_out(Path(args.out), results, rows)
        console.print(f"results written to {args.out}")
    console.print(f"total {time.perf_counter() - t0:.1f} s, {args.jobs} job(s), "
                  f"load average {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

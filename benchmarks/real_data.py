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
  a few lag choices, over ``--seeds`` seeds (SNGP seed = seed).
- **Free run** (simulation): started from the first ``max(ny, nu)`` measured outputs of the
  test part, driven by the measured input alone; the RMSE is over the samples after those
  (at most 8 of 1024 for the tanks; the technical note averages all 1024, the official
  loader skips the first 5 or 50, which changes the figure by well under 0.01 V here).
  A free run that raises ``SimulationDiverged`` or goes non-finite counts as diverged and
  is left out of the median (the count is printed).
- **Terms** are the features of an equation, the constant not counted (ARX: ``ny + nu``).

The published cascaded-tanks numbers are those of the README's table (free-run RMSE on
the test record, V); the DaISy records have no published free-run figures.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import fmt, load_average, median  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DATA = Path(os.environ.get("SYMID_SYSID_DATA") or ROOT.parent / "shared" / "data" / "sysid")
VALIDATION_FRACTION = 0.25
ARX_ORDERS = tuple((ny, nu) for ny in range(1, 9) for nu in range(1, 9))

TANKS_PUBLISHED = (
    ("linear ARX / LTI state space (Champneys et al. 2024)", "0.685 / 0.588"),
    ("best linear approximation (Relan et al. 2017)", "0.75"),
    ("polynomial NARX / GP-NARX (Champneys et al. 2024)", "0.413 / 0.622"),
    ("GRU / LSTM (Champneys et al. 2024)", "0.396 / 0.490"),
    ("PNLSS / NLSS2 (Relan et al. 2017)", "0.45 / 0.34"),
    ("subspace encoder, discrete / continuous (Beintema et al.)", "0.37 / 0.306"),
    ("SINDy with hidden upper tank (Ugolini et al. 2024)", "0.55"),
    ("physics grey box with overflow (Rogers 2017 / Worden 2018)", "0.18 / 0.191"),
)


@dataclass(frozen=True)
class Record:
    """One input/output record and its protocol."""

    name: str
    file: str
    input: str
    output: str
    Ts: float
    n_est: int | None           # chronological split point (None: separate test record)
    lags: tuple                 # (ny, nu) choices for symid
    functions: str | None       # None: symid's default function set
    seeds: int                  # default number of seeds
    published: tuple = ()
    notes: str = ""


RECORDS = {
    "tanks": Record("cascaded tanks", "tanque.csv", "u", "y", 4.0, None,
                    ((1, 1), (2, 2), (3, 3)), "+,-,*,sqrt", 5, TANKS_PUBLISHED,
                    "function set +,-,*,sqrt (the README's Torricelli sqrt terms); "
                    "min/max/clip for the overflow are not in symid's function set."),
    "ball-and-beam": Record("ball and beam (DaISy 96-004)", "ball-and-beam.csv", "u", "y", 0.1,
                            750, ((2, 2), (3, 3), (4, 4)), None, 3,
                            notes="near double integrator: long free runs drift."),
    "robot-arm": Record("flexible robot arm (DaISy 96-009)", "robot-arm.csv", "u", "y", 1.0,
                        768, ((2, 2), (4, 4), (6, 6)), None, 3,
                        notes="no sampling time documented: Ts = 1 (samples)."),
    "exchanger": Record("heat exchanger (DaISy 97-002)", "exchanger.csv", "q", "th", 1.0,
                        3000, ((1, 1), (2, 2), (3, 3)), None, 3,
                        notes="symid's default set contains * for the bilinear q*th term."),
}


# ------------------------------------------------------------------------ loading
def data_dir(path=None) -> Path:
    """The data folder; ``FileNotFoundError`` naming it when it or a record is missing."""
    folder = Path(path) if path is not None else DEFAULT_DATA
    if not folder.is_dir():
        raise FileNotFoundError(f"data folder {folder} not found: the benchmark needs the "
                                "records of shared/data/sysid beside the repository "
                                "(or pass --data DIR)")
    missing = [r.file for r in RECORDS.values() if not (folder / r.file).is_file()]
    if missing:
        raise FileNotFoundError(f"data folder {folder} lacks {missing}")
    return folder


def load_tanks(folder) -> dict:
    """The cascaded-tanks record: ``uEst, yEst, uVal, yVal`` (1024 each) and ``Ts``.

    The file's header names are quoted and each line ends with a comma (an extra,
    empty column, dropped here); ``Ts`` is given in the first data row only.
    """
    frame = pd.read_csv(Path(folder) / "tanque.csv")
    frame = frame.loc[:, ~frame.columns.str.startswith("Unnamed")]
    frame = frame.dropna(how="all")
    expected = ["uEst", "uVal", "yEst", "yVal", "Ts"]
    if list(frame.columns) != expected:
        raise ValueError(f"tanque.csv: columns {list(frame.columns)}, expected {expected}")
    ts = frame["Ts"].dropna().unique()
    if len(ts) != 1:
        raise ValueError(f"tanque.csv: column 'Ts' holds {list(ts)}, expected one value")
    out = {c: frame[c].to_numpy(dtype=float) for c in expected[:4]}
    for c, v in out.items():
        if not np.all(np.isfinite(v)):
            raise ValueError(f"tanque.csv: column {c!r} has a missing value at row "
                             f"{int(np.flatnonzero(~np.isfinite(v))[0])}")
    out["Ts"] = float(ts[0])
    return out


def load_record(folder, key: str) -> dict:
    """``{"u", "y"}`` arrays of a DaISy record (input and output columns of its spec)."""
    rec = RECORDS[key]
    frame = pd.read_csv(Path(folder) / rec.file)
    for c in (rec.input, rec.output):
        if c not in frame.columns:
            raise ValueError(f"{rec.file}: no column {c!r} (has {list(frame.columns)})")
        if not np.all(np.isfinite(frame[c].to_numpy(dtype=float))):
            raise ValueError(f"{rec.file}: column {c!r} has a missing value")
    return {"u": frame[rec.input].to_numpy(dtype=float),
            "y": frame[rec.output].to_numpy(dtype=float)}


def chronological_split(n: int, n_first: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the first ``n_first`` samples and of the rest."""
    if not 0 < n_first < n:
        raise ValueError(f"split point {n_first} must lie in 1..{n - 1}")
    return np.arange(n_first), np.arange(n_first, n)


def validation_split(n: int, fraction: float = VALIDATION_FRACTION):
    """Chronological fit/validation split of an estimation record (last ``fraction``)."""
    return chronological_split(n, n - int(round(fraction * n)))


def splits(folder, key: str) -> dict:
    """``{"est": (u, y), "test": (u, y)}`` of a record under its protocol."""
    if key == "tanks":
        t = load_tanks(folder)
        return {"est": (t["uEst"], t["yEst"]), "test": (t["uVal"], t["yVal"])}
    r = load_record(folder, key)
    first, rest = chronological_split(len(r["y"]), RECORDS[key].n_est)
    return {"est": (r["u"][first], r["y"][first]), "test": (r["u"][rest], r["y"][rest])}


# ------------------------------------------------------------------------ linear ARX
def regressors(y, u, ny: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``[y_k .. y_{k-ny+1}, u_k .. u_{k-nu+1}]`` and targets ``y_{k+1}``."""
    lag = max(ny, nu)
    ks = np.arange(lag - 1, len(y) - 1)
    cols = [y[ks - i] for i in range(ny)] + [u[ks - i] for i in range(nu)]
    return np.stack(cols, axis=1), y[ks + 1]


def fit_arx(y, u, ny: int, nu: int) -> np.ndarray:
    """Least-squares ARX coefficients ``[a_0..a_{ny-1}, b_0..b_{nu-1}, c]``."""
    Z, t = regressors(np.asarray(y, float), np.asarray(u, float), ny, nu)
    A = np.column_stack([Z, np.ones(len(Z))])
    return np.linalg.lstsq(A, t, rcond=None)[0]


def free_run(step, y, u, ny: int, nu: int) -> np.ndarray:
    """Simulated outputs: the first ``max(ny, nu)`` are ``y``'s, the rest fed back.

    ``step`` maps one regressor row (as :func:`regressors`) to ``y_{k+1}``.
    """
    lag = max(ny, nu)
    sim = np.array(y, dtype=float)
    for k in range(lag - 1, len(y) - 1):
        row = np.concatenate([sim[k - np.arange(ny)], u[k - np.arange(nu)]])
        sim[k + 1] = step(row)
        if not np.isfinite(sim[k + 1]):
            return np.full_like(sim, np.inf)
    return sim


def arx_step(coef: np.ndarray):
    return lambda row: float(row @ coef[:-1] + coef[-1])


def sim_rmse(sim, y, lag: int) -> float:
    e = np.asarray(sim[lag:]) - np.asarray(y[lag:])
    return float(np.sqrt(np.mean(e ** 2))) if np.all(np.isfinite(e)) else float("inf")


def arx_benchmark(est, test) -> dict:
    """Orders chosen on the validation part, refitted on the estimation record, tested."""
    (u, y), (ut, yt) = est, test
    fit, val = validation_split(len(y))
    scores = {}
    for ny, nu in ARX_ORDERS:
        coef = fit_arx(y[fit], u[fit], ny, nu)
        sim = free_run(arx_step(coef), y[val], u[val], ny, nu)
        scores[(ny, nu)] = sim_rmse(sim, y[val], max(ny, nu))
    ny, nu = min(scores, key=scores.get)
    coef = fit_arx(y, u, ny, nu)
    sim = free_run(arx_step(coef), yt, ut, ny, nu)
    return {"ny": ny, "nu": nu, "val": scores[(ny, nu)], "test": sim_rmse(sim, yt, max(ny, nu)),
            "terms": ny + nu}


# ------------------------------------------------------------------------ symid
def dataset(u, y, Ts):
    from symid.data import Dataset

    return Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=Ts)


def narx_rmse(model, data) -> float:
    """Free-run RMSE of ``model`` on ``data``; inf when the run diverges."""
    from symid.integrate import SimulationDiverged

    try:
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
    lags = rec.lags[:2] if quick else rec.lags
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
        t.add_column(c, justify="left" if c in ("method", "record", "lags") else "right")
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


def write_out(path: Path, results: list[Result]) -> None:
    """CSV (one row per method and seed) or Markdown (the tables) by the file's suffix."""
    rows = [{"record": RECORDS[r.key].name, **line} for r in results for line in
            record_lines(r)]
    if path.suffix.lower() == ".csv":
        pd.DataFrame(rows).to_csv(path, index=False)
        return
    text = ["# Real-data benchmark", "",
            markdown([r.summary() for r in results], SUMMARY_COLUMNS), ""]
    for r in results:
        text += [f"## {RECORDS[r.key].name}", "",
                 markdown(record_lines(r), [*RECORD_COLUMNS, "equation"]), ""]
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
                   help="seeds per record (default: 5 for the tanks, 3 for the others)")
    p.add_argument("--quick", action="store_true", help="1 seed, 2 lag choices")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--only", default=None, help=f"comma-separated of {sorted(RECORDS)}")
    p.add_argument("--out", default=None, help="write the results to a .csv or .md file")
    return p.parse_args(argv)


def main(argv=None) -> int:
    from rich.console import Console

    console = Console(width=None if sys.stdout.isatty() else 160)
    args = parse_args(argv)
    try:
        folder = data_dir(args.data)
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    chosen = args.only.split(",") if args.only else list(RECORDS)
    unknown = [c for c in chosen if c not in RECORDS]
    if unknown:
        print(f"error: unknown record(s) {unknown}; known: {sorted(RECORDS)}", file=sys.stderr)
        return 2
    t0, results = time.perf_counter(), []
    for key in chosen:
        n = 1 if args.quick else (args.seeds or RECORDS[key].seeds)
        t = time.perf_counter()
        results.append(run_record(folder, key, n, args.quick, args.jobs))
        report_record(console, results[-1])
        console.print(f"[dim]{key}: {time.perf_counter() - t:.1f} s[/dim]\n")
    print_table(console, "Summary: free-run test RMSE, symid (median over seeds) vs linear "
                "ARX of the same run", [r.summary() for r in results], SUMMARY_COLUMNS)
    if args.out:
        write_out(Path(args.out), results)
        console.print(f"results written to {args.out}")
    console.print(f"total {time.perf_counter() - t0:.1f} s, {args.jobs} job(s), "
                  f"load average {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

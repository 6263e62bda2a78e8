"""The four measured records of ``shared/data/sysid`` for ``benchmarks/real_data.py``:
their protocols (splits, published numbers), loaders that handle the files' quirks, and
the linear ARX baseline (least squares and free-run simulation)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DATA = Path(os.environ.get("SYMID_SYSID_DATA") or ROOT.parent / "shared" / "data" / "sysid")
VALIDATION_FRACTION = 0.25
ARX_ORDERS = tuple((ny, nu) for ny in range(1, 9) for nu in range(1, 9))
SCREENED_LAGS = 3           # lag choices of symid: the best ARX orders on validation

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
    lags: tuple                 # (ny, nu) choices of the peers harness (benchmarks/peers)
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
                            750, ((2, 2), (3, 3), (4, 4)), None, 5,
                            notes="near double integrator: long free runs drift."),
    "robot-arm": Record("flexible robot arm (DaISy 96-009)", "robot-arm.csv", "u", "y", 1.0,
                        768, ((2, 2), (4, 4), (6, 6)), None, 5,
                        notes="no sampling time documented: Ts = 1 (samples)."),
    "exchanger": Record("heat exchanger (DaISy 97-002)", "exchanger.csv", "q", "th", 1.0,
                        3000, ((1, 1), (2, 2), (3, 3)), None, 5,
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
    ranked = sorted(scores, key=scores.get)
    ny, nu = ranked[0]
    coef = fit_arx(y, u, ny, nu)
    sim = free_run(arx_step(coef), yt, ut, ny, nu)
    return {"ny": ny, "nu": nu, "val": scores[(ny, nu)], "test": sim_rmse(sim, yt, max(ny, nu)),
            "terms": ny + nu, "ranked": ranked}


def screened_lags(arx: dict, n: int = SCREENED_LAGS) -> tuple:
    """The ``n`` ARX orders with the smallest validation free-run RMSE (training data only):
    linear order screening, the lag choices symid's NARX models are tried with."""
    return tuple(arx["ranked"][:n])

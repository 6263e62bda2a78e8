"""The 100 Feynman equations of SRBench's ground-truth track as problems of the peer harness.

The equations and their variable ranges are read from ``FeynmanEquations.csv``
(``../shared/data/feynman`` relative to the repository root, or the folder named by
``SYMID_FEYNMAN_DATA``).  Each formula is read by symid's own expression parser
(:func:`symid.expr.parse_sympy`: nothing in the file is evaluated), and the data are
generated as SRBench's Feynman data sets were: every variable drawn uniformly from its
range, :data:`N_SAMPLES` rows (SRBench's ``max_train_samples`` cap of 10,000), split
75/25 into training and test rows.  The rows depend on the seed and on the equation's
number only, so every peer and every noise level of one seed sees the same inputs.

Noise is SRBench's *target noise*, added by :func:`with_noise` to the training targets
only: Gaussian, of standard deviation ``noise * sqrt(mean(y_train**2))``.  The test
targets stay clean, so the truth is still the conditional mean the model should find.
"""

from __future__ import annotations

import csv
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy
from problems import Problem, symbols

from symid.expr import parse_sympy

N_SAMPLES = 10_000
TRAIN_SHARE = 0.75
DATA_ENV = "SYMID_FEYNMAN_DATA"
FILE_NAME = "FeynmanEquations.csv"
NOISE_SEED_OFFSET = 7919


def data_dir() -> Path:
    """The folder of ``FeynmanEquations.csv``."""
    if os.environ.get(DATA_ENV):
        return Path(os.environ[DATA_ENV])
    return Path(__file__).resolve().parents[3] / "shared" / "data" / "feynman"


def equations(path: Path | None = None) -> list[dict]:
    """The rows of the equation table: ``name``, ``number``, ``output``, ``formula``,
    ``variables`` and ``ranges`` (a ``(low, high)`` per variable)."""
    path = path or data_dir() / FILE_NAME
    if not path.exists():
        raise FileNotFoundError(f"{path} not found; set {DATA_ENV} to the folder of "
                                f"{FILE_NAME}")
    out = []
    with path.open(newline="") as handle:
        for line, row in enumerate(csv.DictReader(handle), start=2):
            if not row.get("Filename"):
                continue
            n = int(row["# variables"])
            names = tuple(row[f"v{i}_name"] for i in range(1, n + 1))
            try:
                ranges = tuple((float(row[f"v{i}_low"]), float(row[f"v{i}_high"]))
                               for i in range(1, n + 1))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{path.name} line {line}: a variable range is not a "
                                 f"number ({exc})") from None
            out.append({"name": row["Filename"], "number": int(row["Number"]),
                        "output": row["Output"], "formula": row["Formula"],
                        "variables": names, "ranges": ranges})
    return out


def truth_expression(formula: str, variables, name: str = "") -> sympy.Expr:
    """The formula as a SymPy expression over real symbols (parsed, not evaluated)."""
    expr = parse_sympy(formula, list(variables), what=f"Feynman formula {name}")
    syms = symbols(variables)
    return expr.xreplace({s: syms[s.name] for s in expr.free_symbols})


def feynman_problem(eq: dict, seed: int) -> Problem:
    """One equation's noise-free problem for ``seed``."""
    rng = np.random.default_rng([seed, eq["number"]])
    lows, highs = np.array(eq["ranges"]).T
    X = rng.uniform(lows, highs, size=(N_SAMPLES, len(eq["variables"])))
    expr = truth_expression(eq["formula"], eq["variables"], eq["name"])
    syms = symbols(eq["variables"])
    fn = sympy.lambdify([syms[v] for v in eq["variables"]], expr, "numpy")
    with np.errstate(all="ignore"):
        y = np.broadcast_to(np.asarray(fn(*X.T), dtype=float), (N_SAMPLES,)).copy()
    if not np.all(np.isfinite(y)):
        raise ValueError(f"Feynman {eq['name']}: the formula is not finite on its ranges")
    n_train = int(TRAIN_SHARE * N_SAMPLES)
    from feynman_units import units_for  # it reads this module's table

    units = dict(units_for(eq["name"]))
    units["y"] = units.pop(eq["output"])
    return Problem(
        name=f"feynman/{eq['name']}", family="feynman", variables=tuple(eq["variables"]),
        X_train=X[:n_train], y_train=y[:n_train], X_test=X[n_train:], y_test=y[n_train:],
        truth=sympy.sstr(expr), description=f"{eq['output']} = {eq['formula']}",
        meta={"number": eq["number"], "n_variables": len(eq["variables"]),
              # judged over these as nonnegative or positive symbols (their range says so)
              "nonnegative": tuple(v for v, (low, _) in zip(eq["variables"], eq["ranges"],
                                                            strict=True) if low == 0),
              "positive": tuple(v for v, (low, _) in zip(eq["variables"], eq["ranges"],
                                                         strict=True) if low > 0),
              # the physical units of the variables and of the target (as "y")
              "units": {k: v for k, v in units.items() if k in (*eq["variables"], "y")}})


def feynman_problems(seed: int, wanted=None) -> list[Problem]:
    """The Feynman problems for ``seed`` (only those ``wanted`` names select, if given)."""
    out = []
    for eq in equations():
        name = f"feynman/{eq['name']}"
        if wanted is not None and not any(w.rstrip("/") in ("feynman", name)
                                          or name.startswith(w) for w in wanted):
            continue
        out.append(feynman_problem(eq, seed))
    return out


def with_noise(problem: Problem, noise: float, seed: int) -> Problem:
    """``problem`` with SRBench's target noise on its training targets (test clean);
    the name gains ``/noise=...``."""
    if noise == 0:
        return replace(problem, name=f"{problem.name}/noise=0", meta=dict(problem.meta,
                                                                          noise=0.0))
    rng = np.random.default_rng([seed + NOISE_SEED_OFFSET, int(round(noise * 1e6)),
                                 *map(ord, problem.name)])
    y = problem.y_train
    sigma = noise * float(np.sqrt(np.mean(y ** 2)))
    return replace(problem, name=f"{problem.name}/noise={noise:g}",
                   y_train=y + rng.normal(0.0, sigma, size=y.shape),
                   meta=dict(problem.meta, noise=float(noise), noise_sigma=sigma))

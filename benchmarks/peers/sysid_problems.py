"""Noisy project protocols and measured records as one-step problems of the peer benchmark.

The data, splits and true structures are those of ``benchmarks/real_data.py`` (shared
through ``benchmarks/_noisy_protocols.py`` and ``benchmarks/_sysid_records.py``); this
module only turns each modelled variable into one scalar regression problem: the
variable's next value from the regressors its protocol's model uses.

Families
--------
``noisy`` (9 problems, a fresh data set per seed)
    The noisy TurtleBot, pendulum, hopper-NARX, drone and magman protocols of
    :data:`_noisy_protocols.PROTOCOLS`: training on the protocol's training data, test
    on all of its test sequences (one step each).  Regressors: the states and inputs of
    ``Dataset.transitions("next")``, restricted to the protocol's ``model_inputs``
    (drone: ``v, theta, phi, psi``; magman: ``y, v``); the hopper: ``Dataset.lagged(2,
    1)`` (``h, h_1, u``).  Structure: the protocol's true features (none for the hopper).
``real`` (4 problems, the same data for every seed)
    The measured records of :data:`_sysid_records.RECORDS` (``../shared/data/sysid`` or
    ``SYMID_SYSID_DATA``): NARX regressors ``y .. y_{ny-1}, u .. u_{nu-1}`` of the
    record's middle lag choice (tanks 2/2, ball-and-beam 3/3, robot arm 4/4, exchanger
    2/2), target ``y_{k+1}``; training on the estimation part (tanks: ``uEst/yEst``;
    DaISy: the first part of the chronological split), test on the test part (tanks:
    ``uVal/yVal``).  No true structure.  When the data folder is missing, the family
    is skipped with a notice (an error when it was asked for by name).

Each problem carries a reference fitted on the same training rows:
least squares on the true structure (``symid.baselines.GrayBoxRegressor`` on the true
features, intercept included), or linear ARX (least squares on the regressors) where
there is no structure; ``meta["reference_rmse"]`` is its one-step test RMSE, and
``meta["true_terms"]`` the number of additive terms of the true structure.  These
problems have no exact truth: the runner scores them by test RMSE (and its ratio to the
reference), model size and, where a structure is known, structure recovery
(``structure.structure_solution``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

BENCHMARKS = Path(__file__).resolve().parents[1]
if str(BENCHMARKS) not in sys.path:
    sys.path.insert(0, str(BENCHMARKS))

from _noisy_protocols import PROTOCOLS, protocol_data  # noqa: E402
from _sysid_records import RECORDS, data_dir, splits  # noqa: E402
from problems import Problem  # noqa: E402
from real_data import dataset  # noqa: E402
from structure import additive_terms  # noqa: E402

NOISY, REAL = "noisy", "real"
#: which of a record's lag choices gives the regressors (the middle one)
REAL_LAG_CHOICE = 1


def _wanted(wanted, prefix: str) -> bool:
    """Whether a ``--problem`` selection asks for anything under ``prefix``."""
    return wanted is None or any(
        w.rstrip("/") == prefix or w.startswith(prefix + "/")
        or prefix.startswith(w.rstrip("/") + "/") for w in wanted)


def _one_step(data, protocol, variable):
    """``(X, y)`` of one modelled variable: its next value from its regressors."""
    if protocol.narx is not None:
        X, Y = data.lagged(*protocol.narx)
        return X, Y[variable]
    X, Y = data.transitions("next")
    if protocol.model_inputs is not None:
        X = X[list(protocol.model_inputs[variable])]
    return X, Y[variable]


def _stack(datasets, protocol, variable):
    parts = [_one_step(d, protocol, variable) for d in datasets]
    return pd.concat([p[0] for p in parts]), pd.concat([p[1] for p in parts])


def reference_rmse(X, y, Xt, yt, features=None) -> float:
    """One-step test RMSE of least squares on ``features`` (``None``: the regressors)."""
    from symid.baselines import GrayBoxRegressor

    ref = GrayBoxRegressor(None if features is None else list(features)).fit(X, y)
    return float(np.sqrt(np.mean((np.asarray(yt) - ref.predict(Xt)) ** 2)))


def _library(variables, structure) -> tuple[str, ...]:
    """The regressors plus the true structure's terms (PySINDy's "best case")."""
    terms = [str(t) for t in additive_terms(structure or (), variables)]
    return tuple(dict.fromkeys([*variables, *terms]))


def _problem(name, family, X, y, Xt, yt, structure, description, meta) -> Problem:
    variables = tuple(X.columns)
    terms = len(additive_terms(structure, variables)) if structure else None
    meta = dict(meta, reference_rmse=reference_rmse(X, y, Xt, yt, structure),
                true_terms=terms)
    return Problem(name=name, family=family, variables=variables, X_train=X.to_numpy(),
                   y_train=y.to_numpy(), X_test=Xt.to_numpy(), y_test=yt.to_numpy(),
                   truth=None, library=_library(variables, structure),
                   description=description, structure=structure, noisy=True, meta=meta)


def noisy_problems(seed: int, wanted=None) -> list[Problem]:
    """The noisy protocols' variables for one seed (protocols not asked for are skipped)."""
    out = []
    for key, protocol in PROTOCOLS.items():
        family = f"{NOISY}/{key}"
        if not _wanted(wanted, family):
            continue  # simulating costs (the hopper's ~15 s)
        train, _, tests = protocol_data(key, seed)   # the validation data stay unused
        for v in protocol.variables:
            X, y = _stack([train], protocol, v)
            Xt, yt = _stack(tests, protocol, v)
            structure = None if protocol.truth is None else tuple(protocol.truth[v])
            reference = "least squares on the true structure" if structure else "linear ARX"
            out.append(_problem(
                f"{family}/{v}", family, X, y, Xt, yt, structure,
                f"next {v}, {protocol.name}; {protocol.noise}",
                {"reference": reference, "protocol": key}))
    return out


def real_problems(seed: int, wanted=None) -> list[Problem]:
    """The measured records (the same for every seed; ``seed`` is the learners')."""
    keys = [k for k in RECORDS if _wanted(wanted, f"{REAL}/{k}")]
    if not keys:
        return []
    try:
        folder = data_dir()
    except FileNotFoundError as exc:
        if wanted is not None:
            raise
        print(f"skipping the {REAL!r} problems: {exc}", file=sys.stderr)
        return []
    return [_record_problem(folder, key) for key in keys]


def _record_problem(folder, key: str) -> Problem:
    rec = RECORDS[key]
    ny, nu = rec.lags[REAL_LAG_CHOICE]
    parts = splits(folder, key)
    (u, y), (ut, yt) = parts["est"], parts["test"]
    X, Y = dataset(u, y, rec.Ts).lagged(ny, nu)
    Xt, Yt = dataset(ut, yt, rec.Ts).lagged(ny, nu)
    return _problem(f"{REAL}/{key}/y", f"{REAL}/{key}", X, Y["y"], Xt, Yt["y"], None,
                    f"next y of the {rec.name} record, NARX ny={ny}, nu={nu}; "
                    f"{len(Y)} estimation rows, {len(Yt)} test rows",
                    {"reference": "linear ARX", "record": key, "lags": (ny, nu)})


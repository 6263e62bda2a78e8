"""The pools of final models of the BOSNGP runs, shared by Table 1 and Fig. 8.

Every run that kept its candidates stores them as the ``pool`` metric (JSON); here they
are unpacked into one DataFrame (:func:`pool_frame`), with the names of the one-phase
and two-phase methods whose pools the study compares (:data:`ONE_PHASE`,
:data:`TWO_PHASE`).  The tables (:mod:`symid.studies.bosngp._report`) and the
figures (:mod:`symid.studies.bosngp._figures`) both read the pools from here.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from symid.experiments import done_runs

ONE_PHASE, TWO_PHASE = "BOSNGP-1p", "BOSNGP-2p"


def pool_frame(frame) -> pd.DataFrame:
    """Every final model of every run that kept candidates (the ``pool`` metric).

    Returns
    -------
    DataFrame
        Columns ``problem, variable, method, seed, candidate, phase, c_t, train_c_c,
        rmse_sim, c_c, selected`` (validation ``rmse_sim`` and ``c_c``).
    """
    done = done_runs(frame)
    if "pool" not in done.columns:
        return pd.DataFrame(columns=["problem", "variable", "method", "seed", "candidate",
                                     "phase", "c_t", "train_c_c", "rmse_sim", "c_c",
                                     "selected"])
    parts = []
    for _, run in done[done["pool"].notna()].iterrows():
        pool = json.loads(run["pool"])
        n = len(pool["phase"])
        part = pd.DataFrame({
            "problem": run["problem"], "variable": run["variable"], "method": run["method"],
            "seed": run["seed"], "candidate": np.arange(n), "phase": pool["phase"],
            "c_t": pool["c_t"], "train_c_c": pool["train_c_c"],
            "rmse_sim": pool.get("rmse_sim", [np.nan] * n),
            "c_c": pool.get("c_c", [np.nan] * n)})
        part["selected"] = part["candidate"] == pool.get("selected", -1)
        parts.append(part)
    if not parts:
        return pool_frame(done.drop(columns=["pool"]))
    out = pd.concat(parts, ignore_index=True)
    for col in ("c_t", "train_c_c", "rmse_sim", "c_c"):
        out[col] = pd.to_numeric(out[col], errors="coerce").astype(float)
    return out

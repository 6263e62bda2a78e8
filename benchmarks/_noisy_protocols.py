"""Noisy variants of the project's protocols for ``benchmarks/real_data.py``.

Per protocol and seed: symid (``SNGPRegressor`` with default settings and the paper's
function set, the dynamic model's defaults, and the protocol's validation data where it
has some) beside least squares on the true structure
(:class:`symid.baselines.GrayBoxRegressor` on the true features, same model class,
same data).  Reported per variable: symid's model size against the true term count and
its free-run (RMSE_sim) test error against that of the least-squares fit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from _protocols import (
    DRONE_NOISE,
    drone_data,
    hopper_data,
    magman_data,
    pendulum_data,
    turtlebot_data,
)

PENDULUM_NOISE = (0.005, 0.05)   # rad, rad/s: chosen (the lab pendulum's level is not given)
HOPPER_NOISE = 0.002             # m, chosen
MAGMAN_NOISE = (1e-4, 1e-3)      # m, m/s, chosen
HOPPER_HORIZON = 50              # 1 s free runs (a long free run of a hopper drifts in phase)


@dataclass(frozen=True)
class Protocol:
    """A noisy learning protocol, its model class and its true structure."""

    name: str
    functions: str
    variables: tuple
    truth: dict | None            # variable -> true features (None: linear ARX reference)
    noise: str
    model_inputs: dict | None = None
    narx: tuple | None = None     # (ny, nu) for a NARX model


PROTOCOLS = {
    "turtlebot": Protocol(
        "TurtleBot (lag + noise)", "+,-,*,cube,sin,cos,sign", ("x", "y", "phi"),
        {"x": ["x", "vf*cos(phi)"], "y": ["y", "vf*sin(phi)"], "phi": ["phi", "va"]},
        "the protocol's own: noise std 0.002 m, 0.002 m, 0.005 rad and actuator lag"),
    "pendulum": Protocol(
        "pendulum (random-5s)", "+,-,*,sin,cos,sign", ("alpha", "omega"),
        {"alpha": ["alpha", "omega"], "omega": ["omega", "u", "sin(alpha)", "sign(omega)"]},
        f"measurement noise std {PENDULUM_NOISE} (alpha, omega), chosen"),
    "hopper": Protocol(
        "hopper NARX (ny=2, nu=1)", "+,-,*,sin,cos,sign", ("h",), None,
        f"measurement noise std {HOPPER_NOISE} m on h, chosen; reference: linear ARX "
        f"(no closed form); free runs of {HOPPER_HORIZON} steps", narx=(2, 1)),
    "drone": Protocol(
        "drone (figure 8)", "+,-,*,square,cube,sin,cos,tan", ("vx", "vy"),
        {"vx": ["vx", "cos(psi)*tan(theta)/cos(phi) + sin(psi)*tan(phi)"],
         "vy": ["vy", "sin(psi)*tan(theta)/cos(phi) - cos(psi)*tan(phi)"]},
        f"measurement noise std {DRONE_NOISE} (as benchmarks/dynamic_models.py)",
        model_inputs={v: [v, "theta", "phi", "psi"] for v in ("vx", "vy")}),
    "magman": Protocol(
        "magman (coil-3 training set)", "+,-,*,cube,sin,cos", ("y",), {"y": ["y", "v"]},
        f"measurement noise std {MAGMAN_NOISE} (y, v), chosen; truth: Euler-discretised",
        model_inputs={"y": ["y", "v"]}),
}


def protocol_data(key: str, seed: int):
    """``(train, validation or None, [test datasets])`` of one seed.

    The validation data are the protocol's own (TurtleBot's validation sequence, the
    drone's second figure-8 flight, magman's coil-3 settle run); without them symid
    holds out the tail of the training record when it needs validation data.
    """
    if key == "turtlebot":
        train, val, test = turtlebot_data(seed)
        return train, val, [test.select([i]) for i in test.sequence_ids]
    if key == "pendulum":
        train, test = pendulum_data(seed, noise_std=PENDULUM_NOISE)
        return train, None, [test]
    if key == "hopper":
        train, test = hopper_data(seed, noise_std=HOPPER_NOISE)
        return train, None, [test]
    if key == "drone":
        train, tests = drone_data(seed)
    else:
        train, tests = magman_data(seed, noise_std=MAGMAN_NOISE)
    return train, tests["validation"], [d for name, d in tests.items() if name != "validation"]


def _model(p: Protocol, regressor, variable=None, **kw):
    from symid.dynamics import NARXModel, StateSpaceModel

    if p.narx is not None:
        return NARXModel(ny=p.narx[0], nu=p.narx[1], regressor=regressor, **kw)
    states = list(p.variables) if variable is None else [variable]
    inputs = None if p.model_inputs is None else {v: p.model_inputs[v] for v in states}
    return StateSpaceModel(regressor, states=states, model_inputs=inputs, **kw)


def _rmse(model, tests, variable) -> float:
    """Median over the test sets of the free-run RMSE; inf when one diverges."""
    from symid.integrate import SimulationDiverged

    kw = {"horizon": HOPPER_HORIZON} if variable == "h" else {}
    values = []
    for data in tests:
        try:
            with np.errstate(all="ignore"):
                values.append(float(model.rmse_sim(data, variable, **kw)))
        except (SimulationDiverged, FloatingPointError, OverflowError):
            return float("inf")
    value = float(np.median(values))
    return value if np.isfinite(value) else float("inf")


def protocol_seed(key: str, seed: int) -> dict:
    """symid and least squares on the true structure, one seed: per-variable results."""
    import symid
    from symid.baselines import GrayBoxRegressor

    p = PROTOCOLS[key]
    train, validation, tests = protocol_data(key, seed)
    t0 = time.perf_counter()
    model = _model(p, symid.SNGPRegressor(functions=p.functions, random_state=seed,
                                          n_jobs=1)).fit(train, validation)
    seconds = (time.perf_counter() - t0) / len(p.variables)
    out = {}
    for v in p.variables:
        feats = None if p.truth is None else p.truth[v]
        # least squares on the true structure, as before simulation-error refinement
        ref = _model(p, GrayBoxRegressor(feats), v, refine=None).fit(train)
        true_terms = len(feats) if feats else len(ref.predictors_[v].model.coefficients)
        out[v] = {"terms": int(model.predictors_[v].model.n_features), "true terms": true_terms,
                  "rmse": _rmse(model, tests, v), "ls rmse": _rmse(ref, tests, v),
                  "seconds": seconds}
    return out


def run_protocol(key: str, n_seeds: int, jobs: int) -> list[dict]:
    """Per-variable summary rows of ``n_seeds`` seeds run in ``jobs`` processes."""
    from joblib import Parallel, delayed

    runs = Parallel(n_jobs=jobs)(delayed(protocol_seed)(key, s) for s in range(n_seeds))
    return summarise(key, runs)


def summarise(key: str, runs: list[dict]) -> list[dict]:
    """Per-variable rows: medians over seeds, ratios to the true structure's figures."""
    p = PROTOCOLS[key]
    rows = []
    for v in p.variables:
        res = [r[v] for r in runs]
        finite = [r["rmse"] for r in res if np.isfinite(r["rmse"])]
        ls = float(np.median([r["ls rmse"] for r in res]))
        terms = float(np.median([r["terms"] for r in res]))
        sym = float(np.median(finite)) if finite else float("inf")
        true = res[0]["true terms"]
        rows.append({"protocol": p.name, "variable": v, "seeds": len(res),
                     "true terms": true if p.truth else f"{true} (ARX)", "symid terms": terms,
                     "size ratio": terms / res[0]["true terms"], "symid RMSE_sim": sym,
                     "LS-true RMSE_sim": ls, "error ratio": sym / ls,
                     "diverged": len(res) - len(finite),
                     "fit s": float(np.median([r["seconds"] for r in res]))})
    return rows

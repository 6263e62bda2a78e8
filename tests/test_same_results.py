"""Same seed, same results: fixed runs of every engine and dynamic model, compared with the
results recorded in ``tests/data/same_results.json``.

The record is the safeguard of restructuring work (moving modules, sharing code between
engines): a change that is meant to keep the arithmetic must keep every fitted structure
and every constant.  A change that is *meant* to change results records them again, and
says so in its commit::

    python tests/test_same_results.py --record

Structures (feature strings, lags, chosen candidates) must match exactly; constants to
1e-9 relative or 1e-12 absolute.  The same commit did not always reproduce the last bits:
BOSNGP's intercept of 5.7e-4 (from coefficients of order 1) moved by 1e-15 between runs
an hour apart, with every structure and coefficient equal (the cause is not established;
vectorised sums that depend on memory alignment are one candidate).  A real change moves
a constant far more.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

RECORD = Path(__file__).resolve().parent / "data" / "same_results.json"
REL, ABS = 1e-9, 1e-12


def _robot_xy(state: str, n: int = 24):
    from symid.systems import make

    data = make("mobile-robot").collect("uniform", seed=0, n_samples=n)
    X, Y = data.transitions()
    return X, Y[state]


def _sngp():
    import symid

    X, y = _robot_xy("x")
    return symid.SNGPRegressor(n_epochs=5, epoch_length=300, population_size=200,
                               random_state=0, n_jobs=1).fit(X, y)


def _mggp():
    import symid

    X, y = _robot_xy("phi")
    return symid.MGGPRegressor(population_size=60, n_generations=8, random_state=0,
                               n_jobs=1).fit(X, y)


def _bosngp():
    import symid

    X, y = _robot_xy("y")
    return symid.BOSNGPRegressor(n_models=4, population_size=30, n_iterations=5,
                                 n_generations=3, n_mixing_generations=2, random_state=0,
                                 n_jobs=1).fit(X, y)


def _pendulum_state_space():
    import symid
    from symid.dynamics import StateSpaceModel
    from symid.systems import make

    data = make("pendulum").collect("random-5s", seed=0, noise_std=(0.005, 0.05))
    est = symid.SNGPRegressor(functions="+,-,*,sin,cos,sign", n_epochs=4, epoch_length=300,
                              population_size=200, random_state=0, n_jobs=1)
    return StateSpaceModel(est).fit(data)


def _narx():
    import pandas as pd

    import symid
    from symid.data import Dataset
    from symid.dynamics import NARXModel

    rng = np.random.default_rng(0)
    u = np.repeat(rng.uniform(0.1, 1.0, 31), 10)[:300]
    y = np.zeros(300)
    for k in range(299):
        y[k + 1] = 0.9 * y[k] + 0.2 * np.sqrt(u[k])
    y = y + 0.01 * rng.normal(size=300)
    data = Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=1.0)
    est = symid.SNGPRegressor(n_epochs=4, epoch_length=300, population_size=200,
                              random_state=0, n_jobs=1)
    return NARXModel(ny=2, nu=2, regressor=est).fit(data)


def _summary_of_estimator(est) -> dict:
    out = {"model": est.model_.to_dict()}
    if hasattr(est, "front_models_"):
        out["front"] = [m.to_dict() for m in est.front_models_]
    return out


def _summary_of_dynamic(model) -> dict:
    data = model.to_dict()
    data.pop("params", None)
    return data


STUDY_RUNS = {
    "bosngp": [("turtlebot", "BOSNGP-1p", "x", 0), ("turtlebot", "BOSNGP-2p+PF", "phi", 0),
               ("drone", "Gray-box", "vy", 0), ("drone", "Baseline+PF1", "vx", 1)],
    "feature-size": [("pendulum/n=25", "sngp/nf=3", "omega", 0),
                     ("mobile-robot/n=10", "sngp/nf=10", "phi", 0)],
    "free-flight": [("hammer", "ESN", "all", 0), ("ball", "SVR-Poly", "all", 0)],
    "free-flight-grid": [("hammer", "ESN/n_reservoir=20,spectral_radius=0.1", "all", 0)],
    "sample-selection": [("mobile-robot", "PERMIT", "all", 0)],
    "sngp-vs-mggp": [("mobile-robot", "MGGP", "phi", 1), ("mobile-robot", "SNGP", "phi", 1)],
}
"""Runs of every study's smoke profile (``symid reproduce NAME --smoke``), each about a
second: (problem, method, variable, seed)."""

STUDY_REL = {"study-bosngp": 1e-6}
"""Looser relative tolerances of some studies' records.  BOSNGP's results moved in the last
bits (1e-16 relative in the candidates' training RMSE) between a numba cache built by the
whole test suite and a fresh one, and a free-run simulation of a candidate amplified that
to 2e-8; on magman, whose constraint violations are at rounding level (1e-10), it flipped
the count of phase-II front members, so that run is not recorded (the cause is not
established: see the issue notes)."""


def _study_runs(name: str) -> dict:
    """The study's chosen smoke runs through the runner: status, metrics and model."""
    import symid.studies  # noqa: F401 -- registers the studies
    from symid.experiments import execute, get_experiment

    wanted = STUDY_RUNS[name]
    specs = [r for r in get_experiment(name).smoke_profile().run_specs()
             if (r.problem.name, r.method.name, r.variable, r.seed) in wanted]
    assert len(specs) == len(wanted), f"{name}: runs {wanted} not all in the smoke profile"
    out = {}
    for run in specs:
        rec = execute(run)
        metrics = dict(rec.metrics)
        for name_, value in metrics.items():    # JSON text: the sample-selection record,
            if isinstance(value, str) and value.startswith(("{", "[")):   # BOSNGP's pool
                metrics[name_] = json.loads(value)
        metrics.pop("warnings", None)
        out[run.key] = {"status": rec.status, "metrics": metrics, "model": rec.model}
    return out


def _demo_robot() -> dict:
    """``symid demo``'s first part: the mobile robot's three models."""
    from symid.studies.demos import run_demo

    result = run_demo(n_jobs=1)
    return {"rows": [dict(vars(r)) for r in result.rows], "recovered": result.recovered}


def _demo_swing_up() -> dict:
    """``symid demo --quick``'s swing-up: the learned equations, the policy's outcome."""
    from symid.studies.demos import run_swing_up_demo

    r = run_swing_up_demo(quick=True, plots=False, n_jobs=1)
    return {"equations": r.equations, "sweeps": r.sweeps, "success": r.success,
            "learned_return": r.learned_return, "true_return": r.true_return,
            "swing_up_time": r.swing_up_time}


RUNS = {
    **{f"study-{name}": (lambda name=name: _study_runs(name)) for name in STUDY_RUNS},
    "demo-robot": _demo_robot,
    "demo-swing-up": _demo_swing_up,
    "sngp-robot-x": lambda: _summary_of_estimator(_sngp()),
    "mggp-robot-phi": lambda: _summary_of_estimator(_mggp()),
    "bosngp-robot-y": lambda: _summary_of_estimator(_bosngp()),
    "state-space-pendulum": lambda: _summary_of_dynamic(_pendulum_state_space()),
    "narx-first-order": lambda: _summary_of_dynamic(_narx()),
}


WALL_CLOCK = {"seconds", "fit_s", "train_s", "traj_ms", "ekf_step_ms"}
"""Keys that hold measured times, left out of the record (and any ending in ``_seconds``:
the dynamic models' ``fit_seconds``, ``select_seconds``)."""


def _is_time(key: str) -> bool:
    return key in WALL_CLOCK or key.endswith("_seconds")


def _json(value):
    """``value`` as plain JSON types (the record's form), without measured times."""
    return _timeless(json.loads(json.dumps(value, default=_default)))


def _timeless(value):
    if isinstance(value, dict):
        return {k: _timeless(v) for k, v in value.items() if not _is_time(k)}
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def _default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot record {type(value).__name__}")


def differences(expected, actual, where: str = "", rel: float = REL) -> list[str]:
    """Where ``actual`` departs from ``expected`` (numbers to ``rel``, the rest exactly)."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        if set(expected) != set(actual):
            return [f"{where}: keys {sorted(set(expected) ^ set(actual))} differ"]
        return [d for k in expected
                for d in differences(expected[k], actual[k], f"{where}.{k}", rel)]
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: {len(actual)} items, recorded {len(expected)}"]
        return [d for i, (e, a) in enumerate(zip(expected, actual, strict=True))
                for d in differences(e, a, f"{where}[{i}]", rel)]
    numbers = (int, float)
    if (isinstance(expected, numbers) and isinstance(actual, numbers)
            and not isinstance(expected, bool) and not isinstance(actual, bool)):
        if math.isnan(expected) and math.isnan(actual):
            return []
        if expected == actual or math.isclose(expected, actual, rel_tol=rel, abs_tol=ABS):
            return []
        return [f"{where}: {actual!r}, recorded {expected!r}"]
    return [] if expected == actual else [f"{where}: {actual!r}, recorded {expected!r}"]


def _recorded() -> dict:
    if not RECORD.is_file():
        pytest.fail(f"{RECORD.name} is missing: python tests/test_same_results.py --record")
    return json.loads(RECORD.read_text())


@pytest.mark.parametrize("name", sorted(RUNS))
def test_the_same_seed_gives_the_recorded_results(name):
    recorded = _recorded()
    assert name in recorded, f"{name} is not recorded: python tests/test_same_results.py --record"
    found = differences(recorded[name], _json(RUNS[name]()), name, STUDY_REL.get(name, REL))
    assert not found, "results changed:\n" + "\n".join(found[:20])


def test_differences_finds_a_changed_constant_and_structure():
    base = {"a": [1.0, "x*y"], "b": {"c": 2}}
    assert differences(base, _json(base)) == []
    assert differences(base, {"a": [1.0 + 1e-12, "x*y"], "b": {"c": 2}}) == []
    assert differences(base, {"a": [1.0 + 1e-7, "x*y"], "b": {"c": 2}}) != []
    assert differences({"b0": 5.7e-4}, {"b0": 5.7e-4 + 1e-15}) == []   # last bits
    assert differences({"b0": 5.7e-4}, {"b0": 5.7e-4 + 1e-10}) != []
    assert differences(base, {"a": [1.0, "y*x"], "b": {"c": 2}}) != []
    assert differences(base, {"a": [1.0], "b": {"c": 2}}) != []
    assert differences(base, {"a": [1.0, "x*y"], "b": {"d": 2}}) != []


def record() -> None:
    RECORD.parent.mkdir(exist_ok=True)
    RECORD.write_text(json.dumps({name: _json(run()) for name, run in sorted(RUNS.items())},
                                 indent=1, sort_keys=True) + "\n")
    print(f"recorded {len(RUNS)} runs in {RECORD}")


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit("usage: python tests/test_same_results.py --record")
    record()

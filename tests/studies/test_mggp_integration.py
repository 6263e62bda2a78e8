"""MGGP wherever symid takes a regressor: sample selection, control pipelines, free flight."""

import dataclasses
import json
import warnings

import numpy as np
import pandas as pd
import pytest

from symid.sampling import METHODS
from symid.sr import MGGPRegressor, SNGPRegressor
from symid.studies import sample_selection as study

TINY_SR = {"population_size": 40, "n_epochs": 2, "epoch_length": 200, "n_features": 3,
           "max_depth": 4, "n_jobs": 1}
"""A small SNGP for the selection problem (its MGGP: 40 individuals, 8 generations)."""
TINY_MGGP = {"population_size": 20, "n_generations": 3}


def _tiny_problem(**changes):
    return study.get_problem("mobile-robot", n_buffer=60, n_test=40, n_r=2, n_i=2,
                             regressor=TINY_SR, **changes)


# ------------------------------------------------------------------ sample selection
def test_mggp_settings_follow_the_sngp_ones():
    settings = study.mggp_settings(study.STUDY_SR)
    assert settings == {"n_jobs": 1, "max_genes": 4, "max_depth": 5, "population_size": 100,
                        "n_generations": 20}
    custom = study.mggp_settings({"functions": ("+", "*"), "n_features": 2, "max_depth": 12,
                                  "n_epochs": 1, "epoch_length": 10})
    assert custom["functions"] == ("+", "*") and custom["max_genes"] == 2
    assert custom["max_depth"] == 10 and custom["n_generations"] == 1
    problem = _tiny_problem(learner="mggp", mggp={"p_pareto": 0.5})
    est = problem.make_regressor()
    assert isinstance(est, MGGPRegressor) and est.p_pareto == 0.5 and est.max_genes == 3


def test_selection_run_with_the_mggp_learner_records_every_iteration():
    problem = _tiny_problem(learner="mggp", mggp={"max_genes": 5})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        record = study.run_selection(problem, "permit", seed=1)
    # five samples for five genes: the gene cap is expected and not reported
    assert not [w for w in caught if "max_genes" in str(w.message)]
    json.dumps(record, allow_nan=False)
    steps = record["history"]["steps"]
    assert [(s["iteration"], s["variable"]) for s in steps] == [
        (i, v) for i in (1, 2) for v in ("x", "y", "phi")]
    assert [s["n_train"] for s in steps] == [5, 6, 7, 8, 9, 10]
    assert all(np.isfinite(s["test_rmse"]) for s in steps)
    assert record["learner"] == "mggp"
    assert record["settings"]["regressor"] == {**study.mggp_settings(TINY_SR), "max_genes": 5}
    assert all(isinstance(e, str) and e for e in record["equations"].values())


def test_default_selection_run_is_the_plain_sngp_run():
    from symid.sampling import IterativeSelection, make_method
    from symid.studies.sample_selection import problem_data

    problem = _tiny_problem()
    assert problem.learner == "sngp" and problem.mggp == {}
    record = study.run_selection(problem, "variance", seed=2)
    assert set(record) == {"problem", "method", "seed", "settings", "thresholds", "history",
                           "equations", "seconds"}
    assert set(record["settings"]) == {"n_buffer", "n_test", "n0", "n_s", "n_i", "n_r",
                                       "data_seed", "rel_threshold", "options", "regressor"}
    assert record["settings"]["regressor"] == TINY_SR
    # what run_selection did before it had a learner choice
    bX, bY, tX, tY = problem_data(problem, 2)
    old = IterativeSelection(make_method("variance"), SNGPRegressor(**TINY_SR), n0=5, n_s=1,
                             n_i=2, n_r=2, random_state=2).fit(bX, bY, tX, tY).history_
    new = record["history"]["steps"]
    assert [s["test_rmse"] for s in new] == [s.test_rmse for s in old.steps]
    assert [tuple(s["chosen"]) for s in new] == [s.chosen for s in old.steps]


def _selection_run(experiment, method_name, **params):
    from symid.experiments import RunSpec

    exp = experiment.select(problems=["mobile-robot"], methods=[method_name])
    (problem,), (method,) = exp.problems, exp.methods
    method = dataclasses.replace(method, params={**method.params, **params})
    return RunSpec(exp.name, problem, method, "all", 0)


def test_a_learner_param_of_the_method_selects_mggp_in_the_runner_hook():
    from symid.experiments import get_experiment

    smoke = get_experiment("sample-selection").smoke_profile()
    assert all(set(m.params) - {"learner"} == {"method", "n_r", "n_i"} for m in smoke.methods)
    default = get_experiment("sample-selection")
    assert [m.params for m in default.methods] == [*({"method": m} for m in METHODS),
                                                   {"method": "permit", "learner": "mggp"}]
    run = _selection_run(smoke, "PERMIT", learner="mggp", mggp=TINY_MGGP, n_r=2)
    metrics, _ = study.selection_metrics(run)
    record = json.loads(metrics["record"])
    assert record["learner"] == "mggp" and record["settings"]["n_r"] == 2
    assert record["settings"]["regressor"]["n_generations"] == 3
    assert {"final_rmse:x", "final_rmse:y", "final_rmse:phi"} <= set(metrics)
    assert all(np.isfinite(metrics[f"final_rmse:{v}"]) for v in ("x", "y", "phi"))
    assert metrics["samples"] == 5 + 3 * smoke.methods[0].params["n_i"] - 1   # last step


def test_report_keeps_the_learners_apart():
    def record(learner, rmse):
        steps = [{"iteration": 1, "variable": "x", "n_train": 5, "test_rmse": rmse,
                  "median_test_rmse": rmse, "chosen": [0], "refused": [], "fit_seconds": 0.0,
                  "select_seconds": 0.0, "equation": None}]
        out = {"problem": "toy", "method": "permit", "seed": 0, "thresholds": {"x": 0.1},
               "history": {"steps": steps, "variables": ["x"], "initial": [0],
                           "nan_rows": [], "n_buffer": 10, "stopped_by": "n_i",
                           "seconds": 0.0}}
        return out if learner is None else {**out, "learner": learner}

    curves = study.selection_curves([record(None, 1.0), record("mggp", 0.01)])
    assert curves.set_index("method")["median"].to_dict() == {"permit": 1.0,
                                                              "permit+mggp": 0.01}
    table = study.curves_table(curves)
    assert table["method"].tolist() == ["PERMIT", "PERMIT (MGGP)"]


def test_unknown_learners_are_named():
    with pytest.raises(ValueError, match=r"unknown learner 'gp'.*\['sngp', 'mggp'\]"):
        study.get_problem("mobile-robot", learner="gp")
    from symid.control import pendulum_swing_up
    from symid.mbrl import OnlineLearner
    from symid.studies.control import LEARNERS, swing_up_run
    from symid.systems import make

    with pytest.raises(ValueError, match=r"unknown learner 'gp'.*'mggp'"):
        OnlineLearner(make("pendulum"), pendulum_swing_up(), learner="gp")
    with pytest.raises(ValueError, match=r"unknown learner 'gp'.*'mggp'"):
        swing_up_run(0, learner="gp")
    assert set(LEARNERS) == {"sngp", "bosngp-equilibria", "mggp"}


# ------------------------------------------------------------------ control
def test_pendulum_mggp_learner_fits_a_model_that_predicts():
    from symid.dynamics import StateSpaceModel
    from symid.studies.control import PENDULUM_FUNCTIONS
    from symid.studies.control._swing_up import _learner
    from symid.systems import make

    make_regressor, prior = _learner("mggp")
    est = make_regressor(3)
    assert isinstance(est, MGGPRegressor) and prior is None
    assert tuple(est.functions) == PENDULUM_FUNCTIONS and est.random_state == 3
    assert est.max_genes == 6
    pendulum = make("pendulum")
    data = pendulum.collect("random-5s", seed=0)
    model = StateSpaceModel(est.set_params(**TINY_MGGP)).fit(data)
    X = np.array([[0.1, 0.0], [np.pi - 0.2, 2.0], [-1.0, -3.0]])
    U = np.array([[1.0], [-2.0], [0.0]])
    nxt = model.predict_step(X, U)
    assert nxt.shape == (3, 2) and np.isfinite(nxt).all()
    assert set(model.equations()) == {"alpha", "omega"}


def test_swing_up_run_with_the_mggp_learner():
    from symid.studies.control import swing_up_run

    record = swing_up_run(1, n_points=(31, 31), n_actions=5, refine=False, learner="mggp")
    assert record["learner"] == "mggp" and record["discounted"] < 0
    assert record["fit_seconds"] > 0 and set(record["equations"]) == {"alpha", "omega"}


def test_online_learner_with_the_mggp_learner_swaps_in_a_policy():
    from symid.control import pendulum_swing_up
    from symid.mbrl import OnlineLearner
    from symid.systems import make

    task = pendulum_swing_up(n_points=(21, 21), n_actions=5, duration=4.0)
    learner = OnlineLearner(make("pendulum"), task, min_samples=60, refit_every=60,
                            regressor_params=TINY_MGGP, synchronous=True, learner="mggp")
    out = learner.run(duration=5.0, stop_on_success=False, max_swaps=1)
    assert len(out.swaps) == 1 and out.swaps[0].n_samples == 60
    assert set(out.swaps[0].equations) == {"alpha", "omega"}


def test_robot_study_takes_an_mggp_regressor():
    from symid.studies.control import mobile_robot_goal, mobile_robot_study

    task = mobile_robot_goal(n_points=(11, 11, 12))
    (record,) = mobile_robot_study([0], n_samples=12, task=task, starts=[(0.3, 0.3, 0.0)],
                                   regressor=MGGPRegressor(**TINY_MGGP, max_genes=3))
    assert record["return_learned"] < 0 and np.isfinite(record["ratio"])
    assert set(record["equations"]) == {"x", "y", "phi"}


# ------------------------------------------------------------------ free flight
def test_free_flight_sr_mggp_predicts_accelerations_with_a_jacobian():
    from symid.studies import free_flight as ff

    assert ff.LABELS["sr-mggp"] == "SR (MGGP)" and "sr-mggp" in ff.SR_METHODS
    assert ff.method_params("sr-mggp", "ball") == ff.method_params("sr", "ball")
    learner = ff.make_method("sr-mggp", "ball", 0, overrides=TINY_MGGP)
    assert isinstance(learner.estimator, MGGPRegressor)
    assert learner.estimator.max_genes == ff.MGGP_BUDGET["max_genes"]
    assert learner.estimator.n_generations == 3
    data = ff.object_data("ball", n_throws=2)
    X, Y = data["X"], data["Y"]
    ff.fit_method(learner, "sr-mggp", X, Y)
    P = np.asarray(learner.predict(X))
    assert P.shape == Y.shape and np.isfinite(P).all()
    J = learner.jacobian(X.iloc[:4])
    assert J.shape == (4, 6, 13) and np.isfinite(J).all()
    assert "sqrt(gvx**2 + gvy**2 + gvz**2)" in " | ".join(learner.equations_)


def test_free_flight_run_and_report_with_sr_mggp():
    from symid.studies import free_flight as ff

    m = ff.free_flight_run("ball", "sr-mggp", 0, n_throws=4, measures=("acc", "time"),
                           overrides=TINY_MGGP)
    assert np.isfinite(m["acc_rmse_trans"]) and m["fit_s"] > 0 and m["traj_ms"] > 0
    assert "gaz = " in m["equations"] and m["complexity"] > 0
    rows = [{"problem": "ball", "method": "SR (MGGP)", "status": "done", "seed": s,
             "acc_rmse_trans": m["acc_rmse_trans"], "acc_nrmse": m["acc_nrmse"],
             "traj_ms": m["traj_ms"]} for s in range(2)]
    text = ff.free_flight_markdown(pd.DataFrame(rows))
    assert "| SR (MGGP) |" in text and "| SR (GP) |" not in text
    points = ff.grid_points("sr-mggp")
    assert len(points) == 6 and ff.point_name("sr-mggp", points[0]).startswith("SR (MGGP)/")
    with pytest.raises(ValueError, match="no grid for free-flight method 'boost'"):
        ff.grid_points("boost")


def test_free_flight_study_runs_both_sr_engines_and_the_grid_only_the_papers():
    from symid.experiments import get_experiment

    names = [m.name for m in get_experiment("free-flight").methods]
    assert names == ["SVR-RBF", "SVR-Poly", "GMR", "ESN", "LWPR", "SR (GP)", "SR (MGGP)"]
    grid = get_experiment("free-flight-grid").methods
    assert not [m for m in grid if m.params["method"] == "sr-mggp"] and len(grid) == 40

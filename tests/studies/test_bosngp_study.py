"""The BOSNGP study (``symid reproduce bosngp``): spec, metrics, tables and its smoke profile."""

import json

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, RegressorMixin

from symid.cli import main
from symid.experiments import (
    DAGGER,
    Method,
    Problem,
    estimator_params,
    experiment_from_dict,
    make_data,
    make_estimator,
    make_model,
    metrics_of,
    settle_offset,
)
from symid.studies.bosngp import (
    DOUBLE_DAGGER,
    bosngp,
    comparison_table,
    pool_table,
    problem_metrics,
    provenance_table,
    results_summary,
)
from symid.studies.feature_size import feature_size
from symid.systems import gray_box_features, make

PROBLEMS = ("turtlebot", "drone", "magman")


def _problem(name):
    return bosngp().select([name]).problems[0]


# ------------------------------------------------------------------ the spec
def test_spec_methods_problems_and_paper_settings():
    exp = bosngp()
    assert [p.name for p in exp.problems] == list(PROBLEMS)
    runs = exp.run_specs(1)
    by_problem = {p: {r.method.name for r in runs if r.problem.name == p} for p in PROBLEMS}
    core = {"Baseline", "BOSNGP-1p", "BOSNGP-2p"}
    assert by_problem["magman"] == core
    assert by_problem["turtlebot"] == core | {"Baseline+PF", "BOSNGP-2p+PF"}
    assert by_problem["drone"] == core | {"Gray-box", "Baseline+PF1", "Baseline+PF3",
                                          "BOSNGP-2p+PF1", "BOSNGP-2p+PF3"}
    variables = {p: {r.variable for r in runs if r.problem.name == p} for p in PROBLEMS}
    assert variables == {"turtlebot": {"x", "y", "phi"}, "drone": {"vx", "vy"},
                         "magman": {"y"}}
    # Sec. 5.4: n_f and the function set per problem, shared by every SR method
    drone = _problem("drone")
    bo = make_estimator(exp.methods[2], 3, drone, "vx")
    assert (bo.n_features, bo.population_size, bo.max_depth, bo.n_models, bo.ancestor_limit,
            bo.n_iterations, bo.phases, bo.random_state) == (5, 400, 7, 50, 5, 50, 2, 3)
    assert list(bo.functions) == ["+", "-", "*", "square", "cube", "sin", "cos", "tan"]
    base = make_estimator(exp.methods[0], 3, _problem("turtlebot"), "x")
    assert base.n_features == 10 and "sign" in base.functions
    assert base.n_epochs * base.epoch_length == 250_000      # = M (1 + G I) of BOSNGP
    gray = next(m for m in exp.methods if m.name == "Gray-box")
    assert estimator_params(gray, drone, "vy") == {
        "fit_intercept": False, "features": ["vy", "sin(psi)*tan(theta)/cos(phi) - "
                                                   "cos(psi)*tan(phi)"]}
    with pytest.raises(ValueError, match="no problem"):
        exp.select(["nope"])
    smoke = exp.smoke_profile()
    assert all(m.params.get("n_models") == 6 for m in smoke.methods if m.estimator == "bosngp")
    assert "n_models" not in next(m for m in smoke.methods if m.name == "Gray-box").params


def test_new_spec_fields_leave_existing_run_keys_alone():
    problem = Problem(name="p", system="mobile-robot", protocol="uniform")
    method = Method(name="m")
    assert "prior" not in problem.config() and "per_variable" not in method.config()
    assert "data_seed" in Problem(name="p", system="s", protocol="u", data_seed=0).config()
    keys = {r.key for r in feature_size().run_specs(1)}
    assert keys == {r.key for r in feature_size().run_specs(1)}
    exp = experiment_from_dict({
        "name": "t", "problems": [{"name": "a", "system": "mobile-robot",
                                   "protocol": "uniform"},
                                  {"name": "b", "system": "mobile-robot",
                                   "protocol": "uniform"}],
        "methods": [{"name": "m", "problems": ["b"], "per_variable": {"x": {"n_features": 2}}}]})
    assert {r.problem.name for r in exp.run_specs(1)} == {"b"}
    assert estimator_params(exp.methods[0], exp.problems[1], "x") == {"n_features": 2}


def test_gray_box_features_are_the_systems_physics():
    data = make("drone").collect("figure8", seed=0)
    states = data.frame[list(data.states)].to_numpy()
    physics = gray_box_features(states)
    gray = next(m for m in bosngp().methods if m.name == "Gray-box")
    for v in ("vx", "vy"):
        est = make_estimator(gray, 0, _problem("drone"), v)
        cols = [v, "theta", "phi", "psi"]
        est.fit(data.frame[cols], data.frame[v])
        columns = est.model_.feature_values(data.frame[cols].to_numpy())
        np.testing.assert_allclose(columns[:, 0], physics[v][:, 0])
        np.testing.assert_allclose(9.81 * columns[:, 1], physics[v][:, 1], atol=1e-12)


def test_protocols_match_the_paper():
    train, tests = make_data(_problem("turtlebot"), 0)
    assert train.Ts == 0.2 and set(tests) == {"validation", "test1", "test2", "test3"}
    assert all(len(d) == 151 and len(d.sequence_ids) == 1 for d in [train, *tests.values()])
    train, tests = make_data(_problem("drone"), 0)
    assert (len(train), train.Ts) == (160, 0.05)
    assert {k: len(d) for k, d in tests.items()} == {"validation": 160, "test-square": 250,
                                                     "test-roll": 150, "test-pitch": 200}
    train, tests = make_data(_problem("magman"), 0)
    assert 20 <= len(train.sequence_ids) <= 60 and train.Ts == 0.02
    assert len(tests["validation"]) == 425 and len(tests["test1"]) == 421
    # every run shares the data (the paper's one measured data set)
    assert make_data(_problem("magman"), 7)[0] is train


# ------------------------------------------------------------------ the offset metric
class _Map(RegressorMixin, BaseEstimator):
    """A hand-built ``y_next = f(y, v)`` of the magman."""

    def __init__(self, kind="true"):
        self.kind = kind

    def fit(self, X, y):
        return self

    def predict(self, X):
        X = np.asarray(X, dtype=float)
        y, v = X[:, 0], X[:, 1]
        magman = make("magman")
        if self.kind == "true":     # the exact sampled dynamics about coil 3
            pos = magman.coil_position(3)
            u = np.zeros((len(y), 4))
            u[:, 2] = 0.6
            return magman.step(np.column_stack([y + pos, v]), u)[:, 0] - pos
        if self.kind == "euler":    # settles where the ball settles
            return y + magman.Ts * v
        if self.kind == "drift":
            return y + magman.Ts * v + 1e-4
        return 0.9 * y + magman.Ts * v + 0.001    # settles 1 cm off the coil


@pytest.mark.parametrize(("kind", "low", "high"), [("true", 0, 1e-5), ("euler", 0, 1e-4),
                                                   ("offset", 9e-3, 1.1e-2),
                                                   ("drift", 0.1, np.inf)])
def test_settle_offset_is_zero_at_rest_and_large_off_it(kind, low, high):
    problem = _problem("magman")
    train, tests = make_data(problem, 0)
    model = make_model(problem, "y", _Map(kind)).fit(train)
    offsets = [settle_offset(model, tests[f"settle{i}"], "y") for i in (1, 2, 3)]
    assert all(low <= o <= high for o in offsets), offsets
    if kind != "true":
        return
    some = {k: tests[k] for k in ("validation", "test1", "settle1")}
    metrics = metrics_of(model, "y", train, some, problem=problem)
    assert metrics["settle1_offset"] == offsets[0]
    assert {"validation_rmse_sim", "validation_c_c", "test1_rmse_sim_end"} <= set(metrics)
    assert "settle1_rmse_sim" not in metrics          # offset sets measure offsets only
    assert metrics["validation_rmse_sim"] < 1e-9 and metrics["validation_c_c"] < 1e-9


# ------------------------------------------------------------------ tables
def _runs(samples, problem="turtlebot", variable="x"):
    rows = []
    for method, metrics in samples.items():
        n = len(next(iter(metrics.values())))
        for seed in range(n):
            rows.append({"experiment": "bosngp", "problem": problem, "method": method,
                         "variable": variable, "seed": seed, "status": "done",
                         "key": f"{method}{seed}",
                         **{m: float(v[seed]) for m, v in metrics.items()}})
    return pd.DataFrame(rows)


def _lognormal(median, seed, n=12):
    return np.random.default_rng(seed).lognormal(np.log(median), 0.3, n)


def test_comparison_table_marks_best_significant_and_pair_better():
    names = ["train_rmse", "validation_rmse_sim", "validation_c_c", "test1_rmse_sim"]
    samples = {"Baseline": {m: _lognormal(1e-1, i) for i, m in enumerate(names)},
               "BOSNGP-1p": {m: _lognormal(1e-2, 10 + i) for i, m in enumerate(names)},
               "BOSNGP-2p": {m: _lognormal(1e-3 if m == "test1_rmse_sim" else 1e-2, 20 + i)
                             for i, m in enumerate(names)}}
    samples["BOSNGP-2p"]["validation_c_c"][0] = np.inf        # a diverged run
    frame = pd.concat([_runs(samples), _runs(samples, variable="y")], ignore_index=True)
    metrics = problem_metrics(["test1", "test2"])
    table = comparison_table(frame, metrics, ["Baseline", "BOSNGP-1p", "BOSNGP-2p"],
                             ("BOSNGP-1p", "BOSNGP-2p"), variables=("y", "x"))
    assert list(table["variable"]) == ["y"] * 3 + ["x"] * 3
    assert list(table["method"][:3]) == ["Baseline", "BOSNGP-1p", "BOSNGP-2p"]
    assert "test1 RMSE_sim" in table and "test2 RMSE_sim" not in table   # no such runs
    row = table[(table["variable"] == "x") & (table["method"] == "BOSNGP-2p")].iloc[0]
    cell = row["test1 RMSE_sim"]
    assert cell.startswith("**") and DAGGER in cell and DOUBLE_DAGGER in cell
    assert "(1/12 diverged)" in row["validation C_c"]
    same = table[(table["variable"] == "x") & (table["method"] == "BOSNGP-1p")].iloc[0]
    assert DOUBLE_DAGGER not in same["validation RMSE_sim"]    # 1p vs 2p: same distribution
    base = table[(table["variable"] == "x") & (table["method"] == "Baseline")].iloc[0]
    assert DAGGER in base["training RMSE"] and not base["training RMSE"].startswith("**")


def test_pool_tables_and_results_summary():
    rows = []
    for method, phases in (("BOSNGP-1p", [1] * 8), ("BOSNGP-2p", [1] * 4 + [2] * 4)):
        for seed in range(10):
            rng = np.random.default_rng(seed)
            rmse = [float(rng.lognormal(np.log(0.5 if p == 1 else 0.1), 0.2)) for p in phases]
            cc = [float(rng.lognormal(np.log(1e-3), 0.2)) for _ in phases]
            pool = {"phase": phases, "c_t": rmse, "train_c_c": cc, "rmse_sim": rmse,
                    "c_c": cc, "selected": len(phases) - 1}
            rows.append({"experiment": "bosngp", "problem": "turtlebot", "variable": "x",
                         "method": method, "seed": seed, "status": "done",
                         "pool": json.dumps(pool), "n_candidates_p1": phases.count(1),
                         "n_candidates_p2": phases.count(2),
                         "selected_phase": float(phases[-1])})
    frame = pd.DataFrame(rows)
    table = pool_table(frame).iloc[0]
    assert table["phase II: validation RMSE_sim"].startswith("**")
    assert DOUBLE_DAGGER in table["phase II: validation RMSE_sim"]
    assert DOUBLE_DAGGER not in table["phase I: validation C_c"] + table[
        "phase II: validation C_c"]
    counts = provenance_table(frame).iloc[0]
    assert counts["final models per run (I / II)"] == "4 / 4"
    assert counts["selected from phase II"] == "10/10"

    mapping = {"Baseline": ["Baseline", "Not included"],
               "Baseline+PF": ["Baseline", "Included"],
               "BOSNGP-2p": ["Constrained", "Not included"],
               "BOSNGP-2p+PF": ["Constrained", "Included"]}
    ed = _runs({"Baseline": {"test_ed": _lognormal(1.0, 1)},
                "Baseline+PF": {"test_ed": _lognormal(0.1, 2)},
                "BOSNGP-2p": {"test_ed": _lognormal(0.2, 3)},
                "BOSNGP-2p+PF": {"test_ed": _lognormal(0.2, 4)},
                "BOSNGP-1p": {"test_ed": _lognormal(0.2, 5)}})
    summary = results_summary(ed, mapping)
    assert list(summary["method"]) == list(mapping)
    versus = dict(zip(summary["method"], summary["vs not included"], strict=True))
    assert DOUBLE_DAGGER in versus["Baseline+PF"] and DOUBLE_DAGGER not in versus[
        "BOSNGP-2p+PF"]


# ------------------------------------------------------------------ the smoke profile
@pytest.mark.parametrize("problem", PROBLEMS)
def test_smoke_profile_writes_every_table(problem, tmp_path, capsys):
    db, out = tmp_path / "runs.db", tmp_path / "report"
    assert main(["reproduce", "bosngp", "--problem", problem, "--smoke", "--db", str(db),
                 "--out", str(out), "-q", "--jobs", "1"]) == 0
    said = capsys.readouterr().out
    assert "0 failed" in said
    text = (out / "bosngp.md").read_text()
    exp = bosngp()
    spec = _problem(problem)
    number = {"turtlebot": 2, "drone": 3, "magman": 4}[problem]
    section = text.split(f"## Table {number}: {problem}")[1].split("\n## ")[0]
    shown = [m for m in exp.report["table_methods"]
             if any(m2.name == m and m2.runs_on(problem) for m2 in exp.methods)]
    for variable in spec.variables:
        for method in shown:
            assert f"| {variable} | {method} | 2 |" in section
    header = section.strip().splitlines()[0]
    for _, name in problem_metrics(exp.report["tests"][problem]):
        assert name in header
    assert "## Table 1: pools of final models by phase" in text
    assert "## Table 1b" in text
    figures = {p.name for p in (out / "figures").glob("*.png")}
    assert {f"fig8_{problem}_{v}.png" for v in spec.variables} <= figures
    if problem == "magman":
        assert "## Fig. 10: settle offsets, magman" in text
        assert any(name.startswith("offset_magman") for name in figures)
    else:
        assert "## Results Summary" in text
        for method in ("Baseline+PF" if problem == "turtlebot" else "Baseline+PF3",):
            assert f"| {method} |" in text.split("## Results Summary")[1]
    assert (out / "report.md").exists()


def test_unknown_problem_is_a_one_line_error(tmp_path, capsys):
    assert main(["reproduce", "bosngp", "--problem", "pendulum", "--db",
                 str(tmp_path / "x.db")]) == 2
    err = capsys.readouterr().err
    assert "turtlebot" in err and "Traceback" not in err

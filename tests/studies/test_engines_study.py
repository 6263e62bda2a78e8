"""The SNGP vs MGGP comparison: its spec, its table and its smoke profile end to end."""

import numpy as np
import pandas as pd
import pytest

from symid.cli import main
from symid.experiments import get_experiment, make_estimator
from symid.sr import MGGPRegressor, SNGPRegressor
from symid.studies.engines import MGGP_DEPTH, MGGP_GENES, comparison_table, engine_frame


def test_spec_runs_both_engines_on_the_four_systems_with_the_same_functions():
    exp = get_experiment("sngp-vs-mggp")
    assert [p.name for p in exp.problems] == ["mobile-robot", "pendulum", "hopper", "drone"]
    assert [m.estimator for m in exp.methods] == ["sngp", "mggp"]
    hopper = next(p for p in exp.problems if p.name == "hopper")
    assert hopper.model["kind"] == "narx"
    for problem in exp.problems:
        sngp, mggp = (make_estimator(m, 0, problem, "x") for m in exp.methods)
        assert isinstance(sngp, SNGPRegressor) and isinstance(mggp, MGGPRegressor)
        assert tuple(sngp.functions) == tuple(mggp.functions)
        assert mggp.max_depth == MGGP_DEPTH
        # the drone's models have 5 terms in both engines (the bosngp study's n_f)
        expected = 5 if problem.name == "drone" else MGGP_GENES
        assert mggp.max_genes == expected
        assert sngp.n_features == (5 if problem.name == "drone" else 10)
        assert sngp.n_jobs == mggp.n_jobs == 1


def _runs(rows):
    frame = pd.DataFrame(rows)
    frame["status"] = "done"
    return frame


def test_engine_frame_averages_the_test_sets_and_keeps_divergence():
    frame = _runs([
        {"problem": "p", "variable": "v", "method": "SNGP", "seed": 0, "a_rmse": 1.0,
         "b_rmse": 3.0, "a_rmse_sim": 2.0, "b_rmse_sim": float("inf"), "complexity": 5.0,
         "train_s": 1.0},
        {"problem": "p", "variable": "v", "method": "MGGP", "seed": 0, "a_rmse": 2.0,
         "b_rmse": np.nan, "a_rmse_sim": 1.0, "b_rmse_sim": 1.0, "complexity": 7.0,
         "train_s": 0.5}])
    engines = engine_frame(frame, ["a_rmse", "b_rmse", "missing"], ["a_rmse_sim", "b_rmse_sim"])
    assert engines["rmse"].tolist() == [2.0, 2.0]
    assert np.isinf(engines["rmse_sim"][0]) and engines["rmse_sim"][1] == 1.0


def test_comparison_table_gives_medians_quartiles_and_the_ratio():
    rows = [{"problem": "p", "variable": "v", "method": m, "seed": s, "rmse": r,
             "rmse_sim": r * 10, "complexity": c, "train_s": t}
            for m, r0, c, t in (("SNGP", 1.0, 10.0, 2.0), ("MGGP", 2.0, 5.0, 1.0))
            for s, r in enumerate((r0, 2 * r0, 3 * r0))]
    table = comparison_table(pd.DataFrame(rows))
    assert table["method"].tolist() == ["SNGP", "MGGP", "MGGP / SNGP"]
    assert table.loc[0, "test RMSE"] == "2 [1.5, 2.5]"
    ratio = table.iloc[2]
    assert ratio["test RMSE"] == "2" and ratio["complexity"] == "0.5"
    assert ratio["fit time (s)"] == "0.5"


def test_ratio_is_a_dash_when_a_median_diverged():
    rows = [{"problem": "p", "variable": "v", "method": m, "seed": 0, "rmse": 1.0,
             "rmse_sim": sim, "complexity": 3.0, "train_s": 1.0}
            for m, sim in (("SNGP", float("inf")), ("MGGP", 1.0))]
    table = comparison_table(pd.DataFrame(rows))
    assert table.iloc[2]["RMSE_sim"] == "-"
    assert table.iloc[0]["RMSE_sim"] == "inf [inf, inf]"


@pytest.mark.parametrize("problem", ["mobile-robot", "hopper"])
def test_smoke_profile_writes_the_table_and_the_figure(problem, tmp_path, capsys):
    db, out = tmp_path / "runs.db", tmp_path / "report"
    assert main(["reproduce", "sngp-vs-mggp", "--problem", problem, "--smoke", "--runs", "1",
                 "--db", str(db), "--out", str(out), "-q", "--jobs", "1"]) == 0
    assert "0 failed" in capsys.readouterr().out
    text = (out / "sngp-vs-mggp.md").read_text()
    variables = ["x", "y", "phi"] if problem == "mobile-robot" else ["h"]
    for variable in variables:
        for method in ("SNGP", "MGGP", "MGGP / SNGP"):
            assert f"| {problem} | {variable} | {method} |" in text
    rows = [line for line in text.splitlines() if "| SNGP | 1 |" in line]
    assert len(rows) == len(variables)
    assert all(cell.strip() != "-" for row in rows for cell in row.split("|")[5:9])
    assert (out / "sngp-vs-mggp.png").stat().st_size > 10_000

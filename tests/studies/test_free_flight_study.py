"""The free-flying-objects study: data, methods, metrics, the experiment and its report."""

import numpy as np
import pytest

from symid.studies.free_flight import (
    HORIZONS,
    Standardized,
    folds,
    free_flight_markdown,
    free_flight_run,
    make_method,
    method_params,
    object_data,
)
from symid.studies.free_flight._measures import _reach


def test_folds_partition_the_throws():
    parts = folds(20)
    assert len(parts) == 10 and sorted(np.concatenate(parts).tolist()) == list(range(20))
    assert all(len(p) == 2 for p in parts)


def test_object_data_truth_matches_the_pipeline():
    data = object_data("ball", n_throws=2)
    X, truth = data["X"], data["truth"]
    seq = X.index.get_level_values("sequence").to_numpy()
    k = X.index.get_level_values("k").to_numpy()
    # the pipeline's grasp position is the true one up to the 0.1-mm marker noise
    assert np.sqrt(np.mean((X[["gx", "gy", "gz"]].to_numpy() - truth[seq, k, :3]) ** 2)) < 3e-4
    np.testing.assert_allclose(data["true_Y"][..., 2].mean(), -9.81, atol=0.5)


def test_standardized_maps_predictions_and_jacobians_back():
    from symid.baselines import SVRModel
    from symid.testing import numeric_jacobian

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (80, 3)) * [1.0, 10.0, 0.1]
    Y = np.column_stack([np.sin(X[:, 0]) * 50.0, X[:, 1] * X[:, 2]])
    est = Standardized(SVRModel(C=10.0, epsilon=0.001)).fit(X, Y)
    assert np.sqrt(np.mean((est.predict(X) - Y) ** 2, axis=0))[0] < 2.0
    Xq = X[:4]
    np.testing.assert_allclose(est.jacobian(Xq), numeric_jacobian(est.predict, Xq), rtol=1e-4,
                               atol=1e-5)


def test_reach_is_the_horizon_of_the_first_miss():
    dt = 1 / 120
    errors = np.full(120, 5.0)
    errors[:30] = 0.5                   # within 1 unit up to 30 frames = 0.25 s ahead
    assert _reach(errors, 1.0, dt) == pytest.approx(0.25)
    assert _reach(np.zeros(120), 1.0, dt) == pytest.approx(1.0)


def test_table6_parameters_and_unknown_methods():
    assert method_params("svr-rbf", "hammer") == {"gamma": 0.20, "C": 3.0}
    assert method_params("gmr", "ball") == {"n_components": 10}       # the ball: bottle's
    with pytest.raises(ValueError, match="unknown free-flight method 'svm'"):
        make_method("svm", "ball", 0)


@pytest.mark.parametrize("method", ["svr-rbf", "sr", "esn", "lwpr", "gmr"])
def test_one_fold_runs_and_measures(method):
    m = free_flight_run("ball", method, 0, n_throws=4,
                        measures=("acc", "pred", "ekf", "time"))
    assert np.isfinite(m["acc_rmse_trans"]) and m["fit_s"] > 0 and m["traj_ms"] > 0
    assert f"pred_pos_cm@{HORIZONS[0]}" in m
    if method == "esn":                          # the paper leaves the ESN out of the EKF
        assert "ekf_diverged" not in m
    else:   # two training throws: a model may blow up, which is counted, not raised
        assert m["ekf_diverged"] + ("ekf_pos_cm@30" in m) >= 1


def test_sr_with_the_drag_prior_learns_the_ball_from_18_throws():
    # gravity (intercept) + the |v| v prior features; SVR-RBF gets about 0.9 m/s^2 here
    m = free_flight_run("ball", "sr", 0, measures=("acc",))
    assert m["acc_true_rmse_trans"] < 0.3
    assert "gaz = " in m["equations"] and "sqrt(gvx**2 + gvy**2 + gvz**2)" in m["equations"]


def test_report_tables_from_a_frame():
    import pandas as pd

    rows = [{"problem": "ball", "method": "SVR-RBF", "status": "done", "acc_rmse_trans": 0.1,
             "acc_nrmse": 0.01, "traj_ms": 3.0},
            {"problem": "ball", "method": "SVR-RBF", "status": "done", "acc_rmse_trans": 0.3,
             "acc_nrmse": 0.02, "traj_ms": 5.0}]
    text = free_flight_markdown(pd.DataFrame(rows))
    assert "| SVR-RBF | 0.200 ± 0.100 |" in text and "Table 12" in text


def test_grid_search_table6_from_a_frame():
    import pandas as pd

    from symid.studies.free_flight import grid_markdown, grid_points, point_name

    points = grid_points("svr-rbf")
    assert len(points) == 9 and {"C", "gamma"} == set(points[0])
    rows = []
    for i, p in enumerate(points):
        for fold in range(2):
            rows.append({"problem": "hammer", "method": point_name("svr-rbf", p), "seed": fold,
                         "status": "done", "acc_nrmse": 0.1 + 0.01 * i + 0.001 * fold})
    text = grid_markdown(pd.DataFrame(rows))
    best = point_name("svr-rbf", points[0]).split("/")[1]
    assert f"| SVR-RBF | hammer | 2 | {best} | 0.1005 | C=3, gamma=0.2 |" in text


def test_smoke_profile_through_the_cli(tmp_path, capsys):
    from symid.cli import main

    db, out = tmp_path / "runs.db", tmp_path / "report"
    assert main(["reproduce", "free-flight", "--smoke", "--problem", "ball", "--method",
                 "SVR-RBF", "--method", "SR (GP)", "--db", str(db), "--out", str(out), "-q",
                 "--jobs", "1"]) == 0
    assert "2 done, 0 failed" in capsys.readouterr().out
    text = (out / "free-flight.md").read_text()
    assert "## Table 7" in text and "| SR (GP) |" in text and "| SVR-RBF |" in text
    assert (out / "prediction-ball.png").exists()

"""The free-flying-objects study: data, methods, metrics, the experiment and its report."""

import numpy as np
import pytest

from symid.experiments._free_flight_study import (
    HORIZONS,
    Standardized,
    _reach,
    folds,
    free_flight_markdown,
    free_flight_run,
    make_method,
    method_params,
    object_data,
)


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
    if method != "esn":                           # the paper leaves the ESN out of the EKF
        assert m["ekf_pos_cm@30"] > 0 and m["ekf_step_ms"] > 0
    if method == "sr":   # gravity + the drag prior: the ball's flight is learned well
        assert m["acc_true_rmse_trans"] < 0.3 and m["pred_pos_cm@0.5"] < 5.0
        assert "gaz = " in m["equations"]


def test_report_tables_from_a_frame():
    import pandas as pd

    rows = [{"problem": "ball", "method": "SVR-RBF", "status": "done", "acc_rmse_trans": 0.1,
             "acc_nrmse": 0.01, "traj_ms": 3.0},
            {"problem": "ball", "method": "SVR-RBF", "status": "done", "acc_rmse_trans": 0.3,
             "acc_nrmse": 0.02, "traj_ms": 5.0}]
    text = free_flight_markdown(pd.DataFrame(rows))
    assert "| SVR-RBF | 0.200 ± 0.100 |" in text and "Table 12" in text

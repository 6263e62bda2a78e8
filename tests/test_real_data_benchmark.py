"""The real-data benchmark's loaders and protocol (benchmarks/real_data.py).

The checks on the records run only where the shared data folder sits beside the
repository (as in CI); the ARX and free-run checks use synthetic data.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH_DIR))

import real_data as RD  # noqa: E402

needs_data = pytest.mark.skipif(not RD.DEFAULT_DATA.is_dir(),
                                reason="../shared/data/sysid is not beside the repository")


@needs_data
def test_tanks_file_quirks_are_handled():
    import pandas as pd

    raw = pd.read_csv(RD.DEFAULT_DATA / "tanque.csv")
    assert raw.shape == (1024, 6) and raw["Ts"].notna().sum() == 1  # the quirks are there
    t = RD.load_tanks(RD.DEFAULT_DATA)
    assert t["Ts"] == 4.0
    assert set(t) == {"uEst", "yEst", "uVal", "yVal", "Ts"}  # the empty sixth column dropped
    for c in ("uEst", "yEst", "uVal", "yVal"):
        assert t[c].shape == (1024,) and np.all(np.isfinite(t[c])), c
    assert np.isclose(t["yEst"].max(), 10.0, atol=0.05)  # the sensor ceiling


@needs_data
@pytest.mark.parametrize("key", ["ball-and-beam", "robot-arm", "exchanger"])
def test_daisy_splits_are_chronological_and_disjoint(key):
    r = RD.load_record(RD.DEFAULT_DATA, key)
    n = len(r["y"])
    first, rest = RD.chronological_split(n, RD.RECORDS[key].n_est)
    assert len(first) == RD.RECORDS[key].n_est and len(first) + len(rest) == n
    assert first.max() < rest.min() and not set(first) & set(rest)
    assert np.all(np.diff(first) == 1) and np.all(np.diff(rest) == 1)
    parts = RD.splits(RD.DEFAULT_DATA, key)
    assert np.array_equal(parts["test"][1], r["y"][rest])
    fit, val = RD.validation_split(len(first))
    assert fit.max() < val.min() and len(val) == round(0.25 * len(first))


@needs_data
def test_tanks_test_record_is_separate_from_the_estimation_record():
    parts = RD.splits(RD.DEFAULT_DATA, "tanks")
    t = RD.load_tanks(RD.DEFAULT_DATA)
    assert np.array_equal(parts["est"][1], t["yEst"])
    assert np.array_equal(parts["test"][1], t["yVal"])


def test_missing_data_folder_is_reported(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        RD.data_dir(tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="tanque.csv"):
        RD.data_dir(tmp_path)
    assert RD.main(["--data", str(tmp_path / "nowhere")]) == 2


def _linear_system(a, b, c, n=200, seed=0):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=n)
    y = np.zeros(n)
    for k in range(2, n - 1):
        y[k + 1] = a[0] * y[k] + a[1] * y[k - 1] + b[0] * u[k] + b[1] * u[k - 1] + c
    return u, y


@settings(max_examples=20, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.3, 0.3), st.floats(0.3, 2), st.floats(0.3, 2),
       st.floats(-1, 1))
def test_arx_recovers_a_known_linear_system(a0, a1, b0, b1, c):
    # b0, b1 away from zero: y_k and y_{k-1} then carry an input lag the regressors lack
    u, y = _linear_system((a0, a1), (b0, b1), c)
    coef = RD.fit_arx(y[1:], u[1:], 2, 2)
    assert np.allclose(coef, [a0, a1, b0, b1, c], atol=1e-8)
    sim = RD.free_run(RD.arx_step(coef), y[1:], u[1:], 2, 2)
    assert RD.sim_rmse(sim, y[1:], 2) < 1e-8


def test_screened_lags_are_the_best_arx_orders_on_validation():
    # a second-order plant with a little output noise: first-order models simulate worse
    u, y = _linear_system((1.2, -0.5), (1.0, 0.6), 0.1, n=400)
    y = y + np.random.default_rng(1).normal(scale=0.01, size=len(y))
    arx = RD.arx_benchmark((u[:300], y[:300]), (u[300:], y[300:]))
    lags = RD.screened_lags(arx, 3)
    assert len(set(lags)) == 3 and lags[0] == (arx["ny"], arx["nu"])
    assert all(ny >= 2 and nu >= 2 for ny, nu in lags)
    assert set(lags) <= set(RD.ARX_ORDERS)


def test_free_run_matches_a_hand_rolled_recursion():
    y = np.array([1.0, 2.0, 5.0, 7.0, 11.0])
    u = np.array([0.5, -1.0, 2.0, 0.0, 3.0])
    step = lambda row: 0.5 * row[0] - 0.25 * row[1] + 2.0 * row[2]  # noqa: E731  ny=2, nu=1
    sim = RD.free_run(step, y, u, 2, 1)
    expected = [1.0, 2.0]
    for k in range(1, 4):
        expected.append(0.5 * expected[k] - 0.25 * expected[k - 1] + 2.0 * u[k])
    assert np.allclose(sim, expected)
    assert RD.sim_rmse(sim, y, 2) == pytest.approx(np.sqrt(np.mean((sim[2:] - y[2:]) ** 2)))
    assert np.all(np.isinf(RD.free_run(lambda row: np.inf, y, u, 2, 1)))


def test_free_run_agrees_with_symid_narx_model():
    from sklearn.linear_model import LinearRegression

    from symid.dynamics import NARXModel

    u, y = _linear_system((0.6, -0.2), (0.5, 0.1), 0.3, n=60)
    y = y + np.random.default_rng(1).normal(scale=0.01, size=len(y))
    data = RD.dataset(u, y, 1.0)
    model = NARXModel(ny=2, nu=2, regressor=LinearRegression()).fit(data)
    coef = RD.fit_arx(y, u, 2, 2)
    sim = RD.free_run(RD.arx_step(coef), y, u, 2, 2)
    assert RD.sim_rmse(sim, y, 2) == pytest.approx(RD.narx_rmse(model, data), rel=1e-6)


def test_options_name_unknown_records_and_protocols():
    assert RD.chosen_keys("all", RD.RECORDS, "record") == list(RD.RECORDS)
    assert RD.chosen_keys("none", RD.PROTOCOLS, "protocol") == []
    assert RD.chosen_keys("tanks, exchanger", RD.RECORDS, "record") == ["tanks", "exchanger"]
    with pytest.raises(ValueError, match="unknown protocol.*'robot'"):
        RD.chosen_keys("turtlebot,robot", RD.PROTOCOLS, "protocol")


def test_results_are_written_as_markdown_and_csv(tmp_path):
    import pandas as pd

    arx = {"ny": 2, "nu": 1, "val": 0.5, "test": 0.6, "terms": 3}
    runs = [{"seed": s, "ny": 2, "nu": 2, "val": 0.4, "test": t, "terms": 4,
             "equation": "y_next = 0.5*y | u", "seconds": 1.0}
            for s, t in enumerate((0.3, float("inf"), 0.5))]
    result = RD.Result("tanks", arx, runs)
    summary = result.summary()
    assert summary["diverged"] == 1 and summary["symid median"] == pytest.approx(0.4)
    md, csv = tmp_path / "r.md", tmp_path / "r.csv"
    RD.write_out(md, [result], [])
    RD.write_out(csv, [result], [])
    text = md.read_text()
    assert "| cascaded tanks | 3 | 0.4 |" in text and "diverged" in text and "\\|" in text
    frame = pd.read_csv(csv)
    assert len(frame) == 4 and list(frame["method"])[0].startswith("linear ARX")

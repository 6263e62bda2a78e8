"""Experiment reports: medians, rank-sum tests, Markdown tables and plots of many runs."""

import re
import sys

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.experiments import (
    DAGGER,
    markdown_report,
    pairwise_tests,
    plot_distributions,
    plot_heatmap,
    plot_traces,
    quartiles,
    summary_table,
    write_report,
)
from symid.experiments._report import metric_columns, status_table

PNG = b"\x89PNG\r\n\x1a\n"


def runs(samples, problem="robot", variable="x", metric="test_rmse", status=None):
    """One row per value: ``samples`` maps a method to its metric values."""
    rows = []
    for method, values in samples.items():
        for seed, value in enumerate(values):
            rows.append({"experiment": "exp", "problem": problem, "method": method,
                         "variable": variable, "seed": seed, "status": "done",
                         "wall_s": 1.5, "param:n_train": 24, metric: value})
    frame = pd.DataFrame(rows)
    if status is not None:
        frame["status"] = status
    return frame


def lognormal(median, n=20, seed=0, sigma=1.0):
    return np.random.default_rng(seed).lognormal(np.log(median), sigma, n)


def row(table, method, **keys):
    mask = table["method"] == method
    for column, value in keys.items():
        mask &= table[column] == value
    assert mask.sum() == 1
    return table[mask].iloc[0]


@pytest.fixture
def different():
    return runs({"baseline": lognormal(1e-1, seed=1), "sngp": lognormal(1e-3, seed=2)})


@pytest.fixture
def same():
    return runs({"baseline": lognormal(1e-2, seed=3), "sngp": lognormal(1e-2, seed=4)},
                variable="y")


def test_clearly_better_method_is_best_and_significant(different):
    table = summary_table(different)
    good, bad = row(table, "sngp"), row(table, "baseline")
    assert good["test_rmse_best"] and not bad["test_rmse_best"]
    assert good["test_rmse_significant"]
    assert good["test_rmse_median"] < 1e-2 < bad["test_rmse_median"]
    tests = pairwise_tests(different, "test_rmse")
    assert len(tests) == 1
    assert tests["pvalue"].iloc[0] < 0.05 and tests["significant"].iloc[0]
    assert tests["better"].iloc[0] == "sngp"
    # baseline listed first: its values are larger, so the statistic is positive
    assert tests["method_a"].iloc[0] == "baseline" and tests["statistic"].iloc[0] > 0


def test_same_distribution_is_not_significant(same):
    table = summary_table(same)
    assert not table["test_rmse_significant"].any()
    assert table["test_rmse_best"].sum() == 1
    assert pairwise_tests(same, "test_rmse")["pvalue"].iloc[0] >= 0.05


def test_significant_needs_every_other_method():
    frame = runs({"a": lognormal(1e-3, seed=5), "b": lognormal(1e-1, seed=6),
                  "c": lognormal(1.1e-3, seed=7)})
    table = summary_table(frame)
    assert row(table, "b")["test_rmse_significant"]  # differs from a and from c
    assert not row(table, "a")["test_rmse_significant"]  # not from c
    assert not row(table, "c")["test_rmse_significant"]


def test_alpha_is_the_threshold(different):
    p = pairwise_tests(different, "test_rmse")["pvalue"].iloc[0]
    assert summary_table(different, alpha=p * 1.01)["test_rmse_significant"].all()
    assert not summary_table(different, alpha=p * 0.99)["test_rmse_significant"].any()


def test_diverged_runs_are_counted_and_ranked_worst():
    good = lognormal(1e-1, seed=8)
    often_diverged = lognormal(1e-3, seed=9)
    often_diverged[:12] = np.inf
    frame = runs({"stable": good, "fragile": often_diverged})
    table = summary_table(frame)
    fragile, stable = row(table, "fragile"), row(table, "stable")
    assert fragile["test_rmse_n_diverged"] == 12 and fragile["test_rmse_n"] == 20
    assert fragile["test_rmse_median"] == np.inf and stable["test_rmse_best"]
    tests = pairwise_tests(frame, "test_rmse")
    assert tests["better"].iloc[0] == "stable"
    # ranked as large values: the fragile method's ranks are the larger ones
    assert tests["method_a"].iloc[0] == "stable" and tests["statistic"].iloc[0] < 0
    # without the infinities its 8 finite runs (all near 1e-3) would win
    dropped = frame.replace(np.inf, np.nan)
    assert row(summary_table(dropped), "fragile")["test_rmse_best"]


def test_failed_and_missing_runs_are_excluded_and_counted():
    values = lognormal(1e-2, n=10, seed=10)
    values[0] = np.nan  # a done run without this metric
    status = ["done"] * 7 + ["failed"] * 3 + ["done"] * 10
    frame = runs({"a": values, "b": lognormal(1e-2, n=10, seed=11)}, status=status)
    frame.loc[7, "test_rmse"] = 1e-12  # a failed run's stale value must not count
    a = row(summary_table(frame), "a")
    used = values[1:7]
    assert a["test_rmse_n"] == 6
    assert a["test_rmse_median"] == pytest.approx(np.median(used))
    counts = status_table(frame)
    assert counts.set_index("method").loc["a", ["done", "failed", "total"]].tolist() == [7, 3, 10]
    assert counts.set_index("method").loc["b", ["done", "failed"]].tolist() == [10, 0]
    text = markdown_report(frame)
    assert "| exp | a | 7 | 3 | 10 |" in text


def test_medians_and_quartiles_are_numpys(different):
    table = summary_table(different)
    for method in ("baseline", "sngp"):
        values = different.loc[different["method"] == method, "test_rmse"].to_numpy()
        q1, median, q3 = np.percentile(values, [25, 50, 75])
        got = row(table, method)
        assert got["test_rmse_median"] == median
        assert got["test_rmse_q1"] == q1 and got["test_rmse_q3"] == q3
        assert got["test_rmse_n"] == 20 and got["test_rmse_n_diverged"] == 0


def test_quartiles_with_infinities():
    assert quartiles([1.0, 2.0, 3.0, np.inf, np.inf]) == (2.0, 3.0, np.inf)
    assert quartiles([1.0, 2.0, 3.0, 4.0, np.inf]) == (2.0, 3.0, 4.0)
    assert quartiles([1.0, 2.0, np.inf, np.inf]) == (1.75, np.inf, np.inf)
    assert quartiles([np.inf, np.inf]) == (np.inf, np.inf, np.inf)
    assert np.isnan(quartiles([])).all()


def test_metric_columns_leave_out_fixed_params_and_times(different):
    frame = different.assign(cpu_s=2.0, rmse_sim=1.0, converged=True, note="x",
                             finished_at=1.7e9, key="k", error=None)
    frame["metric:seed"] = 3.0  # the store renames a metric that clashes with a fixed column
    assert metric_columns(frame) == ["test_rmse", "rmse_sim", "metric:seed"]
    assert "param:n_train_median" not in summary_table(frame).columns
    with pytest.raises(ValueError, match="no column"):
        summary_table(frame, metrics=["nope"])


def test_markdown_has_a_table_per_group_with_marks(different, same):
    frame = pd.concat([different, same], ignore_index=True)
    text = markdown_report(frame, title="Robot study")
    assert text.startswith("# Robot study\n")
    assert text.count("| method | runs | test_rmse |") == 2
    assert "## problem = robot, variable = x" in text
    assert "## problem = robot, variable = y" in text
    x_part, y_part = text.split("## problem = robot, variable = y")
    sngp = next(line for line in x_part.splitlines() if line.startswith("| sngp |"))
    baseline = next(line for line in x_part.splitlines() if line.startswith("| baseline |"))
    assert "**" in sngp and DAGGER in sngp and "**" not in baseline
    y_rows = [line for line in y_part.splitlines() if line.startswith(("| sngp |", "| baseline |"))]
    assert len(y_rows) == 2 and not any(DAGGER in line for line in y_rows)
    assert sum("**" in line for line in y_rows) == 1
    assert f"{DAGGER}: the method differs from every other method" in text
    median = np.median(different.loc[different["method"] == "sngp", "test_rmse"])
    assert f"**{median:.3g}** [" in sngp
    assert "| sngp vs baseline |" in y_part or "| baseline vs sngp |" in y_part
    assert "n.s. (p = " in y_part and "sngp (p = " in x_part


def test_markdown_shows_diverged():
    values = lognormal(1e-2, seed=12)
    values[:3] = np.inf
    all_diverged = np.full(5, np.inf)
    text = markdown_report(runs({"a": values, "b": all_diverged}))
    a = next(line for line in text.splitlines() if line.startswith("| a |"))
    b = next(line for line in text.splitlines() if line.startswith("| b |"))
    assert "(3/20 diverged)" in a and "**" in a
    assert b.split(" | ")[2].startswith("diverged [diverged, diverged] (5/5 diverged)")
    assert not re.search(r"\binf\b", text)


def test_write_report_writes_markdown_csv_and_pngs(tmp_path, different, same):
    frame = pd.concat([different, same], ignore_index=True)
    out = tmp_path / "new" / "report"
    paths = write_report(frame, out, title="t")
    assert paths[0] == out / "report.md" and paths[1] == out / "summary.csv"
    assert len(paths) == 4  # 2 groups x 1 metric
    for path in paths[2:]:
        data = path.read_bytes()
        assert data.startswith(PNG) and len(data) > 1000
        assert f"(plots/{path.name})" in paths[0].read_text(encoding="utf-8")
    csv = pd.read_csv(paths[1])
    assert len(csv) == 4
    np.testing.assert_allclose(csv["test_rmse_median"], summary_table(frame)["test_rmse_median"])
    assert write_report(frame, tmp_path / "bare", plots=False)[2:] == []


def test_plot_distributions_with_diverged_and_log(tmp_path):
    values = lognormal(1e-3, seed=13, sigma=3.0)
    values[:4] = np.inf
    frame = runs({"a": values, "b": lognormal(1.0, seed=14)})
    for log in (None, False):
        path = plot_distributions(frame, "test_rmse", tmp_path / f"d_{log}.png", "robot", log=log)
        assert path.read_bytes().startswith(PNG)


def test_plot_heatmap_of_a_3_by_4_grid(tmp_path):
    rng = np.random.default_rng(15)
    rows = [{"param:n_features": f, "param:n_train": n, "status": "done",
             "test_rmse": 10.0 ** (f - n / 24) * rng.lognormal(0.0, 0.2)}
            for f in (1, 2, 3) for n in (12, 24, 48, 96) for _ in range(5)]
    rows[0]["test_rmse"] = np.inf
    path = plot_heatmap(pd.DataFrame(rows), "param:n_train", "param:n_features", "test_rmse",
                        tmp_path / "heat" / "map.png", title="features x training set")
    assert path.read_bytes().startswith(PNG)


def test_plot_traces(tmp_path):
    t = np.linspace(0.0, 5.0, 101)
    traces = {"measured": (t, np.sin(t)), "sngp": (t, np.sin(t) + 0.01),
              "baseline": (t, np.exp(t) * np.sin(t))}
    path = plot_traces(traces, tmp_path / "traces.png", ylabel="x [m]", title="test 1")
    assert path.read_bytes().startswith(PNG)
    with pytest.raises(ValueError, match="times"):
        plot_traces({"measured": (t, t[:-1])}, tmp_path / "bad.png")


def test_missing_matplotlib_names_the_extra(tmp_path, monkeypatch, different):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r'pip install "symid\[plot\]"'):
        plot_traces({"measured": ([0, 1], [0, 1])}, tmp_path / "t.png")
    with pytest.raises(ImportError, match=r'pip install "symid\[plot\]"'):
        write_report(different, tmp_path / "r")
    assert not (tmp_path / "r").exists()


values_lists = st.lists(st.one_of(st.floats(0.0, 1e6), st.just(np.inf), st.just(np.nan)),
                        min_size=1, max_size=12)


@settings(max_examples=60, deadline=None)
@given(a=values_lists, b=values_lists, order=st.randoms(use_true_random=False))
def test_summary_is_invariant_to_row_order(a, b, order):
    frame = runs({"a": a, "b": b})
    shuffled = frame.iloc[order.sample(range(len(frame)), len(frame))]
    keys = ["problem", "variable", "method"]
    first = summary_table(frame).set_index(keys).sort_index()
    second = summary_table(shuffled).set_index(keys).sort_index()
    pd.testing.assert_frame_equal(first, second)


def test_runs_without_a_variable_form_their_own_group(different):
    whole_state = runs({"sngp": lognormal(1e-2, n=5, seed=16)}, variable=None)
    table = summary_table(pd.concat([different, whole_state], ignore_index=True))
    assert len(table) == 3 and table["variable"].isna().sum() == 1
    assert not table.loc[table["variable"].isna(), "test_rmse_best"].any()  # a lone method
    text = markdown_report(pd.concat([different, whole_state], ignore_index=True))
    assert "## problem = robot, variable = \u2013" in text

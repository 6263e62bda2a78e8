"""CSV input of ``symid fit`` is validated: errors name the file's lines and columns;
trajectory logs are understood by their usual column names and restarting clocks."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import symid
from symid.cli import main
from symid.cli._csv import file_lines, read_csv

ROOT = Path(symid.__file__).resolve().parent.parent
TINY = ["--n-epochs", "1", "--epoch-length", "20", "--population-size", "20", "-q"]


def symid_cli(*args):
    """``python -m symid ARGS``: (exit code, stdout, stderr)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}
    proc = subprocess.run([sys.executable, "-m", "symid", *map(str, args)],
                          capture_output=True, text=True, env=env, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def assert_one_line_error(result, *words):
    code, _, err = result
    assert code == 2 and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:"), err
    for word in words:
        assert word in err, err


def _table(path, text):
    path.write_text(text)
    return path


def _fit(path, *args):
    return main(["fit", str(path), *args, *TINY])


# ------------------------------------------------------------- tables
def test_header_only_file_says_no_data_rows(tmp_path):
    path = _table(tmp_path / "h.csv", "a,b,y\n")
    assert_one_line_error(symid_cli("fit", path, "--target", "y"), "no data rows")


def test_empty_file(tmp_path, capsys):
    assert _fit(_table(tmp_path / "e.csv", ""), "--target", "y") == 2
    assert "is empty" in capsys.readouterr().err


NAN_TABLE = "a,b,y\n1,2,3\n2,3,4\n\n3,,5\n4,5,inf\n5,6,7\n6,7,8\n7,8,9\n8,9,10\n"


def test_missing_and_infinite_cells_are_named_by_file_line(tmp_path):
    # line 4 is blank (pandas skips it); the empty cell is on line 5, inf on line 6
    path = _table(tmp_path / "n.csv", NAN_TABLE)
    assert_one_line_error(symid_cli("fit", path, "--target", "y", *TINY),
                          "lines 5, 6", "'b' (1 row(s))", "'y' (1 row(s))", "--drop-nan")


def test_line_numbers_do_not_depend_on_the_seed_or_validation(tmp_path, capsys):
    path = _table(tmp_path / "n.csv", NAN_TABLE)
    for seed in ("0", "7"):
        assert _fit(path, "--target", "y", "--seed", seed, "--validation", "0.3") == 2
        assert "lines 5, 6" in capsys.readouterr().err


def test_drop_nan_works_for_tables_and_counts(tmp_path, capsys):
    path = _table(tmp_path / "n.csv", NAN_TABLE)
    assert _fit(path, "--target", "y", "--drop-nan") == 0
    text = capsys.readouterr().out
    assert "dropped 2 of 8 row(s)" in text and "lines 5, 6" in text
    assert "(6 rows)" in text  # the training RMSE line counts what was fitted


def test_drop_nan_of_every_row_is_an_error(tmp_path, capsys):
    path = _table(tmp_path / "n.csv", "a,y\n1,\n2,\n")
    assert _fit(path, "--target", "y", "--drop-nan") == 2
    assert "nothing is left" in capsys.readouterr().err


def test_duplicate_column_names_are_an_error(tmp_path):
    path = _table(tmp_path / "d.csv", "x,x,y\n1,2,3\n2,3,4\n3,4,5\n")
    assert_one_line_error(symid_cli("fit", path, "--target", "y"), "'x'", "twice",
                          "columns 1 and 2")


def test_names_that_become_one_variable_are_an_error(tmp_path, capsys):
    path = _table(tmp_path / "s.csv", "x-1,x_1,y\n1,2,3\n2,3,4\n3,4,5\n")
    assert _fit(path, "--target", "y") == 2
    err = capsys.readouterr().err
    assert "'x-1'" in err and "'x_1'" in err and "variable 'x_1'" in err


def test_a_sanitised_name_alone_is_fine(tmp_path, capsys):
    rows = "".join(f"{a},{2 * a}\n" for a in range(10))
    assert _fit(_table(tmp_path / "s.csv", "pos x,y\n" + rows), "--target", "y") == 0
    assert "pos_x" in capsys.readouterr().out


def test_target_among_the_inputs_is_an_error(tmp_path):
    path = _table(tmp_path / "t.csv", "x,x_next\n1,2\n2,3\n3,4\n")
    assert_one_line_error(symid_cli("fit", path, "--target", "x_next", "--inputs",
                                    "x,x_next"), "'x_next'", "--inputs")


def test_non_numeric_cell_is_named_by_file_line(tmp_path, capsys):
    path = _table(tmp_path / "c.csv", "a,y\n1,2\n\n2,oops\n3,4\n")
    assert _fit(path, "--target", "y") == 2
    assert "line 4: 'oops'" in capsys.readouterr().err


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(["row", "blank", "quoted"]), min_size=1, max_size=12))
def test_file_lines_match_the_file(tmp_path, kinds):
    """Every data row's reported line holds that row, whatever blank lines and quoted
    line breaks come before it."""
    lines, n = ["a,b"], 0
    for kind in kinds:
        if kind == "blank":
            lines.append("")
        elif kind == "quoted":
            lines += [f'{n},"two', 'lines"']
            n += 1
        else:
            lines.append(f"{n},x")
            n += 1
    path = tmp_path / "lines.csv"
    path.write_text("\n".join(lines) + "\n")
    if n == 0:
        return
    frame = read_csv(path)
    assert len(frame) == n
    found = file_lines(path, range(n))
    for row, line in enumerate(found):
        assert lines[line - 1].startswith(f"{frame['a'].iloc[row]},")


# ------------------------------------------------------------- trajectory logs
def _runs(n_runs=3, n=25):
    rows = []
    for run in range(n_runs):
        x = 0.5 * run
        for k in range(n):
            u = float(np.sin(0.3 * k + run))
            rows.append({"run": run, "time": round(k * 0.1, 3), "x": x, "u": u})
            x = 0.9 * x + 0.1 * u
    return pd.DataFrame(rows)


@pytest.mark.parametrize(("time", "sequence"), [("time", "run"), ("t", "sequence"),
                                                ("Time", "episode"), ("t", "traj")])
def test_time_and_run_columns_are_found_by_name(tmp_path, capsys, time, sequence):
    path = tmp_path / "log.csv"
    _runs().rename(columns={"time": time, "run": sequence}).to_csv(path, index=False)
    assert _fit(path, "--states", "x", "--inputs", "u") == 0
    out = capsys.readouterr().out
    assert "75 training samples" in out  # and no "time does not increase" error


def test_no_time_column_names_the_flags(tmp_path):
    path = tmp_path / "log.csv"
    _runs().drop(columns=["time", "run"]).to_csv(path, index=False)
    assert_one_line_error(symid_cli("fit", path, "--states", "x", "--inputs", "u"),
                          "--time", "--ts", "--sequence")


def test_two_candidate_time_columns_ask_for_time(tmp_path, capsys):
    path = tmp_path / "log.csv"
    frame = _runs()
    frame["t"] = frame["time"]
    frame.to_csv(path, index=False)
    assert _fit(path, "--states", "x", "--inputs", "u") == 2
    assert "--time" in capsys.readouterr().err


@pytest.mark.parametrize("ts", [None, "0.1"])
def test_restarting_time_splits_runs_and_says_so(tmp_path, capsys, ts):
    path = tmp_path / "log.csv"
    _runs().drop(columns=["run"]).to_csv(path, index=False)
    args = ["--states", "x", "--inputs", "u"] + (["--ts", ts] if ts else [])
    assert _fit(path, *args) == 0
    out = capsys.readouterr().out
    # runs start on lines 27 and 52 (header on line 1, 25 rows per run)
    assert "goes back at lines 27, 52" in out and "3 runs" in out and "--sequence" in out
    assert "75 training samples" in out


def test_restart_split_matches_an_explicit_sequence_column(tmp_path, capsys):
    frame = _runs()
    frame.to_csv(tmp_path / "with.csv", index=False)
    frame.drop(columns=["run"]).to_csv(tmp_path / "without.csv", index=False)
    outs = []
    for name in ("with", "without"):
        assert _fit(tmp_path / f"{name}.csv", "--states", "x", "--inputs", "u",
                    "--out", str(tmp_path / f"{name}.json")) == 0
        outs.append(capsys.readouterr().out)
    a, b = (symid.load(tmp_path / f"{n}.json") for n in ("with", "without"))
    assert a.equations() == b.equations()


def test_one_run_without_time_is_said_to_be_one_run(tmp_path, capsys):
    path = tmp_path / "log.csv"
    _runs(n_runs=1).drop(columns=["time", "run"]).to_csv(path, index=False)
    assert _fit(path, "--states", "x", "--inputs", "u", "--ts", "0.1") == 0
    assert "read as one run" in capsys.readouterr().out


def test_nan_in_a_trajectory_is_named_by_file_line(tmp_path):
    path = tmp_path / "log.csv"
    frame = _runs()
    frame.loc[30, "x"] = np.nan
    frame.to_csv(path, index=False)
    assert_one_line_error(symid_cli("fit", path, "--states", "x", "--inputs", "u"),
                          "line 32", "'x'", "--drop-nan")


def test_sanitised_collision_in_a_trajectory(tmp_path, capsys):
    path = tmp_path / "log.csv"
    frame = _runs()
    frame["u-1"] = frame["u"]
    frame["u_1"] = frame["u"]
    frame.to_csv(path, index=False)
    assert _fit(path, "--states", "x", "--inputs", "u-1,u_1") == 2
    assert "variable 'u_1'" in capsys.readouterr().err


def test_a_dataset_of_no_rows_says_so():
    from symid.data import Dataset

    with pytest.raises(ValueError, match="no data rows"):
        Dataset(pd.DataFrame({"x": [], "u": []}), states=["x"], inputs=["u"], Ts=0.1)

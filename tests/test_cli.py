"""The command line, run in-process through ``symid.cli.main``."""

import json

import numpy as np
import pandas as pd
import pytest

import symid
from symid.cli import main


@pytest.fixture
def robot_csv(tmp_path):
    rng = np.random.default_rng(3)
    n = 40
    frame = pd.DataFrame({"x": rng.uniform(-1, 1, n), "phi": rng.uniform(-3, 3, n),
                          "vf": rng.uniform(-1, 1, n)})
    frame["x_next"] = frame.x + 0.05 * frame.vf * np.cos(frame.phi)
    path = tmp_path / "robot.csv"
    frame.to_csv(path, index=False)
    return path


def test_version(capsys):
    assert main(["--version"]) == 0
    assert symid.__version__ in capsys.readouterr().out


def test_fit_show_roundtrip(robot_csv, tmp_path, capsys):
    out = tmp_path / "m.json"
    code = main(["fit", str(robot_csv), "--target", "x_next", "--validation", "0.25",
                 "--out", str(out), "--quiet"])
    text = capsys.readouterr().out
    assert code == 0
    assert "x_next =" in text and "validation RMSE" in text and "training RMSE" in text
    assert json.loads(out.read_text())["kind"] == "LinearModel"
    assert main(["show", str(out), "--latex"]) == 0
    shown = capsys.readouterr().out
    assert "vf" in shown and "phi" in shown


def test_missing_target_lists_columns(robot_csv, capsys):
    assert main(["fit", str(robot_csv), "--target", "nope", "-q"]) == 2
    err = capsys.readouterr().err
    assert "nope" in err and "x_next" in err and "Traceback" not in err


def test_missing_input_column(robot_csv, capsys):
    assert main(["fit", str(robot_csv), "--target", "x_next", "--inputs", "x,zz", "-q"]) == 2
    assert "zz" in capsys.readouterr().err


def test_non_numeric_column_named(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    pd.DataFrame({"a": [1.0, 2.0, 3.0], "label": ["p", "q", "r"], "t": [1.0, 2.0, 3.0]}).to_csv(
        path, index=False)
    assert main(["fit", str(path), "--target", "t", "-q"]) == 2
    err = capsys.readouterr().err
    assert "label" in err and "not numeric" in err


def test_unknown_function_lists_known(robot_csv, capsys):
    assert main(["fit", str(robot_csv), "--target", "x_next", "--functions", "+,foo", "-q"]) == 2
    err = capsys.readouterr().err
    assert "foo" in err and "sin" in err


def test_missing_file_and_bad_model(tmp_path, capsys):
    assert main(["fit", str(tmp_path / "none.csv"), "--target", "y"]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["show", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "none.csv" in err and "bad.json" in err


def test_nan_in_data_names_column(tmp_path, capsys):
    path = tmp_path / "nan.csv"
    pd.DataFrame({"a": [1.0, np.nan, 3.0, 4.0], "t": [1.0, 2.0, 3.0, 4.0]}).to_csv(
        path, index=False)
    assert main(["fit", str(path), "--target", "t", "-q"]) == 2
    err = capsys.readouterr().err
    assert "'a'" in err and "1 row" in err


def test_demo_recovers_the_robot_and_swings_the_pendulum_up(capsys, tmp_path):
    assert main(["demo", "--quick", "--out", str(tmp_path / "demo")]) == 0
    text = capsys.readouterr().out
    assert "x_next" in text and "phi_next" in text
    assert "all three models recovered" in text
    assert "Swing-up from hanging down" in text and "return ratio" in text
    # the model the swing-up is computed on is printed in full, with its settings
    controlled = text[text.index("The model the policy is computed on"):]
    assert "validation_fraction=0" in controlled and "tune_constants=False" in controlled
    assert "alpha_next" in controlled and "omega_next" in controlled
    assert (tmp_path / "demo" / "swing-up.png").stat().st_size > 1000


def test_show_exports_a_saved_model_as_source(robot_csv, tmp_path, capsys):
    out = tmp_path / "m.json"
    assert main(["fit", str(robot_csv), "--target", "x_next", "--out", str(out),
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["show", str(out), "--export", "c"]) == 0
    c_source = capsys.readouterr().out
    assert "double x_next(const double *x)" in c_source and "#include <math.h>" in c_source
    assert main(["show", str(out), "--export", "python"]) == 0
    assert "def x_next(X):" in capsys.readouterr().out
    assert main(["show", str(out), "--export", "python", "--out", str(tmp_path / "m.py")]) == 0
    assert "def x_next(X):" in (tmp_path / "m.py").read_text()
    assert main(["show", str(out), "--export", "fortran"]) == 2
    assert "choose one of python, c, casadi" in capsys.readouterr().err


def test_show_writes_a_casadi_function_file(robot_csv, tmp_path, capsys):
    ca = pytest.importorskip("casadi")
    out = tmp_path / "m.json"
    assert main(["fit", str(robot_csv), "--target", "x_next", "--out", str(out),
                 "--quiet"]) == 0
    assert main(["show", str(out), "--export", "casadi"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["show", str(out), "--export", "casadi", "--out", str(tmp_path / "m.casadi")]) == 0
    f = ca.Function.load(str(tmp_path / "m.casadi"))
    model = symid.load(out)
    X = np.random.default_rng(0).uniform(-1, 1, (5, len(model.variables)))
    values = [float(f(x)) for x in X]
    np.testing.assert_allclose(values, model.predict(X), rtol=1e-12, atol=1e-12)


def test_fit_patience_zero_runs_every_epoch(tmp_path, capsys):
    rng = np.random.default_rng(4)
    frame = pd.DataFrame({"a": rng.uniform(-1, 1, 60), "b": rng.uniform(-1, 1, 60)})
    frame["t"] = np.sin(3 * frame.a) * frame.b + 0.1 * rng.standard_normal(60)
    path, out = tmp_path / "noisy.csv", tmp_path / "m.json"
    frame.to_csv(path, index=False)
    assert main(["fit", str(path), "--target", "t", "--n-epochs", "12", "--epoch-length",
                 "50", "--population-size", "30", "--patience", "0", "--holdout", "0",
                 "--out", str(out), "-q"]) == 0
    meta = json.loads(out.read_text())["metadata"]
    assert meta["params"]["patience"] is None and meta["stopped_by"] in ("epochs",
                                                                         "exact_fit")
    capsys.readouterr()
    assert main(["fit", str(path), "--target", "t", "--patience", "-1", "-q"]) == 2
    assert "--patience" in capsys.readouterr().err

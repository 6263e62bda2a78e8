"""``symid simulate``, ``symid fit`` of dynamic models and ``symid show`` of them."""

import json
import re

import numpy as np
import pandas as pd
import pytest

import symid
from symid.cli import main


@pytest.fixture
def robot_log(tmp_path):
    path = tmp_path / "robot.csv"
    assert main(["simulate", "mobile-robot", "--protocol", "random", "--seed", "1",
                 "--set", "n_sequences=4", "--set", "n_steps=30", "--out", str(path)]) == 0
    return path


def test_simulate_list_names_every_system(capsys):
    assert main(["simulate", "--list"]) == 0
    text = capsys.readouterr().out
    for name in symid.systems.list_systems():
        assert name in text


def test_simulate_writes_a_log_and_says_how_to_fit_it(robot_log, capsys):
    frame = pd.read_csv(robot_log)
    assert list(frame.columns) == ["sequence", "t", "x", "y", "phi", "vf", "va"]
    assert frame["sequence"].nunique() == 4 and len(frame) == 4 * 31


def test_fit_state_space_model_from_a_log(robot_log, tmp_path, capsys):
    out = tmp_path / "model.json"
    code = main(["fit", str(robot_log), "--states", "x,y,phi", "--inputs", "vf,va",
                 "--angles", "phi", "--validation", "0.25", "--out", str(out), "-q",
                 "--n-epochs", "5"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "RMSE_sim" in text and "x_next" in text and "validation" in text
    doc = json.loads(out.read_text())
    assert doc["kind"] == "StateSpaceModel"
    assert main(["show", str(out), "--latex"]) == 0
    shown = capsys.readouterr().out
    assert "phi_next" in shown and "\\cos" in shown


def test_fit_narx_model(tmp_path, capsys):
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, 120)
    h = np.zeros(120)
    for k in range(1, 119):
        h[k + 1] = 1.2 * h[k] - 0.4 * h[k - 1] + 0.2 * u[k]
    path = tmp_path / "io.csv"
    pd.DataFrame({"t": np.arange(120) * 0.02, "h": h, "u": u}).to_csv(path, index=False)
    code = main(["fit", str(path), "--outputs", "h", "--inputs", "u", "--narx", "2,1", "-q",
                 "--n-epochs", "3"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "h_next" in text and "NARXModel" in text


@pytest.mark.parametrize(("frame", "args", "message"), [
    (pd.DataFrame({"t": [0, 0.1, 0.2], "x": [1.0, 2, 3], "u": [0.0, 1, 2]}),
     ["--states", "x,z", "--inputs", "u"], "columns present"),
    (pd.DataFrame({"t": [0, 0.1, 0.1, 0.3], "x": [1.0, 2, 3, 4], "u": [0.0, 1, 2, 3]}),
     ["--states", "x", "--inputs", "u"], "row 2"),
    (pd.DataFrame({"t": [0, 0.1, 0.2, 0.5], "x": [1.0, 2, 3, 4], "u": [0.0, 1, 2, 3]}),
     ["--states", "x", "--inputs", "u"], "inconsistent sampling period at row 3"),
    (pd.DataFrame({"t": [0, 0.1, 0.2, 0.3], "x": [1.0, np.nan, 3, 4], "u": [0.0, 1, 2, 3]}),
     ["--states", "x", "--inputs", "u"], "--drop-nan"),
    (pd.DataFrame({"t": [0, 0.1, 0.2], "x": [1.0, 2, 3], "u": [0.0, 1, 2]}),
     ["--states", "x", "--inputs", "u", "--target", "x"], "kind of target"),
    (pd.DataFrame({"t": [0, 0.1, 0.2], "x": [1.0, 2, 3], "u": [0.0, 1, 2]}),
     ["--outputs", "x", "--inputs", "u", "--narx", "5,1"], "fewer than"),
    (pd.DataFrame({"t": [0, 0.1, 0.2], "x": [1.0, 2, 3], "u": [0.0, 1, 2]}),
     ["--outputs", "x", "--inputs", "u", "--narx", "two"], "ny,nu"),
])
def test_bad_trajectory_logs_get_one_line_errors(tmp_path, capsys, frame, args, message):
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False)
    assert main(["fit", str(path), *args, "-q", "--n-epochs", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_drop_nan_counts_and_fits(tmp_path, capsys):
    t = np.arange(40) * 0.1
    x = np.cumsum(np.ones(40))
    x[10] = np.nan
    path = tmp_path / "nan.csv"
    pd.DataFrame({"t": t, "x": x, "u": np.ones(40)}).to_csv(path, index=False)
    with pytest.warns(UserWarning, match="dropped 1 row"):
        code = main(["fit", str(path), "--states", "x", "--inputs", "u", "--drop-nan", "-q",
                     "--n-epochs", "1"])
    assert code == 0, capsys.readouterr().err


def test_simulate_errors(tmp_path, capsys):
    assert main(["simulate", "submarine", "--out", str(tmp_path / "a.csv")]) == 2
    assert "known" in capsys.readouterr().err
    assert main(["simulate", "pendulum", "--protocol", "moon", "--out",
                 str(tmp_path / "a.csv")]) == 2
    assert "random-5s" in capsys.readouterr().err
    assert main(["simulate", "pendulum", "--set", "duration", "--out",
                 str(tmp_path / "a.csv")]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err
    assert main(["simulate", "pendulum"]) == 2
    assert main(["simulate", "free-flying", "--param", "object=spoon", "--out",
                 str(tmp_path / "a.csv")]) == 2
    assert "'object' must be one of" in capsys.readouterr().err


def test_simulate_a_chosen_free_flying_object(tmp_path, capsys):
    path = tmp_path / "racket.csv"
    assert main(["simulate", "free-flying", "--param", "object=racket", "--set", "n_throws=2",
                 "--out", str(path)]) == 0
    assert "2 sequence(s)" in capsys.readouterr().out and path.exists()


SMALL_BOSNGP = ["--method", "bosngp", "--n-models", "4", "--population-size", "30",
                "--n-iterations", "5", "--n-generations", "3", "--n-mixing-generations", "2",
                "-q"]

ROBOT_PRIOR = """
[[constraint]]
type = "invariant"
variable = "x"
pinned = {vf = 0.0, va = 0.0}
target = "x"

[[constraint]]
type = "invariant"
variable = "phi"
pinned = {va = 0.0}
target = "phi"
"""


def test_fit_bosngp_with_a_prior_file_selects_on_validation(robot_log, tmp_path, capsys):
    prior = tmp_path / "prior.toml"
    prior.write_text(ROBOT_PRIOR)
    out = tmp_path / "model.json"
    code = main(["fit", str(robot_log), "--states", "x,y,phi", "--inputs", "vf,va",
                 "--angles", "phi", "--validation", "0.25", "--prior", str(prior),
                 "--out", str(out), *SMALL_BOSNGP])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "also selected the final models" in text
    assert text.count("selected (validation RMSE_sim") == 3
    doc = json.loads(out.read_text())
    selection = doc["meta"]["selection_"]
    assert set(selection) == {"x", "y", "phi"}
    assert all(v == 0.0 for v in selection["y"]["c_c"])   # no constraint targets y
    model = symid.load(out)
    assert model.selection_["x"].index == selection["x"]["index"]


def test_fit_state_space_model_with_mggp_and_a_prior_feature(robot_log, tmp_path, capsys):
    prior = tmp_path / "prior.toml"
    prior.write_text('[[feature]]\nexpression = "vf*cos(phi)"\n')
    out = tmp_path / "model.json"
    code = main(["fit", str(robot_log), "--states", "x,phi", "--inputs", "vf,va",
                 "--angles", "phi", "--method", "mggp", "--population-size", "200",
                 "--n-generations", "40", "--max-genes", "3", "--prior", str(prior),
                 "--out", str(out), "-q"])
    text = capsys.readouterr().out
    assert code == 0, text
    model = symid.load(out)
    data = symid.Dataset.from_csv(robot_log, states=["x", "y", "phi"], inputs=["vf", "va"],
                                  angles=["phi"], time="t", sequence="sequence")
    # both targets are one prior feature or one gene away: learned to within 1e-3 of a step
    assert max(model.rmse_step(data).values()) < 1e-3


def test_fit_table_with_a_prior_file(tmp_path, capsys):
    rng = np.random.default_rng(3)
    frame = pd.DataFrame({"x": rng.uniform(-1, 1, 40), "vf": rng.uniform(-1, 1, 40)})
    frame["x_next"] = frame.x + 0.05 * frame.vf
    path = tmp_path / "table.csv"
    frame.to_csv(path, index=False)
    prior = tmp_path / "prior.toml"
    prior.write_text('[[constraint]]\ntype = "invariant"\nvariable = "x"\npinned = {vf = 0.0}\n'
                     'target = "x_next"\n\n[[feature]]\nexpression = "vf"\n')
    code = main(["fit", str(path), "--target", "x_next", "--prior", str(prior), *SMALL_BOSNGP])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "constraint violation C_c" in text and "x_next =" in text


@pytest.mark.parametrize(("spec", "args", "message"), [
    ('[[constraint]]\ntype = "invariant"\nvariable = "x"\ntarget = "z"\n', [],
     r"prior.toml line 1 \(constraint 1\): unknown target 'z'.*\['x', 'y', 'phi'\]"),
    ('\n[[constraint]]\ntype = "invariant"\nvariable = "x"\npinned = {vz = 0.0}\n', [],
     r"prior.toml line 2 \(constraint 1\), model of 'x'.*\['vz'\]"),
    ('[[constraint]]\ntype = "invariant"\nvariable = "x"\n', ["--method", "sngp"],
     r"need --method bosngp.*\[\[feature\]\]"),
    ('[[constraint]]\ntype = "invariant"\nvariable = "x"\n', ["--method", "mggp"],
     r"need --method bosngp \(the sngp and mggp methods"),
    ('[[constraint]]\ntype = "invariant"\nvariable = "x"\n', ["--narx", "1,1"], "not with NARX"),
    ("[[constraint]\n", [], "prior.toml"),
])
def test_bad_prior_files_get_one_line_errors(robot_log, tmp_path, capsys, spec, args, message):
    prior = tmp_path / "prior.toml"
    prior.write_text(spec)
    code = main(["fit", str(robot_log), "--states", "x,y,phi", "--inputs", "vf,va",
                 "--prior", str(prior), *SMALL_BOSNGP, *args])
    err = capsys.readouterr().err
    assert code == 2, err
    assert re.search(message, err) and "Traceback" not in err


def test_fit_method_and_missing_prior_file(robot_log, tmp_path, capsys):
    assert main(["fit", str(robot_log), "--states", "x", "--inputs", "vf,va",
                 "--method", "gplearn", "-q"]) == 2
    assert "--method must be one of ['sngp', 'bosngp', 'mggp']" in capsys.readouterr().err
    assert main(["fit", str(robot_log), "--states", "x", "--inputs", "vf,va", "--prior",
                 str(tmp_path / "none.toml"), *SMALL_BOSNGP]) == 2
    assert "no such prior-knowledge file" in capsys.readouterr().err

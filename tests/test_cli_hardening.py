"""No traceback reaches a CLI user: each user error is one line and exit code 2; an
unexpected exception is reported as a bug (exit code 70) with its traceback in a log file.

Most cases run the real command in a subprocess (``python -m symid``).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import symid
from symid.cli import EXIT_BUG, EXIT_USAGE, main

ROOT = Path(symid.__file__).resolve().parent.parent
TINY = ["--n-epochs", "1", "--epoch-length", "20", "--population-size", "20", "-q"]


def symid_cli(*args, cwd=None, env=None, code=None):
    """Run ``python -m symid ARGS`` (or ``code``); (exit code, stdout, stderr)."""
    environ = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200", **(env or {})}
    environ.pop("SYMID_DEBUG", None)
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "symid"]
    proc = subprocess.run([*cmd, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          env=environ, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def assert_one_line_error(result, *words):
    code, _, err = result
    assert code == EXIT_USAGE, err
    assert "Traceback" not in err
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    for word in words:
        assert word in err, err


@pytest.fixture(scope="module")
def model_files(tmp_path_factory):
    """A saved table model and a state-space model, written by the real command."""
    folder = tmp_path_factory.mktemp("models")
    (folder / "tab.csv").write_text("a,b,y\n" + "".join(
        f"{a},{b},{2 * a + b}\n" for a, b in zip(range(12), range(5, 17), strict=True)))
    lines = ["t,x,u"] + [f"{0.1 * k:.1f},{0.9 ** k},{(-1) ** k}" for k in range(20)]
    (folder / "log.csv").write_text("\n".join(lines) + "\n")
    assert main(["fit", str(folder / "tab.csv"), "--target", "y", *TINY,
                 "--out", str(folder / "lin.json")]) == 0
    assert main(["fit", str(folder / "log.csv"), "--states", "x", "--inputs", "u", *TINY,
                 "--out", str(folder / "ss.json")]) == 0
    return folder


def _edited(src: Path, dst: Path, edit) -> Path:
    doc = json.loads(src.read_text())
    edit(doc)
    dst.write_text(json.dumps(doc))
    return dst


# ------------------------------------------------------------- user errors
def test_fit_and_show_a_directory(tmp_path):
    assert_one_line_error(symid_cli("fit", tmp_path, "--target", "y"), str(tmp_path),
                          "directory")
    assert_one_line_error(symid_cli("show", tmp_path), str(tmp_path), "directory")


def test_show_format_version_as_text(model_files, tmp_path):
    path = _edited(model_files / "lin.json", tmp_path / "m.json",
                   lambda d: d.update(format_version="1"))
    assert_one_line_error(symid_cli("show", path), "format_version", "'1'")


def test_show_state_space_model_with_unknown_target(model_files, tmp_path):
    path = _edited(model_files / "ss.json", tmp_path / "m.json",
                   lambda d: d["params"].update(target="nope"))
    assert_one_line_error(symid_cli("show", path), "params.target", "'nope'")


def test_show_model_with_non_finite_number(model_files, tmp_path):
    path = tmp_path / "m.json"
    doc = json.loads((model_files / "lin.json").read_text())
    doc["intercept"] = 0.25
    path.write_text(json.dumps(doc).replace('"intercept": 0.25', '"intercept": 1e309'))
    assert_one_line_error(symid_cli("show", path), "intercept", "not a finite number")


def test_simulate_into_a_missing_folder(tmp_path):
    target = tmp_path / "missing" / "p.csv"
    assert_one_line_error(symid_cli("simulate", "pendulum", "--out", target),
                          str(target.parent), "does not exist")
    assert not target.parent.exists()


def test_reproduce_negative_runs(tmp_path):
    assert_one_line_error(symid_cli("reproduce", "bosngp", "--runs", "-3", "--db",
                                    tmp_path / "s.db"), "--runs", "-3")
    assert not (tmp_path / "s.db").exists()


def test_reproduce_zero_jobs_in_process(tmp_path, capsys):
    assert main(["reproduce", "bosngp", "--jobs", "0", "--db",
                 str(tmp_path / "s.db")]) == EXIT_USAGE
    assert "--jobs" in capsys.readouterr().err


@pytest.mark.parametrize(("cls", "args"), [
    ("SNGPRegressor", ["--target", "y"]),
    ("MGGPRegressor", ["--target", "y", "--method", "mggp", "--n-generations", "2"]),
    ("SNGPRegressor", ["--states", "y", "--inputs", "a", "--ts", "0.1"]),
])
def test_time_limit_reaches_the_learner(tmp_path, monkeypatch, capsys, cls, args):
    seen = []
    real = getattr(symid, cls).fit

    def spy(self, *a, **kw):
        seen.append(self.time_limit)
        return real(self, *a, **kw)

    monkeypatch.setattr(getattr(symid, cls), "fit", spy)
    path = tmp_path / "tab.csv"
    path.write_text("a,y\n" + "".join(f"{a},{3 * a}\n" for a in range(10)))
    assert main(["fit", str(path), *args, *TINY, "--time-limit", "2.5"]) == 0
    assert seen == [2.5]


def test_time_limit_must_be_positive(tmp_path, capsys):
    path = tmp_path / "tab.csv"
    path.write_text("a,y\n" + "".join(f"{a},{3 * a}\n" for a in range(10)))
    assert main(["fit", str(path), "--target", "y", *TINY, "--time-limit", "-1"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "time_limit" in err and "Traceback" not in err


# ------------------------------------------------------ the last line of defence
def _crash(monkeypatch, tmp_path):
    """Make ``symid show`` hit an unexpected exception; crash logs go under tmp_path."""
    def broken(path):
        raise AttributeError("'NoneType' object has no attribute 'features'")

    monkeypatch.setattr(symid, "load", broken)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv("SYMID_DEBUG", raising=False)


def test_unexpected_exception_is_reported_as_a_bug_with_a_log(monkeypatch, tmp_path, capsys):
    _crash(monkeypatch, tmp_path)
    assert main(["show", "model.json"]) == EXIT_BUG
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "bug in symid" in err and "AttributeError" in err and "--debug" in err
    logs = list((tmp_path / "cache" / "symid" / "crash").glob("symid-*.log"))
    assert len(logs) == 1 and str(logs[0]) in err.replace("\n", "")
    text = logs[0].read_text()
    assert "Traceback" in text and "in broken" in text and "symid show model.json" in text


def test_two_crashes_get_two_logs(monkeypatch, tmp_path, capsys):
    _crash(monkeypatch, tmp_path)
    assert main(["show", "a.json"]) == EXIT_BUG
    assert main(["show", "b.json"]) == EXIT_BUG
    assert len(list((tmp_path / "cache" / "symid" / "crash").glob("*.log"))) == 2


def test_an_unwritable_cache_falls_back_to_the_temp_dir(monkeypatch, tmp_path, capsys):
    _crash(monkeypatch, tmp_path)
    blocker = tmp_path / "cache"
    blocker.write_text("a file, not a folder")
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    assert main(["show", "m.json"]) == EXIT_BUG
    assert list((tmp_path / "tmp" / "symid-crash").glob("*.log"))
    assert "traceback is in" in capsys.readouterr().err


@pytest.mark.parametrize("how", ["option", "environment"])
def test_debug_shows_the_traceback(monkeypatch, tmp_path, how):
    _crash(monkeypatch, tmp_path)
    args = ["show", "m.json"]
    if how == "option":
        args = ["--debug", *args]
    else:
        monkeypatch.setenv("SYMID_DEBUG", "1")
    with pytest.raises(AttributeError, match="no attribute 'features'"):
        main(args)
    assert not (tmp_path / "cache" / "symid" / "crash").exists()


def test_debug_leaves_user_errors_alone(tmp_path, capsys):
    assert main(["--debug", "show", str(tmp_path / "nothing.json")]) == EXIT_USAGE
    assert "no such model file" in capsys.readouterr().err


CRASHING_RUN = """
import sys
import symid
from symid.cli import run

def broken(path):
    raise KeyError("features")

symid.load = broken
sys.argv = ["symid", *sys.argv[1:]]
run()
"""


def test_bug_through_the_console_entry_point(tmp_path):
    code, _, err = symid_cli("show", "m.json", code=CRASHING_RUN,
                             env={"XDG_CACHE_HOME": str(tmp_path)})
    assert code == EXIT_BUG, err
    assert "Traceback" not in err and "bug in symid" in err and "KeyError" in err
    logs = list((tmp_path / "symid" / "crash").glob("*.log"))
    assert len(logs) == 1 and "KeyError: 'features'" in logs[0].read_text()
    code, _, err = symid_cli("--debug", "show", "m.json", code=CRASHING_RUN,
                             env={"XDG_CACHE_HOME": str(tmp_path)})
    assert code == 1 and "KeyError" in err and "Traceback" in err

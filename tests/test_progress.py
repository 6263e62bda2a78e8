"""Progress of long commands on stderr: the compile notice, the stages, and --quiet."""

import io
import sys

import numpy as np
import pandas as pd
import pytest
from numba import njit
from rich.console import Console

import symid.cli._progress as cli_progress
import symid.sr.core._progress as sr_progress
from symid.cli import main
from symid.sr import SNGPRegressor

NOTICE = "compiling the engine, once"


@pytest.fixture
def uncompiled(monkeypatch):
    """Pretend that no engine has been compiled yet (in this process or in the cache)."""
    monkeypatch.setattr(sr_progress, "needs_compiling", lambda engine="SNGP": True)
    monkeypatch.setattr(cli_progress, "needs_compiling", lambda engine="SNGP": True)


def test_a_kernel_is_compiled_once_it_has_run():
    @njit
    def double(x):
        return 2 * x

    assert not sr_progress.kernel_compiled(double)
    double(1.0)
    assert sr_progress.kernel_compiled(double)
    assert sr_progress.kernel_compiled(lambda x: x)     # not numba: no notice


def test_every_engine_names_a_compiled_kernel():
    for engine in sr_progress.ENGINE_KERNELS:
        assert isinstance(sr_progress.needs_compiling(engine), bool)
    assert sr_progress.needs_compiling("nope") is False


def test_a_verbose_fit_says_it_compiles_on_stderr(uncompiled, capsys):
    X = pd.DataFrame({"x": np.linspace(-1, 1, 20)})
    y = 2 * X["x"] + 1
    SNGPRegressor(population_size=20, n_epochs=1, epoch_length=10, verbose=1,
                  random_state=0).fit(X, y)
    captured = capsys.readouterr()
    assert f"SNGP: {NOTICE}" in captured.err and "1/1 epochs" in captured.err
    assert NOTICE not in captured.out and "epochs" not in captured.out
    SNGPRegressor(population_size=20, n_epochs=1, epoch_length=10, random_state=0).fit(X, y)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("quiet", [False, True])
def test_symid_fit_notice_and_quiet(uncompiled, quiet, tmp_path, capsys):
    path = tmp_path / "t.csv"
    x = np.linspace(-1, 1, 20)
    pd.DataFrame({"x": x, "y": 3 * x}).to_csv(path, index=False)
    args = ["fit", str(path), "--target", "y", "--population-size", "20", "--n-epochs", "1",
            "--epoch-length", "10"]
    assert main(args + (["--quiet"] if quiet else [])) == 0
    captured = capsys.readouterr()
    assert (NOTICE in captured.err) is not quiet
    assert NOTICE not in captured.out and "y =" in captured.out


def test_compile_notice_only_when_needed(monkeypatch, capsys):
    monkeypatch.setattr(cli_progress, "needs_compiling", lambda engine="SNGP": False)
    assert not cli_progress.compile_notice("SNGP")
    monkeypatch.setattr(cli_progress, "needs_compiling", lambda engine="SNGP": True)
    assert not cli_progress.compile_notice("MGGP", quiet=True)
    assert capsys.readouterr().err == ""
    assert cli_progress.compile_notice("MGGP")
    assert f"MGGP: {NOTICE}" in capsys.readouterr().err


def test_stages_show_on_a_terminal_and_not_when_quiet(monkeypatch):
    screen = io.StringIO()
    monkeypatch.setattr(cli_progress, "err", Console(file=screen, force_terminal=True,
                                                     width=100))
    with cli_progress.stages() as stage:
        stage("learning [the] models")
    assert "learning [the] models ..." in screen.getvalue()
    screen.truncate(0)
    with cli_progress.stages(quiet=True) as stage:
        stage("learning the models")
    assert screen.getvalue().strip("\x00") == ""


@pytest.fixture
def colorama_streams():
    """Give colorama its streams back after a test that compiles under a display.

    numba initialises colorama for each typing message, and colorama keeps the
    ``sys.stdout`` of that moment for its exit handler; under a display that is rich's
    proxy of pytest's captured stream, closed by the time the handler runs.
    """
    try:
        import colorama.initialise as initialise
    except ImportError:         # numba then colours nothing
        yield
        return
    out, err = initialise.orig_stdout, initialise.orig_stderr
    yield
    initialise.orig_stdout = out if out is not None else sys.__stdout__
    initialise.orig_stderr = err if err is not None else sys.__stderr__


def _fresh_kernels():
    """Two numba functions compiled by nobody yet (no cache), the second calling the first."""
    @njit(cache=False)
    def triple(x):
        return 3 * x

    @njit(cache=False)
    def triple_plus_one(x):
        return triple(x) + 1

    return triple, triple_plus_one


def test_while_compiling_reports_each_outermost_compilation_once():
    inner, outer = _fresh_kernels()
    calls = []
    with sr_progress.while_compiling(calls.append):
        outer(1.0)                 # compiles inner inside outer: one report
        outer(2.0)                 # compiled: none
    assert calls == [True, False]
    inner(1)                       # a new signature compiles, but nobody listens now
    assert calls == [True, False]
    with sr_progress.while_compiling(lambda active: 1 / 0):
        assert outer(1) == 4       # a failing display does not stop the compilation


def test_the_stage_says_compiling_while_numba_compiles(monkeypatch, colorama_streams):
    screen = io.StringIO()
    monkeypatch.setattr(cli_progress, "err", Console(file=screen, force_terminal=True,
                                                     width=120, color_system=None))
    _, kernel = _fresh_kernels()
    with cli_progress.stages() as stage:
        stage("mobile robot: learning [x]")
        assert NOTICE not in screen.getvalue()
        kernel(1.0)
        assert f"mobile robot: learning [x]: {NOTICE} ..." in screen.getvalue()
        kernel(2.0)
    assert screen.getvalue().count(NOTICE) >= 1


def test_the_fit_progress_bar_says_compiling_while_numba_compiles(monkeypatch,
                                                                 colorama_streams):
    screen = io.StringIO()
    monkeypatch.setattr(sr_progress, "stderr_console",
                        lambda: Console(file=screen, force_terminal=True, width=160,
                                        color_system=None))
    monkeypatch.setattr(sr_progress, "needs_compiling", lambda engine="SNGP": False)
    _, kernel = _fresh_kernels()
    with sr_progress.epoch_progress(1, 2) as advance:
        assert NOTICE not in screen.getvalue()
        kernel(1.0)
        assert NOTICE in screen.getvalue()
        advance(1, 2, 0.5)
    last = screen.getvalue().rsplit("\r", 1)[-1]
    # the total is an upper bound: the bar ends at the one step that ran
    assert "1/1 epochs" in last and NOTICE not in last

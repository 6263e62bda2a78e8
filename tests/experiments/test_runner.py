"""Experiment specs and the runner: joblib and Dask agree, interruptions lose nothing."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
import warnings

import numpy as np
import pytest

from symid.experiments import RunStore, get_experiment, list_experiments, load_spec, run_experiment
from symid.experiments._spec import experiment_from_dict
from symid.studies.feature_size import feature_size

TINY = {
    "name": "tiny",
    "runs": 3,
    "problems": [{"name": "robot", "system": "mobile-robot", "protocol": "uniform",
                  "options": {"n_samples": 12}, "variables": ["x", "phi"],
                  "tests": {"test": {"protocol": "uniform", "options": {"n_samples": 50}}}}],
    "methods": [{"name": "sngp", "params": {"n_epochs": 1, "epoch_length": 200,
                                            "population_size": 40},
                 "grid": {"n_features": [1, 2]}}],
}
FIXED = ["key", "experiment", "problem", "method", "variable", "seed", "status"]


def _table(store, name):
    frame = store.frame(name)
    metrics = [c for c in ("train_rmse", "test_rmse", "complexity") if c in frame]
    return frame[FIXED + metrics].sort_values("key").reset_index(drop=True)


def test_spec_grid_keys_and_smoke_profile():
    exp = experiment_from_dict(TINY)
    assert [m.name for m in exp.methods] == ["sngp/n_features=1", "sngp/n_features=2"]
    specs = exp.run_specs()
    assert len(specs) == 1 * 2 * 2 * 3 and len({s.key for s in specs}) == len(specs)
    assert [s.key for s in experiment_from_dict(TINY).run_specs()] == [s.key for s in specs]
    changed = dict(TINY, methods=[dict(TINY["methods"][0], params={"n_epochs": 2})])
    assert not {s.key for s in experiment_from_dict(changed).run_specs()} & {
        s.key for s in specs}
    smoke = feature_size().smoke_profile()
    assert smoke.runs == 2 and len(smoke.methods) == 3 and len(smoke.problems) == 4
    assert all(m.params["n_epochs"] == 3 for m in smoke.methods)
    assert "feature-size" in list_experiments()
    with pytest.raises(ValueError, match="unknown experiment"):
        get_experiment("nope")


def test_selecting_methods_keeps_the_run_keys():
    exp = experiment_from_dict(TINY)
    one = exp.select(methods=["sngp/n_features=2"])
    assert [m.name for m in one.methods] == ["sngp/n_features=2"]
    assert {s.key for s in one.run_specs()} < {s.key for s in exp.run_specs()}
    assert len(exp.select(methods=["sngp"]).methods) == 2
    with pytest.raises(ValueError, match=r"no method\(s\) \['nope'\]"):
        exp.select(methods=["nope"])


def test_toml_spec_errors_name_the_file_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nruns = \n')
    with pytest.raises(ValueError, match=r"bad\.toml.*line 2"):
        load_spec(bad)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('name = "x"\nproblems = []\nmethods = []\ncolour = "red"\n')
    with pytest.raises(ValueError, match="colour"):
        load_spec(unknown)


def test_runs_are_deterministic_resumable_and_jobs_independent(tmp_path):
    exp = experiment_from_dict(TINY)
    with RunStore(tmp_path / "one.db") as one, RunStore(tmp_path / "two.db") as two:
        first = run_experiment(exp, one, jobs=1, quiet=True)
        assert (first.done, first.failed, first.skipped) == (12, 0, 0)
        again = run_experiment(exp, one, jobs=1, quiet=True)
        assert (again.done, again.skipped) == (0, 12)
        run_experiment(exp, two, jobs=2, quiet=True)
        assert _table(one, "tiny").equals(_table(two, "tiny"))


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_table(tmp_path):
    pytest.importorskip("distributed")
    exp = experiment_from_dict(TINY)
    with RunStore(tmp_path / "joblib.db") as a, RunStore(tmp_path / "dask.db") as b:
        run_experiment(exp, a, jobs=1, quiet=True)
        summary = run_experiment(exp, b, dask_local=2, quiet=True)
        assert summary.done == 12
        assert _table(a, "tiny").equals(_table(b, "tiny"))


@pytest.mark.slow
def test_killing_a_dask_worker_still_completes_every_run_once(tmp_path):
    distributed = pytest.importorskip("distributed")
    exp = experiment_from_dict({
        "name": "busy", "runs": 8,
        "problems": [{"name": "p", "system": "mobile-robot", "protocol": "uniform",
                      "options": {"n_samples": 8}, "variables": ["x"]}],
        "methods": [{"name": "busy", "estimator": "busy", "params": {"seconds": 0.4}}]})
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    pids = list(client.run(os.getpid).values())
    killer = threading.Timer(1.5, os.kill, (pids[0], signal.SIGKILL))
    try:
        killer.start()
        with RunStore(tmp_path / "runs.db") as store:
            summary = run_experiment(exp, store, scheduler=cluster.scheduler_address,
                                     quiet=True)
            keys = [r.key for r in store.records("busy")]
    finally:
        killer.cancel()
        client.close()
        cluster.close()
    assert summary.done == 8 and len(keys) == len(set(keys)) == 8


SCRIPT = textwrap.dedent("""
    import sys
    from symid.experiments import run_experiment
    from symid.experiments._spec import experiment_from_dict
    from symid.experiments import RunStore
    spec = {spec!r}
    with RunStore(sys.argv[1]) as store:
        run_experiment(experiment_from_dict(spec), store, jobs=1, quiet=True)
""")


def test_interrupted_run_resumes_to_the_same_database(tmp_path):
    spec = dict(TINY, runs=6)
    exp = experiment_from_dict(spec)
    script = tmp_path / "run.py"
    script.write_text(SCRIPT.format(spec=spec))
    db = tmp_path / "interrupted.db"
    proc = subprocess.Popen([sys.executable, str(script), str(db)])
    deadline = time.time() + 120
    while time.time() < deadline:
        time.sleep(0.2)
        if db.exists():
            with RunStore(db) as store:
                if len(store.done_keys("tiny")) >= 3:
                    break
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    with RunStore(db) as store:
        partial = len(store.done_keys("tiny"))
        assert 3 <= partial
        rest = run_experiment(exp, store, jobs=1, quiet=True)
        assert rest.skipped == partial and rest.done == 24 - partial
        resumed = _table(store, "tiny")
    with RunStore(tmp_path / "straight.db") as store:
        run_experiment(exp, store, jobs=1, quiet=True)
        assert resumed.equals(_table(store, "tiny"))


def test_a_search_shortened_by_ctrl_c_is_never_stored_as_done(tmp_path, monkeypatch):
    # SNGP turns Ctrl-C into "best model so far" + FitInterrupted; the runner must not
    # record that shortened run as finished (it would differ from an uninterrupted one)
    from symid.experiments import _execute
    from symid.sr import FitInterrupted

    def interrupted_fit(run, wall):
        warnings.warn("the fit was interrupted", FitInterrupted, stacklevel=1)
        return {"test_rmse": 1.0}, None

    monkeypatch.setattr(_execute, "_fit_and_measure", interrupted_fit)
    exp = experiment_from_dict(dict(TINY, runs=1))
    with RunStore(tmp_path / "i.db") as store:
        summary = run_experiment(exp, store, jobs=1, quiet=True)
        assert summary.interrupted and summary.done == 0
        assert store.records("tiny") == []


def test_a_failed_run_is_stored_with_its_error_and_retried(tmp_path):
    spec = dict(TINY, methods=[{"name": "bad", "params": {"n_features": -1}}], runs=1)
    exp = experiment_from_dict(spec)
    with RunStore(tmp_path / "f.db") as store:
        s = run_experiment(exp, store, quiet=True)
        assert s.failed == 2 and s.done == 0
        errors = [r.error for r in store.records(status="failed")]
        assert all("n_features" in e for e in errors)
        assert run_experiment(exp, store, quiet=True).failed == 2  # tried again


def test_feature_size_smoke_metrics_are_sane(tmp_path):
    exp = feature_size().smoke_profile()
    with RunStore(tmp_path / "fs.db") as store:
        small = type(exp)(exp.name, exp.problems[:1], exp.methods[-1:], runs=1)
        run_experiment(small, store, quiet=True)
        frame = store.frame("feature-size")
    assert set(frame["variable"]) == {"x", "y", "phi"}
    assert np.all(frame["status"] == "done")
    assert np.all(frame["test_rmse"] >= 0) and "traj_rmse_sim" in frame

"""Runners on one store share its runs: claims, leases, waiting, crashes, read-only stores."""

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.experiments import RunStore, StoreError, run_experiment
from symid.experiments._claims import Claims
from symid.experiments._spec import experiment_from_dict

ROOT = Path(__file__).resolve().parents[2]
BUSY = {
    "name": "busy", "runs": 5,
    "problems": [{"name": "p", "system": "mobile-robot", "protocol": "uniform",
                  "options": {"n_samples": 8}, "variables": ["x", "y"],
                  "tests": {"test": {"protocol": "uniform", "options": {"n_samples": 20}}}}],
    "methods": [{"name": "busy", "estimator": "busy", "params": {"seconds": 0.2}}],
}
N_BUSY = 10
FIXED = ["key", "experiment", "problem", "method", "variable", "seed", "status"]


def _table(store, name="busy"):
    frame = store.frame(name)
    return frame[FIXED + ["train_rmse", "test_rmse"]].sort_values("key").reset_index(drop=True)


def _claim(store, key, *, host="elsewhere", pid=1, expires=None, owner="someone"):
    """Write a claim as another runner would have (``expires``: Unix time)."""
    expires = time.time() + 600 if expires is None else expires
    with store.writing() as conn:
        conn.execute("INSERT OR REPLACE INTO claims VALUES (?, ?, ?, ?, ?, ?)",
                     (key, owner, host, pid, expires, time.time()))


def _claims(store) -> dict:
    with store.writing() as conn:
        return {r[0]: (r[1], r[2]) for r in conn.execute('SELECT "key", owner, expires '
                                                         "FROM claims")}


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


# ------------------------------------------------------------------ claims alone
def test_a_live_claim_holds_and_a_lapsed_one_is_retaken(tmp_path):
    with RunStore(tmp_path / "c.db") as store, Claims(store) as mine:
        _claim(store, "live")                                        # another host, in lease
        _claim(store, "expired", expires=time.time() - 1)            # its claimant crashed
        _claim(store, "vanished", host=mine.host, pid=_dead_pid())   # kill -9 on this host
        _claim(store, "here", host=mine.host, pid=os.getpid())       # a live process here
        assert not mine.take("live") and not mine.take("here")
        assert mine.take("expired") and mine.take("vanished")
        held = _claims(store)
        assert held["expired"][0] == held["vanished"][0] == mine.owner
        assert held["live"][0] == held["here"][0] == "someone"
        assert mine.take("expired")   # a claim of one's own may be taken again


def test_claims_exclude_each_other_and_finishing_drops_the_claim(tmp_path):
    from tests.experiments.test_store import _rec

    with RunStore(tmp_path / "c.db") as store, Claims(store) as a, Claims(store) as b:
        assert a.take("k0") and not b.take("k0")
        a.finish(_rec("k0"))
        assert "k0" not in _claims(store) and store.done_keys() == {"k0"}
        assert not b.take("k0")                  # done: nothing to claim
        store.record(_rec("old", status="failed", finished_at=100.0))
        store.record(_rec("new", status="failed", finished_at=200.0))
        assert b.take("old", since=150.0)        # failed before this runner started: retried
        assert not b.take("new", since=150.0)    # failed since: left for the next invocation
        assert b.take("x") and b.take("y")
    with RunStore(tmp_path / "c.db") as store:
        assert _claims(store) == {}              # leaving drops every claim still held


def test_the_heartbeat_keeps_a_claim_and_a_silent_claimant_loses_it(tmp_path):
    with RunStore(tmp_path / "c.db") as store:
        with Claims(store, lease_s=1.0) as mine, Claims(store, lease_s=1.0) as other:
            assert mine.take("k")
            time.sleep(2.5)                      # 2.5 leases: alive only by the heartbeat
            assert not other.take("k")
            mine._stop.set()                     # the claimant freezes: no more beats
            mine._thread.join()
            time.sleep(1.2)
            assert other.take("k")
            assert _claims(store)["k"][0] == other.owner


def test_a_lease_must_be_positive(tmp_path):
    with RunStore(tmp_path / "c.db") as store, pytest.raises(ValueError, match="lease_s"):
        Claims(store, lease_s=0)


# ------------------------------------------------------------------ one runner, others' claims
def test_a_runner_waits_for_a_live_claim_and_then_takes_it_when_it_lapses(tmp_path):
    exp = experiment_from_dict(BUSY)
    key = exp.run_specs()[3].key
    with RunStore(tmp_path / "w.db") as store:
        Claims(store).__enter__().__exit__()     # creates the claims table
        lapse = time.time() + 1.5
        _claim(store, key, expires=lapse)
        summary = run_experiment(exp, store, quiet=True, poll_s=0.1)
        assert (summary.done, summary.by_others) == (N_BUSY, 0)
        assert store.get(key).finished_at >= lapse   # not computed while the claim held
        assert _claims(store) == {}


def test_a_runner_counts_a_run_finished_by_another_and_does_not_redo_it(tmp_path):
    from tests.experiments.test_store import _rec

    exp = experiment_from_dict(BUSY)
    run = exp.run_specs()[0]
    with RunStore(tmp_path / "o.db") as store:
        Claims(store).__enter__().__exit__()
        _claim(store, run.key)

        def other_finishes():
            time.sleep(1.0)
            store.record(_rec(run.key, experiment="busy", host="elsewhere",
                              finished_at=time.time()),
                         also=[('DELETE FROM claims WHERE "key" = ?', (run.key,))])

        thread = threading.Thread(target=other_finishes)
        thread.start()
        summary = run_experiment(exp, store, quiet=True, poll_s=0.1)
        thread.join()
        assert (summary.done, summary.by_others) == (N_BUSY - 1, 1)
        assert store.get(run.key).host == "elsewhere"


# ------------------------------------------------------------------ several processes
WORKER = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path
    from symid.experiments import run_experiment
    from symid.experiments._spec import experiment_from_dict
    from symid.experiments import RunStore
    spec, db, go = json.loads(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
    with RunStore(db) as store:
        Path(sys.argv[4]).touch()          # ready: imported and connected
        while not go.exists():
            time.sleep(0.01)
        s = run_experiment(experiment_from_dict(spec), store, jobs=1, quiet=True, poll_s=0.1)
    print(json.dumps({"done": s.done, "failed": s.failed, "others": s.by_others,
                      "skipped": s.skipped}))
""")


def _workers(tmp_path, db, n, spec=BUSY):
    script = tmp_path / "worker.py"
    script.write_text(WORKER)
    go = tmp_path / "go"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    ready = [tmp_path / f"ready{i}" for i in range(n)]
    procs = [subprocess.Popen([sys.executable, str(script), json.dumps(spec), str(db), str(go),
                               str(ready[i])],
                              stdout=subprocess.PIPE, text=True, env=env) for i in range(n)]
    deadline = time.monotonic() + 120     # a loaded machine imports slowly
    while not all(r.exists() for r in ready) and time.monotonic() < deadline:
        if any(p.poll() is not None for p in procs):
            break
        time.sleep(0.05)
    return procs, go


def test_two_processes_on_one_store_share_the_runs(tmp_path):
    db = tmp_path / "shared.db"
    RunStore(db).close()
    procs, go = _workers(tmp_path, db, 2)
    go.touch()
    outs = [json.loads(p.communicate(timeout=300)[0]) for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert sum(o["done"] for o in outs) == N_BUSY          # every run computed once
    assert all(o["done"] >= 1 for o in outs)               # by both
    # each saw the study end (a run already done when it started is skipped, not redone)
    assert all(o["done"] + o["others"] + o["skipped"] == N_BUSY for o in outs)
    with RunStore(db) as shared, RunStore(tmp_path / "single.db") as single:
        keys = [r.key for r in shared.records("busy")]
        assert len(keys) == len(set(keys)) == N_BUSY
        assert _claims(shared) == {}
        run_experiment(experiment_from_dict(BUSY), single, quiet=True)
        assert _table(shared).equals(_table(single))


def test_a_killed_runner_loses_its_claim_and_the_next_one_completes_the_study(tmp_path):
    spec = dict(BUSY, methods=[dict(BUSY["methods"][0], params={"seconds": 30.0})], runs=1)
    db = tmp_path / "killed.db"
    RunStore(db).close()
    (proc,), go = _workers(tmp_path, db, 1, spec)
    go.touch()
    deadline = time.time() + 120
    with RunStore(db) as store:
        while time.time() < deadline and not (
                "claims" in _tables(db) and _claims(store)):
            time.sleep(0.05)
        assert _claims(store), "the worker never claimed a run"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        assert _claims(store)                          # the dead runner's claim is left
        from symid.experiments import _execute

        with pytest.MonkeyPatch.context() as mp:       # the same runs, computed fast
            mp.setattr(_execute.BusyRegressor, "fit", _fast_fit)
            summary = run_experiment(experiment_from_dict(spec), store, quiet=True)
        assert summary.done == 2 and len(store.done_keys("busy")) == 2
        assert _claims(store) == {}


def _fast_fit(self, X, y):
    import numpy as np

    self.mean_ = float(np.mean(y))
    return self


def _tables(db) -> set:
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return {r[0] for r in conn.execute("SELECT name FROM sqlite_master")}
    finally:
        conn.close()


# ------------------------------------------------------------------ read-only stores
def test_check_writable_names_the_file_of_a_read_only_connection(tmp_path):
    db = tmp_path / "ro.db"
    with RunStore(db) as store:
        store.check_writable()                  # a writable store passes
        store._conn.close()
        store._conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, isolation_level=None,
                                      check_same_thread=False)
        with pytest.raises(StoreError, match=r"cannot write the run store .*ro\.db"):
            store.check_writable()
        assert store.done_keys() == set()       # reading still works


def _unprivileged() -> list[str]:
    """A command prefix under which chmod a-w stops writes (root bypasses file modes)."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    caps = "-dac_override,-dac_read_search,-fowner"
    prefix = [setpriv, f"--bounding-set={caps}", f"--inh-caps={caps}"] if setpriv else []
    if not prefix or subprocess.run([*prefix, "true"], capture_output=True).returncode:
        pytest.skip("running as root, and without setpriv to drop the capability that "
                    "lets root write read-only files: a read-only store cannot be made")
    return prefix


def _reproduce(prefix, spec, db):
    return subprocess.run([*prefix, sys.executable, "-m", "symid", "reproduce", str(spec),
                           "--db", str(db), "-q", "--jobs", "1"], capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)


@pytest.mark.parametrize("what", ["file", "directory"])
def test_reproduce_on_a_read_only_store_is_a_one_line_error_before_any_run(tmp_path, what):
    prefix = _unprivileged()
    spec = tmp_path / "busy.toml"
    spec.write_text(_toml(BUSY))
    folder = tmp_path / "store"
    db = folder / "ro.db"
    exp = experiment_from_dict(BUSY)
    with RunStore(db) as store:   # a store with some runs done: the rest are to do
        store.record(_some_run(exp))
    os.chmod(db, 0o444) if what == "file" else os.chmod(folder, 0o555)
    try:
        probe = f"echo x >> {db}" if what == "file" else f"touch {folder}/t"
        wrote = subprocess.run([*prefix, "sh", "-c", probe], capture_output=True).returncode
        assert wrote != 0, "the store is still writable: the test would prove nothing"
        result = _reproduce(prefix, spec, db)
    finally:
        os.chmod(folder, 0o755)
        os.chmod(db, 0o644)
    assert result.returncode == 2, result.stderr
    err = result.stderr.strip()
    assert "Traceback" not in result.stderr and len(err.splitlines()) == 1
    assert "ro.db" in err and "read-only" in err
    with RunStore(db) as store:
        assert len(store.records("busy")) == 1   # nothing computed, nothing written


def test_reproduce_on_a_read_only_store_with_nothing_to_do_reports(tmp_path):
    prefix = _unprivileged()
    spec = tmp_path / "busy.toml"
    spec.write_text(_toml(dict(BUSY, runs=1)))
    db = tmp_path / "done.db"
    with RunStore(db) as store:
        run_experiment(experiment_from_dict(dict(BUSY, runs=1)), store, quiet=True)
    os.chmod(db, 0o444)
    try:
        result = _reproduce(prefix, spec, db)
    finally:
        os.chmod(db, 0o644)
    assert result.returncode == 0, result.stderr
    assert "2 already stored" in result.stdout


def _some_run(exp):
    from symid.experiments import execute

    return execute(exp.run_specs()[0])


def _toml(spec: dict) -> str:
    problem, method = spec["problems"][0], spec["methods"][0]
    test = problem["tests"]["test"]
    return textwrap.dedent(f"""
        name = "{spec['name']}"
        runs = {spec['runs']}
        [[problems]]
        name = "{problem['name']}"
        system = "{problem['system']}"
        protocol = "{problem['protocol']}"
        options = {{n_samples = {problem['options']['n_samples']}}}
        variables = {json.dumps(problem['variables'])}
        tests = {{test = {{protocol = "{test['protocol']}", options = {{n_samples = \
{test['options']['n_samples']}}}}}}}
        [[methods]]
        name = "{method['name']}"
        estimator = "{method['estimator']}"
        params = {{seconds = {method['params']['seconds']}}}
    """)


# ------------------------------------------------------------------ where a runner starts
@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from("abc"), st.integers(0, 4)), min_size=1, max_size=30),
       st.data())
def test_a_runner_starts_away_from_the_runs_others_hold(cells, data):
    from types import SimpleNamespace

    from symid.experiments._runner import _spread

    runs = [SimpleNamespace(problem=SimpleNamespace(name=p), seed=s, key=f"{p}{s}/{i}")
            for i, (p, s) in enumerate(cells)]
    busy = set(data.draw(st.lists(st.sampled_from([r.key for r in runs]), max_size=5)))
    out = _spread(runs, busy)
    assert sorted(r.key for r in out) == sorted(r.key for r in runs)   # a permutation
    groups = [(r.problem.name, r.seed) for r in out]
    assert all(groups.index(g) == i or groups[i - 1] == g for i, g in enumerate(groups))
    hot = {(r.problem.name, r.seed) for r in runs if r.key in busy}
    if not busy:   # the spec's order, grouped by data set
        first = list(dict.fromkeys((r.problem.name, r.seed) for r in runs))
        assert [r.key for r in out] == [r.key for r in sorted(
            runs, key=lambda r: first.index((r.problem.name, r.seed)))]
    elif len(hot) < len(set(groups)):
        assert groups[0] not in hot       # not where another runner works

"""``symid.experiments._store``: the run store (round trips, concurrency, crashes, bad files)."""

import json
import math
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symid
from symid.experiments import RunRecord, RunStore, StoreError
from symid.experiments._store import BUSY_TIMEOUT_S, SCHEMA_VERSION

PROPERTY = settings(max_examples=80, deadline=None)
FIXED = ["key", "experiment", "spec_hash", "problem", "method", "variable", "seed", "status",
         "wall_s", "cpu_s", "host", "finished_at", "error"]


def _rec(key="k0", **changes) -> RunRecord:
    base = dict(key=key, experiment="feature-size", spec_hash="abc123",
                problem="mobile-robot/n=24", method="sngp/nf=3", variable="x", seed=0,
                status="done", metrics={"rmse": 0.5, "max_err": math.inf, "r2": math.nan},
                model={"kind": "linear", "terms": [{"expr": "sin(x)", "coef": 1.5}]},
                wall_s=2.5, cpu_s=2.25, versions={"symid": "0.1", "numpy": "2.0"},
                host="node1", error=None, finished_at=1.7e9, params={"n_train": 24})
    base.update(changes)
    return RunRecord(**base)


def _same(a, b) -> bool:
    """Equal, with NaN equal to NaN and the same type at every leaf (1 is not 1.0 or True)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


def _same_record(a: RunRecord, b: RunRecord) -> bool:
    return _same(asdict(a), asdict(b))


# ------------------------------------------------------------------ writer processes
def _made(prefix: str, i: int, big: int = 0) -> RunRecord:
    """The ``i``-th record a writer process stores (so a reader can tell it is complete)."""
    return _rec(f"{prefix}/{i}", experiment=prefix, seed=i, status="failed" if i % 3 else "done",
                metrics={"rmse": i / 7, "inf": -math.inf, "nan": math.nan, "label": f"run {i}"},
                model={"i": i, "blob": f"{i}:" + "x" * big, "terms": [{"c": i / 3}] * 3},
                error=f"Traceback {i}" if i % 3 else None, params={"i": i, "deep": {"l": [i]}})


def _writer(path, prefix, n, big, ready, go):
    """Write ``n`` records (forever when ``n`` < 0) and print the start and end times."""
    with RunStore(path) as store:
        Path(ready).touch()
        while go != "-" and not Path(go).exists():
            time.sleep(0.001)
        start, i = time.time(), 0
        while i != n:
            store.record(_made(prefix, i, big))
            i += 1
    print(json.dumps([start, time.time()]))


def _spawn(*args) -> subprocess.Popen:
    """This file run as a writer, importing the same symid as the tests do."""
    root = str(Path(symid.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, __file__, *map(str, args)], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_for(path: Path, procs, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, "writer process never started"
        for p in procs:
            assert p.poll() is None, p.communicate()[1]
        time.sleep(0.01)


# ------------------------------------------------------------------ round trips
def test_record_round_trips_non_finite_metrics_nested_dicts_and_the_model(tmp_path):
    rec = _rec(params={"grid": {"nf": [1, 2, 3], "opt": None}, "flag": True},
               metrics={"rmse": 1e-12, "inf": math.inf, "-inf": -math.inf, "nan": math.nan,
                        "note": "inf", "esc": "str:nan", "n": 3})
    with RunStore(tmp_path / "runs.db") as store:
        store.record(rec)
        back = store.get("k0")
    assert _same_record(back, rec)
    assert back.metrics["note"] == "inf" and back.metrics["esc"] == "str:nan"
    assert math.isinf(back.metrics["inf"]) and back.metrics["-inf"] < 0
    with RunStore(tmp_path / "runs.db", create=False) as store:  # and after reopening
        assert _same_record(store.get("k0"), rec)
        assert store.get("missing") is None


def test_json_columns_are_plain_json_text(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        store.record(_rec())
    with sqlite3.connect(tmp_path / "runs.db") as conn:
        text = conn.execute("SELECT metrics FROM runs").fetchone()[0]
    assert json.loads(text) == {"rmse": 0.5, "max_err": "inf", "r2": "nan"}


def test_numpy_values_are_stored_as_python_numbers(tmp_path):
    rec = _rec(seed=np.int64(7), metrics={"a": np.float32(0.5), "b": np.arange(3)},
               wall_s=np.float64(1.0))
    with RunStore(tmp_path / "runs.db") as store:
        store.record(rec)
        back = store.get("k0")
    assert back.seed == 7 and type(back.seed) is int
    assert back.metrics == {"a": 0.5, "b": [0, 1, 2]} and type(back.metrics["a"]) is float


def test_record_replaces_a_row_with_the_same_key(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        store.record(_rec(status="failed", error="Traceback ...", model=None, metrics={}))
        assert store.failed_keys() == {"k0"} and store.done_keys() == set()
        store.record(_rec(metrics={"rmse": 0.1}))
        assert store.failed_keys() == set() and store.done_keys() == {"k0"}
        assert len(store.records()) == 1
        assert store.get("k0").metrics == {"rmse": 0.1} and store.get("k0").error is None


def test_done_and_failed_keys_per_experiment(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        store.record(_rec("a", experiment="e1"))
        store.record(_rec("b", experiment="e1", status="failed", error="boom"))
        store.record(_rec("c", experiment="e2"))
        assert store.done_keys() == {"a", "c"}
        assert store.done_keys("e1") == {"a"} and store.failed_keys("e1") == {"b"}
        assert store.failed_keys("e2") == set() and store.done_keys("nope") == set()
        assert store.experiments() == ["e1", "e2"]
        assert [r.key for r in store.records(status="failed")] == ["b"]
        assert [r.key for r in store.records("e1")] == ["a", "b"]
        with pytest.raises(ValueError, match="status"):
            store.records(status="running")


def _mixed_store(path) -> RunStore:
    """Records over two experiments, written in shuffled order."""
    recs = [_rec(f"{e}/{p}/{m}/{v}/{s}", experiment=e, problem=p, method=m, variable=v, seed=s,
                 metrics={"rmse": s + 0.5, "seed": 100 + s, "model": "m"},
                 params={"nf": s, "opt": "x"}, status="done" if s else "failed")
            for e in ("e2", "e1") for p in ("pb", "pa") for m in ("m1",) for v in ("y", "x")
            for s in (1, 0)]
    recs.append(_rec("extra", experiment="e1", problem="pa", method="m1", variable="x", seed=5,
                     metrics={"time_to_fit": 3.0}, params={}))
    random.Random(0).shuffle(recs)
    store = RunStore(path)
    for r in recs:
        store.record(r)
    return store


def test_frame_columns_and_order(tmp_path):
    with _mixed_store(tmp_path / "runs.db") as store:
        frame = store.frame()
        sub = store.frame("e2")
    assert list(frame.columns) == FIXED + ["rmse", "metric:seed", "metric:model", "time_to_fit",
                                           "param:nf", "param:opt"]
    order = frame[["experiment", "problem", "method", "variable", "seed"]]
    assert list(order.itertuples(index=False)) == sorted(order.itertuples(index=False))
    assert frame["key"].iloc[:5].tolist() == ["e1/pa/m1/x/0", "e1/pa/m1/x/1", "extra",
                                              "e1/pa/m1/y/0", "e1/pa/m1/y/1"]
    assert frame["seed"].dtype == np.int64 and frame["wall_s"].dtype == float
    row = frame.set_index("key").loc["e1/pa/m1/x/1"]
    assert row["metric:seed"] == 101 and row["rmse"] == 1.5 and row["param:nf"] == 1
    assert math.isnan(frame.set_index("key").loc["extra", "rmse"])
    assert set(sub["experiment"]) == {"e2"} and len(sub) == 8


def test_frame_of_an_empty_store_has_the_fixed_columns(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        frame = store.frame()
        counts = store.status_counts()
    assert list(frame.columns) == FIXED and len(frame) == 0
    assert list(counts.columns) == ["experiment", "problem", "method", "done", "failed", "total"]
    assert len(counts) == 0


def test_status_counts(tmp_path):
    with _mixed_store(tmp_path / "runs.db") as store:
        counts = store.status_counts()
        per_exp = store.status_counts(by="experiment")
        with pytest.raises(ValueError, match="groups by"):
            store.status_counts(by=["host; DROP TABLE runs"])
    assert counts.to_dict("records")[:2] == [
        dict(experiment="e1", problem="pa", method="m1", done=3, failed=2, total=5),
        dict(experiment="e1", problem="pb", method="m1", done=2, failed=2, total=4)]
    assert per_exp.to_dict("records") == [dict(experiment="e1", done=5, failed=4, total=9),
                                          dict(experiment="e2", done=4, failed=4, total=8)]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_export_reads_back_with_the_same_rows(tmp_path, suffix):
    out = tmp_path / f"runs{suffix}"
    with _mixed_store(tmp_path / "runs.db") as store:
        store.record(_rec("z", experiment="e3", metrics={"rmse": "diverged", "inf": math.inf},
                         model={"coef": -math.inf, "name": "str:inf"}))
        store.export(out)
        frame = store.frame()
        models = {r.key: r.model for r in store.records()}
    back = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out)
    assert list(back.columns) == list(frame.columns) + ["model"]
    assert back["key"].tolist() == frame["key"].tolist()
    assert back["seed"].tolist() == frame["seed"].tolist()
    assert np.allclose(back["wall_s"], frame["wall_s"])
    assert back["inf"].iloc[-1] == math.inf and back["rmse"].iloc[-1] == "diverged"
    assert back["rmse"].iloc[0] == "0.5"  # a column mixing text and numbers is text
    assert {k: json.loads(m) for k, m in zip(back["key"], back["model"], strict=True)} == models


def test_export_refuses_other_extensions(tmp_path):
    with RunStore(tmp_path / "runs.db") as store, pytest.raises(ValueError, match="csv"):
        store.export(tmp_path / "runs.xlsx")


@pytest.mark.parametrize("change, error, match", [
    (dict(status="running"), ValueError, "status"),
    (dict(metrics=[1.0]), TypeError, "metrics must be a dict"),
    (dict(metrics={"a": object()}), TypeError, r"metrics\['a'\]: object"),
    (dict(params={1: 2}), TypeError, "key 1 is not a string"),
    (dict(model={"x": {1, 2}}), TypeError, "model"),
    (dict(seed=1.5), TypeError, "seed"),
    (dict(seed=2**64), ValueError, "64 bits"),
    (dict(problem=None), TypeError, "problem must be a str"),
    (dict(error=3), TypeError, "error must be a str or None"),
    (dict(wall_s="1.5"), TypeError, "wall_s must be a number"),
    (dict(seed=True), TypeError, "seed must be an int"),
])
def test_bad_records_are_refused_and_nothing_is_stored(tmp_path, change, error, match):
    with RunStore(tmp_path / "runs.db") as store:
        with pytest.raises(error, match=match):
            store.record(_rec(**change))
        assert store.records() == []
        store.record(_rec())  # the store still works: no transaction was left open
        assert store.done_keys() == {"k0"}


def test_the_store_is_in_wal_mode_with_a_long_busy_timeout_and_versioned(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        conn = store._conn
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        timeout_ms = conn.execute("PRAGMA busy_timeout").fetchone()[0]
        assert timeout_ms == BUSY_TIMEOUT_S * 1000 >= 30_000
        assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        meta = dict(conn.execute("SELECT name, value FROM meta").fetchall())
    assert meta == {"format": "symid-runs", "schema_version": str(SCHEMA_VERSION)}


def test_missing_parent_directories_are_created(tmp_path):
    with RunStore(tmp_path / "a" / "b" / "runs.db") as store:
        store.record(_rec())
    assert (tmp_path / "a" / "b" / "runs.db").exists()


# ------------------------------------------------------------------ concurrency and crashes
def test_threads_may_share_one_store(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        def write(name):
            for i in range(50):
                store.record(_made(name, i))
                store.done_keys(name)

        threads = [threading.Thread(target=write, args=(n,)) for n in "abcd"]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert len(store.records()) == 200


def test_two_writer_processes_at_once_lose_nothing(tmp_path):
    path, go = tmp_path / "runs.db", tmp_path / "go"
    procs = [_spawn(path, name, 200, 300, tmp_path / f"ready-{name}", go) for name in ("a", "b")]
    for name in ("a", "b"):  # both have opened (and raced to create) the store
        _wait_for(tmp_path / f"ready-{name}", procs)
    go.touch()
    spans = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0 and "locked" not in err, err
        spans.append(json.loads(out))
    assert max(s[0] for s in spans) < min(s[1] for s in spans), "the writers did not overlap"
    with RunStore(path, create=False) as store:
        assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        for name in ("a", "b"):
            assert (store.done_keys(name) | store.failed_keys(name)
                    == {f"{name}/{i}" for i in range(200)})
        assert len(store.records()) == 400
        assert _same_record(store.get("b/199"), _made("b", 199, 300))


BLOB = 300_000  # characters of model JSON per record


def test_a_writer_killed_at_a_random_moment_leaves_a_sound_store(tmp_path):
    path, rng = tmp_path / "runs.db", random.Random()
    for round_ in range(3):
        prefix, ready = f"r{round_}", tmp_path / f"ready{round_}"
        proc = _spawn(path, prefix, -1, BLOB, ready, "-")  # the writes take most of the time
        _wait_for(ready, [proc])
        time.sleep(rng.uniform(0.02, 0.3))
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=60)
        assert proc.returncode == -signal.SIGKILL
        with RunStore(path, create=False) as store:
            assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            for r in range(round_ + 1):  # every row is complete; commits form a prefix
                recs = store.records(f"r{r}")
                assert sorted(rec.seed for rec in recs) == list(range(len(recs)))
                assert all(_same_record(rec, _made(f"r{r}", rec.seed, BLOB)) for rec in recs)
    with RunStore(path, create=False) as store:
        assert store.records(), "the writer was killed before it stored anything"
    for f in tmp_path.glob("runs.db*"):  # some 50 MB
        f.unlink()


# ------------------------------------------------------------------ bad files
def _a_store(path, n=40) -> Path:
    with RunStore(path) as store:
        for i in range(n):
            store.record(_made("e", i, 2000))
    assert not Path(f"{path}-wal").exists()  # closed: the log is folded in
    return path


def _sqlite(path, *sql):
    conn = sqlite3.connect(path)
    for s in sql:
        conn.execute(s)
    conn.commit()
    conn.close()


def _newer(path):
    _sqlite(_a_store(path, 2), "UPDATE meta SET value = '2' WHERE name = 'schema_version'",
            "PRAGMA user_version = 2")


def _corrupt_middle(path):
    _a_store(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2: len(data) // 2 + 8192] = random.Random(1).randbytes(8192)
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("make, match", [
    (lambda p: p.write_text("key,seed\na,1\n"), "not a symid run store.*not a SQLite"),
    (lambda p: p.write_bytes(random.Random(0).randbytes(4096)), "not a SQLite"),
    (lambda p: _sqlite(p, "CREATE TABLE people (name TEXT)"), "another application.*people"),
    (lambda p: _sqlite(p, "CREATE TABLE meta (x)", "INSERT INTO meta VALUES (1)"),
     "another application"),
    (lambda p: _sqlite(p, "CREATE TABLE meta (name, value)",
                       "INSERT INTO meta VALUES ('format', 'other')"), "another application"),
    (_newer, "schema version 2, newer"),
    (lambda p: _sqlite(_a_store(p, 2), "PRAGMA user_version = 5"), "schema version 5, newer"),
    (lambda p: _sqlite(_a_store(p, 2), "DROP TABLE runs"), "corrupted"),
    (lambda p: os.truncate(_a_store(p), p.stat().st_size // 2), "corrupted.*truncated"),
    (lambda p: os.truncate(_a_store(p), 4096 + 100), "corrupted.*truncated"),
    (lambda p: os.truncate(_a_store(p), 60), "corrupted.*truncated"),
    (_corrupt_middle, "corrupted"),
    (lambda p: p.mkdir(), "a directory"),
])
def test_bad_files_give_a_store_error_naming_the_file(tmp_path, make, match):
    path = tmp_path / "weird name.db"
    make(path)
    before = path.read_bytes() if path.is_file() else None
    with pytest.raises(StoreError, match=match) as info:
        RunStore(path)
    assert str(path) in str(info.value)
    if before is not None:
        assert path.read_bytes() == before  # a bad file is left as it was


def test_a_missing_file_without_create_is_file_not_found(tmp_path):
    path = tmp_path / "nope.db"
    with pytest.raises(FileNotFoundError, match="nope.db"):
        RunStore(path, create=False)
    assert not path.exists()


def test_an_empty_file_is_a_new_store_unless_create_is_false(tmp_path):
    path = tmp_path / "empty.db"
    path.touch()
    with pytest.raises(StoreError, match="empty"):
        RunStore(path, create=False)
    with RunStore(path) as store:
        store.record(_rec())
    with RunStore(path, create=False) as store:
        assert store.done_keys() == {"k0"}


# ------------------------------------------------------------------ property
_JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
    | st.sampled_from(["inf", "-inf", "nan", "str:", "str:inf", "Infinity", "NaN"]),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                                max_size=3),
    max_leaves=12)
_DICT = st.dictionaries(st.text(max_size=6), _JSON, max_size=5)
_RECORDS = st.builds(
    RunRecord, key=st.text(min_size=1), experiment=st.text(), spec_hash=st.text(),
    problem=st.text(), method=st.text(), variable=st.text(),
    seed=st.integers(-2**63, 2**63 - 1), status=st.sampled_from(["done", "failed"]),
    metrics=st.dictionaries(st.text(max_size=6), st.floats() | st.text(max_size=6) | _JSON,
                            max_size=6),
    model=st.none() | _DICT, wall_s=st.floats(), cpu_s=st.floats(), versions=_DICT,
    host=st.text(), error=st.none() | st.text(), finished_at=st.floats(), params=_DICT)


@pytest.fixture(scope="module")
def shared_store():
    with tempfile.TemporaryDirectory() as tmp, RunStore(Path(tmp) / "runs.db") as store:
        yield store


@PROPERTY
@given(rec=_RECORDS)
def test_any_record_round_trips(shared_store, rec):
    shared_store.record(rec)
    assert _same_record(shared_store.get(rec.key), rec)
    assert _same_record(replace(rec), rec)  # the comparison itself is sound
    assert not _same(1, 1.0) and not _same(True, 1) and _same(math.nan, math.nan)


if __name__ == "__main__":  # a writer process of the tests above
    _writer(sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), *sys.argv[5:7])

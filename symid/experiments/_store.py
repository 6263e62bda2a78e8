"""The run store: one SQLite file holding the results of many independent SR runs.

Each run is one row (:class:`RunRecord`) keyed by a unique ``key``; a run
recorded again under the same key replaces the old row (a failed run retried).
Several processes may write the same file at once: the database is in WAL
mode, every write is one ``BEGIN IMMEDIATE`` transaction and a connection
waits up to :data:`BUSY_TIMEOUT_S` for the write lock instead of failing with
"database is locked".  A process killed while writing leaves the whole row or
none of it.  Processes that run the same experiment on one store share its runs
through claims (:mod:`symid.experiments._claims`).  A store that cannot be written
(a read-only file or directory) is reported by :meth:`RunStore.check_writable`
before anything is computed for it.

Dictionaries are stored as JSON text, non-finite floats included (see
:mod:`symid.experiments._record`).

Examples
--------
>>> import os, tempfile
>>> from symid.experiments._store import RunRecord, RunStore
>>> tmp = tempfile.TemporaryDirectory()
>>> rec = RunRecord(key="demo/0", experiment="demo", spec_hash="abc123",
...                 problem="mobile-robot/n=24", method="sngp/nf=3", variable="x",
...                 seed=0, status="done", metrics={"rmse": 0.25, "max_err": float("inf")},
...                 model=None, wall_s=1.5, cpu_s=1.4, versions={"symid": "0.1"},
...                 host="node1", error=None, finished_at=0.0)
>>> store = RunStore(os.path.join(tmp.name, "runs.db"))
>>> store.record(rec)
>>> store.done_keys()
{'demo/0'}
>>> store.get("demo/0") == rec
True
>>> store.frame()[["key", "seed", "rmse", "max_err"]]
      key  seed  rmse  max_err
0  demo/0     0  0.25      inf
>>> store.close()
>>> tmp.cleanup()
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import threading
import time
from pathlib import Path

import pandas as pd

from symid.experiments._export import write_runs
from symid.experiments._record import (
    _COLUMNS,
    _FIXED,
    _FLOATS,
    STATUSES,
    RunRecord,
    _loads,
    _record,
    _row,
)

__all__ = ["BUSY_TIMEOUT_S", "FORMAT", "SCHEMA_VERSION", "RunRecord", "RunStore", "StoreError"]

FORMAT = "symid-runs"
SCHEMA_VERSION = 1
BUSY_TIMEOUT_S = 60.0
_INSERT = (f"INSERT OR REPLACE INTO runs ({', '.join(map(json.dumps, _COLUMNS))}) "
           f"VALUES ({', '.join('?' * len(_COLUMNS))})")
_ORDER = "ORDER BY experiment, problem, method, variable, seed, \"key\""
_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY NOT NULL, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    "key" TEXT PRIMARY KEY NOT NULL, experiment TEXT NOT NULL, spec_hash TEXT NOT NULL,
    problem TEXT NOT NULL, method TEXT NOT NULL, variable TEXT NOT NULL, seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')), metrics TEXT NOT NULL, model TEXT,
    wall_s REAL, cpu_s REAL, versions TEXT NOT NULL, host TEXT NOT NULL, error TEXT,
    finished_at REAL, params TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS runs_experiment_status ON runs (experiment, status);
INSERT OR IGNORE INTO meta VALUES ('format', '{FORMAT}'), ('schema_version', '{SCHEMA_VERSION}');
PRAGMA user_version = {SCHEMA_VERSION};
"""
_HEADER = b"SQLite format 3\x00"


class StoreError(ValueError):
    """A file that is not a usable symid run store (foreign, corrupted, too new, read-only)."""


class _RolledBack(Exception):
    """Raised inside a transaction to roll it back (the write probe)."""


def _readonly(exc: sqlite3.Error) -> bool:
    """Whether SQLite failed because it may not write the file, its journal or directory."""
    name = getattr(exc, "sqlite_errorname", "")
    return name.startswith(("SQLITE_READONLY", "SQLITE_CANTOPEN", "SQLITE_PERM")) or \
        "readonly" in str(exc) or "unable to open" in str(exc)


# ------------------------------------------------------------------ the store
class RunStore:
    """A SQLite file of :class:`RunRecord` rows, safe for several writing processes.

    Parameters
    ----------
    path : str or path-like
        The database file; created (with missing parent directories) when absent.
    create : bool, default=True
        False to require an existing store: a missing file raises FileNotFoundError.

    Raises
    ------
    StoreError
        When the file is not a SQLite database, is one of another application, is
        truncated or corrupted, or has a newer schema than this version of symid reads.
    """

    def __init__(self, path, *, create: bool = True):
        self.path = Path(path)
        self._lock = threading.Lock()
        if not self.path.exists():
            if not create:
                raise FileNotFoundError(f"no such run store: {self.path}")
            self.path.parent.mkdir(parents=True, exist_ok=True)
        elif self.path.is_dir():
            raise StoreError(f"not a symid run store: {self.path} (a directory)")
        else:
            self._check_file()
        self._conn = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None,
                                     check_same_thread=False)
        self._conn.row_factory = sqlite3.Row
        try:
            with self._guard():
                self._setup(create)
        except sqlite3.OperationalError as exc:
            self._conn.close()
            if _readonly(exc):
                raise StoreError(f"cannot open the run store {self.path}: "
                                 f"{self._unwritable(exc)}") from None
            raise
        except BaseException:
            self._conn.close()
            raise

    def _check_file(self) -> None:
        """Reject non-SQLite and truncated files before SQLite touches them."""
        size = self.path.stat().st_size
        if size == 0:
            return  # SQLite treats an empty file as an empty database
        with open(self.path, "rb") as f:
            head = f.read(100)
        if not head.startswith(_HEADER):
            raise StoreError(f"not a symid run store: {self.path} (not a SQLite database)")
        if len(head) < 100:
            raise StoreError(f"corrupted symid run store: {self.path} (truncated header)")
        page = int.from_bytes(head[16:18], "big")
        page = 65536 if page == 1 else page
        pages = int.from_bytes(head[28:32], "big")
        wal = Path(f"{self.path}-wal")
        if wal.exists() and wal.stat().st_size > 0:
            return  # the file is only complete together with its write-ahead log
        if page < 512 or size % page or (head[24:28] == head[92:96] and size < pages * page):
            raise StoreError(f"corrupted symid run store: {self.path} (truncated: {size} bytes, "
                             f"the header promises {pages} pages of {page} bytes)")

    def _setup(self, create: bool) -> None:
        if not self._tables():
            if not create:
                raise StoreError(f"not a symid run store: {self.path} (an empty file)")
            self._wal()
            with self._transaction():
                if not self._tables():  # another process may have won the race
                    for statement in _SCHEMA.strip().split(";\n"):
                        self._conn.execute(statement)
        self._check_schema()
        self._wal()
        result = self._conn.execute("PRAGMA quick_check").fetchone()[0]
        if result != "ok":
            raise StoreError(f"corrupted symid run store: {self.path} ({result})")

    def _tables(self) -> set[str]:
        rows = self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        return {r[0] for r in rows}

    def _check_schema(self) -> None:
        tables = self._tables()
        foreign = f"not a symid run store: {self.path} (a SQLite database of another " \
                  f"application; tables: {', '.join(sorted(tables))})"
        if "meta" not in tables:
            raise StoreError(foreign)
        try:
            meta = dict(self._conn.execute("SELECT name, value FROM meta").fetchall())
        except sqlite3.OperationalError:
            raise StoreError(foreign) from None
        if meta.get("format") != FORMAT:
            raise StoreError(foreign)
        user_version = self._conn.execute("PRAGMA user_version").fetchone()[0]
        text = str(meta.get("schema_version", ""))
        version = int(text) if text.isdigit() else None
        if max(version or 0, user_version) > SCHEMA_VERSION:
            raise StoreError(f"run store {self.path} has schema version "
                             f"{max(version or 0, user_version)}, newer than this symid reads "
                             f"({SCHEMA_VERSION}): upgrade symid")
        if version != SCHEMA_VERSION or user_version != version or "runs" not in tables:
            raise StoreError(f"corrupted symid run store: {self.path} (schema version "
                             f"{meta.get('schema_version')!r}, user_version {user_version}, "
                             f"tables: {', '.join(sorted(tables))})")

    def _wal(self) -> None:
        """Switch to WAL; retried, since the switch can fail at once while another opens."""
        deadline = time.monotonic() + BUSY_TIMEOUT_S
        while True:
            try:
                self._conn.execute("PRAGMA journal_mode = WAL")
                return
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    raise
            time.sleep(0.02)

    @contextlib.contextmanager
    def _guard(self):
        """Report a corrupted file as a StoreError naming it."""
        try:
            yield
        except sqlite3.DatabaseError as exc:
            if getattr(exc, "sqlite_errorname", "") in ("SQLITE_CORRUPT", "SQLITE_NOTADB"):
                raise StoreError(f"corrupted symid run store: {self.path} ({exc})") from exc
            raise

    @contextlib.contextmanager
    def _transaction(self):
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            yield
            self._conn.execute("COMMIT")
        except BaseException:
            if self._conn.in_transaction:
                self._conn.execute("ROLLBACK")
            raise

    def _query(self, sql: str, params=()) -> list[sqlite3.Row]:
        with self._lock, self._guard():
            return self._conn.execute(sql, params).fetchall()

    @staticmethod
    def _where(experiment: str | None = None, status: str | None = None) -> tuple[str, list]:
        if status is not None and status not in STATUSES:
            raise ValueError(f"status must be 'done', 'failed' or None, not {status!r}")
        terms = {c: v for c, v in (("experiment", experiment), ("status", status)) if v is not None}
        sql = " AND ".join(f"{c} = ?" for c in terms)
        return (f" WHERE {sql}" if sql else ""), list(terms.values())

    # -------------------------------------------------------------- writing
    @contextlib.contextmanager
    def writing(self):
        """A ``BEGIN IMMEDIATE`` transaction of this store's connection (yielded).

        Committed when the block ends, rolled back when it raises; other threads of
        this process wait, other processes get "database is locked" only after
        :data:`BUSY_TIMEOUT_S`.
        """
        with self._lock, self._guard(), self._transaction():
            yield self._conn

    def record(self, rec: RunRecord, *, also=()) -> None:
        """Store ``rec`` in one transaction, replacing a row with the same key.

        ``also``: ``(sql, params)`` statements run in the same transaction (a claim
        released with the result it was held for).
        """
        row = _row(rec)
        with self.writing() as conn:
            conn.execute(_INSERT, row)
            for sql, params in also:
                conn.execute(sql, params)

    def check_writable(self) -> None:
        """Raise StoreError naming the file and the cause when the store cannot be written.

        A real write (rolled back) is tried: SQLite opens a file it may not write
        read-only without saying so, and only the first write fails.
        """
        try:
            with self.writing() as conn:
                conn.execute("CREATE TABLE IF NOT EXISTS write_probe (x)")
                conn.execute("INSERT INTO write_probe VALUES (1)")
                raise _RolledBack
        except _RolledBack:
            return
        except sqlite3.OperationalError as exc:
            if not _readonly(exc):
                raise
            raise StoreError(f"cannot write the run store {self.path}: "
                             f"{self._unwritable(exc)}") from None

    def _unwritable(self, exc: Exception) -> str:
        """Why the store cannot be written, in words (the SQLite error as the fallback)."""
        directory = self.path.parent
        if not os.access(self.path, os.W_OK) and self.path.exists():
            return f"the file is read-only ({exc})"
        if not os.access(directory, os.W_OK):
            return (f"its directory {directory} is read-only and SQLite needs to create "
                    f"{self.path.name}-wal and {self.path.name}-shm there ({exc})")
        return f"{exc} (check the permissions of the file, its -wal and -shm files and " \
               f"its directory)"

    # -------------------------------------------------------------- reading
    def _keys(self, experiment, status) -> set[str]:
        where, params = self._where(experiment, status)
        return {r[0] for r in self._query(f'SELECT "key" FROM runs{where}', params)}

    def done_keys(self, experiment: str | None = None) -> set[str]:
        """Keys of the runs that finished (of one experiment, or of all)."""
        return self._keys(experiment, "done")

    def failed_keys(self, experiment: str | None = None) -> set[str]:
        """Keys of the runs that failed (of one experiment, or of all)."""
        return self._keys(experiment, "failed")

    def settled_keys(self, experiment: str, since: float) -> set[str]:
        """Keys of the runs of ``experiment`` done, or failed at or after ``since`` (Unix time).

        What a runner started at ``since`` no longer needs to do: a run failed before
        it started is tried again, one that failed since is left for the next invocation.
        """
        rows = self._query('SELECT "key" FROM runs WHERE experiment = ? AND '
                           "(status = 'done' OR finished_at >= ?)", (experiment, since))
        return {r[0] for r in rows}

    def get(self, key: str) -> RunRecord | None:
        """The run stored under ``key``, or None."""
        rows = self._query('SELECT * FROM runs WHERE "key" = ?', (key,))
        return _record(rows[0]) if rows else None

    def records(self, experiment: str | None = None,
                status: str | None = None) -> list[RunRecord]:
        """Runs ordered by experiment, problem, method, variable, seed (and key)."""
        where, params = self._where(experiment, status)
        return [_record(r) for r in self._query(f"SELECT * FROM runs{where} {_ORDER}", params)]

    def experiments(self) -> list[str]:
        """Names of the experiments with stored runs, sorted."""
        return [r[0] for r in self._query("SELECT DISTINCT experiment FROM runs ORDER BY 1")]

    def frame(self, experiment: str | None = None, *, model: bool = False) -> pd.DataFrame:
        """One row per run: the fixed columns, one per metric, one ``param:NAME`` per param.

        A metric is named as it is, except when that would clash with a fixed column,
        ``model`` or a ``param:`` column (or starts with ``metric:``): then ``metric:NAME``.
        Metric and param columns appear in order of first appearance.  ``model=True``
        adds a last ``model`` column of JSON text that :func:`json.loads` turns back into
        the model dict (non-finite numbers as ``NaN``/``Infinity``).  Rows are ordered as
        :meth:`records`.
        """
        where, params = self._where(experiment)
        cols = ", ".join(f'"{c}"' for c in (*_FIXED, "metrics", "params", "model"))
        rows = self._query(f"SELECT {cols} FROM runs{where} {_ORDER}", params)
        runs = [(dict(zip(_FIXED, r[:len(_FIXED)], strict=True)), _loads(r["metrics"]),
                 _loads(r["params"])) for r in rows]
        param_cols = {f"param:{k}": k for _, _, p in runs for k in p}
        reserved = {*_FIXED, "model", *param_cols}
        metric_cols = {n: (f"metric:{n}" if n in reserved or n.startswith("metric:") else n)
                       for _, m, _ in runs for n in m}
        data = [{**fixed, **{metric_cols[n]: v for n, v in metrics.items()},
                 **{f"param:{k}": v for k, v in par.items()}} for fixed, metrics, par in runs]
        out = pd.DataFrame(data, columns=[*_FIXED, *metric_cols.values(), *param_cols])
        out = out.astype({**dict.fromkeys(_FLOATS, float), "seed": "int64"})
        if model:
            out["model"] = [None if r["model"] is None else json.dumps(_loads(r["model"]))
                            for r in rows]
        return out

    def status_counts(self, by=("experiment", "problem", "method")) -> pd.DataFrame:
        """Columns ``*by, done, failed, total``: runs counted per group, ordered by group."""
        by = [by] if isinstance(by, str) else list(by)
        if not by or not set(by) <= {"experiment", "problem", "method", "variable", "seed"}:
            raise ValueError(f"status_counts groups by experiment, problem, method, variable "
                             f"or seed, not {by!r}")
        group = ", ".join(by)
        rows = self._query(f"SELECT {group}, SUM(status = 'done'), SUM(status = 'failed'), "
                           f"COUNT(*) FROM runs GROUP BY {group} ORDER BY {group}")
        out = pd.DataFrame([tuple(r) for r in rows], columns=[*by, "done", "failed", "total"])
        return out.astype({c: "int64" for c in ("done", "failed", "total")})

    def export(self, path) -> None:
        """Write ``frame(model=True)`` as ``.csv`` or ``.parquet`` (by the extension).

        Columns that mix strings, booleans and numbers, or hold lists and dicts, are
        written as text: JSON for the values that are not strings.
        """
        write_runs(self.frame(model=True), path)

    # -------------------------------------------------------------- lifetime
    def close(self) -> None:
        """Close the connection (the last one to close folds the write-ahead log in)."""
        with self._lock:
            self._conn.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"RunStore({os.fspath(self.path)!r})"

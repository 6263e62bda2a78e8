"""Benchmark: two ``symid reproduce`` processes on one store share the runs.

Run from the repository root::

    python benchmarks/store_workers.py             # sample-selection --smoke --runs 3
    python benchmarks/store_workers.py --study feature-size --runs 10

The same study runs twice through the real command line (``--jobs 1`` each), on
fresh stores: once with one process, once with two processes started together on
one store.  Printed: the wall times (process start and engine compilation
included, as a user sees them), the speed-up, the runs each process computed, the
rows stored, the runs computed more than once, and whether the two stores hold the
same results (every column but timings and host).  The load average is printed
before and after, and the CPU time the processes got: on a shared machine two
processes cannot be faster than the share of the cores they obtain.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import load_average

from symid.experiments import RunStore

ROOT = Path(__file__).resolve().parents[1]
TIMINGS = ("wall_s", "cpu_s", "finished_at", "host", "fit_s", "train_s")


def _command(args, db: Path) -> list[str]:
    cmd = [sys.executable, "-m", "symid", "reproduce", args.study, "--jobs", "1", "-q",
           "--db", str(db)]
    return cmd + (["--smoke"] if args.smoke else []) + (
        ["--runs", str(args.runs)] if args.runs else [])


def timed(args, db: Path, processes: int) -> tuple[float, float, list[int]]:
    """Wall and CPU time of ``processes`` invocations started together, the runs each did."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    RunStore(db).close()   # created before the race to create it
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    procs = [subprocess.Popen(_command(args, db), stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(processes)]
    outs = [p.communicate()[0] for p in procs]
    seconds = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    if any(p.returncode for p in procs):
        raise SystemExit(f"symid reproduce failed:\n{''.join(outs)}")
    done = [int(re.search(r"(\d+) done", out).group(1)) for out in outs]
    return seconds, cpu, done


def rows(db: Path) -> tuple[int, int]:
    """Rows of the runs table, and distinct keys among them."""
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return conn.execute('SELECT COUNT(*), COUNT(DISTINCT "key") FROM runs').fetchone()
    finally:
        conn.close()


def run_share(db: Path) -> float:
    """CPU over wall time of the runs themselves: 1.0 when each process had a core."""
    with RunStore(db, create=False) as store:
        frame = store.frame()
    return float(frame["cpu_s"].sum() / frame["wall_s"].sum())


def _untimed(doc):
    """A JSON document without durations (keys ``seconds`` and ``*_seconds``)."""
    if isinstance(doc, dict):
        return {k: _untimed(v) for k, v in doc.items()
                if k != "seconds" and not k.endswith("_seconds")}
    return [_untimed(v) for v in doc] if isinstance(doc, list) else doc


def _json_untimed(value):
    if not (isinstance(value, str) and value.startswith("{")):
        return value
    return json.dumps(_untimed(json.loads(value)))


def table(db: Path):
    """Every column of the runs but timings and host, JSON text without durations."""
    with RunStore(db, create=False) as store:
        frame = store.frame(model=True)
    keep = [c for c in frame.columns if c not in TIMINGS]
    frame = frame[keep].sort_values("key").reset_index(drop=True)
    for name in frame.select_dtypes(exclude="number").columns:
        frame[name] = [_json_untimed(v) for v in frame[name]]
    return frame


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", default="sample-selection")
    parser.add_argument("--no-smoke", dest="smoke", action="store_false")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--keep", type=Path, default=None,
                        help="Keep the two stores in this directory.")
    args = parser.parse_args(argv)
    print(f"study {args.study}{' --smoke' if args.smoke else ''}"
          f"{f' --runs {args.runs}' if args.runs else ''}; cpus {os.cpu_count()}; "
          f"load before {load_average()}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        one_db, two_db = folder / "one.db", folder / "two.db"
        for db in (one_db, two_db):
            db.unlink(missing_ok=True)
        t1, cpu1, done1 = timed(args, one_db, 1)
        print(f"1 process  : {t1:7.1f} s wall, {cpu1:7.1f} s CPU ({cpu1 / t1:.2f} cores "
              f"obtained, {run_share(one_db):.2f} per process while running); runs computed "
              f"{done1}; load {load_average()}")
        t2, cpu2, done2 = timed(args, two_db, 2)
        print(f"2 processes: {t2:7.1f} s wall, {cpu2:7.1f} s CPU ({cpu2 / t2:.2f} cores "
              f"obtained, {run_share(two_db):.2f} per process while running); runs computed "
              f"{done2}; load {load_average()}")
        n_rows, n_keys = rows(two_db)
        one, two = table(one_db), table(two_db)
        same = one.equals(two)
        differ = [] if same or one.shape != two.shape else [
            c for c in one.columns if c not in two or not one[c].equals(two[c])]
    print(f"speed-up {t1 / t2:.2f}x (CPU share obtained: {(cpu2 / t2) / (cpu1 / t1):.2f}x, "
          f"CPU spent: {cpu2 / cpu1:.2f}x); rows {n_rows} (distinct keys {n_keys}, "
          f"single process {sum(done1)}); runs computed twice {sum(done2) - n_keys}; "
          f"tables equal: {same}{f' (columns that differ: {differ})' if differ else ''}")


if __name__ == "__main__":
    main()

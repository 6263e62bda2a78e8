"""Benchmark of the experiment runner: overhead per run and parallel throughput.

Run from the repository root::

    python benchmarks/experiments.py            # 24 one-second runs per configuration
    python benchmarks/experiments.py --quick    # 8 runs of 0.5 s

Every run of the ``runner-calibration`` experiment burns a fixed amount of CPU
(``BusyRegressor``) on a tiny mobile-robot problem, so everything beyond that is the
runner's own cost: data generation of the tiny problem, metrics, the SQLite write,
scheduling and result transfer.  Printed:

- overhead per run with one in-process worker, as a fraction of the run time;
- throughput with 2 joblib workers and with a 2-worker Dask ``LocalCluster``,
  relative to one worker, measured with warm workers (the one-off start-up of the
  worker processes is printed separately).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from symid.experiments import Method, RunStore, run_experiment
from symid.studies.calibration import runner_calibration

console = Console(width=None if sys.stdout.isatty() else 120)


def calibration(seconds: float, runs: int, tag: str):
    exp = runner_calibration()
    method = Method(name=f"busy/{seconds}s/{tag}", estimator="busy",
                    params={"seconds": seconds})
    return dataclasses.replace(exp, methods=(method,), runs=runs)


def timed(exp, tmp: Path, **kw) -> tuple[float, float]:
    """Wall time of a fresh invocation, and the summed wall time of its runs."""
    with RunStore(tmp / f"{exp.methods[0].name.replace('/', '_')}.db") as store:
        t0 = time.perf_counter()
        summary = run_experiment(exp, store, quiet=True, **kw)
        wall = time.perf_counter() - t0
        inner = float(store.frame(exp.name)["wall_s"].sum())
    assert summary.done == exp.runs, summary
    return wall, inner


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true")
    args = p.parse_args(argv)
    seconds, runs = (0.5, 8) if args.quick else (1.0, 24)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        timed(calibration(0.01, 2, "warm-inline"), tmp)               # imports, numba
        wall1, inner1 = timed(calibration(seconds, runs, "one"), tmp)
        rows.append(("1 worker (in process)", wall1, runs * seconds / wall1))
        t0 = time.perf_counter()
        timed(calibration(0.01, 4, "warm-joblib"), tmp, jobs=2)          # start the pool
        start_joblib = time.perf_counter() - t0
        wall2, _ = timed(calibration(seconds, runs, "two"), tmp, jobs=2)
        rows.append(("2 joblib workers", wall2, runs * seconds / wall2))
        dask = _dask(seconds, runs, tmp)
        if dask is not None:
            rows.append(("2 Dask workers (LocalCluster)", dask[0], runs * seconds / dask[0]))
    overhead = (wall1 - runs * seconds) / runs
    table = Table(title=f"Runner: {runs} runs of {seconds:g} s CPU each")
    for col in ("configuration", "wall s", "runs' CPU / wall", "speed-up vs 1 worker"):
        table.add_column(col)
    for name, wall, eff in rows:
        table.add_row(name, f"{wall:.2f}", f"{eff:.3f}", f"{wall1 / wall:.2f}x")
    console.print(table)
    console.print(f"overhead per run, 1 worker: {overhead * 1e3:.1f} ms = "
                  f"{100 * overhead / seconds:.2f} % of a {seconds:g}-s run (runs' own wall "
                  f"time summed: {inner1:.2f} s; store, data and metrics included)")
    console.print(f"one-off start of 2 joblib workers (imports, numba cache load): "
                  f"{start_joblib:.1f} s" + (f"; Dask LocalCluster start: {dask[1]:.1f} s"
                                            if dask is not None else ""))
    return 0


def _dask(seconds, runs, tmp):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        console.print("dask.distributed not installed: Dask row skipped")
        return None
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    try:
        timed(calibration(0.01, 4, "warm-dask"), tmp, scheduler=cluster.scheduler_address)
        start = time.perf_counter() - t0
        wall, _ = timed(calibration(seconds, runs, "dask"), tmp,
                        scheduler=cluster.scheduler_address)
    finally:
        client.close()
        cluster.close()
    return wall, start


if __name__ == "__main__":
    sys.exit(main())

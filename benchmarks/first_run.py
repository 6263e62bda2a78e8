"""First run of ``symid demo --quick``: the time numba spends compiling symid's kernels.

Run from the repository root::

    python benchmarks/first_run.py               # 2 cold/warm pairs, ~1-3 min on 2 cores
    python benchmarks/first_run.py --repeat 1 --top 20
    python benchmarks/first_run.py --out first_run.json

Each repetition runs the demo twice in fresh subprocesses, side by side:

cold
    ``NUMBA_CACHE_DIR`` points to an empty directory, so every kernel the demo
    uses is compiled, as on the first run after an install.
warm
    the same directory, now filled by the cold run, so every kernel is loaded.

The script prints the wall time of each run (interpreter start to exit) and its
CPU time, the cold-minus-warm difference (what a user waits for once), the compile
seconds by kernel and the load average.  The compile seconds come from numba's event API
(``numba.core.event``, event ``numba:compile``) inside the subprocess: a
*top-level* compile is one that no other compile is running around (its time
includes the callees and overloads compiled for it, so these add up to the total
compile time); *self* time is a compile's time less that of the compiles nested in
it, summed by function over every call site (it shows which callee or numba
overload costs the most).  numba fires the event only for a real compilation, not
for a function loaded from the cache.

The machine's other jobs change every figure: compare cold and warm of the same
pair (they run back to back) and read the load average printed with them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from numba.core import event

stack, top, self_time, counts = [], {}, {}, {}


def _name(data):
    disp = data["dispatcher"]
    func = getattr(disp, "py_func", None)
    if func is None:
        return type(disp).__name__
    return f"{func.__module__}.{func.__qualname__}"


class Recorder(event.Listener):
    def on_start(self, ev):
        stack.append([_name(ev.data), time.perf_counter(), 0.0])

    def on_end(self, ev):
        name, start, nested = stack.pop()
        seconds = time.perf_counter() - start
        self_time[name] = self_time.get(name, 0.0) + seconds - nested
        counts[name] = counts.get(name, 0) + 1
        if stack:
            stack[-1][2] += seconds
        else:
            top[name] = top.get(name, 0.0) + seconds


event.register("numba:compile", Recorder())
from symid.cli import main

code = main(["demo", "--quick", "--quiet", "--out", sys.argv[2]])
report = {"code": code, "seconds": time.perf_counter() - t0, "cpu": time.process_time(),
          "top": top, "self": self_time, "counts": counts}
with open(sys.argv[1], "w") as f:
    json.dump(report, f)
"""


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages, or ``n/a``."""
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"


def run_demo(cache: Path, work: Path) -> dict:
    """One ``symid demo --quick`` in a subprocess with ``NUMBA_CACHE_DIR=cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    report = work / "report.json"
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, str(report), str(work / "plots")],
                          cwd=work, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, check=False)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"the demo failed (exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    result = json.loads(report.read_text())
    result["wall"] = wall
    result["load"] = load_average()
    return result


def _table(title: str, rows: list[tuple[str, list[float]]], top: int) -> None:
    print(f"\n{title}")
    rows = sorted(rows, key=lambda r: -max(r[1]))[:top]
    width = max((len(name) for name, _ in rows), default=10)
    for name, values in rows:
        cells = "  ".join(f"{v:6.2f}" for v in values)
        print(f"  {name:<{width}}  {cells}")


def _by_kernel(runs: list[dict], key: str) -> list[tuple[str, list[float]]]:
    names = sorted({name for r in runs for name in r[key]})
    return [(name, [r[key].get(name, 0.0) for r in runs]) for name in names]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2, help="cold/warm pairs (default 2)")
    parser.add_argument("--top", type=int, default=12, help="kernels listed (default 12)")
    parser.add_argument("--out", type=Path, help="write every run's figures as JSON")
    args = parser.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load before: "
          f"{load_average()}")
    cold, warm = [], []
    with tempfile.TemporaryDirectory(prefix="symid-first-run-") as tmp:
        for rep in range(args.repeat):
            cache, work = Path(tmp) / f"cache{rep}", Path(tmp) / f"work{rep}"
            cache.mkdir()
            work.mkdir()
            cold.append(run_demo(cache, work))
            warm.append(run_demo(cache, work))
            c, w = cold[-1], warm[-1]
            print(f"pair {rep + 1}: cold {c['wall']:6.1f} s (cpu {c['cpu']:5.1f} s, load "
                  f"{c['load']}), warm {w['wall']:6.1f} s (cpu {w['cpu']:5.1f} s, load "
                  f"{w['load']}), difference {c['wall'] - w['wall']:6.1f} s; compile "
                  f"{sum(c['top'].values()):6.1f} s cold, {sum(w['top'].values()):4.1f} s warm")
    diffs = sorted(c["wall"] - w["wall"] for c, w in zip(cold, warm, strict=True))
    print(f"\ncold - warm: median {diffs[len(diffs) // 2]:.1f} s over {len(diffs)} pair(s); "
          f"cold {min(r['wall'] for r in cold):.1f} s, warm {min(r['wall'] for r in warm):.1f}"
          " s at best")
    header = "  ".join(f"cold{i + 1:<2d}" for i in range(len(cold)))
    _table(f"Top-level compile seconds by kernel (cold runs)        {header}",
           _by_kernel(cold, "top"), args.top)
    _table(f"Self compile seconds by function (cold runs)           {header}",
           _by_kernel(cold, "self"), args.top)
    counts = cold[0]["counts"]
    print(f"\n{sum(counts.values())} compilations of {len(counts)} functions in the first "
          f"cold run; load after: {load_average()}")
    if args.out:
        args.out.write_text(json.dumps({"cold": cold, "warm": warm}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of model-based control with learned models: mobile robot and hopper.

Run from the repository root::

    python benchmarks/control_robots.py                 # 10 seeds per study
    python benchmarks/control_robots.py --quick         # 2 seeds
    python benchmarks/control_robots.py --only hopper --json hopper.json

Sections (each seed a fresh data set and a fresh SNGP seed; every policy runs on the
true simulator; ratio = reference return / learned return, both discounted and
negative, so 1 is parity and less is worse):

- ``mobile-robot``: 24 uniform transitions -> StateSpaceModel(SNGP) -> value iteration
  on a 21 x 21 x 24 grid, 9 actions -> goal pose (0, 0, 0) from four starts; the
  reference is value iteration on the true model.
- ``hopper``: 10 s of random-input data -> NARXModel(ny=2, nu=2, SNGP) -> value
  iteration on the NARX state (h, dh, u_1), 53 x 29 x 5 grid, 5 actions -> keep
  hopping above 0.35 m for 5 s after a 10-cm drop; the reference is a NARX model
  fitted to 60 s of data by a larger SNGP run (no true model exists on the NARX
  state).

Seeds run one after the other (the times are those of one process).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from rich.console import Console
from rich.table import Table

from symid.studies.control import hopper_study, mobile_robot_study, summarize_study

console = Console(width=None if sys.stdout.isatty() else 140)

COLUMNS = [("seed", "seed", "{}"), ("success", "success", "{}"),
           ("starts", "n_starts_reached", "{}"), ("R learned", "return_learned", "{:.4g}"),
           ("R reference", "return_reference", "{:.4g}"), ("ratio", "ratio", "{:.3f}"),
           ("VI s", "vi_seconds", "{:.2f}"), ("sweeps", "sweeps", "{}"),
           ("clipped", "n_clipped", "{}"), ("fit s", "fit_seconds", "{:.2f}")]


def per_seed_table(title: str, records, extra=()) -> None:
    t = Table(title=title)
    for name, _, _ in (*COLUMNS, *extra):
        t.add_column(name, justify="right")
    for r in records:
        t.add_row(*[fmt.format(r[key]) for _, key, fmt in COLUMNS],
                  *[fn(r) for _, fn, _ in extra])
    console.print(t)


def print_summary(label: str, s: dict, seconds: float) -> None:
    ref = "success" if s["success_reference"] else "failure"
    console.print(
        f"[bold]{label} summary[/bold] ({seconds:.0f} s): success {s['n_success']}/"
        f"{s['n_seeds']} (reference policy: {ref}), median ratio {s['median_ratio']:.3f}, "
        f"median return {s['median_return_learned']:.4g} vs reference "
        f"{s['return_reference']:.4g}, median VI {s['median_vi_seconds']:.2f} s / "
        f"{s['median_sweeps']:.0f} sweeps, median clipped transitions "
        f"{s['median_n_clipped']:.0f}")


def section_mobile_robot(seeds) -> dict:
    t0 = time.perf_counter()
    records = mobile_robot_study(seeds)
    seconds = time.perf_counter() - t0
    per_seed_table("Mobile robot: goal pose from 24 uniform samples (SNGP state-space model)",
                   records)
    summary = summarize_study(records)
    print_summary("Mobile robot", summary, seconds)
    console.print("Learned equations, seed " + str(records[0]["seed"]) + ": "
                  + "; ".join(records[0]["equations"].values()))
    return {"records": records, "summary": summary}


def section_hopper(seeds) -> dict:
    t0 = time.perf_counter()
    records = hopper_study(seeds)
    seconds = time.perf_counter() - t0
    extra = [("apexes > 0.35 m", lambda r: str(sum(a > 0.35 for a in r["apexes"])), ""),
             ("median apex m", lambda r: f"{sorted(r['apexes'])[len(r['apexes']) // 2]:.3f}"
              if r["apexes"] else "-", "")]
    per_seed_table("Hopper: keep hopping, NARX(2, 2) model from 10 s of random input (SNGP)",
                   records, extra)
    summary = summarize_study(records)
    print_summary("Hopper", summary, seconds)
    passive = records[0]["return_passive"]
    console.print(f"Passive robot (u = 0): return {passive:.4g}, ratio to the reference "
                  f"{summary['return_reference'] / passive:.3f} (the level of no control).")
    return {"records": records, "summary": summary}


SECTIONS = {"mobile-robot": section_mobile_robot, "hopper": section_hopper}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--quick", action="store_true", help="2 seeds")
    p.add_argument("--only", default=None, help=f"comma-separated of {sorted(SECTIONS)}")
    p.add_argument("--json", default=None, help="write the records and summaries here")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    seeds = list(range(2 if args.quick else args.seeds))
    chosen = args.only.split(",") if args.only else list(SECTIONS)
    unknown = [c for c in chosen if c not in SECTIONS]
    if unknown:
        console.print(f"unknown section(s) {unknown}; known: {sorted(SECTIONS)}")
        return 2
    out = {name: SECTIONS[name](seeds) for name in chosen}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

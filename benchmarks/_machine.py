"""Helpers shared by the engine benchmarks: robust medians, number formatting, CPU pinning
and the load average (what the machine was doing while they timed)."""

from __future__ import annotations

import os

import numpy as np


def median(values) -> float:
    """Median of the finite values (None and non-finite ones dropped); NaN when none."""
    values = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(values)) if values else float("nan")


def fmt(value, spec: str = ".3g") -> str:
    """``value`` formatted with ``spec``; ``-`` for None or a non-finite number."""
    return "-" if value is None or not np.isfinite(value) else format(value, spec)


def pin_to_one_cpu() -> str:
    """Pin the process to one CPU (the last allowed one); returns a description."""
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    allowed = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {allowed[-1]})
    return f"pinned to CPU {allowed[-1]} of {len(allowed)} allowed"


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages, or ``n/a``."""
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"

"""What a physics grey box built from the README's hint reaches on the cascaded tanks.

Run from the repository root::

    python benchmarks/tanks_grey_box.py            # 12 starts per model (~10 s)
    python benchmarks/tanks_grey_box.py --starts 4 --data DIR

The reference for ``benchmarks/real_data.py``'s cascaded-tanks target.  Two-tank
Torricelli models with the unmeasured upper tank ``x1`` as a latent state, Euler steps
of ``Ts = 4 s`` (the input is held over a sample), the lower tank ``x2`` read through
the sensor's 10 V ceiling::

    x1' = -k1 sqrt(x1) + k4 u
    x2' =  k2 sqrt(x1) - k3 sqrt(x2)            y = min(x2, 10)

and the same with an overflow of the upper tank (above a level ``h``, a share ``w`` of
the excess spills into the lower tank and ``x1`` stays at ``h``).  The parameters and
both initial levels (the same for both records, as the benchmark note says) are
fitted by ``scipy.optimize.least_squares`` on the free-run error of the estimation
record ``uEst/yEst`` from ``--starts`` random starts, the best start by estimation
error; the test record ``uVal/yVal`` is simulated once with the fitted model.
No choice looks at the test record.

The published physics grey boxes (0.18-0.19 V) model more than this: the overflow of
both tanks and the sensors; the figures here show how far the README's ``sqrt`` terms
alone go.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import load_average  # noqa: E402
from _sysid_records import data_dir, load_tanks  # noqa: E402

TS = 4.0
CEILING = 10.0
# k1, k2, k3, k4, x1(0), x2(0) [, overflow level h, spilled share w]
SCALES = np.array([0.05, 0.05, 0.05, 0.05, 5.0, 5.0, 10.0, 1.0])


def simulate(theta, u, overflow: bool) -> np.ndarray:
    """Measured-output free run ``y_k`` of the grey box with parameters ``theta``."""
    k1, k2, k3, k4, x1, x2 = theta[:6]
    out = np.empty(len(u))
    for k in range(len(u)):
        out[k] = min(x2, CEILING)
        s1, s2 = np.sqrt(max(x1, 0.0)), np.sqrt(max(x2, 0.0))
        x1n = x1 + TS * (-k1 * s1 + k4 * u[k])
        x2n = x2 + TS * (k2 * s1 - k3 * s2)
        if overflow and x1n > theta[6]:
            x2n += theta[7] * (x1n - theta[6])
            x1n = theta[6]
        x1, x2 = x1n, x2n
    return out


def fit(u, y, overflow: bool, starts: int):
    """Best of ``starts`` least-squares fits of the free-run error (estimation data)."""
    n = 8 if overflow else 6
    best = None
    for seed in range(starts):
        rng = np.random.default_rng(seed)
        theta0 = SCALES[:n] * np.exp(rng.normal(0.0, 0.7, n))
        theta0[4], theta0[5] = rng.uniform(2.0, 10.0), y[0]
        result = least_squares(lambda th: simulate(th, u, overflow) - y, theta0, max_nfev=2000)
        if best is None or result.cost < best.cost:
            best = result
    return best.x


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", default=None)
    p.add_argument("--starts", type=int, default=12)
    args = p.parse_args(argv)
    try:
        t = load_tanks(data_dir(args.data))
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{'model':<34}{'params':>7}{'est RMSE':>10}{'test RMSE':>11}{'fit s':>8}")
    for overflow in (False, True):
        t0 = time.perf_counter()
        theta = fit(t["uEst"], t["yEst"], overflow, args.starts)
        name = "Torricelli + upper-tank overflow" if overflow else "Torricelli, latent upper tank"
        est = rmse(simulate(theta, t["uEst"], overflow), t["yEst"])
        test = rmse(simulate(theta, t["uVal"], overflow), t["yVal"])
        print(f"{name:<34}{len(theta):>7}{est:>10.3f}{test:>11.3f}"
              f"{time.perf_counter() - t0:>8.1f}")
    print("free-run RMSE in V over all 1024 samples; published: linear ARX 0.685, best "
          f"black box 0.31-0.37, physics grey boxes 0.18-0.19; load average {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

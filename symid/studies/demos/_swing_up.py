"""The final part of ``symid demo``: swing the lab pendulum up with a model learned from 5 s.

5 s of random input (100 samples) -> SNGP state-space model -> value iteration on
the model -> the greedy policy executed on the *true* simulator, beside the policy
that value iteration computes on the true simulator itself; plots of both swing-ups
(angle, velocity and input against time) are written to the output directory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symid.control import pendulum_swing_up
from symid.data import wrap_angle
from symid.dynamics import StateSpaceModel
from symid.sr import SNGPRegressor
from symid.studies.control import PENDULUM_FUNCTIONS, execute, plan
from symid.systems import make

SETTINGS = {"validation_fraction": 0.0, "tune_constants": False, "n_epochs": 30,
            "patience": None}
"""The swing-up model's settings that differ from SNGP's defaults: the paper's rule."""


def describe_settings() -> str:
    """The swing-up model's SNGP settings, as the demo prints them."""
    return (f"SNGP, functions {' '.join(PENDULUM_FUNCTIONS)}; the paper's rule: every evolved "
            f"feature (validation_fraction={SETTINGS['validation_fraction']:g}), no constant "
            f"tuned inside them (tune_constants={SETTINGS['tune_constants']}), "
            f"{SETTINGS['n_epochs']} epochs (patience={SETTINGS['patience']})")


@dataclass(frozen=True)
class SwingUpDemoResult:
    """What :func:`run_swing_up_demo` did (returns are discounted, negative)."""

    equations: dict
    fit_seconds: float
    vi_seconds: float
    sweeps: int
    grid: str
    success: bool
    learned_return: float
    true_return: float
    true_success: bool
    swing_up_time: float | None
    plots: tuple = field(default_factory=tuple)
    settings: str = ""

    @property
    def ratio(self) -> float:
        """True-model return / learned-model return (1 at parity, smaller is worse)."""
        return self.true_return / self.learned_return if self.learned_return < 0 else 1.0


def _first_upright(X, Ts: float, tolerance: float = 0.1) -> float | None:
    near = np.abs(np.pi - np.abs(wrap_angle(X[:, 0]))) <= tolerance
    hits = np.flatnonzero(near)
    return float(hits[0] * Ts) if hits.size else None


def run_swing_up_demo(seed: int = 0, quick: bool = False, out_dir="symid-demo",
                      plots: bool = True, n_jobs=None) -> SwingUpDemoResult:
    """Learn, plan and swing up; ``quick`` uses a 51 x 51 grid and 11 actions."""
    pendulum = make("pendulum")
    task = (pendulum_swing_up(n_points=(51, 51), n_actions=11) if quick
            else pendulum_swing_up())
    data = pendulum.collect("random-5s", seed=seed)
    start = time.perf_counter()
    # the paper's experiment, with its rule: every feature the search evolved, no constant
    # tuned inside them (with the front's choice on 75 of the 100 rows, or with the tuning,
    # the learned model fails to swing up: symid's real-data issue)
    model = StateSpaceModel(SNGPRegressor(functions=PENDULUM_FUNCTIONS, random_state=seed,
                                          n_jobs=n_jobs, **SETTINGS),
                            refine=None).fit(data)
    fit_s = time.perf_counter() - start
    result, policy = plan(model.predict_step, task)
    learned = execute(pendulum, policy, task)
    _, true_policy = plan(pendulum.step, task)
    reference = execute(pendulum, true_policy, task)
    assert task.success is not None   # the swing-up has its success test
    paths: tuple[str, ...] = ()
    if plots:
        paths = _plot(learned, reference, pendulum.Ts, Path(out_dir))
    shape = "x".join(str(k) for k in task.grid.shape)
    return SwingUpDemoResult(
        equations=model.equations(4), fit_seconds=fit_s, vi_seconds=result.timings["total"],
        sweeps=result.n_sweeps, grid=f"{shape} grid, {len(task.actions)} actions",
        success=bool(task.success(learned.X)), learned_return=learned.discounted,
        true_return=reference.discounted, true_success=bool(task.success(reference.X)),
        swing_up_time=_first_upright(learned.X, pendulum.Ts), plots=paths,
        settings=describe_settings())


def _plot(learned, reference, Ts: float, out_dir: Path) -> tuple[str, ...]:
    """Angle, velocity and input vs time of both swing-ups; the PNG's path."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return ()
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ro, label, style in ((learned, "policy on the learned model", "-"),
                             (reference, "policy on the true model", "--")):
        t = np.arange(len(ro.X)) * Ts
        axes[0].plot(t, np.abs(wrap_angle(ro.X[:, 0])), style, label=label)
        axes[1].plot(t, ro.X[:, 1], style, label=label)
        axes[2].step(t[:-1], ro.U[:, 0], style, where="post", label=label)
    axes[0].axhline(np.pi, color="grey", lw=0.8)
    axes[0].set_ylabel("|alpha| (rad)")
    axes[1].set_ylabel("omega (rad/s)")
    axes[2].set_ylabel("u (V)")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(loc="lower right")
    axes[0].set_title("Pendulum swing-up on the true simulator")
    fig.tight_layout()
    path = out_dir / "swing-up.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return (str(path),)

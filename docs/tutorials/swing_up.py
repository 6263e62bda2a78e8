# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Swing up a pendulum on a learned model
#
# The lab pendulum's motor is too weak to lift it in one go: it has to swing back and forth
# to gather energy. This tutorial learns the pendulum from **5 s of random input** (100
# samples), computes a swing-up policy on the learned model by value iteration, and runs
# that policy on the *true* pendulum — beside the policy computed on the true model.
#
# With `SYMID_DOCS_QUICK=1` value iteration uses a 51 x 51 grid and 11 actions instead of
# 101 x 101 and 41.

# %%
import os
import time

import matplotlib.pyplot as plt
import numpy as np

from symid import SNGPRegressor, StateSpaceModel
from symid.control import GreedyPolicy, pendulum_swing_up, rollout, value_iteration
from symid.data import wrap_angle
from symid.systems import make

QUICK = os.environ.get("SYMID_DOCS_QUICK") == "1"
task = pendulum_swing_up(n_points=(51, 51), n_actions=11) if QUICK else pendulum_swing_up()
print(task.grid, f"{len(task.actions)} actions, gamma {task.gamma}")

# %% [markdown]
# ## Learn from 5 s of data
#
# The settings of `symid demo`: the function set `+ - * sin cos`, and the papers' rule for
# the model (every evolved feature, `validation_fraction=0`; no constant tuned inside the
# features; 30 epochs, `patience=None`; no refinement on simulation).

# %%
pendulum = make("pendulum")
data = pendulum.collect("random-5s", seed=0)
print(data)

sr = SNGPRegressor(functions="+,-,*,sin,cos", validation_fraction=0, tune_constants=False,
                   n_epochs=30, patience=None, random_state=0)
start = time.perf_counter()
model = StateSpaceModel(sr, refine=None).fit(data)
print(f"fitted in {time.perf_counter() - start:.1f} s")
for equation in model.equations(3).values():
    print(equation)

# %% [markdown]
# ## Plan on the model
#
# Value iteration evaluates the model for every grid point and action in one batch call,
# then sweeps in compiled code until the values converge. The greedy policy picks, in any
# state, the action with the best one-step look-ahead on the model.


# %%
def plan(transition):
    """Value iteration on ``transition`` and its greedy policy."""
    result = value_iteration(transition, task.reward, task.grid, task.actions, task.gamma)
    return result, GreedyPolicy(result, transition, task.reward)


vi, policy = plan(model.predict_step)
print(f"{vi.n_sweeps} sweeps in {vi.timings['total']:.1f} s; "
      f"{vi.n_clipped} next states clipped to the grid")

# %% [markdown]
# ## Run it on the true pendulum
#
# The reference is the same planner on the true simulator's transitions.

# %%
learned = rollout(pendulum.step, policy, task.start, task.horizon, task.reward, task.gamma)
_, true_policy = plan(pendulum.step)
reference = rollout(pendulum.step, true_policy, task.start, task.horizon, task.reward,
                    task.gamma)
print("learned model: success", task.success(learned.X), f"return {learned.discounted:.2f}")
print("true model:    success", task.success(reference.X), f"return {reference.discounted:.2f}")

# %%
t = np.arange(task.horizon + 1) * pendulum.Ts
fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
for run, label, style in [(learned, "policy on the learned model", "-"),
                          (reference, "policy on the true model", "--")]:
    axes[0].plot(t, np.abs(wrap_angle(run.X[:, 0])), style, label=label)
    axes[1].plot(t, run.X[:, 1], style)
    axes[2].step(t[:-1], run.U[:, 0], style, where="post")
axes[0].axhline(np.pi, color="gray", lw=0.8, ls=":")
axes[0].set_ylabel("|alpha| (rad)")
axes[1].set_ylabel("omega (rad/s)")
axes[2].set_ylabel("u (V)")
axes[2].set_xlabel("time (s)")
axes[0].legend(loc="lower right")
fig.tight_layout()
plt.show()

# %% [markdown]
# Upright is `|alpha| = pi` (the dotted line). The policy computed on the model learned from
# 5 s of data swings the true pendulum up much as the policy computed on the true model
# does; `symid.prior.pendulum_prior()` with `BOSNGPRegressor` makes this work for more
# seeds (see the control guide).

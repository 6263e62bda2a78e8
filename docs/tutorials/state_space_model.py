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
# # A state-space model of a mobile robot
#
# The TurtleBot protocol of the papers logs a unicycle robot at `Ts = 0.2` s, with an input
# lag and sensor noise, in five sequences. This tutorial learns the three next-state models
# from one sequence, chooses them on a second, and simulates the model against a held-out
# sequence it has never seen.
#
# With `SYMID_DOCS_QUICK=1` the search budget is small.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from symid import SNGPRegressor, StateSpaceModel
from symid.systems import make

QUICK = os.environ.get("SYMID_DOCS_QUICK") == "1"
budget = dict(n_epochs=10, epoch_length=500) if QUICK else {}

# %% [markdown]
# ## Data
#
# `collect` runs the simulator under a protocol and returns a `Dataset`; `split` keeps whole
# sequences together, as the papers do: one to train on, one to validate, three to test.

# %%
robot = make("mobile-robot")
data = robot.collect("turtlebot", seed=0)
train, val, test = data.split((1, 1, 3), seed=0)
print(data)
print(train)

# %% [markdown]
# ## Fit
#
# One `SNGPRegressor` per state (cloned from the one given), each with at most three
# features. `validation=val` makes each state's model the smallest candidate of its front
# whose free-run error on `val` is within 5 % of the best.

# %%
sr = SNGPRegressor(n_features=3, random_state=0, **budget)
model = StateSpaceModel(sr).fit(train, validation=val)
for equation in model.equations(4).values():
    print(equation)

# %% [markdown]
# ## Errors
#
# The one-step error, the papers' RMSE_sim (each variable simulated with only its own
# prediction fed back), and the full free run (every state fed back), on the test
# sequences:

# %%
errors = pd.DataFrame({"one step": model.rmse_step(test), "RMSE_sim": model.rmse_sim(test),
                       "free run": model.rmse_sim_full(test)})
errors  # noqa: B018 -- a notebook cell shows its last expression

# %% [markdown]
# ## Simulate a held-out sequence
#
# `simulate(x0, U)` runs the model from the first measured state under the logged inputs.

# %%
states, inputs = list(test.states), list(test.inputs)
X_true = test.arrays(states)[0]
U = test.arrays(inputs)[0]
X_sim = model.simulate(X_true[0], U[:-1])
t = np.arange(len(X_true)) * test.Ts

fig, (ax_xy, ax_phi) = plt.subplots(1, 2, figsize=(9, 3.8))
ax_xy.plot(X_true[:, 0], X_true[:, 1], label="measured")
ax_xy.plot(X_sim[:, 0], X_sim[:, 1], "--", label="learned model")
ax_xy.plot(X_true[0, 0], X_true[0, 1], "ko", label="start")
ax_xy.set_xlabel("x (m)")
ax_xy.set_ylabel("y (m)")
ax_xy.set_aspect("equal", adjustable="datalim")
ax_xy.legend()
ax_phi.plot(t, X_true[:, 2], label="measured")
ax_phi.plot(t, X_sim[:, 2], "--", label="learned model")
ax_phi.set_xlabel("time (s)")
ax_phi.set_ylabel("phi (rad)")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The model as code
#
# The one-step map, integrator and angle wrapping included, as a C function
# `void robot_step(const double *x, const double *u, double *x_next)`; `save` writes it
# as JSON for `symid.load`.

# %%
source = model.to_source("c", name="robot")
print(source[source.index("void robot_step"):])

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
# # Fit an equation and read its front
#
# The mobile robot's position update is `x_next = x + Ts*vf*cos(phi)` with `Ts = 0.05` s.
# This tutorial learns it from 60 noisy samples with `SNGPRegressor`, reads the
# accuracy–complexity front the fit ends with, and exports the chosen model.
#
# The script runs as it is (`python fit_an_equation.py`) or as a notebook; with
# `SYMID_DOCS_QUICK=1` it uses a small search budget.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from symid import SNGPRegressor

QUICK = os.environ.get("SYMID_DOCS_QUICK") == "1"
budget = dict(n_epochs=10) if QUICK else {}        # SNGP default: 30 epochs of 1000

# %% [markdown]
# ## Data
#
# Sixty random states and inputs, and the next `x` with a little measurement noise
# (a standard deviation of 2 mm against a spread of a metre).

# %%
rng = np.random.default_rng(0)
X = pd.DataFrame({"x": rng.uniform(-1, 1, 60), "phi": rng.uniform(-np.pi, np.pi, 60),
                  "vf": rng.uniform(-0.5, 0.5, 60)})
y = X.x + 0.05 * X.vf * np.cos(X.phi) + rng.normal(0, 0.002, 60)

# %% [markdown]
# ## Fit
#
# `n_features=5` allows up to five features; the model is then chosen from the front on a
# held-out quarter of the rows.

# %%
est = SNGPRegressor(n_features=5, random_state=0, **budget).fit(X, y)
print(est.equation_)

# %% [markdown]
# ## The front
#
# Each row is a model that no other beats in both size (`complexity`, the nodes of its
# features) and error on the held-out rows (`val_rmse`). `selected` marks `est.model_`: the
# smallest model whose held-out error is within the noise of the best one's.

# %%
pd.set_option("display.width", 120)
pd.set_option("display.max_colwidth", 60)
est.front_[["n_terms", "complexity", "train_rmse", "val_rmse", "equation", "selected"]]

# %%
front = est.front_
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.semilogy(front.complexity, front.val_rmse, "o-", label="held-out RMSE")
ax.semilogy(front.complexity, front.train_rmse, "s--", alpha=0.6, label="training RMSE")
chosen = front[front.selected]
ax.semilogy(chosen.complexity, chosen.val_rmse, "o", ms=14, mfc="none", mec="C3",
            label="selected")
ax.axhline(0.002, color="gray", lw=0.8, ls=":", label="noise level")
ax.set_xlabel("complexity (nodes)")
ax.set_ylabel("RMSE")
ax.legend()
fig.tight_layout()
plt.show()

# %% [markdown]
# Beyond the selected model the error falls only to the noise level: more features would
# fit the noise. `select(i)` switches to any other row, for instance the second one, a
# smaller model that misses part of the motion (its training RMSE is larger):

# %%
est.select(1)
print(est.equation_, est.rmse_)
est.select(int(np.flatnonzero(front.selected)[0]))
print(est.equation_, est.rmse_)

# %% [markdown]
# ## Use the model
#
# The fitted estimator predicts like any scikit-learn regressor, and gives the same model as
# SymPy, NumPy and C:

# %%
print(est.sympy())
f = est.to_numpy()
print("NumPy export equals predict:", np.allclose(f(X), est.predict(X)))
print(est.to_source("c"))

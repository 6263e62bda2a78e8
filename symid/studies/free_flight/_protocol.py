"""The free-flying-objects study of Kim & Billard 2012, on symid's simulated objects.

Building blocks of ``symid reproduce free-flight``.  One run is one (object, method,
fold): 20 throws of 1.5 s at 120 Hz are recorded from noisy markers and put through the
paper's pipeline (:func:`symid.systems.second_order_data`); the throws are split into
10 folds (2 throws each, a fixed permutation); the method learns ``xi_ddot = f(zeta)``
on the other 18 throws and is measured on the fold's two:

* Tables 7-8: RMSE of the translational (m/s^2) and rotational (deg/s^2) accelerations
  against the pipeline's targets (and, ours, against the simulator's true values);
* Fig. 5: the error of the position (cm) and orientation (deg) predicted by integrating
  the model from the pipeline's state 0.1 .. 1.0 s before the end of the throw;
* Table 9: how far ahead (s, in 0.01-s steps) the prediction stays within 1 cm and 1 deg;
* Tables 10-11: the EKF's RMS tracking error over the last 50 frames, measurements (the
  pose fitted to the markers) taken at 120, 60 and 30 Hz;
* Table 12: the time to predict a 1-s trajectory at 120 Hz; and the EKF's step time.

Errors are taken against the simulator's true grasp-point states (the paper, having no
ground truth, used its 25-Hz filtered measurements).  Methods: SVR with RBF and
polynomial kernels, GMR, ESN, LWPR, and the paper's "GP" column filled by symid's SR
(one SNGP model per output, the Table-6 population size and tree depth, and ballistic
prior features: quadratic drag ``|v| v_i`` on each translational acceleration, the
intercept carrying gravity); ``sr-mggp`` (ours, not in the experiment's methods) is the
same with symid's multi-gene GP in place of SNGP.  Parameters are the paper's Table-6
optima (the ball,
which the paper does not list, takes the full bottle's); the grid search of Table 6
is the ``free-flight-grid`` experiment.  Inputs of the non-SR methods are standardised and their
outputs normalised to ``[-0.5, 0.5]`` (Sec. 4.1.2); the Jacobian is mapped back.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symid.systems import FreeFlyingObject, second_order_data

OBJECTS = ("ball", "bottle", "half-bottle", "hammer", "racket")
HORIZONS = tuple(round(0.1 * k, 1) for k in range(1, 11))
RATES = (120, 60, 30)
PRECISION = (1.0, 1.0)
"""Desired precision of Table 9: 1 cm in position, 1 deg in orientation."""
N_FOLDS = 10
ESN_HISTORY = 6
"""Frames (0.05 s at 120 Hz) the ESN's reservoir is warmed up on before it predicts."""

TABLE6: dict[str, dict[str, dict[str, Any]]] = {
    "svr-rbf": {"bottle": {"gamma": 0.16, "C": 3.0}, "half-bottle": {"gamma": 0.12, "C": 3.0},
                "hammer": {"gamma": 0.20, "C": 3.0}, "racket": {"gamma": 0.24, "C": 3.0}},
    "svr-poly": {o: {"degree": 6, "C": 3.0} for o in OBJECTS[1:]},
    "gmr": {"bottle": {"n_components": 10}, "half-bottle": {"n_components": 11},
            "hammer": {"n_components": 12}, "racket": {"n_components": 12}},
    "esn": {"bottle": {"n_reservoir": 80, "spectral_radius": 0.26},
            "half-bottle": {"n_reservoir": 80, "spectral_radius": 0.41},
            "hammer": {"n_reservoir": 80, "spectral_radius": 0.49},
            "racket": {"n_reservoir": 80, "spectral_radius": 0.57}},
    "sr": {"bottle": {"population_size": 150, "max_depth": 5},
           "half-bottle": {"population_size": 94, "max_depth": 4},
           "hammer": {"population_size": 94, "max_depth": 5},
           "racket": {"population_size": 122, "max_depth": 4}},
    "sr-mggp": {"bottle": {"population_size": 150, "max_depth": 5},
                "half-bottle": {"population_size": 94, "max_depth": 4},
                "hammer": {"population_size": 94, "max_depth": 5},
                "racket": {"population_size": 122, "max_depth": 4}},
    "lwpr": {"bottle": {"init_D": 1.4}, "half-bottle": {"init_D": 1.1},
             "hammer": {"init_D": 1.1}, "racket": {"init_D": 1.4}},
}
"""The optimum parameters of the paper's Table 6 (its "GP" column's population size and
maximum tree depth are SR's here; ``sr-mggp`` takes the same, as individuals and gene
depth, ours)."""

GRID: dict[str, dict[str, list]] = {
    "svr-rbf": {"gamma": [0.01, 0.16, 0.6], "C": [0.1, 1.0, 3.0]},
    "svr-poly": {"degree": [2, 4, 6], "C": [0.1, 1.0, 3.0]},
    "gmr": {"n_components": [1, 4, 8, 12]},
    "esn": {"n_reservoir": [20, 50, 80], "spectral_radius": [0.1, 0.45, 0.8]},
    "sr": {"population_size": [10, 80, 150], "max_depth": [2, 5]},
    "lwpr": {"init_D": [0.1, 1.0, 3.0]},
}
"""Grid of :func:`grid_search` inside the ranges of Table 6 (3-4 values per parameter)."""

EXTRA_GRID: dict[str, dict[str, list]] = {
    "sr-mggp": {"population_size": [10, 80, 150], "max_depth": [2, 5]}}
"""Grids of methods that are not in the ``free-flight-grid`` experiment (which runs every
method of :data:`GRID`); :func:`grid_points` knows them too."""

LABELS = {"svr-rbf": "SVR-RBF", "svr-poly": "SVR-Poly", "gmr": "GMR", "esn": "ESN",
          "sr": "SR (GP)", "lwpr": "LWPR", "sr-mggp": "SR (MGGP)"}
SR_METHODS = ("sr", "sr-mggp")
"""The symbolic methods: fitted on named columns, their equations recorded."""
ESN_FIXED = {"input_scaling": 0.02, "ridge": 1e-3, "leak_rate": 1.0}
"""ESN settings the paper does not give (ours, chosen on one hammer fold): inputs scaled
small keep the units near their linear range, which generalises across throws; larger
scalings and reservoirs fit the training throws' reservoir states and generalise worse
than a linear model."""
SR_BUDGET = {"n_features": 10, "n_epochs": 20, "epoch_length": 1000, "patience": None}
"""SNGP run per output (ours): 20,000 generations, 10 features."""
MGGP_BUDGET = {"max_genes": 10, "n_generations": 150, "patience": None}
"""MGGP run per output of ``sr-mggp`` (ours): 10 genes like SR's 10 features, 150
generations of the Table-6 population: about 2 s an output on 18 throws of the bottle
and the hammer, as :data:`SR_BUDGET` takes (1.7-2.6 s), the test RMSE of the same order."""


# ------------------------------------------------------------------ data
def object_data(obj: str, seed: int = 0, n_throws: int = 20, noise_std: float = 1e-4):
    """Recorded throws of ``obj``, the pipeline's inputs/targets and the true states.

    Returns
    -------
    dict
        ``X``, ``Y`` (DataFrames of :func:`second_order_data`, index ``(sequence, k)``),
        ``truth`` ``(n_throws, n_frames, 13)`` true grasp-point states in the
        ``RIGID_BODY_STATE`` layout, ``true_Y`` ``(n_throws, n_frames, 6)`` true
        accelerations, ``measured`` ``(n_throws, n_frames, 7)`` poses fitted to the
        markers, ``Ts``.
    """
    system = FreeFlyingObject(obj)
    states, recorded = system.record_throws(seed, n_throws=n_throws, noise_std=noise_std)
    X, Y = second_order_data(recorded, Ts=system.Ts)
    p, v, a = system.grasp_kinematics(states)
    q = states[..., 6:10] / np.linalg.norm(states[..., 6:10], axis=-1, keepdims=True)
    w = states[..., 10:13]
    dw = system.dynamics(states.reshape(-1, 13))[:, 10:13].reshape(w.shape)
    return {"X": X, "Y": Y, "truth": np.concatenate([p, q, v, w], axis=-1),
            "true_Y": np.concatenate([a, dw], axis=-1), "measured": recorded[..., :7],
            "Ts": system.Ts}


def folds(n_throws: int = 20, n_folds: int = N_FOLDS, seed: int = 0) -> list[np.ndarray]:
    """Throw ids of each test fold (a fixed random permutation split evenly)."""
    return np.array_split(np.random.default_rng(seed).permutation(n_throws), n_folds)



def throw_lengths(index) -> np.ndarray:
    """Frames per throw of a ``(sequence, k)`` index, in order of appearance."""
    return index.get_level_values("sequence").value_counts(sort=False).to_numpy()

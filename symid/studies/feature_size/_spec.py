"""The feature-size study of Derner et al.: features against training-set size."""

from __future__ import annotations

from symid.experiments import Experiment, Method, Problem

SIZES = (10, 25, 50, 100, 200)
N_FEATURES = tuple(range(1, 11))
PENDULUM_TS = 0.05


def feature_size() -> Experiment:
    """Derner et al.: models for different numbers of features and training-set sizes.

    Mobile robot (independent random transitions, Euler, ``Ts = 0.05`` s; tested on
    1000 fresh transitions and on five 100-step trajectories under held random
    inputs) and the lab pendulum (random-input logs of the given length from rest;
    tested on five fresh 5-s logs): SNGP with 1..10 features on 10..200 samples.
    """
    problems = []
    for n in SIZES:
        problems.append(Problem(
            name=f"mobile-robot/n={n}", system="mobile-robot", protocol="uniform",
            options={"n_samples": n},
            tests={"test": {"protocol": "uniform", "options": {"n_samples": 1000}},
                   "traj": {"protocol": "random",
                            "options": {"n_sequences": 5, "n_steps": 100, "hold": 5}}},
            params={"n_train": n, "system": "mobile-robot"}))
    for n in SIZES:
        problems.append(Problem(
            name=f"pendulum/n={n}", system="pendulum", protocol="random",
            options={"duration": n * PENDULUM_TS},
            tests={"test": {"protocol": "random",
                            "options": {"duration": 5.0, "n_sequences": 5}}},
            params={"n_train": n, "system": "pendulum"}))
    methods = tuple(Method(name=f"sngp/nf={k}", params={"n_features": k}) for k in N_FEATURES)
    return Experiment(
        name="feature-size", problems=tuple(problems), methods=methods, runs=10,
        description=(feature_size.__doc__ or "").split("\n")[0],
        smoke={"runs": 2, "method_params": {"n_epochs": 3},
               "problems": ["mobile-robot/n=10", "mobile-robot/n=50", "pendulum/n=25",
                            "pendulum/n=100"],
               "methods": ["sngp/nf=1", "sngp/nf=3", "sngp/nf=10"]},
        report={"metrics": ["train_rmse", "test_rmse", "test_rmse_sim", "traj_rmse_sim"],
                "heatmaps": [["param:n_features", "param:n_train", "test_rmse"],
                             ["param:n_features", "param:n_train", "test_rmse_sim"],
                             ["param:n_features", "param:n_train", "traj_rmse_sim"]]})

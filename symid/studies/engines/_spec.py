"""The engines study of Derner et al.: SNGP against MGGP on the same dynamic systems."""

from __future__ import annotations

import dataclasses

from symid.experiments import Experiment, Method, Problem
from symid.studies.bosngp._spec import bosngp

HOPPER_FUNCTIONS = ("+", "-", "*", "sin", "cos", "sign")
MGGP_GENES, MGGP_DEPTH = 6, 5
"""MGGP's genes and gene depth in the comparison (ours: the seed gives none): six genes of
depth 5 hold the robots' models (at most 3 terms of depth 3) with room to spare, as SNGP's
10 features of depth 7 do, and keep a run within the run time of SNGP's default budget;
on the drone 5 genes, as SNGP's 5 features there."""


def sngp_vs_mggp() -> Experiment:
    """Derner et al.: the two SR engines, SNGP and MGGP, on the same dynamic systems.

    - mobile-robot: 24 independent random transitions (Euler, Ts = 0.05 s), noise-free;
      tested on 1000 fresh transitions (one-step RMSE) and on five 100-step trajectories
      under held random inputs (RMSE_sim).  Models of x, y, phi.
    - pendulum: one 5-s random-input log (100 samples); tested on five fresh 5-s logs.
    - hopper: a NARX model (``ny = nu = 2``) of the body height from one 10-s random-input
      log (500 samples, the control study's); tested on three fresh 10-s logs
      (one-step and free-run simulation).  Functions ``+ - * sin cos sign``.
    - drone: the bosngp study's noisy 160-sample figure-8 flight; vx and vy from
      ``(v, theta, phi, psi)``, tested on test-square, test-roll and test-pitch.

    Methods: SNGP (400 nodes, 30 epochs of 1000 generations without the stall rule, 10
    features of depth 7; 5 on the drone, as in the bosngp study) and MGGP (500
    individuals, 100 generations, genes :data:`MGGP_GENES` of depth 5; 5 on the drone), the
    same function sets.  Every run reports test RMSE, RMSE_sim, model complexity
    (nodes) and run time; the report gives their medians and distributions.
    """
    traj = {"protocol": "random", "options": {"n_sequences": 5, "n_steps": 100, "hold": 5}}
    robot = Problem(
        name="mobile-robot", system="mobile-robot", protocol="uniform",
        options={"n_samples": 24}, estimator={"max_genes": MGGP_GENES},
        tests={"test": {"protocol": "uniform", "options": {"n_samples": 1000},
                        "metrics": ["rmse"]},
               "traj": {**traj, "metrics": ["rmse_sim"]}})
    pendulum = Problem(
        name="pendulum", system="pendulum", protocol="random", options={"duration": 5.0},
        estimator={"max_genes": MGGP_GENES},
        tests={"test": {"protocol": "random", "options": {"duration": 5.0, "n_sequences": 5}}})
    hopper = Problem(
        name="hopper", system="hopper", protocol="random", options={"duration": 10.0},
        tests={"test": {"protocol": "random", "options": {"duration": 10.0,
                                                          "n_sequences": 3}}},
        model={"kind": "narx", "ny": 2, "nu": 2},
        estimator={"functions": list(HOPPER_FUNCTIONS), "max_genes": MGGP_GENES})
    base = bosngp()
    drone = next(p for p in base.problems if p.name == "drone")
    drone_tests = {k: v for k, v in drone.tests.items() if k != "validation"}
    drone = dataclasses.replace(
        drone, tests=drone_tests, prior=None,
        model={k: v for k, v in drone.model.items() if k != "validation"},
        estimator={**drone.estimator, "max_genes": 5})
    # the comparison's fixed budgets (the engines' defaults before the stall rule)
    methods = (Method("SNGP", "sngp", {"n_epochs": 30, "patience": None}),
               Method("MGGP", "mggp", {"max_depth": MGGP_DEPTH, "n_generations": 100,
                                       "patience": None}))
    rmse = ["test_rmse", "test-square_rmse", "test-roll_rmse", "test-pitch_rmse"]
    sim = ["traj_rmse_sim", "test_rmse_sim", "test-square_rmse_sim", "test-roll_rmse_sim",
           "test-pitch_rmse_sim"]
    return Experiment(
        name="sngp-vs-mggp", problems=(robot, pendulum, hopper, drone), methods=methods,
        runs=10, description=(sngp_vs_mggp.__doc__ or "").split("\n")[0],
        smoke={"runs": 2, "problems": ["mobile-robot", "hopper"],
               "estimator_params": {"sngp": {"n_epochs": 2, "epoch_length": 200,
                                             "population_size": 60},
                                    "mggp": {"population_size": 60, "n_generations": 10}}},
        report={"study": "sngp-vs-mggp", "metrics": ["train_rmse", *rmse, *sim, "complexity",
                                                     "train_s", "fit_s"],
                "rmse": rmse, "rmse_sim": sim})

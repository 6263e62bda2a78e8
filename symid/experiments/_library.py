"""The experiments that ship with symid (``symid reproduce --list``)."""

from __future__ import annotations

import dataclasses

from symid.experiments._spec import Experiment, Method, Problem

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
        description=feature_size.__doc__.split("\n")[0],
        smoke={"runs": 2, "method_params": {"n_epochs": 3},
               "problems": ["mobile-robot/n=10", "mobile-robot/n=50", "pendulum/n=25",
                            "pendulum/n=100"],
               "methods": ["sngp/nf=1", "sngp/nf=3", "sngp/nf=10"]},
        report={"metrics": ["train_rmse", "test_rmse", "test_rmse_sim", "traj_rmse_sim"],
                "heatmaps": [["param:n_features", "param:n_train", "test_rmse"],
                             ["param:n_features", "param:n_train", "test_rmse_sim"],
                             ["param:n_features", "param:n_train", "traj_rmse_sim"]]})


def runner_calibration() -> Experiment:
    """Runs that each burn one second of CPU: the runner's own overhead and scaling."""
    problem = Problem(name="mobile-robot/n=24", system="mobile-robot", protocol="uniform",
                      options={"n_samples": 24}, variables=("x",))
    return Experiment(name="runner-calibration", problems=(problem,),
                      methods=(Method(name="busy/1s", estimator="busy",
                                      params={"seconds": 1.0}),),
                      runs=16, description=runner_calibration.__doc__.split("\n")[0],
                      smoke={"runs": 4, "method_params": {"seconds": 0.2}})


# ------------------------------------------------------------------ BOSNGP study
TURTLEBOT_FUNCTIONS = ("+", "-", "*", "cube", "sin", "cos", "sign")
DRONE_FUNCTIONS = ("+", "-", "*", "square", "cube", "sin", "cos", "tan")
MAGMAN_FUNCTIONS = ("+", "-", "*", "cube", "sin", "cos")
BASELINE_BUDGET = {"n_epochs": 250, "epoch_length": 1000}
"""SNGP generations of the Baseline: 250,000, as many as BOSNGP's model evaluations
``M (1 + G I) = 50 (1 + 100 * 50)`` (every child of a generation tries ``I = 50``
mutated models; Sec. 5.4: every method runs 100 generations)."""
VALIDATION = {"metrics": ["rmse_sim", "c_c"]}
TEST = {"metrics": ["rmse", "rmse_sim", "ed"]}
MAGMAN_TEST = {"metrics": ["rmse", "rmse_sim", "rmse_sim_end"], "window": 1.5}
DRONE_NOISE = (0.01, 0.01, 0.01, 0.002, 0.002, 0.002)
"""Measurement noise (std) of ``(vx, vy, vz, theta, phi, psi)`` in every drone data set
(the protocols' ``noise_std``; chosen, of the order of motion-capture velocities and
attitude estimates): without it the cross velocity of test-roll / test-pitch is exactly
zero and any model that keeps the prior knowledge has no error there."""
MAGMAN_COILS = (1, 2, 4)
MAGMAN_SETTLE_SAMPLES = 1500
"""30 s: the simulated ball still swings by +-2 mm after the paper's 421 samples (8.4 s;
damping ``b / m = 0.5 1/s``) and is at rest to 0.01 mm after 1500."""


def _drone_terms() -> dict[str, tuple[tuple[float, str], ...]]:
    """Terms ``(coefficient, expression)`` of the drone's ``dv/dt`` (Eqs. (5)-(6)): the two
    tilt terms times ``g`` and the drag ``-k_D v``, constants from the simulated system."""
    from symid.systems import DroneParams

    p = DroneParams()
    return {"vx": ((p.g, "cos(psi)*tan(theta)/cos(phi)"), (p.g, "sin(psi)*tan(phi)"),
                   (-p.k_D, "vx")),
            "vy": ((p.g, "sin(psi)*tan(theta)/cos(phi)"), (-p.g, "cos(psi)*tan(phi)"),
                   (-p.k_D, "vy"))}


def _signed_sum(terms) -> str:
    """``"9.81*a - b"`` from ``[(9.81, "a"), (-1, "b")]`` (a unit coefficient not written)."""
    text = " ".join(f"{'-' if c < 0 else '+'} {'' if abs(c) == 1 else f'{abs(c):g}*'}{e}"
                    for c, e in terms)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def _drone_methods(bosngp) -> tuple[Method, ...]:
    """Gray-box (Eqs. (5)-(6): least squares on ``v`` and the tilt term, Sec. 5.5) and
    the seed's 1 / 3 prior features (the theoretical ``dv/dt`` whole, or its three terms)."""
    terms = _drone_terms()
    gray = {v: {"features": [v, _signed_sum((c / abs(c), e) for c, e in t[:2])]}
            for v, t in terms.items()}
    one = {v: {"prior_features": [_signed_sum(t)]} for v, t in terms.items()}
    three = {v: {"prior_features": [_signed_sum([term]) for term in t]}
             for v, t in terms.items()}
    drone = ("drone",)
    return (Method("Gray-box", "graybox", {"fit_intercept": False}, problems=drone,
                   per_variable=gray),
            Method("Baseline+PF1", "sngp", BASELINE_BUDGET, problems=drone, per_variable=one),
            Method("Baseline+PF3", "sngp", BASELINE_BUDGET, problems=drone, per_variable=three),
            Method("BOSNGP-2p+PF1", "bosngp", bosngp, problems=drone, per_variable=one),
            Method("BOSNGP-2p+PF3", "bosngp", bosngp, problems=drone, per_variable=three))


def _turtlebot_problem() -> Problem:
    """The TurtleBot protocol of the BOSNGP study (a random split of five sequences)."""
    split = {"split": (1, 1, 1, 1, 1), "split_names": ("validation", "test1", "test2", "test3"),
             "tests": {"validation": VALIDATION, "test1": TEST, "test2": TEST, "test3": TEST}}
    return Problem(
        name="turtlebot", system="mobile-robot", protocol="turtlebot",
        options={"n_sequences": 5, "n_pairs": 30, "hold": 5}, variables=("x", "y", "phi"),
        model={"kind": "state-space", "target": "next", "validation": "validation"},
        prior="turtlebot", data_seed=0, **split,
        estimator={"functions": list(TURTLEBOT_FUNCTIONS), "n_features": 10})


def _drone_problem() -> Problem:
    """The drone protocol of the BOSNGP study (figure 8 to train and validate, three tests)."""
    drone_inputs = {v: [v, "theta", "phi", "psi"] for v in ("vx", "vy")}
    noise = list(DRONE_NOISE)
    return Problem(
        name="drone", system="drone", protocol="figure8",
        options={"n_samples": 160, "noise_std": noise},
        tests={"validation": {"protocol": "figure8",
                              "options": {"n_samples": 160, "noise_std": noise}, **VALIDATION},
               "test-square": {"protocol": "square",
                               "options": {"n_samples": 250, "noise_std": noise}, **TEST},
               "test-roll": {"protocol": "test-roll",
                             "options": {"n_samples": 150, "noise_std": noise}, **TEST},
               "test-pitch": {"protocol": "test-pitch",
                              "options": {"n_samples": 200, "noise_std": noise}, **TEST}},
        variables=("vx", "vy"), prior="drone", data_seed=0,
        model={"kind": "state-space", "target": "next", "validation": "validation",
               "model_inputs": drone_inputs},
        estimator={"functions": list(DRONE_FUNCTIONS), "n_features": 5})


def _magman_problem() -> Problem:
    """The magman protocol of the BOSNGP study (sparse coil-3 training set, settles)."""
    magman_tests = {"validation": {"protocol": "settle", "options": {"coil": 3,
                                                                     "n_samples": 425},
                                   **VALIDATION}}
    for i, coil in enumerate(MAGMAN_COILS, 1):
        magman_tests[f"test{i}"] = {"protocol": "settle",
                                    "options": {"coil": coil, "n_samples": 421}, **MAGMAN_TEST}
    for i, coil in enumerate(MAGMAN_COILS, 1):
        magman_tests[f"settle{i}"] = {"protocol": "settle", "metrics": ["offset"], "rest": 0.0,
                                      "options": {"coil": coil,
                                                  "n_samples": MAGMAN_SETTLE_SAMPLES}}
    return Problem(
        name="magman", system="magman", protocol="training", options={"coil": 3},
        tests=magman_tests, variables=("y",), prior="magman", data_seed=0,
        model={"kind": "state-space", "target": "next", "validation": "validation",
               "model_inputs": {"y": ["y", "v"]}},
        estimator={"functions": list(MAGMAN_FUNCTIONS), "n_features": 5})


def _bosngp_methods() -> tuple:
    """Baseline, BOSNGP-1p/2p, the prior-feature variants and the drone's gray box."""
    bo2 = {"phases": 2}
    pf = {"x": {"prior_features": ["vf*cos(phi)"]}, "y": {"prior_features": ["vf*sin(phi)"]},
          "phi": {"prior_features": ["va"]}}
    return (Method("Baseline", "sngp", BASELINE_BUDGET),
            Method("BOSNGP-1p", "bosngp", {"phases": 1}),
            Method("BOSNGP-2p", "bosngp", bo2),
            Method("Baseline+PF", "sngp", BASELINE_BUDGET, problems=("turtlebot",),
                   per_variable=pf),
            Method("BOSNGP-2p+PF", "bosngp", bo2, problems=("turtlebot",), per_variable=pf),
            *_drone_methods(bo2))


def bosngp() -> Experiment:
    """Kubalik, Derner & Babuska (2021): Baseline vs BOSNGP-1p/-2p (+ Gray-box, prior features).

    The paper's protocols on the simulated systems, one data set per problem (all runs
    share it, as the measured data in the paper; only the learner's seed changes):

    - turtlebot: five 150-sample sequences (Ts = 0.2 s, 30 random input pairs held 5
      samples, from the origin, actuator lags and measurement noise); one for training,
      one for validation, three for test (a random split).  Models of x, y, phi.
    - drone: a 160-sample 8-shape flight for training, another for validation; tests
      test-square (250), test-roll (150), test-pitch (200).  Models of vx and vy from
      ``(v, theta, phi, psi)``; measurement noise :data:`DRONE_NOISE` on every set.
    - magman: the sparse coil-3 training set (about 45 transitions), the full coil-3
      sequence (425) for validation, coils 1, 2, 4 (421) for test; model of y from
      ``(y, v)``; and 30-s settles on the test coils for the offset of Fig. 10.

    Methods (Sec. 5.4): Baseline (SNGPRegressor, training RMSE only), BOSNGP-1p and
    BOSNGP-2p with the paper's prior knowledge; on the drone also Gray-box; and the
    seed's prior-feature variants (turtlebot: the theoretical model as one prior
    feature; drone: 1 or 3 prior features).  Population 400, depth 7, M = 50, A = 5,
    I = 50, n_f = 10 (turtlebot) / 5 (drone, magman), the paper's function sets; the
    final model of every BOSNGP run is chosen by Algorithm 2 on the validation set.
    """
    methods = _bosngp_methods()
    turtlebot, drone, magman = _turtlebot_problem(), _drone_problem(), _magman_problem()
    summary = {"Baseline": ["Baseline", "Not included"],
               "Baseline+PF": ["Baseline", "Included"],
               "Baseline+PF1": ["Baseline", "1 prior feature"],
               "Baseline+PF3": ["Baseline", "3 prior features"],
               "BOSNGP-2p": ["Constrained", "Not included"],
               "BOSNGP-2p+PF": ["Constrained", "Included"],
               "BOSNGP-2p+PF1": ["Constrained", "1 prior feature"],
               "BOSNGP-2p+PF3": ["Constrained", "3 prior features"]}
    tests = {"turtlebot": ["test1", "test2", "test3"],
             "drone": ["test-square", "test-roll", "test-pitch"],
             "magman": ["test1", "test2", "test3"]}
    return Experiment(
        name="bosngp", problems=(turtlebot, drone, magman), methods=methods, runs=50,
        description=bosngp.__doc__.split("\n")[0],
        smoke={"runs": 2,
               "estimator_params": {
                   "sngp": {"n_epochs": 2, "epoch_length": 200, "population_size": 40},
                   "bosngp": {"n_models": 6, "population_size": 40, "n_iterations": 3,
                              "n_generations": 3, "n_mixing_generations": 3}}},
        report={"study": "bosngp",
                "metrics": ["train_rmse", "validation_rmse_sim", "validation_c_c",
                            *sorted({f"{t}_rmse_sim" for ts in tests.values() for t in ts}),
                            "test_ed", *(f"settle{i}_offset" for i in (1, 2, 3))],
                "tests": tests, "compare": ["BOSNGP-1p", "BOSNGP-2p"],
                "table_methods": ["Baseline", "Gray-box", "BOSNGP-1p", "BOSNGP-2p"],
                "summary": summary, "summary_metric": "test_ed",
                "offsets": [f"settle{i}_offset" for i in (1, 2, 3)]})


def sample_selection() -> Experiment:
    """Derner et al.: informed sample selection (PERMIT and others) vs uninformed.

    The iterative algorithm of the seed's "Model Learning with Sample Selection" slides
    on simulated problems (:mod:`symid.experiments._sampling_study`): the mobile
    robot (a 500-sample buffer of a repetitive task with 20 % random input, 50 models
    per iteration; noise-free, and with measured poses noisy) and the drone (about
    1000 samples of teleoperation, six state variables, 10 models per iteration;
    noise-free, and with measured states noisy); all
    start with 5 samples and add 1 per variable and iteration; every selection method
    learns with SNGP, and "PERMIT (MGGP)" is PERMIT with MGGP models
    (:func:`symid.experiments._sampling_study.mggp_settings`).  One run = one (problem,
    method, seed); the seed drives the SR instances and the random method, the buffer
    is the same for every run.
    """
    # 10 iterations: the training set grows to 35 (mobile robot) and 65 (drone) samples.
    # The noise-free robot is learned exactly from about 10 samples whatever the method,
    # and the noise-free drone's angles and vz too, so the methods separate only on
    # noisy data, as in the seed's real robots (ours): mobile-robot-noisy measures poses
    # with noise of std 2 mm / 2 mrad (n_r = 50, the seed's); drone-noisy
    # measures states with DRONE_NOISE and counts samples until every variable beats the
    # persistence model (rel_threshold 1: SR does not get vx, vy much below it here)
    noisy = {"n_i": 15, "options": {"random_fraction": 0.2, "noise_std": 0.002}}
    noisy_drone = {"n_i": 15, "rel_threshold": 1.0,
                   "options": {"noise_std": list(DRONE_NOISE)}}
    problems = tuple(
        Problem(name=name, system=system, protocol="selection", variables=("all",),
                options=options, model={"kind": "selection", "selection": system})
        for name, system, options in (("mobile-robot", "mobile-robot", {"n_i": 10}),
                                      ("mobile-robot-noisy", "mobile-robot", noisy),
                                      ("drone", "drone", {"n_i": 10}),
                                      ("drone-noisy", "drone", noisy_drone)))
    from symid.sampling import METHODS

    labels = {"sequential": "Sequential", "random": "Random", "variance": "MaxVariance",
              "coverage": "OutputCoverage", "permit": "PERMIT", "robust-permit": "RobustPERMIT"}
    methods = (*(Method(labels.get(m, m), "selection", {"method": m}) for m in METHODS),
               Method("PERMIT (MGGP)", "selection", {"method": "permit", "learner": "mggp"}))
    return Experiment(
        name="sample-selection", problems=problems, methods=methods, runs=10,
        description=sample_selection.__doc__.split("\n")[0],
        smoke={"runs": 1, "estimator_params": {"selection": {"n_r": 3, "n_i": 2}}},
        report={"study": "sample-selection"})


def free_flight() -> Experiment:
    """Kim & Billard 2012: SVR, GMR, ESN, LWPR and SR models of thrown objects (Tables 7-12).

    The five simulated objects (``make("free-flying", object=...)``), 20 throws of 1.5 s at
    120 Hz each from three markers with 0.1 mm noise (the paper's measured error is
    0.14 mm); one run = one (object, method, fold) of the 10-fold cross-validation over
    throws (:mod:`symid.experiments._free_flight_study`): acceleration errors, trajectory
    prediction 0.1-1.0 s ahead, EKF tracking at 120/60/30 Hz and prediction time.
    Parameters: the paper's Table-6 optima; "SR (GP)" is SNGP, "SR (MGGP)" multi-gene GP
    with the same prior features.
    """
    from symid.experiments._free_flight_study import LABELS, OBJECTS

    problems = tuple(Problem(name=o, system="free-flying", protocol="throws",
                             variables=("all",), options={"noise_std": 1e-4, "n_throws": 20},
                             model={"kind": "free-flight", "object": o}) for o in OBJECTS)
    methods = tuple(Method(LABELS[m], "free-flight", {"method": m})
                    for m in ("svr-rbf", "svr-poly", "gmr", "esn", "lwpr", "sr", "sr-mggp"))
    return Experiment(
        name="free-flight", problems=problems, methods=methods, runs=10,
        description=free_flight.__doc__.split("\n")[0],
        smoke={"runs": 1, "problems": ["ball", "hammer"],
               "estimator_params": {"free-flight": {"n_throws": 4,
                                                    "measures": ["acc", "pred", "time"]}}},
        report={"study": "free-flight",
                "metrics": ["acc_nrmse", "acc_rmse_trans", "acc_rmse_rot_deg", "pred_pos_cm@0.5",
                            "ekf_pos_cm@30", "traj_ms"]})


def free_flight_grid() -> Experiment:
    """Kim & Billard 2012, Table 6: grid search of every method's parameters, 10-fold CV.

    The problems of ``free-flight``; one method per grid point of
    :data:`symid.experiments._free_flight_study.GRID` (inside Table 6's ranges); one run =
    one (object, point, fold), measuring only the accelerations' normalised RMSE.
    """
    from symid.experiments._free_flight_study import GRID, grid_points, point_name

    base = free_flight()
    methods = tuple(Method(point_name(m, p), "free-flight",
                           {"method": m, "measures": ["acc"], **p})
                    for m in GRID for p in grid_points(m))
    return Experiment(
        name="free-flight-grid", problems=base.problems, methods=methods, runs=10,
        description=free_flight_grid.__doc__.split("\n")[0],
        smoke={"runs": 1, "problems": ["hammer"],
               "methods": [m.name for m in methods if m.name.startswith(("SVR-RBF", "ESN"))],
               "estimator_params": {"free-flight": {"n_throws": 4}}},
        report={"study": "free-flight-grid", "metrics": ["acc_nrmse"]})


# ------------------------------------------------------------------ SNGP vs MGGP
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

    Methods: SNGP with its defaults (400 nodes, 30 epochs of 1000 generations, 10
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
    methods = (Method("SNGP", "sngp"), Method("MGGP", "mggp", {"max_depth": MGGP_DEPTH}))
    rmse = ["test_rmse", "test-square_rmse", "test-roll_rmse", "test-pitch_rmse"]
    sim = ["traj_rmse_sim", "test_rmse_sim", "test-square_rmse_sim", "test-roll_rmse_sim",
           "test-pitch_rmse_sim"]
    return Experiment(
        name="sngp-vs-mggp", problems=(robot, pendulum, hopper, drone), methods=methods,
        runs=10, description=sngp_vs_mggp.__doc__.split("\n")[0],
        smoke={"runs": 2, "problems": ["mobile-robot", "hopper"],
               "estimator_params": {"sngp": {"n_epochs": 2, "epoch_length": 200,
                                             "population_size": 60},
                                    "mggp": {"population_size": 60, "n_generations": 10}}},
        report={"study": "sngp-vs-mggp", "metrics": ["train_rmse", *rmse, *sim, "complexity",
                                                     "train_s", "fit_s"],
                "rmse": rmse, "rmse_sim": sim})


EXPERIMENTS = {"bosngp": bosngp, "feature-size": feature_size,
               "runner-calibration": runner_calibration, "sample-selection": sample_selection,
               "free-flight": free_flight, "free-flight-grid": free_flight_grid,
               "sngp-vs-mggp": sngp_vs_mggp}


def study_report(name: str):
    """The study-specific report ``report(store, experiment, out_dir) -> [Path]``."""
    if name == "bosngp":
        from symid.experiments._bosngp_study import bosngp_report

        return bosngp_report
    if name == "sample-selection":
        from symid.experiments._sampling_study import sampling_report

        return sampling_report
    if name == "free-flight":
        from symid.experiments._free_flight_study import free_flight_report

        return free_flight_report
    if name == "free-flight-grid":
        from symid.experiments._free_flight_study import grid_report

        return grid_report
    if name == "sngp-vs-mggp":
        from symid.experiments._engines_study import engines_report

        return engines_report
    raise ValueError(f"unknown study report {name!r}; known: ['bosngp', 'sample-selection', "
                     "'free-flight', 'free-flight-grid', 'sngp-vs-mggp']")


def list_experiments() -> list[str]:
    return sorted(EXPERIMENTS)


def get_experiment(name: str) -> Experiment:
    """A shipped experiment by name, or a TOML spec file by path."""
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]()
    if name.endswith(".toml"):
        from symid.experiments._spec import load_spec

        return load_spec(name)
    raise ValueError(f"unknown experiment {name!r}; known: {list_experiments()} "
                     "(or a path to a .toml spec)")

"""The BOSNGP study of Kubalik, Derner & Babuska (2021): its protocols and methods (Tables 1-4)."""

from __future__ import annotations

from typing import Any

from symid.experiments import Experiment, Method, Problem
from symid.systems import DroneParams

TURTLEBOT_FUNCTIONS = ("+", "-", "*", "cube", "sin", "cos", "sign")
DRONE_FUNCTIONS = ("+", "-", "*", "square", "cube", "sin", "cos", "tan")
MAGMAN_FUNCTIONS = ("+", "-", "*", "cube", "sin", "cos")
BASELINE_BUDGET = {"n_epochs": 250, "epoch_length": 1000, "patience": None}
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
    split: dict[str, Any] = {
        "split": (1, 1, 1, 1, 1), "split_names": ("validation", "test1", "test2", "test3"),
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
    magman_tests: dict[str, dict[str, Any]] = {
        "validation": {"protocol": "settle", "options": {"coil": 3, "n_samples": 425},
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
        description=(bosngp.__doc__ or "").split("\n")[0],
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

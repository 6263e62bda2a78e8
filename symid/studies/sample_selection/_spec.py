"""The sample-selection study of Derner et al.: PERMIT and others against uninformed selection."""

from __future__ import annotations

from symid.experiments import Experiment, Method, Problem
from symid.sampling import METHODS
from symid.studies.bosngp._spec import DRONE_NOISE


def sample_selection() -> Experiment:
    """Derner et al.: informed sample selection (PERMIT and others) vs uninformed.

    The iterative algorithm of the seed's "Model Learning with Sample Selection" slides
    on simulated problems (:mod:`symid.studies.sample_selection`): the mobile
    robot (a 500-sample buffer of a repetitive task with 20 % random input, 50 models
    per iteration; noise-free, and with measured poses noisy) and the drone (about
    1000 samples of teleoperation, six state variables, 10 models per iteration;
    noise-free, and with measured states noisy); all
    start with 5 samples and add 1 per variable and iteration; every selection method
    learns with SNGP, and "PERMIT (MGGP)" is PERMIT with MGGP models
    (:func:`symid.studies.sample_selection.mggp_settings`).  One run = one (problem,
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

    labels = {"sequential": "Sequential", "random": "Random", "variance": "MaxVariance",
              "coverage": "OutputCoverage", "permit": "PERMIT", "robust-permit": "RobustPERMIT"}
    methods = (*(Method(labels.get(m, m), "selection", {"method": m}) for m in METHODS),
               Method("PERMIT (MGGP)", "selection", {"method": "permit", "learner": "mggp"}))
    return Experiment(
        name="sample-selection", problems=problems, methods=methods, runs=10,
        description=(sample_selection.__doc__ or "").split("\n")[0],
        smoke={"runs": 1, "estimator_params": {"selection": {"n_r": 3, "n_i": 2}}},
        report={"study": "sample-selection"})

"""The problems of the sample-selection study (Derner et al., "Model Learning with Sample
Selection").

- :data:`PROBLEMS`: the simulated mobile robot -- a 500-sample buffer from a repetitive
  task with 20 % random input, a test set of fresh random transitions in the operating
  range, 50 models per iteration -- and the drone -- a buffer of about 1000 samples of
  simulated teleoperation, six state variables, 10 models per iteration; both start
  from 5 samples and add 1 per variable and iteration (their buffers and test sets are
  built in :mod:`symid.studies.sample_selection._data`);
- the problem's model learner (:data:`LEARNERS`): SNGP (the seed's, the default) or
  MGGP with settings derived from the SNGP ones (:func:`mggp_settings`); a method's
  ``"learner": "mggp"`` param selects it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from symid.learners import learner_class, make_learner
from symid.sr import SNGPRegressor

METHOD_LABELS = {"sequential": "Sequential", "random": "Random", "variance": "Max. variance",
                 "coverage": "Output coverage", "permit": "PERMIT",
                 "robust-permit": "Robust PERMIT"}
"""Display names of :data:`symid.sampling.METHODS` in tables and plots."""

STUDY_SR = {"n_features": 4, "max_depth": 5, "population_size": 100, "n_epochs": 4,
            "epoch_length": 250, "n_jobs": 1}
"""SNGP settings of the study (ours; the seed does not give them): small and fast."""

LEARNERS = ("sngp", "mggp")
"""Model learners of the selection runs: ``SNGPRegressor`` (the default) and
``MGGPRegressor`` (:func:`mggp_settings`)."""

SNGP_GENERATIONS_PER_MGGP_GENERATION = 50
"""The MGGP budget of :func:`mggp_settings`: one MGGP generation (``population_size``
individuals) per 50 SNGP generations of the problem's settings."""

_SHARED = ("functions", "constants", "n_restarts", "n_jobs", "time_limit")


def mggp_settings(sngp: dict) -> dict:
    """``MGGPRegressor`` settings comparable to the ``SNGPRegressor`` settings ``sngp``.

    The same function set, constants, restarts, jobs and time limit; as many genes as
    SNGP has features (``max_genes = n_features``), genes as deep as SNGP's features
    (``max_depth``, at most 10); as many individuals as SNGP has nodes
    (``population_size``) and one generation per
    :data:`SNGP_GENERATIONS_PER_MGGP_GENERATION` SNGP generations
    (``n_epochs * epoch_length``).  For :data:`STUDY_SR` that is 4 genes of depth 5,
    100 individuals, 20 generations: about 20 ms a fit on the study's training sets
    of 8-60 samples against SNGP's 17 ms (ours, both problems, median test RMSE no
    worse).  Missing SNGP settings take ``SNGPRegressor``'s defaults.
    """
    full = {**SNGPRegressor().get_params(deep=False), **sngp}
    generations = int(full["n_epochs"]) * int(full["epoch_length"])
    out = {k: full[k] for k in _SHARED if k in sngp}
    return {**out, "max_genes": int(full["n_features"]),
            "max_depth": min(int(full["max_depth"]), 10),
            "population_size": max(2, int(full["population_size"])),
            "n_generations": max(1, round(generations / SNGP_GENERATIONS_PER_MGGP_GENERATION))}


@dataclass(frozen=True)
class SelectionProblem:
    """One system of the study and the algorithm's settings on it.

    ``threshold`` of a variable (for :func:`samples_needed`) is ``rel_threshold`` times
    the test RMSE of the persistence model ``x_{k+1} = x_k``.  The buffer and the test
    set come from ``data_seed`` (the same for every run, like the seed's one recorded
    buffer) or, when it is ``None``, from the run's seed.

    ``learner`` (a name of :data:`LEARNERS`) picks the model learner: ``"sngp"``
    (``SNGPRegressor(**regressor)``) or ``"mggp"`` (``MGGPRegressor`` with
    :func:`mggp_settings` of ``regressor``, updated by ``mggp``).
    """

    name: str
    system: str
    n_buffer: int
    n_test: int
    n0: int = 5
    n_s: int = 1
    n_i: int = 15
    n_r: int = 50
    data_seed: int | None = 0
    rel_threshold: float = 0.1
    options: dict = field(default_factory=dict)
    regressor: dict = field(default_factory=lambda: dict(STUDY_SR))
    learner: str = "sngp"
    mggp: dict = field(default_factory=dict)

    def __post_init__(self):
        try:
            learner_class(self.learner, LEARNERS)
        except ValueError as exc:
            raise ValueError(f"sample-selection problem {self.name!r}: {exc}") from None

    def replace(self, **changes) -> SelectionProblem:
        return dataclasses.replace(self, **changes)

    def learner_settings(self) -> dict:
        """The settings of the learner's regressor (without ``random_state``)."""
        if self.learner == "sngp":
            return dict(self.regressor)
        return {**mggp_settings(self.regressor), **self.mggp}

    def make_regressor(self):
        """A new unseeded regressor of the learner (``IterativeSelection`` seeds clones)."""
        return make_learner(self.learner, allowed=LEARNERS, **self.learner_settings())


# ------------------------------------------------------------------ problems
def mobile_robot_problem(**changes) -> SelectionProblem:
    """The simulated mobile robot of the seed (500 samples, 20 % random input, 50 models)."""
    return SelectionProblem("mobile-robot", "mobile-robot", n_buffer=500, n_test=500,
                            n_r=50, options={"random_fraction": 0.2}).replace(**changes)


def drone_problem(**changes) -> SelectionProblem:
    """The drone of the seed (about 1000 teleoperation samples, 6 variables, 10 models)."""
    return SelectionProblem("drone", "drone", n_buffer=1000, n_test=300, n_r=10,
                            n_i=10).replace(**changes)


PROBLEMS = {"mobile-robot": mobile_robot_problem, "drone": drone_problem}


def get_problem(name: str, **changes) -> SelectionProblem:
    """A problem of :data:`PROBLEMS` by name, with settings changed."""
    if name not in PROBLEMS:
        raise ValueError(f"unknown sample-selection problem {name!r}; known: {list(PROBLEMS)}")
    return PROBLEMS[name](**changes)


def thresholds(problem: SelectionProblem, test_X, test_Y) -> dict[str, float]:
    """Per variable, ``rel_threshold`` times the test RMSE of ``x_{k+1} = x_k``."""
    out = {}
    for v in test_Y.columns:
        step = test_Y[v].to_numpy() - test_X[v].to_numpy()
        out[v] = float(problem.rel_threshold * np.sqrt(np.mean(step ** 2)))
    return out

"""Goal reaching with models learned from selected samples (the study's control check)."""

from __future__ import annotations

import numpy as np

from symid.sampling import IterativeSelection, make_method
from symid.studies.control import mobile_robot_study
from symid.studies.sample_selection._data import problem_data
from symid.studies.sample_selection._problems import SelectionProblem, mobile_robot_problem
from symid.systems import make


# ------------------------------------------------------------------ the control check
def selected_dataset(method: str = "permit", seed: int = 0, n_samples: int = 24,
                     n_r: int = 20, problem: SelectionProblem | None = None,
                     learner: str | None = None):
    """The ``n_samples`` transitions a selection method picks from the mobile-robot buffer.

    The iterative algorithm adds one sample per state variable and iteration, so it
    starts from ``n0 = n_samples - 3 n_i`` samples with ``n_i = (n_samples - 5) // 3``
    (24 samples: 6 to start, 6 iterations).  The models that guide the selection come
    from ``learner`` (a name of :data:`LEARNERS`; default: the problem's, SNGP).
    Returns a :class:`~symid.data.Dataset` of two-row sequences, like the robot's
    ``uniform`` protocol.
    """
    problem = problem or mobile_robot_problem()
    if learner is not None:
        problem = problem.replace(learner=learner)
    n_i = (n_samples - problem.n0) // 3
    bX, bY, tX, tY = problem_data(problem, seed)
    sel = IterativeSelection(make_method(method), problem.make_regressor(),
                             n0=n_samples - 3 * n_i, n_s=1, n_i=n_i, n_r=n_r, n_jobs=1,
                             random_state=seed).fit(bX, bY, tX, tY)
    rows = sel.training_indices_
    robot = make("mobile-robot")
    states, inputs = list(robot.state_names), list(robot.input_names)
    runs = [(np.vstack([bX[states].to_numpy()[i], bY[states].to_numpy()[i]]),
             bX[inputs].to_numpy()[i:i + 1]) for i in rows]
    return robot.to_dataset(runs)


def control_check(seeds, method: str = "permit", n_samples: int = 24, n_r: int = 20,
                  learner: str | None = None, regressor=None,
                  problem: SelectionProblem | None = None):
    """Goal reaching with the model learned from ``n_samples`` selected transitions.

    :func:`symid.control.mobile_robot_study` with its data from :func:`selected_dataset`
    (``learner`` guides the selection, ``problem`` gives the buffer, default
    :func:`mobile_robot_problem`; e.g. ``mobile_robot_problem(options={"random_fraction":
    0.2, "noise_std": 0.002})`` selects from measured, noisy poses): per seed, the policy
    computed on the learned model -- fitted by ``regressor``, default the study's SNGP --
    and the one computed on the true model both drive the true robot;
    ``ratio = R_true / R_learned`` (1 at parity).
    """
    return mobile_robot_study(
        seeds, n_samples=n_samples, regressor=regressor,
        dataset=lambda s: selected_dataset(method, s, n_samples, n_r, problem=problem,
                                           learner=learner))

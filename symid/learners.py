"""One registry of the regressors symid builds by name (``--method``, an experiment's
``estimator``, a control loop's or a study's ``learner``).

Each user of a name may accept only some of the learners (the control loops learn with
the SR engines that need no prior, ``("sngp", "mggp")``); every one checks and builds
through :func:`make_learner`/:func:`learner_class`, so an unknown name gets the same
message everywhere.

Examples
--------
>>> from symid.learners import learner_names, make_learner
>>> learner_names()
['bosngp', 'graybox', 'mggp', 'sngp']
>>> make_learner("sngp", seed=3, n_features=2).get_params()["random_state"]
3
"""

from __future__ import annotations

from symid.baselines import GrayBoxRegressor
from symid.sr import ESTIMATORS as SR_ESTIMATORS

LEARNERS = {**SR_ESTIMATORS, "graybox": GrayBoxRegressor}
"""Name -> regressor class: the SR engines (``symid.sr.ESTIMATORS``) and least squares
on given features."""

SR_LEARNERS = tuple(sorted(SR_ESTIMATORS))
"""The symbolic-regression engines."""


def learner_names() -> list[str]:
    """The registered names, sorted."""
    return sorted(LEARNERS)


def learner_class(name: str, allowed=None, what: str = "learner") -> type:
    """The class of learner ``name``.

    Parameters
    ----------
    name : str
    allowed : sequence of str, optional
        The names this use accepts (default: all registered).
    what : str
        What the name is called in the error message (``"learner"``, ``"estimator"``).

    Raises
    ------
    ValueError
        ``"unknown <what> '<name>'; known: [...]"``.
    """
    known = learner_names() if allowed is None else list(allowed)
    if not isinstance(name, str) or name not in known or name not in LEARNERS:
        raise ValueError(f"unknown {what} {name!r}; known: {known}")
    return LEARNERS[name]


def seeded(cls: type) -> bool:
    """Whether the learner takes a seed (``random_state``); least squares does not."""
    return "random_state" in cls().get_params(deep=False)


def make_learner(name: str, *, seed: int | None = None, allowed=None, **params):
    """A new learner ``name`` with ``params`` (and ``random_state=seed`` when it takes
    one and ``seed`` is given); errors as :func:`learner_class`."""
    cls = learner_class(name, allowed)
    if seed is not None and seeded(cls):
        params = {**params, "random_state": seed}
    return cls(**params)

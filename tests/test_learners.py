"""The learner registry: one name -> class table for the CLI, the runner, control and the
studies."""

import pytest
from sklearn.base import is_regressor

from symid.learners import LEARNERS, SR_LEARNERS, learner_class, learner_names, make_learner
from symid.sr import ESTIMATORS


def test_the_registry_holds_every_sr_engine_and_least_squares():
    assert set(ESTIMATORS) <= set(LEARNERS) and set(SR_LEARNERS) == set(ESTIMATORS)
    assert learner_names() == sorted(LEARNERS)
    assert all(is_regressor(cls()) for cls in LEARNERS.values())


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_make_learner_seeds_what_takes_a_seed(name):
    est = make_learner(name, seed=7)
    params = est.get_params(deep=False)
    if "random_state" in params:
        assert params["random_state"] == 7
    assert type(est) is learner_class(name)


@pytest.mark.parametrize("bad", ["gp", "SNGP", None, 3])
def test_an_unknown_name_is_refused_with_the_known_ones(bad):
    with pytest.raises(ValueError, match=r"unknown learner .*; known: \['bosngp'"):
        make_learner(bad)


def test_a_use_may_accept_only_some_learners():
    with pytest.raises(ValueError, match=r"unknown learner 'bosngp'; known: \['sngp', 'mggp'\]"):
        learner_class("bosngp", ("sngp", "mggp"))
    with pytest.raises(ValueError, match="unknown estimator 'x'"):
        learner_class("x", what="estimator")
    assert learner_class("mggp", ("sngp", "mggp")) is LEARNERS["mggp"]


def test_settings_reach_the_learner():
    assert make_learner("sngp", n_features=3).get_params()["n_features"] == 3
    with pytest.raises(TypeError):
        make_learner("sngp", no_such_setting=1)

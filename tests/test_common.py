"""Every registered component passes its conformance checks."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.systems import list_systems, make
from symid.testing import (
    all_estimators,
    check_dynamic_model,
    check_sr_estimator,
    check_system,
    dynamic_models,
    small_settings,
)

ESTIMATORS = [cls(**small_settings(name)) for name, cls in all_estimators().items()]
# the held-out choice of the model size is a fit of its own: it keeps the contract too
ESTIMATORS += [all_estimators()[name](**small_settings(name), **{param: "auto"})
               for name, param in (("sngp", "n_features"), ("mggp", "max_genes"))]


@pytest.mark.parametrize("estimator", ESTIMATORS, ids=lambda e: type(e).__name__)
def test_symid_contract(estimator):
    check_sr_estimator(estimator)


@parametrize_with_checks(ESTIMATORS)
def test_sklearn_contract(estimator, check):
    check(estimator)


@pytest.mark.parametrize("system_name", list_systems())
def test_system_contract(system_name):
    check_system(make(system_name))


@pytest.mark.parametrize("model_name", sorted(dynamic_models()))
def test_dynamic_model_contract(model_name):
    check_dynamic_model(dynamic_models()[model_name])

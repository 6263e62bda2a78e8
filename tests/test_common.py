"""Every registered component passes its conformance checks."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.testing import all_estimators, check_sr_estimator, small_settings

ESTIMATORS = [cls(**small_settings(name)) for name, cls in all_estimators().items()]


@pytest.mark.parametrize("estimator", ESTIMATORS, ids=lambda e: type(e).__name__)
def test_symid_contract(estimator):
    check_sr_estimator(estimator)


@parametrize_with_checks(ESTIMATORS)
def test_sklearn_contract(estimator, check):
    check(estimator)

"""The dynamic models' settings tables: every setting is checked, and a bad one is named."""

import numpy as np
import pytest

from symid.dynamics import NARXModel, StateSpaceModel
from symid.dynamics._settings import NARX, STATE_SPACE, check_narx, check_state_space

UNCHECKED = {"regressor", "prior"}   # checked where they are used (any regressor, priors)


@pytest.mark.parametrize("cls, table", [(StateSpaceModel, STATE_SPACE), (NARXModel, NARX)])
def test_the_table_covers_every_setting(cls, table):
    assert set(table) == set(cls().get_params(deep=False)) - UNCHECKED


@pytest.mark.parametrize("cls, check", [(StateSpaceModel, check_state_space),
                                        (NARXModel, check_narx)])
def test_the_defaults_pass(cls, check):
    check(cls())


BAD = [np.array([1, 2]), np.nan, -1, 1.5, "nope", True, None, ["x"], {"a": 1}]


@pytest.mark.parametrize("cls, table, check", [(StateSpaceModel, STATE_SPACE, check_state_space),
                                               (NARXModel, NARX, check_narx)])
def test_a_bad_value_is_named_never_a_bare_error(cls, table, check):
    defaults = cls().get_params(deep=False)
    for name in table:
        for value in BAD:
            model = cls(**{**defaults, name: value})
            if table[name](value) is None:      # a value the rule accepts
                check(model)
                continue
            with pytest.raises(ValueError, match=rf"^params\.{name} must be .*, got "):
                check(model, "params.")

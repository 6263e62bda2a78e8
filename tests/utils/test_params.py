"""The declarative parameter tables' ranges (``symid._utils._params``)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from symid._utils._params import Interval, check_params


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_an_interval_holds_finite_numbers_only(value):
    unbounded = Interval(float)
    assert unbounded.accepts(value) == math.isfinite(value)


@pytest.mark.parametrize("interval, inside, outside", [
    (Interval(float, 0.0, 1.0, closed="right"), [1.0, 0.5], [0.0, 1.5, float("inf")]),
    (Interval(float, 0.0, closed="neither"), [1e300], [0.0, -1.0, float("inf")]),
    (Interval(int, 1), [1, 10**12], [0, 1.5, True, None]),
    (Interval(float, 0.0, allow_none=True), [None, 0.0], [-1.0, "1"]),
])
def test_interval_bounds(interval, inside, outside):
    assert all(interval.accepts(v) for v in inside)
    assert not any(interval.accepts(v) for v in outside)


def test_an_unbounded_side_is_described_open():
    assert Interval(int, 1).describe() == "an int in [1, inf)"
    assert Interval(float, None, 0.0).describe() == "a real number in (-inf, 0.0]"


def test_check_params_names_the_owner_and_the_parameter():
    with pytest.raises(ValueError, match=r"Model: parameter 'n' must be an int in \[1, inf\), "
                       r"got 0"):
        check_params("Model", {"n": 0}, {"n": Interval(int, 1)})
    with pytest.raises(ValueError, match="Model: parameter 'flag' must be a bool, got 2"):
        check_params("Model", {"flag": 2},
                     {"flag": lambda v: None if isinstance(v, bool) else "must be a bool"})

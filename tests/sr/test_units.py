"""Physical units: unit text, Buckingham-pi groups, the dimension of an expression, and the
unit table of the Feynman equations."""

import re
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.sr.core._units import (
    BASE_UNITS,
    DIMENSIONLESS,
    UNITS,
    dimensionless_groups,
    expression_dimension,
    format_dimension,
    parse_unit,
)

PEERS_DIR = Path(__file__).resolve().parents[2] / "benchmarks" / "peers"


def _dim(*exponents):
    padded = list(exponents) + [0] * (len(BASE_UNITS) - len(exponents))
    return tuple(Fraction(e) for e in padded)


def _dimension_of(monomial, dims):
    out = DIMENSIONLESS
    for name, exponent in monomial.items():
        out = tuple(a + exponent * b for a, b in zip(out, parse_unit(dims[name]), strict=True))
    return out


# --- parse_unit ----------------------------------------------------------------------------

@pytest.mark.parametrize("text, expected", [
    ("kg*m/s**2", _dim(1, 1, -2)),
    ("m^2", _dim(2)),
    ("1", DIMENSIONLESS),
    ("m/s", _dim(1, 0, -1)),
    ("J*s", _dim(2, 1, -1)),
    ("1/s", _dim(0, 0, -1)),
    ("m**0.5", _dim(Fraction(1, 2))),
    ("m**(1/2)", _dim(Fraction(1, 2))),
    ("m^(2/3)*s**-0.25", _dim(Fraction(2, 3), 0, Fraction(-1, 4))),
    ("2*m", _dim(1)),
    ("m/m", DIMENSIONLESS),
    ("G", None),
])
def test_parses_unit_text(text, expected):
    if expected is None:     # 'G' is not a unit: no SI prefixes or constants
        with pytest.raises(ValueError, match="unknown unit 'G'"):
            parse_unit(text)
        return
    got = parse_unit(text)
    assert got == expected and all(isinstance(e, Fraction) for e in got)


@pytest.mark.parametrize("derived, base", [
    ("N", "kg*m/s**2"), ("J", "N*m"), ("W", "J/s"), ("Pa", "N/m**2"), ("Hz", "1/s"),
    ("C", "A*s"), ("V", "W/A"), ("T", "Wb/m**2"), ("Wb", "V*s"), ("F", "C/V"),
    ("ohm", "V/A"), ("H", "Wb/A"), ("rad", "1"), ("sr", "1"),
])
def test_derived_units_agree_with_their_definitions(derived, base):
    assert parse_unit(derived) == parse_unit(base) == UNITS[derived]


def test_a_ready_dimension_becomes_fractions():
    got = parse_unit([1, 0, -2, 0, 0, 0, 0.5])
    assert got == _dim(1, 0, -2, 0, 0, 0, Fraction(1, 2))
    assert all(isinstance(e, Fraction) for e in got)
    assert parse_unit(_dim(1)) == _dim(1)


@pytest.mark.parametrize("text, message", [
    ("kg*foo", "unit 'kg*foo': unknown unit 'foo'; known units: 1, m, kg, s"),
    ("m + s", "unit 'm + s': units cannot be added or subtracted"),
    ("m - m", "unit 'm - m': units cannot be added or subtracted"),
    ("sin(m)", "unit 'sin(m)': functions are not allowed in a unit"),
    ("m**x", "unit 'm**x': the exponent 'x' of a unit must be a rational number"),
    ("m**0.333", "unit 'm**0.333': the exponent '0.333' of a unit must be a rational"),
    ("m^^2", "unit 'm^^2'"),
    ("", "unit '': cannot parse an empty expression"),
    ("m.s", "unit 'm.s'"),
    ("__import__('os')", "unit \"__import__('os')\""),
])
def test_bad_unit_text_is_named_in_the_error(text, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        parse_unit(text)


def test_bad_input_names_what_it_is():
    with pytest.raises(ValueError, match=re.escape("unit of 'v' 'm/ss': unknown unit 'ss'")):
        parse_unit("m/ss", what="unit of 'v'")
    with pytest.raises(ValueError, match="a dimension has 7 exponents"):
        parse_unit([1, 2])
    with pytest.raises(ValueError, match="an exponent must be a number"):
        parse_unit([1, 0, 0, 0, 0, 0, "x"])
    with pytest.raises(ValueError, match="must be unit text or 7 exponents"):
        parse_unit(3)


_exponents = st.fractions(min_value=-3, max_value=3, max_denominator=6)


@given(st.tuples(*[_exponents] * len(BASE_UNITS)))
@settings(max_examples=50, deadline=None)
def test_formatted_dimensions_read_back(dim):
    text = format_dimension(dim)
    assert parse_unit(text) == dim
    assert (text == "1") == (dim == DIMENSIONLESS)


# --- dimensionless_groups ------------------------------------------------------------------

def test_pendulum_period_is_sqrt_of_length_over_gravity_and_mass_drops_out():
    monomial, groups = dimensionless_groups({"l": "m", "g": "m/s**2", "mass": "kg"}, "s")
    assert monomial == {"l": Fraction(1, 2), "g": Fraction(-1, 2)}
    assert groups == []


def test_pendulum_with_an_amplitude_has_one_group_without_mass():
    dims = {"l": "m", "g": "m/s**2", "mass": "kg", "theta0": "rad"}
    monomial, groups = dimensionless_groups(dims, "s")
    assert monomial == {"l": Fraction(1, 2), "g": Fraction(-1, 2)}
    assert groups == [{"theta0": 1}]


def test_relativistic_speeds_give_the_group_v_over_c():
    monomial, groups = dimensionless_groups({"m0": "kg", "v": "m/s", "c": "m/s"}, "kg")
    assert monomial == {"m0": 1}
    assert groups == [{"v": 1, "c": -1}]


def test_groups_are_sparse_integer_and_start_positive():
    monomial, groups = dimensionless_groups({"x": "m", "y": "m", "z": "m", "t": "s"}, "1")
    assert monomial == {}
    assert groups == [{"x": 1, "y": -1}, {"x": 1, "z": -1}]
    _, groups = dimensionless_groups({"a": "m**2", "b": "m**3"}, "1")
    assert groups == [{"a": 3, "b": -2}]
    assert all(isinstance(e, Fraction) for g in groups for e in g.values())


def test_fewest_variables_win_for_the_monomial():
    dims = {"rho": "kg/m**3", "v": "m/s", "L": "m", "mu": "Pa*s"}
    monomial, groups = dimensionless_groups(dims, "N")
    assert len(monomial) == 2 and _dimension_of(monomial, dims) == parse_unit("N")
    assert groups == [{"rho": 1, "v": 1, "L": 1, "mu": -1}]     # the Reynolds number


def test_no_monomial_names_the_target():
    with pytest.raises(ValueError, match=re.escape("has the target dimension 'kg'")):
        dimensionless_groups({"l": "m", "g": "m/s**2"}, "kg")
    with pytest.raises(ValueError, match=re.escape("unit of 'g' 'm/sec'")):
        dimensionless_groups({"l": "m", "g": "m/sec"}, "s")


def test_no_variables():
    assert dimensionless_groups({}, "1") == ({}, [])
    with pytest.raises(ValueError, match="target dimension 'm'"):
        dimensionless_groups({}, "m")


@st.composite
def _problems(draw):
    n = draw(st.integers(1, 5))
    entry = st.integers(-2, 2)
    dims = {f"x{i}": _dim(*draw(st.lists(entry, min_size=3, max_size=3)))
            for i in range(n)}
    coefficients = draw(st.lists(st.integers(-2, 2), min_size=n, max_size=n))
    target = DIMENSIONLESS
    for c, d in zip(coefficients, dims.values(), strict=True):
        target = tuple(a + c * b for a, b in zip(target, d, strict=True))
    return dims, target


@given(_problems())
@settings(max_examples=60, deadline=None)
def test_groups_are_dimensionless_and_the_monomial_has_the_target_dimension(problem):
    dims, target = problem
    monomial, groups = dimensionless_groups(dims, target)
    assert _dimension_of(monomial, dims) == target
    rank = sympy.Matrix([list(d) for d in dims.values()]).rank()
    assert len(groups) == len(dims) - rank
    for group in groups:
        assert group and _dimension_of(group, dims) == DIMENSIONLESS
        exponents = list(group.values())
        assert all(e.denominator == 1 and e != 0 for e in exponents) and exponents[0] > 0
        assert list(group) == [v for v in dims if v in group]      # in the variables' order
    if groups:
        rows = [[g.get(v, 0) for v in dims] for g in groups]
        assert sympy.Matrix(rows).rank() == len(groups)            # a basis


# --- expression_dimension ------------------------------------------------------------------

UNITS_OF = {"m": "kg", "v": "m/s", "c": "m/s", "x": "m", "t": "s", "theta": "1",
            "k": "N/m"}


@pytest.mark.parametrize("text, unit", [
    ("m*v**2/2 + k*x**2/2", "J"),
    ("m*c**2/sqrt(1 - v**2/c**2)", "J"),
    ("x*cos(theta) + v*t", "m"),
    ("exp(-x/(v*t)) + 1", "1"),
    ("Abs(v)*t", "m"),
    ("sign(v)*x", "m"),
    ("x**0.5", "m**(1/2)"),
    ("(v/c)**theta", "1"),
    ("pi*E*x", "m"),
    ("log(v/c) + tanh(theta) + asin(theta)", "1"),
    ("2", "1"),
])
def test_consistent_expressions_have_their_dimension(text, unit):
    assert expression_dimension(text, UNITS_OF) == parse_unit(unit)
    ready = {k: parse_unit(u) for k, u in UNITS_OF.items()}
    assert expression_dimension(text, ready) == parse_unit(unit)


@pytest.mark.parametrize("text", [
    "m + v", "1 + v", "exp(v)", "sin(x)", "log(m)", "x**theta", "x**v", "theta**x",
    "x**pi", "x**0.123456", "sqrt(x - t)",
])
def test_inconsistent_expressions_give_none(text):
    assert expression_dimension(text, UNITS_OF) is None


def test_expression_dimension_takes_sympy_expressions():
    x, t = sympy.symbols("x t")
    assert expression_dimension(x / t, UNITS_OF) == parse_unit("m/s")
    assert expression_dimension(sympy.Max(x, 2 * x), UNITS_OF) == parse_unit("m")
    assert expression_dimension(sympy.Function("f")(x), UNITS_OF) is None


def test_a_variable_without_a_unit_is_named():
    with pytest.raises(ValueError, match=r"no unit given for the variable\(s\) \['y'\]"):
        expression_dimension(sympy.Symbol("y") + sympy.Symbol("x"), UNITS_OF)


# --- the unit table of the Feynman equations -----------------------------------------------

@pytest.fixture(scope="module")
def feynman_units():
    sys.path.insert(0, str(PEERS_DIR))
    import feynman
    import feynman_units as module
    if not (feynman.data_dir() / feynman.FILE_NAME).exists():
        pytest.skip("FeynmanEquations.csv is not available")
    return module


def test_every_feynman_equation_is_dimensionally_consistent(feynman_units):
    result = feynman_units.check_table()
    assert result["stray"] == []
    assert len(result["rows"]) == 100
    failing = {r["name"] for r in result["rows"] if not r["consistent"]}
    assert failing == set(feynman_units.INCONSISTENT), feynman_units.report(result)
    assert result["ok"]


def test_units_for_one_feynman_equation(feynman_units):
    assert feynman_units.units_for("I.12.2") == {
        "q1": "C", "q2": "C", "epsilon": "C**2/(N*m**2)", "r": "m", "F": "N"}
    # n is a number density in Clausius-Mossotti, a refractive index in Snell's law
    assert feynman_units.units_for("II.11.28")["n"] == "1/m**3"
    assert feynman_units.units_for("I.26.2")["n"] == "1"
    with pytest.raises(ValueError, match="unknown Feynman equation 'I.0'"):
        feynman_units.units_for("I.0")

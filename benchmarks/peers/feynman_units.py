"""The SI units of the variables and outputs of the 100 Feynman equations, and their check.

:data:`VARIABLE_UNITS` gives the unit of every input name of ``FeynmanEquations.csv``
(read by :func:`feynman.equations`) in the meaning most equations give it;
:data:`EQUATION_UNITS` gives, per equation id, the unit of its output and of the inputs
that mean something else there (``n`` is a refractive index, a count or an occupation
number in most equations, a number density in a few).  :func:`units_for` merges the two
for one equation.  The units are unit text of :func:`symid.sr.core._units.parse_unit`.

:func:`check_table` parses every formula (with :func:`symid.expr.parse_sympy`; nothing is
evaluated), computes its dimension from the units of its variables and compares it with the
unit of its output.  :data:`INCONSISTENT` lists the equations known not to check out, with
the reason; it is empty: every formula of the file is dimensionally consistent with the
units below (angles, counts, refractive indices and ratios being dimensionless).

Run ``python benchmarks/peers/feynman_units.py`` for the report.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path

from feynman import equations

from symid.expr import parse_sympy
from symid.sr.core._units import expression_dimension, format_dimension, parse_unit

VARIABLE_UNITS: dict[str, str] = {
    # geometry and kinematics
    "x": "m", "x1": "m", "x2": "m", "x3": "m",
    "y": "m", "y1": "m", "y2": "m", "y3": "m",
    "z": "m", "z1": "m", "z2": "m",
    "r": "m", "r1": "m", "r2": "m", "d": "m", "d1": "m", "d2": "m", "lambd": "m",
    "A": "m**2",                 # an area (a cross-section in I.43.43)
    "V": "m**3", "V1": "m**3", "V2": "m**3",
    "theta": "1", "theta1": "1", "theta2": "1", "delta": "1",   # angles and phases
    "t": "s",
    "u": "m/s", "v": "m/s", "w": "m/s", "c": "m/s",
    "a": "m/s**2", "g": "m/s**2",
    "omega": "1/s", "omega_0": "1/s",                           # angular frequencies
    "k": "1/m",                                                 # a wave number
    # mechanics
    "m": "kg", "m1": "kg", "m2": "kg", "m_0": "kg",
    "p": "kg*m/s",                                              # a momentum
    "F": "N", "Nn": "N",                                        # forces (Nn: normal force)
    "mu": "1",                                                  # a friction coefficient
    "k_spring": "N/m",
    "U": "J", "E_n": "J",
    "Jz": "J*s",                                                # an angular momentum
    "G": "m**3/(kg*s**2)",
    "Y": "Pa",                                                  # Young's modulus
    "sigma": "1",                # a standard deviation of an angle; Poisson's ratio
    "rho": "kg/m**3",
    "pr": "Pa",                                                 # a pressure
    "Pwr": "W",
    # thermodynamics and transport
    "T": "K", "T1": "K", "T2": "K",
    "kb": "J/K",
    "gamma": "1",                                               # the adiabatic index
    "kappa": "W/(m*K)",                                         # a thermal conductivity
    "mob": "m/(N*s)", "mu_drift": "m/(N*s)",                    # mobilities: speed/force
    "n_0": "1/m**3", "n_rho": "1/m**3",                         # number densities
    "n": "1",            # a refractive index, a count, an order or an occupation number
    # waves and quantum mechanics
    "h": "J*s",
    "Int_0": "W/m**2", "I1": "W/m**2", "I2": "W/m**2",          # intensities
    "alpha": "1", "beta": "1", "chi": "1", "g_": "1",
    # electromagnetism
    "q": "C", "q1": "C", "q2": "C",
    "epsilon": "C**2/(N*m**2)",
    "Ef": "V/m",
    "B": "T", "Bx": "T", "By": "T", "Bz": "T",
    "H": "T",           # II.36.38: the field enters as mom*H/(kb*T), so it is mu_0*H, in T
    "C": "F",
    "Volt": "V",
    "I": "A", "I_0": "A",
    "p_d": "C*m",                                               # an electric dipole moment
    "mom": "A*m**2",                                            # a magnetic moment (J/T)
    "M": "A/m",                                                 # a magnetisation
    "sigma_den": "C/m**2",
    "rho_c_0": "C/m**3",
    "A_vec": "T*m",                                             # a vector potential
}
"""The unit of every input name of the Feynman equations, in its usual meaning there."""

_DENSITY = {"n": "1/m**3", "alpha": "m**3"}
"""Clausius-Mossotti (II.11.27, II.11.28): a number density and a polarisability volume."""

EQUATION_UNITS: dict[str, dict[str, str]] = {
    "I.6.2a": {"f": "1"},
    "I.6.2": {"f": "1"},
    "I.6.2b": {"f": "1"},
    "I.8.14": {"d": "m"},
    "I.9.18": {"F": "N"},
    "I.10.7": {"m": "kg"},
    "I.11.19": {"A": "m**2"},            # a dot product of two vectors of lengths
    "I.12.1": {"F": "N"},
    "I.12.2": {"F": "N"},
    "I.12.4": {"Ef": "V/m"},
    "I.12.5": {"F": "N"},
    "I.12.11": {"F": "N"},
    "I.13.4": {"K": "J"},
    "I.13.12": {"U": "J"},
    "I.14.3": {"U": "J"},
    "I.14.4": {"U": "J"},
    "I.15.3x": {"x1": "m"},
    "I.15.3t": {"t1": "s"},
    "I.15.1": {"p": "kg*m/s"},
    "I.16.6": {"v1": "m/s"},
    "I.18.4": {"r": "m"},
    "I.18.12": {"tau": "N*m"},
    "I.18.14": {"L": "J*s"},
    "I.24.6": {"E_n": "J"},
    "I.25.13": {"Volt": "V"},
    "I.26.2": {"theta1": "1"},
    "I.27.6": {"foc": "m"},
    "I.29.4": {"k": "1/m"},
    "I.29.16": {"x": "m"},
    "I.30.3": {"Int": "W/m**2"},
    "I.30.5": {"theta": "1"},
    "I.32.5": {"Pwr": "W"},
    "I.32.17": {"Pwr": "W"},
    "I.34.8": {"omega": "1/s"},
    "I.34.1": {"omega": "1/s"},
    "I.34.14": {"omega": "1/s"},
    "I.34.27": {"E_n": "J"},
    "I.37.4": {"Int": "W/m**2"},
    "I.38.12": {"r": "m"},
    "I.39.1": {"E_n": "J"},
    "I.39.11": {"E_n": "J"},
    "I.39.22": {"pr": "Pa"},
    "I.40.1": {"n": "1/m**3"},
    "I.41.16": {"L_rad": "J/m**2"},      # intensity per unit angular frequency: W/m**2/(1/s)
    "I.43.16": {"v": "m/s"},
    "I.43.31": {"D": "m**2/s"},
    "I.43.43": {"kappa": "W/(m*K)"},
    "I.44.4": {"E_n": "J"},
    "I.47.23": {"c": "m/s"},
    "I.48.2": {"E_n": "J"},
    "I.50.26": {"x": "m"},
    "II.2.42": {"Pwr": "W"},
    "II.3.24": {"flux": "W/m**2"},
    "II.4.23": {"Volt": "V"},
    "II.6.11": {"Volt": "V"},
    "II.6.15a": {"Ef": "V/m"},
    "II.6.15b": {"Ef": "V/m"},
    "II.8.7": {"E_n": "J"},
    "II.8.31": {"E_den": "J/m**3"},
    "II.10.9": {"Ef": "V/m"},
    "II.11.3": {"x": "m"},
    "II.11.17": {"n": "1/m**3"},
    "II.11.20": {"Pol": "C/m**2"},
    "II.11.27": {"Pol": "C/m**2", **_DENSITY},
    "II.11.28": {"theta": "1", **_DENSITY},   # the output is a relative permittivity
    "II.13.17": {"B": "T"},
    "II.13.23": {"rho_c": "C/m**3"},
    "II.13.34": {"j": "A/m**2"},
    "II.15.4": {"E_n": "J"},
    "II.15.5": {"E_n": "J"},
    "II.21.32": {"Volt": "V"},
    "II.24.17": {"k": "1/m"},
    "II.27.16": {"flux": "W/m**2"},
    "II.27.18": {"E_den": "J/m**3"},
    "II.34.2a": {"I": "A"},
    "II.34.2": {"mom": "A*m**2"},
    "II.34.11": {"omega": "1/s"},
    "II.34.29a": {"mom": "A*m**2"},
    "II.34.29b": {"E_n": "J"},
    "II.35.18": {"n": "1/m**3"},
    "II.35.21": {"M": "A/m"},
    "II.36.38": {"f": "1"},
    "II.37.1": {"E_n": "J"},
    "II.38.3": {"F": "N"},
    "II.38.14": {"mu_S": "Pa"},          # a shear modulus
    "III.4.32": {"n": "1"},              # an occupation number
    "III.4.33": {"E_n": "J"},
    "III.7.38": {"omega": "1/s"},
    "III.8.54": {"prob": "1"},
    "III.9.52": {"prob": "1"},
    "III.10.19": {"E_n": "J"},
    "III.12.43": {"L": "J*s"},
    "III.13.18": {"v": "m/s"},
    "III.14.14": {"I": "A"},
    "III.15.12": {"E_n": "J"},
    "III.15.14": {"m": "kg"},
    "III.15.27": {"k": "1/m"},
    "III.17.37": {"f": "1"},
    "III.19.51": {"E_n": "J"},
    "III.21.20": {"j": "A/m**2"},
}
"""Per equation id: the unit of its output (under the output's name) and of the inputs
whose meaning differs from :data:`VARIABLE_UNITS` there."""

INCONSISTENT: dict[str, str] = {}
"""Equations whose formula is dimensionally inconsistent as written, with the reason
(none: every formula checks out with the units above)."""


@lru_cache(maxsize=4)
def _equations(path: Path | None = None) -> dict[str, dict]:
    return {eq["name"]: eq for eq in equations(path)}


def _equation(equation_id: str, path: Path | None = None) -> dict:
    table = _equations(path)
    if equation_id not in table:
        raise ValueError(f"unknown Feynman equation {equation_id!r}; known: {sorted(table)}")
    return table[equation_id]


def units_for(equation_id: str, path: Path | None = None) -> dict[str, str]:
    """The units of one equation's inputs and of its output (under the output's name).

    Parameters
    ----------
    equation_id : str
        The equation's ``Filename``, e.g. ``"I.12.2"``.
    path : Path, optional
        The equation table (default: :func:`feynman.data_dir`'s ``FeynmanEquations.csv``).

    Raises
    ------
    ValueError
        For an unknown equation, an output without a unit, an input without one, or an
        output named like one of the equation's inputs.
    """
    eq = _equation(equation_id, path)
    own = EQUATION_UNITS.get(equation_id, {})
    if eq["output"] not in own:
        raise ValueError(f"Feynman {equation_id}: no unit given for the output "
                         f"{eq['output']!r} in EQUATION_UNITS")
    if eq["output"] in eq["variables"]:
        raise ValueError(f"Feynman {equation_id}: the output {eq['output']!r} is also an "
                         "input")
    out = {}
    for name in eq["variables"]:
        unit = own.get(name, VARIABLE_UNITS.get(name))
        if unit is None:
            raise ValueError(f"Feynman {equation_id}: no unit given for the variable "
                             f"{name!r}")
        out[name] = unit
    out[eq["output"]] = own[eq["output"]]
    return out


def _stray_entries(table: dict[str, dict]) -> list[str]:
    """Entries of the unit tables that name no equation or variable of the file."""
    used = {v for eq in table.values() for v in eq["variables"]}
    stray = [f"VARIABLE_UNITS[{v!r}]: no equation has this input"
             for v in VARIABLE_UNITS if v not in used]
    for name, own in EQUATION_UNITS.items():
        if name not in table:
            stray.append(f"EQUATION_UNITS[{name!r}]: no such equation")
            continue
        known = {*table[name]["variables"], table[name]["output"]}
        stray += [f"EQUATION_UNITS[{name!r}][{v!r}]: not a variable of the equation"
                  for v in own if v not in known]
    stray += [f"INCONSISTENT[{name!r}]: no such equation" for name in INCONSISTENT
              if name not in table]
    return stray


def check_equation(eq: dict, path: Path | None = None) -> dict:
    """One equation's check: the dimension of its formula against its output's unit.

    Returns
    -------
    dict
        ``name``, ``formula``, ``dimension`` (of the formula, as SI text, or None when
        it is inconsistent), ``expected`` (the output's, as SI text), ``consistent``
        (they are equal) and ``listed`` (it is in :data:`INCONSISTENT`).
    """
    units = units_for(eq["name"], path)
    output = units.pop(eq["output"])
    expr = parse_sympy(eq["formula"], variables=list(eq["variables"]),
                       what=f"Feynman formula {eq['name']}")
    dims = {v: parse_unit(u, what=f"Feynman {eq['name']}: unit of {v!r}")
            for v, u in units.items()}
    found = expression_dimension(expr, dims)
    expected = parse_unit(output, what=f"Feynman {eq['name']}: unit of {eq['output']!r}")
    return {"name": eq["name"], "formula": f"{eq['output']} = {eq['formula']}",
            "dimension": None if found is None else format_dimension(found),
            "expected": format_dimension(expected), "consistent": found == expected,
            "listed": eq["name"] in INCONSISTENT}


def check_table(path: Path | None = None) -> dict:
    """Check every equation of the file against the unit tables.

    Returns
    -------
    dict
        ``rows``: :func:`check_equation`'s record of every equation, in file order;
        ``stray``: entries of the tables that name no equation or variable of the file;
        ``ok``: every equation not in :data:`INCONSISTENT` is consistent, every listed one
        is not, and nothing is stray.
    """
    table = _equations(path)
    rows = [check_equation(eq, path) for eq in table.values()]
    stray = _stray_entries(table)
    ok = not stray and all(r["consistent"] != r["listed"] for r in rows)
    return {"rows": rows, "stray": stray, "ok": ok}


def report(result: dict) -> str:
    """A plain-text report of :func:`check_table`'s result."""
    rows = result["rows"]
    good = sum(r["consistent"] for r in rows)
    lines = [f"{good} of {len(rows)} Feynman equations are dimensionally consistent with "
             "their output's unit"]
    for r in rows:
        if r["listed"]:
            state = "still listed, but consistent" if r["consistent"] else "listed"
            lines.append(f"  {r['name']} ({state}): {INCONSISTENT[r['name']]}")
        elif not r["consistent"]:
            shown = r["dimension"] or "inconsistent"
            lines.append(f"  {r['name']}: {r['formula']} has dimension {shown}, the "
                         f"output's unit is {r['expected']}")
    lines += [f"  {s}" for s in result["stray"]]
    lines.append("OK" if result["ok"] else "FAILED")
    return "\n".join(lines)


if __name__ == "__main__":
    outcome = check_table()
    print(report(outcome))
    sys.exit(0 if outcome["ok"] else 1)

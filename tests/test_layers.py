"""Import layering of the symid package, checked on the source (AST), not by importing."""

import ast
from pathlib import Path

import pytest

import symid

ROOT = Path(symid.__file__).resolve().parent
ANYTHING = "*"

# package (or top-level module) -> symid packages it may import (besides itself and _utils)
ALLOWED = {
    "cli": ANYTHING,
    "testing.py": ANYTHING,
    "__init__.py": ANYTHING,
    "__main__.py": ANYTHING,
    "control": {"dynamics", "expr", "data", "systems", "sr", "prior", "integrate.py",
                "learners.py"},
    "learners.py": {"sr", "baselines"},
    "estimation": {"dynamics", "expr"},
    "sampling": {"data", "sr", "dynamics", "systems", "expr"},
    "baselines": {"expr", "dynamics", "prior"},
    "dynamics": {"sr", "prior", "expr", "data", "integrate.py"},
    "systems": {"data", "integrate.py"},
    "sr": {"prior", "expr", "_utils"},
    "prior": {"expr"},
    "metrics": {"expr"},
    "srbench.py": {"sr", "expr", "metrics"},
    "data": set(),
    "integrate.py": set(),
    "expr": set(),
    "_utils": set(),
    "_version.py": set(),
}
ALLOWED["experiments"] = {p for p in ALLOWED if not p.endswith(".py")} | {"integrate.py",
                                                                           "learners.py"}
ALWAYS = {"_utils", "_version.py"}


def _modules():
    return sorted(p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts)


def _unit(path):
    """The layer a module belongs to: its top-level package, or the top-level file name."""
    rel = path.relative_to(ROOT)
    return rel.parts[0] if len(rel.parts) > 1 else rel.name


def _targets(tree):
    """(line, symid unit) for every symid import; the unit ``symid`` is the top package."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "symid":
                    out.append((node.lineno, _unit_of(parts[1:])))
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] != "symid":
                continue
            if len(parts) > 1:
                out.append((node.lineno, _unit_of(parts[1:])))
            else:                                 # from symid import a, b
                for alias in node.names:
                    out.append((node.lineno, _unit_of([alias.name], maybe_attribute=True)))
    return out


def _unit_of(parts, maybe_attribute=False):
    """The unit of module path ``symid.<parts>``; with ``maybe_attribute`` the single name
    may also be something the top package defines (``from symid import __version__``)."""
    if not parts:
        return "symid"
    head = parts[0]
    if (ROOT / f"{head}.py").is_file():
        return f"{head}.py"
    if maybe_attribute and not (ROOT / head).is_dir():
        return "symid"
    return head


def _root_dependencies():
    """Units that the top package ``symid/__init__.py`` imports: importing ``symid``
    from inside a package depends on all of them."""
    tree = ast.parse((ROOT / "__init__.py").read_text())
    return {u for _, u in _targets(tree) if u != "symid"}


MODULES = _modules()
IDS = [str(p.relative_to(ROOT)) for p in MODULES]


def test_always_importable_units_are_leaves():
    for unit in ALWAYS:
        for path in MODULES:
            if _unit(path) == unit:
                targets = {t for _, t in _targets(ast.parse(path.read_text()))}
                assert targets <= {unit}, f"{path}: {targets}"


def test_the_walk_sees_the_package():
    units = {_unit(p) for p in MODULES}
    assert {"expr", "sr", "_utils", "__init__.py"} <= units


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_imports_follow_the_layers(path):
    unit = _unit(path)
    assert unit in ALLOWED, f"{unit!r} is not in the layering table of tests/test_layers.py"
    allowed = ALLOWED[unit]
    if allowed == ANYTHING:
        return
    tree = ast.parse(path.read_text(), filename=str(path))
    bad = []
    for line, target in _targets(tree):
        deps = _root_dependencies() if target == "symid" else {target}
        for dep in deps:
            if dep != unit and dep not in ALWAYS and dep not in allowed:
                bad.append(f"line {line}: {unit} imports {target}"
                           + (f" (-> {dep})" if dep != target else ""))
    assert not bad, f"{path.relative_to(ROOT.parent)}: " + "; ".join(bad)


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_no_relative_imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    relative = [n.lineno for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level]
    assert not relative, f"relative imports at lines {relative}"


# ---------------------------------------------------------- the checker itself
def _violations(unit, source):
    tree = ast.parse(source)
    out = []
    for _, target in _targets(tree):
        deps = _root_dependencies() if target == "symid" else {target}
        out += [d for d in deps if d != unit and d not in ALWAYS and d not in ALLOWED[unit]]
    return out


@pytest.mark.parametrize(("unit", "source", "bad"), [
    ("expr", "import symid.sr", ["sr"]),
    ("expr", "from symid.sr._search import run_sngp", ["sr"]),
    ("expr", "from symid import sr", ["sr"]),
    ("expr", "def f():\n    from symid import SNGPRegressor", ["data", "dynamics", "sr"]),
    ("expr", "from symid.expr import _tree\nfrom symid._utils import _params", []),
    ("expr", "from symid import __version__", ["data", "dynamics", "sr"]),
    ("expr", "from symid._version import __version__", []),
    ("sr", "from symid.expr import parse", []),
    ("prior", "import symid.sr._search", ["sr"]),
    ("systems", "from symid.integrate import rk4", []),
    ("systems", "from symid.expr import parse", ["expr"]),
    ("experiments", "from symid.sr import SNGPRegressor", []),
    ("experiments", "import numpy, os", []),
])
def test_checker_examples(unit, source, bad):
    assert sorted(_violations(unit, source)) == bad

"""Import layering of the symid package, checked on the source (AST), not by importing."""

import ast
from pathlib import Path

import pytest

import symid

ROOT = Path(symid.__file__).resolve().parent
DESIGN = ROOT.parent / "docs" / "design.md"
ANYTHING = "*"
ENTRY_FILES = {"__init__.py": ANYTHING, "__main__.py": ANYTHING}
"""The top package's own files: ``symid/__init__.py`` (the public estimators and models)
and ``symid/__main__.py`` (the CLI) are above every layer."""
ALWAYS = {"_utils", "_version.py"}


def _unit_name(cell: str) -> str:
    """``symid/cli/`` -> ``cli``; ``symid/learners.py`` -> ``learners.py``."""
    return cell.strip().strip("`").removeprefix("symid/").rstrip("/")


def _design_table(text: str) -> dict:
    """The design document's layer table: unit -> the units it may import (or ANYTHING)."""
    start = text.index("| package | concept | may import")
    rows = {}
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[_unit_name(cells[0])] = cells[-1]
    units = set(rows)
    table = {}
    for unit, cell in rows.items():
        if cell == "everything":
            table[unit] = ANYTHING
        elif cell.startswith("everything except"):
            table[unit] = units - {unit} - {n.strip() for n in
                                              cell.removeprefix("everything except").split(",")}
        elif cell == "nothing":
            table[unit] = set()
        else:
            names = {n.strip() for n in cell.split(",")}
            table[unit] = {n if n in units else f"{n}.py" for n in names}
    return table


ALLOWED = {**_design_table(DESIGN.read_text()), **ENTRY_FILES}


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
    assert unit in ALLOWED, f"{unit!r} has no row in the layer table of docs/design.md"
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
    ("expr", "from symid.sr.sngp._search import run_sngp", ["sr"]),
    ("expr", "from symid import sr", ["sr"]),
    ("expr", "def f():\n    from symid import SNGPRegressor", ["data", "dynamics", "sr"]),
    ("expr", "from symid.expr import _tree\nfrom symid._utils import _params", []),
    ("expr", "from symid import __version__", ["data", "dynamics", "sr"]),
    ("expr", "from symid._version import __version__", []),
    ("sr", "from symid.expr import parse", []),
    ("prior", "import symid.sr.sngp._search", ["sr"]),
    ("systems", "from symid.integrate import rk4", []),
    ("systems", "from symid.expr import parse", ["expr"]),
    ("experiments", "from symid.sr import SNGPRegressor", []),
    ("experiments", "import numpy, os", []),
])
def test_checker_examples(unit, source, bad):
    assert sorted(_violations(unit, source)) == bad


def test_the_design_table_names_units_of_the_package():
    units = {_unit(p) for p in MODULES}
    table = _design_table(DESIGN.read_text())
    assert set(table) <= units, f"rows for no unit: {set(table) - units}"
    for unit, allowed in table.items():
        if allowed != ANYTHING:
            assert allowed <= units, f"{unit} may import unknown units {allowed - units}"
    assert units - set(table) - set(ENTRY_FILES) == set(), "units without a row"


def test_the_table_parser():
    text = ("| package | concept | may import (symid units) |\n|---|---|---|\n"
            "| `symid/cli/` | c | everything |\n| `symid/a/` | a | b, x |\n"
            "| `symid/b/` | b | nothing |\n| `symid/x.py` | x | nothing |\n"
            "| `symid/s/` | s | everything except cli |\n\nafter")
    assert _design_table(text) == {"cli": ANYTHING, "a": {"b", "x.py"}, "b": set(),
                                   "x.py": set(), "s": {"a", "b", "x.py"}}


# ---------------------------------------------------------- no import cycles
def _module_name(path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _module_graph() -> dict[str, set[str]]:
    """Module -> the symid modules it imports (at the top or inside functions); an
    ``from pkg import name`` counts ``pkg.name`` when that is a module, else ``pkg``."""
    names = {_module_name(p) for p in MODULES}
    graph = {}
    for path in MODULES:
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name in names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in names:
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    edges.add(sub if sub in names else node.module)
        graph[_module_name(path)] = edges - {_module_name(path)}
    return graph


def _cycle(graph):
    """One import cycle among modules (ignoring edges into packages' ``__init__``), or None."""
    packages = {_module_name(p) for p in MODULES if p.name == "__init__.py"}
    state, stack = {}, []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt in packages:
                continue
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_no_import_cycles_between_modules():
    cycle = _cycle(_module_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


# ---------------------------------------------------------- inside symid.sr
SR_LAYERS = {"core": set(), "sngp": {"core"}, "mggp": {"core"}, "bosngp": {"core", "sngp"}}
"""What each part of ``symid.sr`` may import of the others: the shared core knows no
engine; BOSNGP runs SNGP's mutation kernels with its own acceptance."""


@pytest.mark.parametrize("part", sorted(SR_LAYERS))
def test_sr_engines_share_only_the_core(part):
    bad = []
    for path in sorted((ROOT / "sr" / part).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                parts = node.module.split(".")
                if parts[:2] == ["symid", "sr"]:
                    other = parts[2] if len(parts) > 2 else None
                    if other in SR_LAYERS and other != part and other not in SR_LAYERS[part]:
                        bad.append(f"{path.name}:{node.lineno} imports symid.sr.{other}")
                    if other is None:
                        bad.append(f"{path.name}:{node.lineno} imports the symid.sr package")
    assert not bad, "; ".join(bad)

"""Packages use each other's public names only; tests of a module's internals sit next to it.

A module of symid that imports another package's private module or name fails (export the
name from that package's ``__init__``); so does a test file that imports a private name of
a package without living in that package's folder of ``tests/`` (``tests/sr/`` for
``symid.sr``, ``tests/utils/`` for ``symid._utils``).
"""

import ast
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "benchmarks"))

import layout  # noqa: E402

FOLDER = {"_utils": "utils"}
"""The tests folder of a package, where it is not the package's own name."""


def test_no_private_import_across_packages():
    found = sorted(p.key() for p in layout.private_imports())
    assert not found, ("imports of another package's private module or name (use its public "
                       "names):\n" + "\n".join(found))


def test_a_private_import_is_found(tmp_path):
    pkg = tmp_path / "a"
    pkg.mkdir()
    (tmp_path / "b").mkdir()
    (pkg / "m.py").write_text("from symid.b._x import f\nfrom symid.b import _g, h\n"
                              "from symid.a._y import k\nfrom symid._utils._z import q\n")
    found = sorted(p.key() for p in layout.private_imports(tmp_path))
    assert found == ["a/m.py -> symid.b._x:f", "a/m.py -> symid.b:_g"]


def private_packages(source: str) -> set[str]:
    """The symid packages whose private modules or names ``source`` imports."""
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] != "symid" or len(parts) < 2:
                continue
            private_name = any(a.name.startswith("_") and not a.name.startswith("__")
                               for a in node.names)
            if any(p.startswith("_") for p in parts[2:]) or private_name:
                out.add(parts[1])
    return out


def test_tests_of_internals_sit_in_their_package_folder():
    misplaced = []
    for path in sorted(HERE.rglob("test_*.py")):
        folder = path.parent.name
        for package in private_packages(path.read_text()):
            home = FOLDER.get(package, package)
            if home != folder:
                misplaced.append(f"{path.relative_to(HERE)} imports private names of "
                                 f"symid.{package} (move it to tests/{home}/ or use public "
                                 "names)")
    assert not misplaced, "\n".join(misplaced)


def test_private_packages_of_a_source():
    source = ("from symid.sr.core._front import x\nfrom symid.expr import _opcodes\n"
              "from symid.sr import SNGPRegressor\nfrom symid._utils._params import I\n")
    assert private_packages(source) == {"sr", "expr", "_utils"}

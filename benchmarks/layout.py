"""Figures of the package's layout: what the restructuring (issue 20) is measured by.

Run from the repository root::

    python benchmarks/layout.py             # the tables
    python benchmarks/layout.py --private   # also every private cross-package import

Read from the source (AST), nothing is imported.  Printed:

- lines per package (top-level unit of ``symid/``: a subpackage or a top-level module);
- private cross-package imports: an import, in one unit, of another unit's private
  module (a path component after the unit that starts with ``_``) or of a private name
  (``from symid.x import _name``); ``symid._utils`` is shared by design and not counted;
- imports inside functions (symid's own and third-party ones apart);
- the largest files and the longest function bodies.
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "symid"
SHARED_NAMES = {"_utils", "_version"}   # shared by every package, by design


@dataclass(frozen=True)
class PrivateImport:
    """One import of another unit's private module or name."""

    file: str          # relative to symid/
    line: int
    target: str        # "symid.sr.core._front:build_front"

    def key(self) -> str:
        """``file -> target`` (no line number: stable while code moves inside a file)."""
        return f"{self.file} -> {self.target}"


def modules(root: Path = ROOT) -> list[Path]:
    return sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def unit(rel: Path) -> str:
    """The top-level unit of a path relative to ``symid/``."""
    return rel.parts[0] if len(rel.parts) > 1 else rel.name


def _unit_of(parts: list[str], root: Path = ROOT) -> str | None:
    """The unit of ``symid.<parts>`` (None for the top package itself)."""
    if not parts:
        return None
    return parts[0] if (root / parts[0]).is_dir() else parts[0] + ".py"


def _imports(tree):
    """``(line, module path parts after 'symid', imported names)`` of symid imports."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "symid":
                    yield node.lineno, parts[1:], []
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] == "symid":
                yield node.lineno, parts[1:], [a.name for a in node.names]


def private_imports(root: Path = ROOT) -> list[PrivateImport]:
    """Every private cross-package import (module docstring)."""
    found = []
    for path in modules(root):
        rel = path.relative_to(root)
        here = unit(rel)
        tree = ast.parse(path.read_text(), filename=str(path))
        for line, parts, names in _imports(tree):
            there = _unit_of(parts, root)
            if there is None or there == here or parts[0] in SHARED_NAMES:
                continue
            private_module = any(p.startswith("_") for p in parts[1:])
            private_names = [n for n in names if n.startswith("_")]
            if private_module or private_names:
                shown = names if private_module else private_names
                module = "symid." + ".".join(parts)
                for n in shown or [""]:
                    found.append(PrivateImport(str(rel), line, f"{module}:{n}" if n else module))
    return found


def _parents(tree):
    parent = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            parent[child] = node
    return parent


def _in_function(node, parent) -> bool:
    while node in parent:
        node = parent[node]
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            return True
    return False


def function_imports(root: Path = ROOT) -> Counter:
    """``Counter({"symid": n, "third-party": m})`` of imports inside function bodies."""
    counts = Counter({"symid": 0, "third-party": 0})
    for path in modules(root):
        tree = ast.parse(path.read_text())
        parent = _parents(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom) and _in_function(node, parent):
                name = (node.names[0].name if isinstance(node, ast.Import)
                        else (node.module or ""))
                own = name.split(".")[0] == "symid" or (isinstance(node, ast.ImportFrom)
                                                        and node.level > 0)
                counts["symid" if own else "third-party"] += 1
    return counts


def function_lengths(root: Path = ROOT) -> list[tuple[int, str]]:
    """``(body lines, "file:function")`` of every function, longest first."""
    out = []
    for path in modules(root):
        tree = ast.parse(path.read_text())
        rel = path.relative_to(root)
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                first = node.body[0]
                start = (first.end_lineno + 1 if isinstance(first, ast.Expr)
                         and isinstance(getattr(first, "value", None), ast.Constant)
                         and isinstance(first.value.value, str) and len(node.body) > 1
                         else first.lineno)
                out.append((node.end_lineno - start + 1, f"{rel}:{node.name}"))
    return sorted(out, reverse=True)


def package_lines(root: Path = ROOT) -> Counter:
    lines = Counter()
    for path in modules(root):
        lines[unit(path.relative_to(root))] += len(path.read_text().splitlines())
    return lines


def file_lines(root: Path = ROOT) -> list[tuple[int, str]]:
    return sorted(((len(p.read_text().splitlines()), str(p.relative_to(root)))
                   for p in modules(root)), reverse=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--private", action="store_true", help="list every private import")
    p.add_argument("--top", type=int, default=8)
    args = p.parse_args(argv)
    lines = package_lines()
    print(f"{'package':<20}{'lines':>8}")
    for name, n in sorted(lines.items(), key=lambda kv: -kv[1]):
        print(f"{name:<20}{n:>8}")
    print(f"{'total':<20}{sum(lines.values()):>8}\n")
    private = private_imports()
    by_unit = Counter(unit(Path(pi.file)) for pi in private)
    print(f"private cross-package imports: {len(private)} ("
          + ", ".join(f"{u} {n}" for u, n in by_unit.most_common()) + ")")
    inside = function_imports()
    print(f"imports inside functions: {inside['symid']} of symid, "
          f"{inside['third-party']} third-party\n")
    print("largest files:")
    for n, f in file_lines()[:args.top]:
        print(f"  {n:>5}  {f}")
    print("longest function bodies:")
    for n, f in function_lengths()[:args.top]:
        print(f"  {n:>5}  {f}")
    if args.private:
        print("\nprivate imports:")
        for pi in private:
            print(f"  {pi.file}:{pi.line}  {pi.target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

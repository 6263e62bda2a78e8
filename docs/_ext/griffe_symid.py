"""A griffe extension for symid's API pages: the docstrings as the running code shows them.

Two rewrites of the docstrings griffe reads from the source, done once the ``symid``
package is loaded and before mkdocstrings parses any of them:

- ``.. shared:: NAME, OTHER`` lines of the SR estimators become the shared numpydoc
  entries, as ``symid.sr.core._docs.shared_docs`` does when the class is defined;
- Sphinx roles (``:class:`X```, ``:func:`~a.b```, ``:meth:`select```, ...) become
  links to the page that documents the object.  An object is documented once, under the
  first module of ``API_MODULES`` that exports it (the reference pages follow the same
  order and leave out the names an earlier page documents).  A role whose target is not
  on any page (a private module, say) stays as code; the links are *optional* autorefs,
  so a target that the pages do not render never fails the strict build;
- the citation markers of References sections (``.. [1] A. Author, ...``) become a plain
  ``[1]``.
"""

from __future__ import annotations

import re
import textwrap

import griffe

from symid.sr.core._docs import ENTRIES

API_MODULES = (
    "symid", "symid.sr", "symid.dynamics", "symid.data", "symid.prior", "symid.sampling",
    "symid.control", "symid.mbrl", "symid.estimation", "symid.systems", "symid.experiments",
    "symid.baselines", "symid.expr", "symid.metrics", "symid.learners", "symid.integrate",
)
"""The modules of the reference pages, in the order of the navigation."""

_SHARED = re.compile(r"^\.\. shared:: ([\w, ]+)$", re.M)
_CITATION = re.compile(r"^\.\. \[(\w+)\]\s+", re.M)
_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):"
                   r"`(~?)([\w.]+)(\(\))?`")


def _shared_entries(match: re.Match) -> str:
    names = [name.strip() for name in match.group(1).split(",")]
    return "\n".join(textwrap.dedent(ENTRIES[name]) for name in names)


def _target(obj: griffe.Object | griffe.Alias) -> griffe.Object | None:
    try:
        return obj.final_target if obj.is_alias else obj
    except (griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def public_paths(pkg: griffe.Module) -> dict[str, str]:
    """Canonical path -> the identifier under which the reference pages render it."""
    paths: dict[str, str] = {}
    for name in API_MODULES:
        module = pkg if name == pkg.path else pkg[name.removeprefix(pkg.path + ".")]
        paths.setdefault(module.path, name)
        if module.exports is not None:
            exported = [str(export) for export in module.exports]
        else:
            exported = [key for key, member in module.members.items() if member.is_public]
        for key in exported:
            target = _target(module.members[key]) if key in module.members else None
            if target is not None:
                paths.setdefault(target.path, f"{name}.{key}")
    return paths


class SymidDocstrings(griffe.Extension):
    """Expand the shared entries and turn Sphinx roles into optional cross-references."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs) -> None:
        """Rewrite every docstring of the ``symid`` package once it is loaded."""
        if pkg.path != "symid":
            return
        self._pkg = pkg
        self._public = public_paths(pkg)
        for obj in _objects(pkg):
            if obj.docstring is not None:
                text = _SHARED.sub(_shared_entries, obj.docstring.value)
                text = _CITATION.sub(r"\\[\1\\] ", text)
                obj.docstring.value = _ROLE.sub(lambda m, o=obj: self._link(m, o), text)

    def _link(self, match: re.Match, obj: griffe.Object) -> str:
        short, name, call = match.groups()
        shown = (name.rsplit(".", 1)[-1] if short else name) + (call or "")
        public = self._public_path(self._resolve(name, obj))
        if public is None:
            return f"`{shown}`"
        return f'<autoref identifier="{public}" optional><code>{shown}</code></autoref>'

    def _resolve(self, name: str, obj: griffe.Object) -> str | None:
        """The canonical path that ``name`` means in the docstring of ``obj``."""
        head, _, rest = name.partition(".")
        if head == "symid":
            return self._canonical(name)
        scope: griffe.Object | None = obj
        while scope is not None:
            members = scope.all_members if scope.is_class else scope.members
            if head in members:
                target = _target(members[head])
                if target is None:
                    return None
                return target.path + (f".{rest}" if rest else "")
            scope = scope.parent
        return None

    def _canonical(self, path: str) -> str | None:
        """``path`` with its longest importable prefix replaced by the canonical one."""
        parts = path.split(".")
        for n in range(len(parts), 0, -1):
            try:
                found = self._pkg.modules_collection[".".join(parts[:n])]
            except KeyError:
                continue
            target = _target(found)
            if target is None:
                return None
            return ".".join([target.path, *parts[n:]])
        return None

    def _public_path(self, path: str | None) -> str | None:
        """The rendered identifier of a canonical path: its longest mapped prefix."""
        if path is None:
            return None
        parts = path.split(".")
        for n in range(len(parts), 0, -1):
            prefix = ".".join(parts[:n])
            if prefix in self._public:
                return ".".join([self._public[prefix], *parts[n:]])
        return None


def _objects(obj: griffe.Object):
    """``obj`` and every object defined in it (aliases left out: they are rewritten where
    their target is defined)."""
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)

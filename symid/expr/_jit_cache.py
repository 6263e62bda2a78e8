"""Keep numba's on-disk cache of symid's kernels consistent with their sources.

numba (``cache=True``) revalidates a cached function only against the file
that defines it.  A kernel that calls a compiled function from another file
(``run_generations`` -> ``apply_op`` -> ``sin_into``) therefore keeps running
the old callee after that file changed -- silently different numbers.  A
release install never edits files in place, but a checkout or an editable
install does.  At import, symid hashes the sources of its compiled packages
and, when the hash differs from the one recorded beside the cache, deletes
symid's cache files so that every kernel is compiled afresh once.

Only the cache next to the sources is managed; a cache that the user moved
elsewhere with ``NUMBA_CACHE_DIR`` is left to the user.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_PACKAGES = ("expr", "sr")
_STAMP = "symid-kernels.sha256"


def _sources(root: Path) -> list[Path]:
    """The compiled packages' modules, subpackages included (an engine's kernels)."""
    return sorted(p for pkg in _PACKAGES for p in (root / pkg).rglob("*.py")
                  if "__pycache__" not in p.parts)


def source_hash(root: Path) -> str:
    """SHA-256 over the compiled packages' sources (names and bytes)."""
    digest = hashlib.sha256()
    for path in _sources(root):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def ensure_fresh_cache(root: Path | None = None) -> bool:
    """Delete symid's numba cache files if its sources changed since they were made.

    Returns True when stale files were removed.  Never raises on a read-only
    installation: the cache then cannot be written next to the sources anyway.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    root = root or Path(__file__).resolve().parent.parent
    try:
        current = source_hash(root)
        stamp = root / "__pycache__" / _STAMP
        if stamp.exists() and stamp.read_text().strip() == current:
            return False
        removed = False
        for pkg in _PACKAGES:
            for cached in (root / pkg).rglob("__pycache__/*.nb[ic]"):
                cached.unlink(missing_ok=True)
                removed = True
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(current + "\n")
        return removed
    except OSError:
        return False

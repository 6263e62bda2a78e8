"""The numba cache is dropped when any kernel source changes, subpackages included."""

from symid.expr._jit_cache import _STAMP, ensure_fresh_cache, source_hash


def _tree(root):
    for rel in ("expr/_kernels.py", "sr/core/_lstsq.py", "sr/sngp/_kernels.py"):
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"# {rel}\n")
    return root


def test_a_change_in_an_engine_subpackage_changes_the_hash(tmp_path):
    root = _tree(tmp_path)
    before = source_hash(root)
    (root / "sr" / "sngp" / "_kernels.py").write_text("# changed\n")
    assert source_hash(root) != before


def test_stale_cache_files_of_subpackages_are_removed(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)   # a moved cache is the user's
    root = _tree(tmp_path)
    cached = root / "sr" / "sngp" / "__pycache__" / "_kernels.run-1.py311.nbi"
    cached.parent.mkdir()
    cached.write_text("stale")
    assert ensure_fresh_cache(root) is True     # no stamp yet: the cache is not trusted
    assert not cached.exists() and (root / "__pycache__" / _STAMP).is_file()
    cached.write_text("fresh")
    assert ensure_fresh_cache(root) is False    # same sources: kept
    assert cached.exists()
    (root / "sr" / "core" / "_lstsq.py").write_text("# changed\n")
    assert ensure_fresh_cache(root) is True
    assert not cached.exists()

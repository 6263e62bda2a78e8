"""No new import of another package's private module or name (the debt is listed).

``tests/data/private_imports.txt`` lists the private cross-package imports that exist;
issue 20 removes them.  The test fails on an import that is not on the list (use the
package's public names, or export the name from its ``__init__``) and on a listed import
that is gone (take it off the list, so the list only shrinks).
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
LIST = HERE / "data" / "private_imports.txt"
sys.path.insert(0, str(HERE.parent / "benchmarks"))

import layout  # noqa: E402


def _listed() -> set[str]:
    return {line.strip() for line in LIST.read_text().splitlines()
            if line.strip() and not line.startswith("#")}


def test_no_new_private_import_across_packages():
    new = sorted({p.key() for p in layout.private_imports()} - _listed())
    assert not new, ("imports of another package's private module or name (use its public "
                     "names):\n" + "\n".join(new))


def test_the_list_of_private_imports_only_shrinks():
    gone = sorted(_listed() - {p.key() for p in layout.private_imports()})
    assert not gone, ("no longer imported: take them off tests/data/private_imports.txt:\n"
                      + "\n".join(gone))


def test_a_private_import_is_found(tmp_path):
    pkg = tmp_path / "a"
    pkg.mkdir()
    (tmp_path / "b").mkdir()
    (pkg / "m.py").write_text("from symid.b._x import f\nfrom symid.b import _g, h\n"
                              "from symid.a._y import k\nfrom symid._utils._z import q\n")
    found = sorted(p.key() for p in layout.private_imports(tmp_path))
    assert found == ["a/m.py -> symid.b._x:f", "a/m.py -> symid.b:_g"]


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit("usage: python tests/test_private_imports.py --record")
    keys = sorted({p.key() for p in layout.private_imports()})
    head = [line for line in LIST.read_text().splitlines() if line.startswith("#")]
    LIST.write_text("\n".join(head + keys) + "\n")
    print(f"{len(keys)} private imports listed in {LIST}")

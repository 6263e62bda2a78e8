"""Optional dependencies: every missing one is named with the extra that installs it."""

import sys

import pytest

from symid._utils._optional import EXTRAS, require


@pytest.mark.parametrize("package", sorted(EXTRAS))
def test_a_missing_optional_package_names_its_extra(package, monkeypatch):
    monkeypatch.setitem(sys.modules, package, None)     # import of it fails
    with pytest.raises(ImportError) as info:
        require(package, "this feature needs")
    assert str(info.value) == (f'this feature needs {package}: pip install '
                               f'"symid[{EXTRAS[package]}]"')


def test_an_installed_optional_package_is_returned():
    assert require("gymnasium", "x needs").__name__ == "gymnasium"


def test_only_known_optional_packages_are_required():
    with pytest.raises(ValueError, match="'numpy' is not an optional dependency"):
        require("numpy", "x needs")


def test_every_extra_is_declared_in_the_project():
    import tomllib
    from pathlib import Path

    meta = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    declared = meta["project"]["optional-dependencies"]
    assert set(EXTRAS.values()) <= set(declared)


def test_no_module_hand_rolls_its_install_hint():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "symid"
    hand_rolled = [str(p.relative_to(root)) for p in root.rglob("*.py")
                   if p.name != "_optional.py" and "raise ImportError(" in p.read_text()]
    assert hand_rolled == []

"""symid is a typed package (PEP 561): it ships ``py.typed`` and mypy passes over it.

The mypy run uses the project's settings (``[tool.mypy]`` of ``pyproject.toml``).  It is
skipped where mypy is not installed, unless ``SYMID_REQUIRE_MYPY=1`` (CI) makes a missing
mypy a failure.
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

import symid

ROOT = Path(__file__).resolve().parents[1]


def test_the_package_ships_py_typed():
    assert (Path(symid.__file__).parent / "py.typed").is_file()


def test_mypy_passes_over_the_package():
    if importlib.util.find_spec("mypy") is None:
        if os.environ.get("SYMID_REQUIRE_MYPY") == "1":
            pytest.fail("SYMID_REQUIRE_MYPY=1 but mypy is not installed (pip install mypy)")
        pytest.skip("mypy is not installed")
    if not (ROOT / "pyproject.toml").is_file() or not (ROOT / "symid").is_dir():
        pytest.skip("not a source checkout: no pyproject.toml and symid/ beside tests/")
    done = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    errors = [line for line in done.stdout.splitlines() if ": error:" in line]
    assert done.returncode == 0, (f"mypy exited with {done.returncode}, {len(errors)} error(s):\n"
                                  + "\n".join(errors or [done.stdout, done.stderr]))

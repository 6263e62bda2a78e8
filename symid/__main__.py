"""``python -m symid``."""

from symid.cli import run

run()

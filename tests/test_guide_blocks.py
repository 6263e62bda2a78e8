"""What a reader copies from the user guide works: every ``python`` block of
``docs/guide/*.md`` runs as printed, a script of its own in an empty folder, with the claims of
its hidden ``<!-- check: ... -->`` comments (the machinery of ``tests/test_readme.py``; a file
of its own so that a second test worker takes it)."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_readme import blocks, run_block

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide"
PAGES = sorted(GUIDE.glob("*.md"))
BLOCKS = [(page, b) for page in PAGES for b in blocks(page.read_text(encoding="utf-8"),
                                                       "python")]


def test_the_guide_has_blocks():
    assert len(PAGES) >= 10 and len(BLOCKS) >= 10


@pytest.mark.parametrize("page, block", BLOCKS,
                         ids=[f"{p.stem}-line{b.line}" for p, b in BLOCKS])
def test_guide_block_runs(page, block, tmp_path):
    run_block(block, tmp_path, f"{page.name}, block at line {block.line}")

"""Variable names usable in equations."""

from __future__ import annotations

import keyword
import re

from symid.expr._functions import FUNCTIONS

_RESERVED = {name for name in FUNCTIONS if name.isidentifier()}


def sanitize_names(names) -> list[str]:
    """Make names usable as variables in equations: identifiers, unique, no function names.

    ``"pos x"`` becomes ``"pos_x"``, ``"sin"`` becomes ``"_sin"``, ``"0"``
    becomes ``"_0"``; a name that is already fine is kept.
    """
    out: list[str] = []
    for raw in names:
        name = re.sub(r"\W", "_", str(raw))
        if not name or name[0].isdigit() or keyword.iskeyword(name) or name in _RESERVED:
            name = "_" + name
        base, i = name, 1
        while name in out:
            name = f"{base}_{i}"
            i += 1
        out.append(name)
    return out

"""JSON persistence of symid objects, without pickle.

Every saved file is one JSON object with a ``format`` marker, the ``kind`` of
object and the format version; :func:`load` dispatches on ``kind`` to the
loader that the kind registered.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from symid._version import __version__

FORMAT = "symid"
FORMAT_VERSION = 1

_LOADERS: dict[str, Callable[[dict], object]] = {}


def register_kind(kind: str, loader: Callable[[dict], object]) -> None:
    """Register the function that rebuilds objects of ``kind`` from their dict."""
    _LOADERS[kind] = loader


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item") and callable(value.item):
        return _jsonable(value.item())
    return value


def write_json(path, kind: str, payload: dict) -> None:
    """Write ``payload`` as a symid JSON file of the given ``kind``."""
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": kind,
           "symid_version": __version__}
    doc.update(_jsonable(payload))
    Path(path).write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")


def load(path):
    """Load any saved symid object (a model, for now) from a JSON file.

    Parameters
    ----------
    path : str or path-like

    Raises
    ------
    ValueError
        If the file is not valid JSON, not a symid file, or of an unknown kind.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"no such model file: {path}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not a symid file (no \"format\": \"symid\" field)")
    if doc.get("format_version", 0) > FORMAT_VERSION:
        raise ValueError(f"{path}: format version {doc['format_version']} is newer than "
                         f"this symid understands ({FORMAT_VERSION}); upgrade symid")
    kind = doc.get("kind")
    if kind not in _LOADERS:
        raise ValueError(f"{path}: unknown kind {kind!r}; known kinds: {sorted(_LOADERS)}")
    try:
        return _LOADERS[kind](doc)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: invalid {kind} description: {exc}") from None

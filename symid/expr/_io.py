"""JSON persistence of symid objects, without pickle.

Every saved file is one JSON object with a ``format`` marker, the ``kind`` of
object and the format version; :func:`load` dispatches on ``kind`` to the
loader that the kind registered.
"""

from __future__ import annotations

import errno
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import overload

from symid._version import __version__

FORMAT = "symid"
FORMAT_VERSION = 1

_LOADERS: dict[str, Callable[[dict], object]] = {}


def register_kind(kind: str, loader: Callable[[dict], object]) -> None:
    """Register the function that rebuilds objects of ``kind`` from their dict."""
    _LOADERS[kind] = loader


def _jsonable(value, text_non_finite: bool = True):
    """Plain JSON values (numpy scalars and arrays, tuples, keys as text); non-finite
    floats become the strings ``'nan'``, ``'inf'`` unless ``text_non_finite`` is false."""
    if isinstance(value, float) and not math.isfinite(value) and text_non_finite:
        return repr(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v, text_non_finite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, text_non_finite) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):
        return _jsonable(value.tolist(), text_non_finite)
    if hasattr(value, "item") and callable(value.item):
        return _jsonable(value.item(), text_non_finite)
    return value


def write_json(path, kind: str, payload: dict) -> None:
    """Write ``payload`` as a symid JSON file of the given ``kind``.

    Raises
    ------
    ValueError
        If a number of the model is NaN or infinite (naming its key): :func:`load`
        refuses such files, so symid never writes one.  Free-form ``metadata`` may hold
        them; they are written as the strings ``'nan'``, ``'inf'``.
    """
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": kind,
           "symid_version": __version__}
    plain = _jsonable(payload, text_non_finite=False)
    bad = _non_finite(plain, skip="metadata")
    doc.update(_jsonable(plain))
    if bad is not None:
        raise ValueError(f"cannot save the {kind}: {bad} is not a finite number")
    Path(path).write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")


def _non_finite(doc, skip: str | None = None) -> str | None:
    """The key path of the first non-finite number in a parsed JSON value, if any
    (iterative, so a deeply nested file cannot exhaust the stack); values under a key
    named ``skip`` are not looked at."""
    stack = [("", doc)]
    while stack:
        where, value = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            return where or "(top level)"
        if isinstance(value, dict):
            stack += [(f"{where}.{k}" if where else str(k), v)
                      for k, v in reversed(list(value.items())) if k != skip]
        elif isinstance(value, list):
            stack += [(f"{where}[{i}]", v) for i, v in reversed(list(enumerate(value)))]
    return None


def _check_version(doc: dict) -> None:
    version = doc.get("format_version")
    if "format_version" not in doc:
        raise ValueError("no format_version (symid writes \"format_version\": "
                         f"{FORMAT_VERSION})")
    if isinstance(version, bool) or not isinstance(version, int):
        raise ValueError(f"format_version must be an integer, got {version!r}")
    if version < 1:
        raise ValueError(f"format_version must be >= 1, got {version}")
    if version > FORMAT_VERSION:
        raise ValueError(f"format version {version} is newer than this symid understands "
                         f"({FORMAT_VERSION}); upgrade symid")


def _read(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"no such model file: {path}") from None
    except IsADirectoryError:
        raise IsADirectoryError(errno.EISDIR, "is a directory, not a model file",
                                str(path)) from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text (UTF-8) file, so not a symid model") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:
        raise ValueError(f"{path}: JSON nested too deeply to be a symid file") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not a symid file (no \"format\": \"symid\" field)")
    bad = _non_finite(doc)
    if bad is not None:  # NaN / Infinity literals, or 1e309 that overflowed to inf
        raise ValueError(f"{path}: {bad} is not a finite number (NaN, Infinity or too large "
                         "for a float); symid never writes such numbers")
    try:
        _check_version(doc)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return doc


def load(path):
    """Load any saved symid object (a model, for now) from a JSON file.

    The file is validated, not trusted: every number must be finite, the
    ``format_version`` an integer this symid understands, and each kind's loader
    checks its keys, types and values.

    Parameters
    ----------
    path : str or path-like

    Raises
    ------
    ValueError
        If the file is not valid JSON, not a symid file, of an unknown kind, or does
        not describe a valid object; the message names the offending key.
    FileNotFoundError, IsADirectoryError
        If there is no file at ``path``.
    """
    path = Path(path)
    doc = _read(path)
    kind = doc.get("kind")
    if not isinstance(kind, str) or kind not in _LOADERS:
        raise ValueError(f"{path}: unknown kind {kind!r}; known kinds: {sorted(_LOADERS)}")
    try:
        return _LOADERS[kind](doc)
    except (KeyError, TypeError, ValueError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise ValueError(f"{path}: invalid {kind} description: {what}") from None


# ---------------------------------------------------------------- field checks
# Loaders use these to read a dict parsed from JSON; ``where`` is the key path of the
# dict in the file (e.g. ``"models.x.model."``) so that an error names the full key.
_MISSING = object()


def _get(doc, key: str, where: str, default=_MISSING):
    if not isinstance(doc, dict):
        raise ValueError(f"{where.rstrip('.') or 'the file'} must be an object, got "
                         f"{type(doc).__name__}")
    if key in doc:
        return doc[key]
    if default is _MISSING:
        raise ValueError(f"{where}{key} is missing")
    return default


@overload
def get_number(doc: dict, key: str, where: str = "") -> float: ...
@overload
def get_number(doc: dict, key: str, where: str, default: float | None) -> float | None: ...
def get_number(doc, key, where="", default=_MISSING):
    """``doc[key]`` as a finite float (a JSON number, not text, not true/false)."""
    value = _get(doc, key, where, default)
    if value is None and default is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value):
        raise ValueError(f"{where}{key} must be a finite number, got {value!r}")
    return float(value)


def get_numbers(doc: dict, key: str, where: str = "") -> list[float]:
    """``doc[key]`` as a list of finite floats."""
    value = _get(doc, key, where)
    if not isinstance(value, list):
        raise ValueError(f"{where}{key} must be a list of numbers, got {value!r}")
    return [get_number({key: v}, key, where) for v in value]


def get_string(doc: dict, key: str, where: str = "", default=_MISSING) -> str:
    """``doc[key]`` as a string."""
    value = _get(doc, key, where, default)
    if not isinstance(value, str):
        raise ValueError(f"{where}{key} must be a string, got {value!r}")
    return value


@overload
def get_strings(doc: dict, key: str, where: str = "") -> list[str]: ...
@overload
def get_strings(doc: dict, key: str, where: str, default: list[str] | None) -> list[str] | None:
    ...
def get_strings(doc, key, where="", default=_MISSING):
    """``doc[key]`` as a list of strings (``None`` only when that is the default)."""
    value = _get(doc, key, where, default)
    if value is None and default is None:
        return None
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{where}{key} must be a list of strings, got {value!r}")
    return list(value)


@overload
def get_mapping(doc: dict, key: str, where: str = "") -> dict: ...
@overload
def get_mapping(doc: dict, key: str, where: str, default: dict | None) -> dict | None: ...
def get_mapping(doc, key, where="", default=_MISSING):
    """``doc[key]`` as a dict (``None`` only when that is the default)."""
    value = _get(doc, key, where, default)
    if value is None and default is None:
        return None
    if not isinstance(value, dict):
        raise ValueError(f"{where}{key} must be an object (a mapping), got {value!r}")
    return value


def check_keys(doc: dict, known, where: str) -> None:
    """Refuse keys of ``doc`` that are not ``known``."""
    unknown = sorted(set(doc) - set(known))
    if unknown:
        raise ValueError(f"{where.rstrip('.')} has unknown key(s) {unknown}; known: "
                         f"{sorted(known)}")

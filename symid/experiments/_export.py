"""Export of a store's runs to CSV or Parquet (``symid runs --export``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from symid._utils._optional import require

__all__ = ["write_runs"]


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _kind(value) -> str:
    if isinstance(value, str | bool):
        return type(value).__name__
    return "number" if isinstance(value, int | float) else "json"


def write_runs(frame: pd.DataFrame, path) -> None:
    """Write ``frame`` (a store's ``frame(model=True)``) as ``.csv`` or ``.parquet``.

    Columns that mix strings, booleans and numbers, or hold lists and dicts, are
    written as text: JSON for the values that are not strings.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise ValueError(f"export writes .csv or .parquet files, not {path.name!r}")
    out = frame.copy()
    for name in out.columns[out.dtypes.map(pd.api.types.is_object_dtype)]:
        kinds = {_kind(v) for v in out[name] if not _missing(v)}
        if len(kinds) > 1 or "json" in kinds:
            out[name] = [v if isinstance(v, str) else None if _missing(v) else json.dumps(v)
                         for v in out[name]]
    if suffix == ".csv":
        out.to_csv(path, index=False)
        return
    require("pyarrow", "Parquet files need")
    out.to_parquet(path, index=False)

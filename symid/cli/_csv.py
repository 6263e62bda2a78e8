"""Tables read by ``symid fit``: checked against the file they came from.

A row of the DataFrame is reported by its line number in the CSV file (the header
is line 1), never by a position after shuffling or sorting.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symid.cli._common import UserError

PARQUET = (".parquet", ".pq")
LOGS = (".mcap", ".bag")
"""Suffixes of robot logs (MCAP, ROS 1 bags); a ROS 2 bag is a folder with a metadata.yaml."""


@dataclass(frozen=True)
class LogFile:
    """A robot log given to ``symid fit``: its signals are read by the specs of
    ``--states/--inputs/--outputs`` (see ``symid.cli._dynamic``), not as a table's
    columns, so any use of it as a table is a :class:`UserError`."""

    path: Path

    def __getattr__(self, name):
        if name.startswith("_"):   # copy, pickle, rich and hasattr() probe such names
            raise AttributeError(name)
        raise UserError(f"{self.path} is a robot log: fit a dynamic model of its signals with "
                        "--states name=/topic.field,... (and --inputs, --outputs); --target "
                        "fits a column of a CSV or Parquet table")


def is_log(path: Path) -> bool:
    """An ``.mcap`` or ``.bag`` file, or a ROS 2 bag folder (it has a ``metadata.yaml``)."""
    path = Path(path)
    return (path.suffix.lower() in LOGS
            or (path.is_dir() and (path / "metadata.yaml").is_file()))


def read_csv(path: Path):
    """A CSV file (or a Parquet file, by its extension) as a DataFrame, with at least one
    data row and no column name twice; a robot log (:func:`is_log`) as a :class:`LogFile`."""
    import pandas as pd

    path = Path(path)
    if not path.exists():
        raise UserError(f"no such file: {path}")
    if is_log(path):
        return LogFile(path)
    if path.is_dir():
        raise UserError(f"{path} is a directory; give a CSV file (or a robot log: an .mcap "
                        "or .bag file, or a ROS 2 bag folder with a metadata.yaml)")
    if path.suffix.lower() in PARQUET:
        frame = _read_parquet(path)
    else:
        _check_header(path)
        try:
            frame = pd.read_csv(path)
        except pd.errors.EmptyDataError:
            raise UserError(f"{path} is empty: no header line and no data rows") from None
        except (pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise UserError(f"{path}: cannot read as CSV: {exc}") from None
    if len(frame) == 0:
        raise UserError(f"{path} has no data rows (only the header "
                        f"{[str(c) for c in frame.columns]})")
    return frame


def _read_parquet(path: Path):
    from symid.data import read_parquet

    try:
        return read_parquet(path)
    except ImportError as exc:
        raise UserError(str(exc)) from None


def _header(path: Path) -> list[str]:
    with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:
        for row in csv.reader(f):
            if row:
                return row
    return []


def _check_header(path: Path) -> None:
    """Refuse a column name used twice (pandas would silently rename it ``x.1``)."""
    try:
        header = _header(path)
    except csv.Error as exc:
        raise UserError(f"{path}: cannot read the header line as CSV: {exc}") from None
    seen: dict[str, int] = {}
    for j, name in enumerate(header, start=1):
        if name in seen and name.strip():
            raise UserError(f"{path}: column name {name!r} appears twice in the header "
                            f"(columns {seen[name]} and {j}); rename one of them")
        seen.setdefault(name, j)


def file_lines(path: Path, rows) -> list[int]:
    """Line numbers in ``path`` (1-based, the header is line 1) of data rows given by
    their 0-based positions in the DataFrame that :func:`read_csv` returned.

    Blank lines (which pandas skips) and quoted line breaks are counted; a CSV file that
    does not scan as pandas read it gets the position plus 2.  For a Parquet file: the
    1-based row number.
    """
    rows = [int(r) for r in rows]
    if Path(path).suffix.lower() in PARQUET:
        return [r + 1 for r in rows]
    starts: list[int] = []
    try:
        with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:
            reader, line, header = csv.reader(f), 0, False
            for record in reader:
                first, line = line + 1, reader.line_num
                if record:
                    if header:
                        starts.append(first)
                    header = True
    except csv.Error:
        starts = []
    if any(r >= len(starts) for r in rows):
        return [r + 2 for r in rows]
    return [starts[r] for r in rows]


def where(path: Path, rows, limit: int = 5) -> str:
    """``"line 7"`` or ``"lines 7, 9, 12, ..."`` of data rows (positions), for messages."""
    rows = list(rows)
    lines = file_lines(path, rows[:limit])
    text = ", ".join(str(n) for n in lines) + (", ..." if len(rows) > limit else "")
    kind = "row" if Path(path).suffix.lower() in PARQUET else "line"
    return f"{kind}{'s' if len(rows) > 1 else ''} {text}"


def non_finite_rows(frame, columns) -> tuple[np.ndarray, dict[str, int]]:
    """Positions of rows with a NaN, infinite or empty cell in ``columns``, and the
    count per column that has any."""
    values = frame[list(columns)].to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    per = {str(c): int(n) for c, n in zip(columns, bad.sum(axis=0), strict=True) if n}
    return np.flatnonzero(bad.any(axis=1)), per


def check_finite(frame, columns, path: Path, drop_nan: bool):
    """``frame`` without its rows that have NaN, infinite or empty cells in ``columns``
    (with ``drop_nan``, saying how many), or a :class:`UserError` naming their lines."""
    from symid.cli._common import out

    rows, per = non_finite_rows(frame, columns)
    if rows.size == 0:
        return frame
    if not drop_nan:
        cols = ", ".join(f"{c!r} ({n} row(s))" for c, n in per.items())
        raise UserError(f"{path}: NaN, infinite or empty values in {rows.size} row(s), at "
                        f"{where(path, rows)}, in column(s) {cols}; --drop-nan drops those "
                        "rows")
    if rows.size == len(frame):
        raise UserError(f"{path}: every row has a NaN, infinite or empty value in "
                        f"{list(per)}; nothing is left to fit")
    out.print(f"dropped {rows.size} of {len(frame)} row(s) with NaN, infinite or empty "
              f"values ({where(path, rows)})")
    keep = np.ones(len(frame), dtype=bool)
    keep[rows] = False
    return frame[keep]


def check_variable_names(columns, path: Path) -> None:
    """Refuse two columns whose names become the same variable in an equation."""
    from symid.expr import sanitize_names

    seen: dict[str, str] = {}
    for name in (str(c) for c in columns):
        var = sanitize_names([name])[0]
        if var in seen and seen[var] != name:
            raise UserError(f"{path}: columns {seen[var]!r} and {name!r} would both be the "
                            f"variable {var!r} in an equation; rename one of them")
        seen.setdefault(var, name)

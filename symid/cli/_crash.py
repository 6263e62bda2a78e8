"""The last line of defence of the ``symid`` command: an unexpected exception is a bug.

A user error (bad data, a bad option, a missing file) is reported in one line with
exit code :data:`EXIT_USAGE`.  Anything else is a bug in symid: the user gets one line
that says so and where the full traceback was written, and exit code
:data:`EXIT_BUG` (``EX_SOFTWARE`` of ``sysexits.h``).  ``symid --debug`` (or the
environment variable ``SYMID_DEBUG=1``) shows the traceback instead.
"""

from __future__ import annotations

import datetime
import os
import sys
import tempfile
import traceback
from pathlib import Path

EXIT_USAGE = 2
EXIT_BUG = 70
DEBUG_ENV = "SYMID_DEBUG"


def debug_from_env() -> bool:
    """Whether ``SYMID_DEBUG`` asks for tracebacks (any value but empty, 0, false, no)."""
    return os.environ.get(DEBUG_ENV, "").strip().lower() not in ("", "0", "false", "no")


def log_dirs() -> list[Path]:
    """Where crash logs go, first choice first: the user's cache, then the temp dir."""
    cache = os.environ.get("XDG_CACHE_HOME") or (
        os.environ.get("LOCALAPPDATA") if sys.platform == "win32" else None)
    base = Path(cache) if cache else Path.home() / ".cache"
    return [base / "symid" / "crash", Path(tempfile.gettempdir()) / "symid-crash"]


def write_log(exc: BaseException, argv) -> Path | None:
    """Write the traceback of ``exc`` to a new, timestamped log file; its path (or None)."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    text = ("symid command: " + " ".join(["symid", *map(str, argv or sys.argv[1:])]) + "\n"
            + "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))
    for folder in log_dirs():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"symid-{stamp}-{os.getpid()}.log"
            path.write_text(text)
        except OSError:
            continue
        return path
    return None


def bug_message(exc: BaseException, log: Path | None) -> str:
    """The one line a user sees for an unexpected exception."""
    where = (f"the full traceback is in {log}" if log is not None
             else "the traceback could not be written to a log file")
    first = (str(exc).strip().splitlines() or [""])[0]
    what = f"{type(exc).__name__}: {first}" if first else type(exc).__name__
    return (f"internal error (a bug in symid, not in your input): {what}; {where}; "
            "please report it, and run with --debug to see the traceback here")

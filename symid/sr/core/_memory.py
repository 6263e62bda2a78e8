"""Memory of a search, estimated before it allocates, and the error when it would not fit.

The caches of the SR engines hold one row of values per node (SNGP), gene (MGGP) or
model node (BOSNGP) and per sample the search works on, so they scale with the
population times the rows.  The rows are bounded by ``max_search_samples`` (see
:mod:`symid.sr.core._working_set`); what is left is checked here: each engine estimates its
bytes from its settings, and a fit that would need more than the memory the machine has
available raises :class:`InsufficientMemoryError`, naming the numbers and the
parameters that lower them, instead of being killed by the system.
"""

from __future__ import annotations

import os

MEMORY_SHARE = 0.9
"""Largest share of the available memory a fit may plan to use."""


class InsufficientMemoryError(MemoryError, ValueError):
    """A fit would need more memory than the machine has available (raised before
    anything large is allocated)."""


def available_bytes() -> int:
    """Memory available to a new allocation: ``MemAvailable`` of ``/proc/meminfo``,
    else the physical memory (``os.sysconf``), else a very large number."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return 1 << 62


def gib(n_bytes: float) -> str:
    """``n_bytes`` as GiB for a message."""
    return f"{n_bytes / 2**30:.2f} GiB"


def check_memory(estimator: str, needed: float, parts: str, advice: str) -> None:
    """Raise :class:`InsufficientMemoryError` when ``needed`` bytes do not fit.

    Parameters
    ----------
    estimator : str
        The estimator's name, for the message.
    needed : float
        The estimated peak bytes of the fit.
    parts : str
        What the estimate is made of (for the message).
    advice : str
        The parameters to change.
    """
    available = available_bytes()
    if needed <= MEMORY_SHARE * available:
        return
    raise InsufficientMemoryError(
        f"{estimator}: the fit would need about {gib(needed)} ({parts}) but only "
        f"{gib(available)} of memory is available; {advice}")

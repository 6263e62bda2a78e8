"""The wall-time budget of a fit and the cadence at which a search checks it.

``time_limit`` is the budget of the whole ``fit``: validation, every restart, every size
an ``"auto"`` fit tries, both BOSNGP phases and the final refits.  The fit turns it into
one absolute :class:`Deadline` when it starts; each part of the fit gets a share of what
is left (:meth:`Deadline.share`), so time a part does not use passes on to the next.

A search never runs past its deadline by more than one *slice*: a :class:`Cadence`
measures the cost of one unit of work (an SNGP generation, an MGGP generation, a BOSNGP
child) and schedules at most as many units as fit both into the time left and into a
slice of ``SLICE_SHARE`` of the budget (at most ``MAX_SLICE`` seconds), so the clock is
read often enough however costly a unit is, and rarely enough that reading it costs
nothing.  The cost of one unit is bounded by the number of rows the search works on
(``max_search_samples``), so the overshoot stays bounded at any data size.  A search
stops early by ``reserve`` seconds, its estimate of the work still to come after it
(the refit of the final model on all the rows).
"""

from __future__ import annotations

import time

SLICE_SHARE = 0.05
"""Largest share of the budget run between two reads of the clock."""
MAX_SLICE = 0.25
"""Largest slice in seconds, whatever the budget."""
MIN_SLICE = 0.002
"""Smallest slice in seconds: below this the call overhead would dominate."""


class Deadline:
    """An absolute end time on :func:`time.perf_counter`'s clock (``None``: no limit).

    Parameters
    ----------
    at : float or None
        The end time; ``None`` means unlimited.
    budget : float or None
        The length of the budget this deadline ends (sets the check slice).
    """

    def __init__(self, at: float | None, budget: float | None = None):
        self.at = at
        self.budget = budget

    @classmethod
    def after(cls, time_limit: float | None) -> Deadline:
        """The deadline ``time_limit`` seconds from now (unlimited for ``None``)."""
        if time_limit is None:
            return cls(None)
        return cls(time.perf_counter() + float(time_limit), float(time_limit))

    @property
    def limited(self) -> bool:
        return self.at is not None

    def remaining(self) -> float:
        """Seconds left (``inf`` when unlimited, never negative)."""
        if self.at is None:
            return float("inf")
        return max(0.0, self.at - time.perf_counter())

    def expired(self, reserve: float = 0.0) -> bool:
        """Whether fewer than ``reserve`` seconds are left."""
        return self.at is not None and self.remaining() <= reserve

    def share(self, n_parts: float) -> Deadline:
        """The deadline of the next of ``n_parts`` parts that split what is left evenly."""
        if self.at is None:
            return self
        part = self.remaining() / max(1, n_parts)
        return Deadline(time.perf_counter() + part, part)

    def minus(self, seconds: float) -> Deadline:
        """The deadline ``seconds`` earlier (for work kept for after it)."""
        if self.at is None:
            return self
        return Deadline(self.at - seconds, max(0.0, (self.budget or 0.0) - seconds))

    def waves(self, n_runs: int, n_workers: int = 1) -> list[Deadline]:
        """Deadlines of ``n_runs`` runs on ``n_workers`` workers: run ``i`` is in wave
        ``i // n_workers`` of ``ceil(n_runs / n_workers)`` that split what is left
        evenly, and ends with its wave (absolute times, so a wave that ends early
        leaves its time to the next)."""
        if self.at is None:
            return [self] * n_runs
        n_waves = -(-n_runs // max(1, n_workers))
        now, left = time.perf_counter(), self.remaining()
        part = left / n_waves
        return [Deadline(now + part * (i // n_workers + 1), part) for i in range(n_runs)]


class Cadence:
    """How many units of work a search runs before it reads the clock again.

    Parameters
    ----------
    deadline : Deadline
        The search's deadline (limited).
    reserve : float, default=0.0
        Seconds to leave for the work after the search.

    Attributes
    ----------
    unit_seconds : float
        The measured cost of one unit (the mean of the last slice; 0 until measured).
    n_checks : int
        How many times the clock was read.
    """

    def __init__(self, deadline: Deadline, reserve: float = 0.0):
        self.deadline = deadline
        self.reserve = reserve
        self.unit_seconds = 0.0
        self.n_checks = 0
        self.slice = min(MAX_SLICE, max(MIN_SLICE, SLICE_SHARE * (deadline.budget or 1.0)))

    def next(self, n_left: int) -> int:
        """Units to run now, at most ``n_left``; 0 when the time is up."""
        self.n_checks += 1
        left = self.deadline.remaining() - self.reserve
        if left <= 0 or n_left <= 0:
            return 0
        if self.unit_seconds <= 0:
            return 1                      # measure one unit first
        if self.unit_seconds > left:
            return 0                      # the next unit would end past the deadline
        fits = int(min(left, self.slice) / self.unit_seconds + 1e-9)
        return max(1, min(n_left, fits))

    def record(self, n_units: int, seconds: float) -> None:
        """``n_units`` units took ``seconds``."""
        if n_units > 0:
            self.unit_seconds = seconds / n_units

    def run(self, n_units: int, step) -> int:
        """Run ``step(k)`` in chunks until ``n_units`` are done or the time is up.

        Returns the number of units run.
        """
        done = 0
        while done < n_units:
            k = self.next(n_units - done)
            if k == 0:
                break
            t0 = time.perf_counter()
            step(k)
            self.record(k, time.perf_counter() - t0)
            done += k
        return done

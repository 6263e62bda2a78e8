"""When an anytime search stops: its accuracy--complexity front has stopped improving.

Design (*ours*).  A fixed number of epochs is either too many for an easy problem or too
few for a hard one: on held-out ODE problems, searches stopped after 30 epochs solved
16 of 24 where searches that went on to an exact fit or their budget solved 23.  So a
search watches the models it holds at the end of its epochs (SNGP) or generations
(MGGP) and stops when they have not improved

* in the last ``patience`` steps, and
* in the last half of the steps run so far (a search that still improved at step 200
  gets 200 more: the time it took to the last gain is the measure of what the next one
  may take).

Which models improve the accuracy--complexity front?  Not every new point on it: on
noisy data the front goes on growing at its ends, by larger models that fit the noise a
few per cent better and by the small first models of a restarted population.  A model
with ``k`` nodes and training RMSE ``r`` on ``n`` rows is a *gain* when its Bayesian
information criterion ``n log(r^2) + k log(n)`` is at least ``log(n) / 2`` below the best
one seen: a fit better by more than its extra nodes explain, or as good a fit with fewer
nodes.  On clean data every real step towards the truth is a gain (the fit's error falls
by orders of magnitude); on noisy data a larger model must lower the RMSE by about
``log(n) / (2 n)`` a node, more than fitting the noise does, so the search ends a few
patiences after its front reached the noise.

The fixed count (``n_epochs``, ``n_generations``) stays as the upper bound, and
``time_limit`` and the exact fit stop a search as before.  ``patience=None`` keeps the
papers' rule: every step is run.
"""

from __future__ import annotations

import math

PATIENCE = 10
"""Default ``patience`` of SNGP, in epochs."""
MGGP_PATIENCE = 50
"""Default ``patience`` of MGGP, in generations (an MGGP generation is a small step)."""
RESTART_PATIENCE = 2
"""Restarts without a gain after which a time-limited fit starts no further restart."""


def check_patience(value):
    """Parameter check of ``patience``: None or an int >= 1."""
    if value is None or (isinstance(value, int) and not isinstance(value, bool)
                         and value >= 1):
        return None
    return "must be None or an int >= 1"


class FrontStall:
    """The best information criterion a search has reached, and whether it has stalled.

    Parameters
    ----------
    patience : int or None
        Steps without a gain that stall the search at least; ``None``: never stalls.
    n_rows : int
        Rows the search fits (the ``n`` of the criterion).

    Attributes
    ----------
    last_gain : int
        The step of the last gain (0 before any).
    best : float
        The best criterion seen (``inf`` before any model).
    """

    def __init__(self, patience: int | None, n_rows: int):
        self.patience = patience
        self.n_rows = max(int(n_rows), 2)
        self.log_n = math.log(self.n_rows)
        self.last_gain = 0
        self.best = math.inf

    def criterion(self, complexity: float, rmse: float) -> float:
        """``n log(rmse^2) + complexity log(n)`` (``-inf`` for an exact fit)."""
        if rmse <= 0:
            return -math.inf
        return self.n_rows * 2.0 * math.log(rmse) + float(complexity) * self.log_n

    def observe(self, step: int, complexity: float, rmse: float) -> bool:
        """Record the model held at the end of ``step``; returns whether it is a gain."""
        if not rmse == rmse:              # a NaN RMSE is no model
            return False
        value = self.criterion(complexity, rmse)
        if not value <= self.best - 0.5 * self.log_n:
            return False
        self.best = value
        self.last_gain = step
        return True

    def stalled(self, step: int) -> bool:
        """Whether the search, after ``step`` steps, should stop."""
        if self.patience is None:
            return False
        return step - self.last_gain >= max(self.patience, self.last_gain)

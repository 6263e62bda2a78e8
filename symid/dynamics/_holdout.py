"""The held-out tail: validation data carved out of a training record.

When a dynamic model's ``fit`` gets no validation data but needs some (to choose among
a regressor's candidate models by simulation error, or to accept a simulation-error
refinement), it holds out the *end* of the record, as system identification does
(estimation data first, validation data after, never shuffled):

- every sequence of ``n`` samples gives up its last ``round(fraction * n)`` samples,
  provided that tail has at least ``min_tail`` samples and at least ``min_head`` stay
  for fitting (a shorter sequence stays whole in the fitting part);
- when no sequence can give a tail that way but the data have several sequences, the
  last ``max(1, round(fraction * n_sequences))`` whole sequences are held out instead
  (as long as one stays for fitting, and each of them has at least ``min_tail``
  samples: a validation sequence must be long enough for a free run);
- otherwise nothing is held out.
"""

from __future__ import annotations

import numpy as np

from symid.data import Dataset

DEFAULT_FRACTION = 0.2


def tail_length(n: int, fraction: float, min_tail: int, min_head: int) -> int:
    """Samples held out at the end of a sequence of ``n`` samples (0: none)."""
    tail = int(round(fraction * n))
    return tail if tail >= min_tail and n - tail >= min_head else 0


def split_tail(data: Dataset, fraction: float = DEFAULT_FRACTION, min_tail: int = 3,
               min_head: int = 3) -> tuple[Dataset, Dataset] | None:
    """``(fitting part, held-out part)`` of ``data`` by the rule of the module docstring.

    Parameters
    ----------
    data : symid.data.Dataset
    fraction : float
        Share of each sequence (or of the sequences) held out, in ``(0, 1)``.
    min_tail, min_head : int
        Fewest samples of a held-out tail and of the part of its sequence that stays.

    Returns
    -------
    tuple of Dataset, or None
        ``None`` when nothing can be held out (or ``fraction`` is 0).
    """
    if fraction <= 0:
        return None
    bounds = data._bounds()
    head_rows, tail_rows = [], []
    for _, a, b in bounds:
        n_tail = tail_length(b - a, fraction, min_tail, min_head)
        head_rows.append(np.arange(a, b - n_tail))
        tail_rows.append(np.arange(b - n_tail, b))
    if sum(len(t) for t in tail_rows) == 0:
        if len(bounds) < 2:
            return None
        n_out = max(1, int(round(fraction * len(bounds))))
        if any(b - a < min_tail for _, a, b in bounds[-n_out:]):
            return None
        head_rows = [np.arange(a, b) for _, a, b in bounds[:-n_out]]
        tail_rows = [np.arange(a, b) for _, a, b in bounds[-n_out:]]
    head = np.concatenate(head_rows)
    tail = np.concatenate(tail_rows)
    return data._derived(data.frame.iloc[head]), data._derived(data.frame.iloc[tail])

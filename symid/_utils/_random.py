"""One random generator, passed explicitly; children for parallel work."""

from __future__ import annotations

import numbers

import numpy as np


def check_random_state(random_state) -> np.random.Generator:
    """Turn ``None``, an int, a SeedSequence or a Generator into a Generator.

    A legacy ``RandomState`` is accepted too (scikit-learn passes them around);
    a seed is drawn from it, so numpy's global state is never used.
    """
    if random_state is None or isinstance(random_state, (numbers.Integral, np.random.SeedSequence)):
        return np.random.default_rng(random_state)  # type: ignore[arg-type]  # any Integral
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(0, 2**31 - 1))
    raise ValueError(
        f"random_state must be None, an int or a numpy Generator, got {random_state!r}")


def spawn(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    """``n`` independent child generators, the same for the same parent state."""
    seeds = rng.integers(0, 2**63 - 1, size=n)
    return [np.random.default_rng(np.random.SeedSequence(int(s))) for s in seeds]

"""NSGA-II selection for bi-objective SNGP (Deb et al. 2002), with the ancestor limit.

Fast non-dominated sorting, crowding distance, binary tournament and the merge of
Algorithm 1 (Kubalik, Derner & Babuska 2021): the population and the intermediate
population are sorted into fronts and the new population is filled front by front,
the less crowded first, keeping at most ``A`` models that descend from one model of
the initial population.  Written here because the ancestor limit is not offered by
the NSGA-II implementations of the general optimisation libraries, and the
populations are tiny (2M ~ 100 points), so plain numpy suffices.
"""

from __future__ import annotations

import numpy as np


def quantised(objectives: np.ndarray, quantum: float) -> np.ndarray:
    """``(n, 2)`` objectives as the search compares them (differences below ``quantum`` tie)."""
    with np.errstate(invalid="ignore"):
        q = np.floor(np.asarray(objectives, dtype=float)[:, :2] / quantum)
    return np.where(np.isnan(q), np.inf, q)


def dominance(objectives: np.ndarray) -> np.ndarray:
    """``D[i, j]``: model ``i`` dominates model ``j`` (all objectives minimised)."""
    a = objectives[:, None, :]
    b = objectives[None, :, :]
    return np.all(a <= b, axis=2) & np.any(a < b, axis=2)


def fronts(objectives: np.ndarray) -> np.ndarray:
    """Non-domination rank of every model (0: the Pareto front)."""
    dom = dominance(objectives)
    n_dominators = dom.sum(axis=0)
    rank = np.full(len(objectives), -1)
    current = np.flatnonzero(n_dominators == 0)
    level = 0
    while current.size:
        rank[current] = level
        n_dominators = n_dominators - dom[current].sum(axis=0)
        n_dominators[rank >= 0] = -1
        current = np.flatnonzero(n_dominators == 0)
        level += 1
    return rank


def crowding(objectives: np.ndarray, rank: np.ndarray) -> np.ndarray:
    """Crowding distance within each front (the ends of a front get infinity)."""
    dist = np.zeros(len(objectives))
    finite = np.where(np.isfinite(objectives), objectives, np.finfo(float).max)
    for level in np.unique(rank):
        members = np.flatnonzero(rank == level)
        if members.size <= 2:
            dist[members] = np.inf
            continue
        for m in range(objectives.shape[1]):
            values = finite[members, m]
            order = members[np.argsort(values, kind="stable")]
            span = finite[order[-1], m] - finite[order[0], m]
            dist[order[0]] = dist[order[-1]] = np.inf
            if span > 0 and np.isfinite(span):
                gaps = (finite[order[2:], m] - finite[order[:-2], m]) / span
                dist[order[1:-1]] += gaps
    return dist


def preference(objectives: np.ndarray) -> np.ndarray:
    """Indices from most to least preferred: by front, then by crowding (descending)."""
    rank = fronts(objectives)
    dist = crowding(objectives, rank)
    return np.lexsort((-dist, rank))


def merge(objectives: np.ndarray, ancestors: np.ndarray, size: int, limit: int) -> np.ndarray:
    """Indices of the ``size`` models kept by the NSGA-II merge with ancestor limit.

    At most ``limit`` kept models share an ancestor while other models remain; the
    limit yields only when too few lineages are left to fill the population.
    """
    order = preference(objectives)
    count: dict[int, int] = {}
    kept, skipped = [], []
    for i in order:
        a = int(ancestors[i])
        if count.get(a, 0) < limit:
            count[a] = count.get(a, 0) + 1
            kept.append(int(i))
        else:
            skipped.append(int(i))
        if len(kept) == size:
            break
    kept.extend(skipped[:size - len(kept)])
    return np.asarray(kept, dtype=np.int64)


def tournament(rng: np.random.Generator, rank: np.ndarray, dist: np.ndarray) -> int:
    """Binary tournament: the lower front wins, then the larger crowding distance."""
    i, j = rng.integers(len(rank), size=2)
    if (rank[i], -dist[i]) <= (rank[j], -dist[j]):
        return int(i)
    return int(j)


def pareto_indices(objectives: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated models."""
    return np.flatnonzero(fronts(objectives) == 0)

"""Features of the final SNGP population chosen by forward selection (*ours*).

The search optimises the training error of a model of ``n_features`` features, so on
noisy data it may spend features on an approximation (``x0*(cos(x1) - 2) +
8.3*sin(x0) - 1.2*sin(2*x0)`` for ``3*x0*cos(x1)``) while the nodes of the population
hold a simpler one (``x0*(cos(x1) - 2)`` and the terminal ``x0``).  At the end of a run
every node of the population is brought up to date and the nodes are chosen greedily,
as orthogonal forward regression does: at each step the node whose column, made
orthogonal to those chosen, explains most of what is left of the target (ties going to
the smaller tree).  Those nodes become candidate features of the accuracy--complexity
front (:mod:`symid.sr.core._front`) beside the model's own.  The work is a few passes over
the node-by-row value cache, vectorised with NumPy.
"""

from __future__ import annotations

import numpy as np

TIE_REL = 1e-9
"""Gains this close (relative to the best gain) count as ties."""
SPREAD_REL = 1e-7
"""Columns whose standard deviation is below this fraction of their mean are constant
(the squared norm is taken as ``sum(v**2) - n*mean**2``, rounded at about 1e-16 of
``n*mean**2``)."""
DEPENDENT_REL = 1e-12
"""A column whose part orthogonal to the chosen ones has a squared norm below this
fraction of its own is taken as dependent on them."""


def forward_nodes(values: np.ndarray, yc: np.ndarray, k: int, sizes: np.ndarray,
                  candidates: np.ndarray) -> list[int]:
    """Up to ``k`` node indices chosen by orthogonal forward selection.

    Parameters
    ----------
    values : ndarray of shape (n_nodes, n_samples)
        Up-to-date node values.
    yc : ndarray of shape (n_samples,)
        The centred target.
    k : int
        Most nodes chosen.
    sizes : ndarray of shape (n_nodes,)
        Tree sizes (ties go to the smaller).
    candidates : ndarray of int
        The nodes that may be chosen (variables and function nodes; not constants).
    """
    n = yc.shape[0]
    v = values                                   # products over every node, no copy
    with np.errstate(all="ignore"):
        means = v.mean(axis=1)
        sq = np.einsum("ij,ij->i", v, v) - n * means**2     # |centred column|^2
        usable = np.zeros(v.shape[0], dtype=bool)
        usable[candidates] = True
        # a column whose spread is near the rounding of its mean counts as constant
        usable &= np.isfinite(sq) & (sq > n * (SPREAD_REL * means) ** 2) & (sq > 0)
    # the residual and the chosen directions stay centred, so the products of the raw
    # columns with them equal those of the centred columns: no centred copy is needed
    r = yc.astype(float, copy=True)
    explained = np.zeros(v.shape[0])            # |projection on the chosen directions|^2
    basis: list[np.ndarray] = []
    chosen: list[int] = []
    for _ in range(k):
        left = sq - explained
        ok = usable & (left > DEPENDENT_REL * sq)
        if not ok.any():
            break
        with np.errstate(all="ignore"):
            gain = np.where(ok, np.abs(v @ r) / np.sqrt(np.where(ok, left, 1.0)), -1.0)
        gain[~np.isfinite(gain)] = -1.0
        top = gain.max()
        if not top > 0:
            break
        ties = np.flatnonzero(gain >= top * (1.0 - TIE_REL))
        j = int(ties[np.argmin(sizes[ties])])
        u = v[j] - means[j]
        for b in basis:                          # Gram-Schmidt, twice for stability
            u -= (b @ u) * b
        for b in basis:
            u -= (b @ u) * b
        norm = float(np.sqrt(u @ u))
        usable[j] = False
        if not norm > 0:
            continue
        u /= norm
        basis.append(u)
        chosen.append(j)
        r -= (u @ r) * u
        with np.errstate(all="ignore"):
            explained += (v @ u) ** 2
    return chosen

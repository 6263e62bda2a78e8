"""Features of the final SNGP population chosen by forward selection (*ours*).

The search optimises the training error of a model of ``n_features`` features, so on
noisy data it may spend features on an approximation (``x0*(cos(x1) - 2) +
8.3*sin(x0) - 1.2*sin(2*x0)`` for ``3*x0*cos(x1)``) while the nodes of the population
hold a simpler one (``x0*(cos(x1) - 2)`` and the terminal ``x0``).  At the end of a run
every node of the population is brought up to date and the nodes are chosen greedily,
as orthogonal forward regression does: at each step the node whose column, made
orthogonal to those chosen, explains most of what is left of the target (ties going to
the smaller tree).  Those nodes become candidate features of the accuracy--complexity
front (:mod:`symid.sr._front`) beside the model's own.  The work is a few passes over
the node-by-row value cache, vectorised with NumPy.
"""

from __future__ import annotations

import numpy as np

TIE_REL = 1e-9
"""Gains this close (relative to the best gain) count as ties."""
DEPENDENT_REL = 1e-8
"""A column whose part orthogonal to the chosen ones is below this fraction of its norm
is taken as dependent on them."""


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
    with np.errstate(all="ignore"):
        q = values[candidates].astype(float, copy=True)
        q -= q.mean(axis=1, keepdims=True)
        norms = np.sqrt(np.einsum("ij,ij->i", q, q))
        usable = np.isfinite(norms) & (norms > 0) & np.all(np.isfinite(q), axis=1)
    q[~usable] = 0.0
    r = yc.astype(float, copy=True)
    chosen: list[int] = []
    for _ in range(k):
        left = np.sqrt(np.einsum("ij,ij->i", q, q))
        ok = usable & (left > DEPENDENT_REL * norms)
        if not ok.any():
            break
        gain = np.where(ok, np.abs(q @ r) / np.where(ok, left, 1.0), -1.0)
        top = gain.max()
        if top <= 0:
            break
        ties = np.flatnonzero(gain >= top * (1.0 - TIE_REL))
        j = int(ties[np.argmin(sizes[candidates[ties]])])
        chosen.append(int(candidates[j]))
        u = q[j] / left[j]
        r -= (u @ r) * u
        q -= np.outer(q @ u, u)
        usable[j] = False
    return chosen

"""Compiled least squares of MGGP's individuals over the cached gene columns."""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.sr.core._lstsq import _FAST, solve_n
from symid.sr.mggp._layout import (
    _MIX1,
    _S27,
    _S30,
    _S32,
    CX,
    FY,
    IDIRTY,
    LEN,
    MEAN,
    N_DOT_HITS,
    N_DOTS,
    NGEN,
    NORM,
    OK,
    VERSION,
)


# --------------------------------------------------------------- least squares
@njit(cache=True, nogil=True, fastmath=_FAST)
def _centred_dot(cols, a, ma, b, mb):
    acc = 0.0
    for s in range(cols.shape[1]):
        acc += (cols[a, s] - ma) * (cols[b, s] - mb)
    return acc


@njit(cache=True, nogil=True, inline="always")
def gram_system(cache, pairs, feat, k, G, Fy, means, colok):
    """The centred Gram system of the cache rows ``feat[:k]``: cached diagonal, means and
    right-hand side; one centred dot product per pair of usable columns, remembered in
    the direct-mapped table ``pairs = (keys, values)`` under both rows and their
    versions (a row refilled with another gene gets a new version)."""
    cols, cstats, cint, counters = cache[0], cache[1], cache[3], cache[7]
    keys, values = pairs
    mask = np.uint64(values.shape[0] - 1)
    for j in range(k):
        c = feat[j]
        means[j], G[j, j], Fy[j] = cstats[c, MEAN], cstats[c, NORM], cstats[c, FY]
        colok[j] = cstats[c, OK] > 0.0
    for j in range(k):
        for t in range(j + 1, k):
            acc = 0.0
            if colok[j] and colok[t]:
                a, b = min(feat[j], feat[t]), max(feat[j], feat[t])
                h = (np.uint64(a) << _S32) | np.uint64(b)
                h ^= h >> _S30
                h *= _MIX1
                h ^= h >> _S27
                slot = np.int64(h & mask)
                va, vb = cint[a, VERSION], cint[b, VERSION]
                if keys[slot, 0] == a and keys[slot, 1] == b and keys[slot, 2] == va and (
                        keys[slot, 3] == vb):
                    acc = values[slot]
                    counters[N_DOT_HITS] += 1
                else:
                    acc = _centred_dot(cols, a, cstats[a, MEAN], b, cstats[b, MEAN])
                    keys[slot, 0], keys[slot, 1], keys[slot, 2], keys[slot, 3] = a, b, va, vb
                    values[slot] = acc
                    counters[N_DOTS] += 1
            G[j, t] = acc
            G[t, j] = acc


def fit_workspace(n_features, n_samples):
    """Scratch of :func:`fit_population` for models of up to ``n_features`` columns."""
    k = n_features
    return (np.zeros(k, np.int64), np.zeros((k, k)), np.zeros(k), np.zeros(k),
            np.zeros(k, np.bool_), np.zeros(k), np.zeros(k, np.bool_), np.zeros((k, k)),
            np.zeros((4, k)), np.zeros(k, np.int64), np.zeros(n_samples))


@njit(cache=True, nogil=True)
def fit_population(pop, cache, pairs, yc, y_scale, n_fixed, ws):
    """Least-squares RMSE and complexity of every individual marked ``IDIRTY``.

    The model of an individual is intercept + weighted prior columns + weighted
    genes; :func:`symid.sr.core._lstsq.solve_n` drops non-finite, constant and
    collinear columns.  Poor models get the normal-equation RMSE estimate, near
    exact ones the explicit residual.  Complexity is the genes' total node count.
    ``ws`` comes from :func:`fit_workspace`: whole buffers, never sliced per model.
    """
    code, meta, rmse = pop
    col0 = LEN + code.shape[1]
    feat, G, Fy, means, colok, coef, kept, Lm, vec, order, r = ws
    scale, delta, z, rhs = vec[0], vec[1], vec[2], vec[3]
    for p in range(meta.shape[0]):
        if meta[p, IDIRTY] == 0:
            continue
        meta[p, IDIRTY] = 0
        n_genes = meta[p, NGEN]
        k = n_fixed + n_genes
        total = 0
        for g in range(n_genes):
            total += meta[p, LEN + g]
        meta[p, CX] = total
        if k == 0:
            rmse[p] = y_scale
            continue
        for j in range(n_fixed):
            feat[j] = j
        for g in range(n_genes):
            feat[n_fixed + g] = meta[p, col0 + g]
        gram_system(cache, pairs, feat, k, G, Fy, means, colok)
        rmse[p] = solve_n(cache[0], feat, k, yc, y_scale, G, Fy, means, colok, coef, kept, Lm,
                          scale, delta, z, rhs, order, r, 0.0)

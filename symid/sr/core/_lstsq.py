"""Compiled least squares over the model's feature columns, updated row by row.

The search keeps the Gram matrix of the centred feature columns
``G[j, k] = sum_s (F_j[s] - m_j) * (F_k[s] - m_k)`` and ``Fy[j] = sum_s (F_j[s] - m_j) yc[s]``.
A mutation changes one or two columns, so only their rows are recomputed
(``O(n_samples * n_features)``), and the small system is solved by a Cholesky
factorisation of the equilibrated matrix that drops invalid (non-finite),
constant and collinear columns.  Near an exact fit the residual is computed
explicitly from the data, and such fits get one
step of iterative refinement, so a noise-free model reaches an RMSE near
machine precision.  A model that is far from an exact fit (RSS above
``CHEAP_ABOVE`` of the total sum of squares) and clearly worse than the
current one is rejected on the RSS from the normal equations, which saves a
pass over every feature column.
"""

import numpy as np
from numba import njit

COLLINEAR_TOL = 1e-10
CONSTANT_TOL = 1e-10
REFINE_BELOW = 1e-6
CHEAP_ABOVE = 1e-4
CHEAP_MARGIN = 1e-6

# Reassociation lets LLVM vectorise the dot products; no flag that assumes finite
# values, since invalid columns are detected by testing for NaN and infinity.
_FAST = {"reassoc", "contract"}


@njit(cache=True, nogil=True, fastmath=_FAST)
def update_gram_row(values, feat, j, yc, G, Fy, means, colok):
    """Recompute row and column ``j`` of the Gram system for feature slot ``j``."""
    col = values[feat[j]]
    n = col.shape[0]
    m = 0.0
    for s in range(n):
        m += col[s]
    m /= n
    means[j] = m
    if not np.isfinite(m):
        colok[j] = False
        return
    for k in range(feat.shape[0]):
        # both sides centred: with one side raw, a large mean m_k brings a rounding
        # error of n*eps*|m_j*m_k| that can swamp the true entry
        other = values[feat[k]]
        mk = m if k == j else means[k]
        acc = 0.0
        for s in range(n):
            acc += (col[s] - m) * (other[s] - mk)
        G[j, k] = acc
        G[k, j] = acc
    acc = 0.0
    for s in range(n):
        acc += (col[s] - m) * yc[s]
    Fy[j] = acc
    gjj = G[j, j]
    colok[j] = np.isfinite(gjj) and np.isfinite(acc) and (
        gjj / n > (CONSTANT_TOL * (abs(m) + 1e-150)) ** 2
    )


@njit(cache=True, nogil=True)
def _cholesky_drop(G, nf, colok, scale, Lm, kept, order):
    """Cholesky of ``D^-1 G D^-1`` over the usable columns of ``G[:nf, :nf]``, skipping
    dependent ones.

    The factor is stored compactly: row/column ``c`` of ``Lm`` belongs to
    feature slot ``order[c]``, and the diagonal holds the reciprocals of the
    factor's diagonal (multiplications instead of divisions in the
    substitutions).  Every array may be larger than ``nf``: only the leading
    ``nf`` entries are used, so callers pass whole buffers, not views (numba
    reference-counts each view, which costs more than a small system's
    arithmetic).  Returns the number of kept columns.
    """
    for j in range(nf):
        kept[j] = False
        scale[j] = 1.0 / np.sqrt(G[j, j]) if colok[j] else 0.0
    m = 0
    for j in range(nf):
        if not colok[j]:
            continue
        s = 1.0
        for c in range(m):
            v = G[j, order[c]] * scale[j] * scale[order[c]]
            for t in range(c):
                v -= Lm[m, t] * Lm[c, t]
            v *= Lm[c, c]
            Lm[m, c] = v
            s -= v * v
        if s > COLLINEAR_TOL:
            Lm[m, m] = 1.0 / np.sqrt(s)
            order[m] = j
            kept[j] = True
            m += 1
    return m


@njit(cache=True, nogil=True)
def _cholesky_solve(Lm, m, order, scale, rhs, out, z, nf):
    """Solve ``G x = rhs`` on the kept columns given the compact scaled factor.

    Returns ``|z|^2`` for ``z = L^-1 D^-1 rhs``: with ``rhs = Fy`` this is the
    part of ``|yc|^2`` that the model explains.  Dropped slots among the first
    ``nf`` get ``out = 0``.
    """
    explained = 0.0
    for c in range(m):
        v = rhs[order[c]] * scale[order[c]]
        for t in range(c):
            v -= Lm[c, t] * z[t]
        z[c] = v * Lm[c, c]
        explained += z[c] * z[c]
    for j in range(nf):
        out[j] = 0.0
    for c in range(m - 1, -1, -1):
        # back substitution in place: z[t] already holds the solution for t > c
        v = z[c]
        for t in range(c + 1, m):
            v -= Lm[t, c] * z[t]
        z[c] = v * Lm[c, c]
        out[order[c]] = z[c] * scale[order[c]]
    return explained


@njit(cache=True, nogil=True, fastmath=_FAST)
def _residual(values, feat, nf, kept, coef, means, yc, r):
    n = yc.shape[0]
    offset = 0.0
    for j in range(nf):
        if kept[j]:
            offset += coef[j] * means[j]
    for s in range(n):
        r[s] = yc[s] + offset
    for j in range(nf):
        if kept[j]:
            col = values[feat[j]]
            b = coef[j]
            for s in range(n):
                r[s] -= b * col[s]
    rss = 0.0
    for s in range(n):
        rss += r[s] * r[s]
    return np.sqrt(rss / n)


@njit(cache=True, nogil=True, fastmath=_FAST, inline="always")
def solve_n(values, feat, nf, yc, y_scale, G, Fy, means, colok, coef, kept, Lm, scale, delta,
            z, rhs, order, r, reject_above):
    """:func:`solve` on the first ``nf`` slots of whole buffers (no views, no allocation).

    ``Lm`` is scratch of at least ``(nf, nf)``; ``scale``, ``delta``, ``z``, ``rhs``
    (float) and ``order`` (int) of at least ``nf``; the other arguments as for
    :func:`solve`.  For callers that solve many small systems of varying size.
    """
    m = _cholesky_drop(G, nf, colok, scale, Lm, kept, order)
    explained = _cholesky_solve(Lm, m, order, scale, Fy, coef, z, nf)
    n = yc.shape[0]
    total = n * y_scale * y_scale
    rss = total - explained
    if rss > CHEAP_ABOVE * total:
        # far from an exact fit the normal-equation identity RSS = |yc|^2 - |z|^2
        # is accurate to about 1e-8 relative and saves a pass over every column
        cheap = np.sqrt(rss / n)
        if cheap > reject_above * (1.0 + CHEAP_MARGIN):
            return cheap
    rmse = _residual(values, feat, nf, kept, coef, means, yc, r)
    if rmse < REFINE_BELOW * y_scale:
        for j in range(nf):
            acc = 0.0
            if kept[j]:
                col = values[feat[j]]
                for s in range(r.shape[0]):
                    acc += (col[s] - means[j]) * r[s]
            delta[j] = acc
            rhs[j] = acc
        _cholesky_solve(Lm, m, order, scale, rhs, delta, z, nf)
        for j in range(nf):
            coef[j] += delta[j]
        rmse = _residual(values, feat, nf, kept, coef, means, yc, r)
    return rmse


@njit(cache=True, nogil=True, fastmath=_FAST)
def solve(values, feat, yc, y_scale, G, Fy, means, colok, coef, kept, work, r, reject_above):
    """Least-squares coefficients of the centred model; returns the training RMSE.

    When the RMSE from the normal equations is clearly above ``reject_above``
    (the caller will reject the model) that estimate is returned; every other
    RMSE is computed from the explicit residual, so any model the search keeps
    carries an exact figure.

    ``work`` is scratch of shape ``(n_features + 4, n_features)``; ``r`` of
    shape ``(n_samples,)`` receives the residual.  ``coef[j]`` is 0 for every
    dropped column.  The scratch vectors are rows of ``work`` (C-contiguous, like
    ``Fy`` and ``coef``), so both calls of :func:`_cholesky_solve` share one
    compiled signature.
    """
    nf = feat.shape[0]
    return solve_n(values, feat, nf, yc, y_scale, G, Fy, means, colok, coef, kept,
                   work[:nf], work[nf], work[nf + 1], work[nf + 2], work[nf + 3],
                   np.empty(nf, dtype=np.int64), r, reject_above)

"""One BLAS thread inside a fit, so that its result does not depend on the workers around it."""

from __future__ import annotations

import functools

from threadpoolctl import threadpool_limits


def single_blas(method):
    """Run ``method`` with the BLAS and OpenMP pools limited to one thread.

    A least-squares solve or an SVD rounds differently with one BLAS thread than with
    several, and a fit steered by such results (the search's ties, the constant tuning's
    steps) can end elsewhere; a worker process of joblib or Dask gets fewer BLAS threads
    than the main process, so without this the same seed could give another model with
    ``n_jobs=2``.  The limit costs about 0.2 ms a fit; symid's linear algebra is on small
    matrices, where more threads do not pay.
    """
    @functools.wraps(method)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1):
            return method(*args, **kwargs)
    return wrapper

"""Run a computation in a child process that is killed when its time or memory runs out.

SymPy's simplification can run for minutes and grow to gigabytes on an unlucky pair of
expressions, and it cannot be stopped from inside the process: an exception raised into
it asynchronously (a ``SIGALRM`` handler) lands wherever the interpreter happens to be,
possibly inside a library's bookkeeping.  A child process can be killed cleanly.

The child comes from a *forkserver* (``spawn`` where there is none): a small server
process, started on the first call with SymPy and this package imported, forks each
child.  So the children inherit no threads or locks of the caller, and a call costs a
fork and two pickles (about 10-30 ms) rather than a fresh interpreter.  Written here
because the standard library has the pieces (``multiprocessing``) but no call with a
time limit that kills the worker.
"""

from __future__ import annotations

import multiprocessing

try:
    import resource
except ImportError:  # not POSIX: no address-space limit for the child
    resource = None

MEMORY_LIMIT = 4 * 2**30
"""Address space of a child in bytes: past it, its allocations fail (``MemoryError``)."""

_PRELOAD = ["sympy", "symid.metrics._solution"]
_CONTEXT = None


def _context():
    global _CONTEXT
    if _CONTEXT is None:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(_PRELOAD)
        _CONTEXT = ctx
    return _CONTEXT


def can_start_children() -> bool:
    """Whether this process may start a child (a daemonic process may not)."""
    return not multiprocessing.current_process().daemon


def _child(conn, fn, args, memory):
    try:
        if resource is not None:
            _, hard = resource.getrlimit(resource.RLIMIT_AS)
            limit = memory if hard == resource.RLIM_INFINITY else min(memory, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
        conn.send((True, fn(*args)))
    except BaseException:  # out of memory or a failure: the caller learns "undecided"
        try:
            conn.send((False, None))
        except BaseException:  # noqa: S110 - nothing left to tell; the parent sees EOF
            pass
    finally:
        conn.close()


def call_bounded(fn, args=(), *, timeout: float, memory: int = MEMORY_LIMIT):
    """``(True, fn(*args))`` from a child process, or ``(False, None)`` when it failed.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled by reference); its arguments and result
        must pickle too.
    args : tuple
    timeout : float
        Wall-clock seconds the child may take, start-up included; then it is killed.
    memory : int, default=:data:`MEMORY_LIMIT`
        Address-space limit of the child in bytes (POSIX only).

    Returns
    -------
    tuple of (bool, object)
        ``(False, None)`` when the child ran out of time or memory, raised, or died.

    Raises
    ------
    RuntimeError
        When this process may not start children (see :func:`can_start_children`).

    Examples
    --------
    >>> import operator
    >>> call_bounded(operator.add, (2, 3), timeout=60.0)
    (True, 5)
    """
    if not can_start_children():
        raise RuntimeError("a daemonic process cannot start the child process")
    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(send, fn, tuple(args), int(memory)), daemon=True)
    child.start()
    send.close()
    try:
        if receive.poll(max(float(timeout), 0.0)):
            return receive.recv()
        return False, None
    except (EOFError, OSError):  # the child died without a word (killed, crashed)
        return False, None
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receive.close()

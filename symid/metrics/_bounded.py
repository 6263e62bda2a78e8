"""Run a computation in a child process that is killed when its time or memory runs out.

SymPy's simplification can run for minutes and grow to gigabytes on an unlucky pair of
expressions, and it cannot be stopped from inside the process: an exception raised into
it asynchronously (a ``SIGALRM`` handler) lands wherever the interpreter happens to be,
possibly inside a library's bookkeeping.  A child process can be killed cleanly.

On Linux the child is a plain ``fork`` of the caller: it starts in milliseconds with
everything imported, and it does not run the caller's ``__main__`` again (``spawn`` and
``forkserver`` children do, which re-runs an unguarded script).  It runs only SymPy's
pure-Python code, so the threads of the caller it leaves behind (numba, joblib) hold
nothing it needs.  Elsewhere it is a ``spawn`` child, with the usual rule that a script
guards its entry point with ``if __name__ == "__main__"``.  Written here because the
standard library has the pieces (``multiprocessing``) but no call with a time limit that
kills the worker.
"""

from __future__ import annotations

import multiprocessing
import sys
import warnings

try:
    import resource
except ImportError:  # not POSIX: no address-space limit for the child
    resource = None

MEMORY_LIMIT = 4 * 2**30
"""Address space a child may add in bytes: past it, its allocations fail (``MemoryError``)."""


def _context():
    return multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")


def _address_space() -> int:
    """This process's virtual size in bytes (0 where ``/proc`` does not tell)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[0]) * resource.getpagesize()
    except (OSError, ValueError, IndexError):
        return 0


def can_start_children() -> bool:
    """Whether this process may start a child (a daemonic process may not)."""
    return not multiprocessing.current_process().daemon


def _child(conn, fn, args, memory):
    try:
        if resource is not None:
            _, hard = resource.getrlimit(resource.RLIMIT_AS)
            limit = _address_space() + memory   # a forked child starts with the caller's
            limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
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
        Its result must pickle; under ``spawn`` (not Linux) ``fn`` and its arguments too.
    args : tuple
    timeout : float
        Wall-clock seconds the child may take, start-up included; then it is killed.
    memory : int, default=:data:`MEMORY_LIMIT`
        Bytes of address space the child may add to what it starts with (POSIX only).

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
    with warnings.catch_warnings():
        # Python >= 3.12 warns of forking a threaded process; the child needs no lock of
        # those threads (see the module docstring)
        warnings.filterwarnings("ignore", "This process .* is multi-threaded",
                                DeprecationWarning)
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

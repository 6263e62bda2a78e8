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
from typing import NamedTuple

try:
    import resource
except ImportError:  # not POSIX: no address-space limit for the child
    resource = None  # type: ignore[assignment]  # not POSIX: no such module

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


class Outcome(NamedTuple):
    """What a :func:`call_bounded` child did.

    Attributes
    ----------
    status : str
        ``"done"`` (``value`` is the result), ``"raised"`` (``value`` is the exception as
        text; running out of memory is a ``MemoryError``), ``"timeout"`` (killed) or
        ``"died"`` (it ended without a word; ``exitcode`` says how).
    value : object
    exitcode : int or None
    """

    status: str
    value: object = None
    exitcode: int | None = None

    @property
    def done(self) -> bool:
        return self.status == "done"


def can_start_children() -> bool:
    """Whether this process may start a child (a daemonic process may not)."""
    return not multiprocessing.current_process().daemon


def _child(conn, fn, args, memory):
    try:
        if resource is not None and memory is not None:
            _, hard = resource.getrlimit(resource.RLIMIT_AS)
            limit = _address_space() + memory   # a forked child starts with the caller's
            limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
        conn.send(("done", fn(*args)))
    except BaseException as exc:  # out of memory or a failure: the caller is told
        try:
            conn.send(("raised", f"{type(exc).__name__}: {exc}"[:300]))
        except BaseException:  # noqa: S110 - nothing left to tell; the parent sees EOF
            pass
    finally:
        conn.close()


def call_bounded(fn, args=(), *, timeout: float, memory: int | None = MEMORY_LIMIT) -> Outcome:
    """``fn(*args)`` in a child process that is killed after ``timeout`` seconds.

    Parameters
    ----------
    fn : callable
        Its result must pickle; under ``spawn`` (not Linux) ``fn`` and its arguments too.
    args : tuple
    timeout : float
        Wall-clock seconds the child may take, start-up included; then it is killed.
    memory : int or None, default=:data:`MEMORY_LIMIT`
        Bytes of address space the child may add to what it starts with (POSIX only;
        ``None``: no limit).

    Returns
    -------
    Outcome

    Raises
    ------
    RuntimeError
        When this process may not start children (see :func:`can_start_children`).

    Examples
    --------
    >>> import operator
    >>> call_bounded(operator.add, (2, 3), timeout=60.0)
    Outcome(status='done', value=5, exitcode=None)
    """
    if not can_start_children():
        raise RuntimeError("a daemonic process cannot start the child process")
    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    memory = None if memory is None else int(memory)
    child = ctx.Process(target=_child, args=(send, fn, tuple(args), memory), daemon=True)
    with warnings.catch_warnings():
        # Python >= 3.12 warns of forking a threaded process; the child needs no lock of
        # those threads (see the module docstring)
        warnings.filterwarnings("ignore", "This process .* is multi-threaded",
                                DeprecationWarning)
        child.start()
    send.close()
    outcome = Outcome("timeout")
    try:
        if receive.poll(max(float(timeout), 0.0)):
            outcome = Outcome(*receive.recv())
    except (EOFError, OSError):  # the child died without a word (killed, crashed)
        outcome = Outcome("died")
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receive.close()
    if outcome.status == "died":
        outcome = Outcome("died", exitcode=child.exitcode)
    return outcome

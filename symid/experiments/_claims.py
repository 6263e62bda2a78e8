"""Claims on runs: processes that run one experiment on one store share its runs.

Before a run is computed, its runner claims the run's key in the store's ``claims``
table, in one ``BEGIN IMMEDIATE`` transaction, so two processes cannot both claim it.
A claim is a lease: it holds until its ``expires`` time (Unix seconds), and a
heartbeat thread of the claimant extends every claim it holds each ``lease_s / 4``
seconds while the runs are computed.  The result is stored and the claim dropped in
one transaction; a runner that stops (Ctrl-C, an error) drops the claims it holds.

A claim whose lease has expired (its claimant crashed, was killed, froze or lost the
file) may be taken by another runner; so may one whose claimant was a process of
this host that no longer exists, at once (``kill -9`` and run again: no wait for the
lease).  The leases compare wall clocks, so runners on several hosts need
synchronised clocks; a run computed twice after a lost lease is stored once (the
second, equal, result replaces the first).

Examples
--------
>>> import os, tempfile
>>> from symid.experiments._store import RunStore
>>> tmp = tempfile.TemporaryDirectory()
>>> with RunStore(os.path.join(tmp.name, "runs.db")) as store:
...     with Claims(store) as mine, Claims(store) as theirs:
...         mine.take("run/0"), theirs.take("run/0"), theirs.take("run/1")
(True, False, True)
>>> tmp.cleanup()
"""

from __future__ import annotations

import os
import platform
import secrets
import threading
import time

__all__ = ["LEASE_S", "POLL_S", "Claims"]

LEASE_S = 60.0
"""How long a claim holds without a heartbeat of its claimant (seconds)."""
POLL_S = 2.0
"""How often a runner that waits for others' claims looks again (seconds)."""

_SCHEMA = """CREATE TABLE IF NOT EXISTS claims (
    "key" TEXT PRIMARY KEY NOT NULL, owner TEXT NOT NULL, host TEXT NOT NULL,
    pid INTEGER NOT NULL, expires REAL NOT NULL, claimed_at REAL NOT NULL)"""
_CLAIM = "INSERT OR REPLACE INTO claims VALUES (?, ?, ?, ?, ?, ?)"
_RELEASE = 'DELETE FROM claims WHERE "key" = ? AND owner = ?'


def alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (one of another user counts)."""
    if pid <= 0:
        return True  # not a process id: os.kill would signal a process group
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # PermissionError: it exists
        return True
    return True


class Claims:
    """This process's claims on the runs of a store, kept alive by a heartbeat thread.

    Parameters
    ----------
    store : RunStore
        A store that can be written (:meth:`RunStore.check_writable`).
    lease_s : float, default=LEASE_S
        How long a claim outlives the last heartbeat of its claimant.

    Notes
    -----
    Use as a context manager: entering creates the ``claims`` table when the store
    has none and starts the heartbeat; leaving stops it and drops every claim still
    held (of runs that did not finish).
    """

    def __init__(self, store, lease_s: float = LEASE_S):
        if not lease_s > 0:
            raise ValueError(f"lease_s must be > 0, not {lease_s!r}")
        self.store = store
        self.lease_s = float(lease_s)
        self.host, self.pid = platform.node(), os.getpid()
        self.owner = f"{self.host}:{self.pid}:{secrets.token_hex(6)}"
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -------------------------------------------------------------- lifetime
    def __enter__(self) -> Claims:
        with self.store.writing() as conn:
            conn.execute(_SCHEMA)
        self._stop.clear()
        self._thread = threading.Thread(target=self._beat, name="symid-claims", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.release_all()

    def _beat(self) -> None:
        while not self._stop.wait(self.lease_s / 4):
            try:
                self.renew()
            except Exception:  # noqa: BLE001 -- a missed beat only shortens the lease
                continue

    # -------------------------------------------------------------- claims
    def take(self, key: str, since: float | None = None) -> bool:
        """Claim run ``key``; False when it is done, failed since ``since`` or claimed.

        A claim of another runner counts while its lease holds and its claimant is
        not a vanished process of this host.
        """
        with self.store.writing() as conn:
            now = time.time()
            row = conn.execute('SELECT status, finished_at FROM runs WHERE "key" = ?',
                               (key,)).fetchone()
            if row is not None and (row[0] == "done"
                                    or (since is not None and (row[1] or 0.0) >= since)):
                return False
            claim = conn.execute('SELECT owner, host, pid, expires FROM claims WHERE "key" = ?',
                                 (key,)).fetchone()
            if claim is not None and claim[0] != self.owner and self._holds(claim, now):
                return False
            conn.execute(_CLAIM, (key, self.owner, self.host, self.pid,
                                  now + self.lease_s, now))
        return True

    def _holds(self, claim, now: float) -> bool:
        """Whether another runner's claim ``(owner, host, pid, expires)`` still holds."""
        _, host, pid, expires = claim
        if expires <= now:
            return False
        return host != self.host or alive(int(pid))

    def renew(self) -> int:
        """Extend the lease of every claim held; how many are held."""
        with self.store.writing() as conn:
            cur = conn.execute("UPDATE claims SET expires = ? WHERE owner = ?",
                               (time.time() + self.lease_s, self.owner))
            return cur.rowcount

    def finish(self, rec) -> None:
        """Store the run's record and drop its claim, in one transaction."""
        self.store.record(rec, also=[(_RELEASE, (rec.key, self.owner))])

    def release_all(self) -> None:
        """Drop every claim held (the runs are free for others at once)."""
        with self.store.writing() as conn:
            conn.execute("DELETE FROM claims WHERE owner = ?", (self.owner,))

    def others(self) -> set[str]:
        """Keys of the runs other runners hold claims on (claims that still hold)."""
        with self.store.writing() as conn:
            now = time.time()
            rows = conn.execute('SELECT "key", host, pid, expires FROM claims WHERE owner != ?',
                                (self.owner,)).fetchall()
        return {r[0] for r in rows if self._holds((None, *tuple(r)[1:]), now)}

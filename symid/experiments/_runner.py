"""Run an experiment's pending runs in parallel (joblib or Dask) and store each as it ends.

Only the calling process writes the store, one transaction per finished run, so an
interruption (Ctrl-C, a killed worker, a lost Dask worker) loses no finished run and
leaves no half-written row.  Runs already stored as done are skipped (resume);
failed runs are tried again.  Scheduling is joblib's (local processes) or Dask's
(an existing cluster, or a ``LocalCluster`` started here); symid adds no scheduler.

Several invocations on one store share the work: each claims a run in the store
before computing it (:mod:`symid.experiments._claims`), so every run is computed
once; one that finds every run left claimed by another live invocation waits for
them, and so ends when the experiment is complete.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from contextlib import contextmanager
from dataclasses import dataclass

from symid._utils._optional import require
from symid.experiments._claims import LEASE_S, POLL_S, Claims
from symid.experiments._execute import execute
from symid.experiments._spec import Experiment
from symid.experiments._store import RunStore


@dataclass(frozen=True)
class RunSummary:
    """What one invocation did (``by_others``: runs other invocations did meanwhile)."""

    experiment: str
    total: int
    skipped: int
    done: int
    failed: int
    seconds: float
    interrupted: bool = False
    by_others: int = 0


def pending_runs(experiment: Experiment, store: RunStore, runs: int | None = None):
    """The runs of ``experiment`` not yet stored as done, and how many are."""
    done = store.done_keys(experiment.name)
    specs = experiment.run_specs(runs)
    todo = [r for r in specs if r.key not in done]
    return todo, len(specs) - len(todo)


def run_experiment(experiment: Experiment, store: RunStore, *, runs: int | None = None,
                   jobs: int = 1, scheduler: str | None = None, dask_local: int | None = None,
                   quiet: bool = False, lease_s: float = LEASE_S,
                   poll_s: float = POLL_S) -> RunSummary:
    """Execute every pending run and record it; share them with other runners of the store.

    Parameters
    ----------
    experiment : Experiment
    store : RunStore
    runs : int, optional
        Seeds per (problem, method, variable); the spec's default when omitted.
    jobs : int, default=1
        Local worker processes (joblib) when no Dask option is given.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``).
    dask_local : int, optional
        Start a ``dask.distributed.LocalCluster`` with this many worker processes.
    quiet : bool, default=False
        No progress bar.
    lease_s : float, default=LEASE_S
        How long this runner's claims outlive it when it is killed on another host.
    poll_s : float, default=POLL_S
        How often to look again while the runs left are claimed by other runners.

    Raises
    ------
    StoreError
        When there are runs to do and the store cannot be written (before any is run).
    """
    todo, skipped = pending_runs(experiment, store, runs)
    start = time.perf_counter()
    if not todo:
        return RunSummary(experiment.name, skipped, skipped, 0, 0, 0.0)
    store.check_writable()
    counts = {"done": 0, "failed": 0, "others": 0}
    interrupted = False
    workers = dask_local or (jobs if scheduler is None else 0)
    with (_progress(len(todo), skipped, quiet, workers) as advance,
          Claims(store, lease_s) as claims,
          _backend(jobs, scheduler, dask_local) as results):
        try:
            _share(experiment, todo, claims, results, advance, counts, poll_s)
        except KeyboardInterrupt:
            interrupted = True
    return RunSummary(experiment.name, len(todo) + skipped, skipped, counts["done"],
                      counts["failed"], time.perf_counter() - start, interrupted,
                      counts["others"])


def _share(experiment, todo, claims, results, advance, counts, poll_s) -> None:
    """Claim, compute and record runs of ``todo`` until every one is settled."""
    since = time.time()
    mine: set[str] = set()
    while True:
        settled = claims.store.settled_keys(experiment.name, since) | mine
        left = [r for r in todo if r.key not in settled]
        for _ in range(len(todo) - len(left) - len(mine) - counts["others"]):
            counts["others"] += 1
            advance("other")
        if not left:
            return
        taken: list[str] = []
        for record in results(_claimed(left, claims, since, taken)):
            claims.finish(dataclasses.replace(record, spec_hash=experiment.spec_hash))
            mine.add(record.key)
            counts[record.status] += 1
            advance(record.status)
        if not taken:  # every run left is claimed by another runner: wait for them
            time.sleep(poll_s)


def _spread(runs, busy: set[str]) -> list:
    """``runs`` grouped by their data (problem, seed), starting far from others' claims.

    The groups keep their order but start in the middle of the longest stretch
    (circularly) with no run claimed by another runner: two runners on one store work
    on different data sets, and each makes a data set once, instead of both making
    every one (simulating a system can cost more than fitting it).  With no other
    runner the order is the spec's.
    """
    groups: dict = {}
    for run in runs:
        groups.setdefault((run.problem.name, run.seed), []).append(run)
    order = list(groups.values())
    hot = [i for i, group in enumerate(order) if any(r.key in busy for r in group)]
    start = 0
    if hot:
        n = len(order)
        gap, after = max(((hot[(j + 1) % len(hot)] - hot[j]) % n or n, hot[j])
                         for j in range(len(hot)))
        start = (after + (gap + 1) // 2) % n
    return [run for group in order[start:] + order[:start] for run in group]


def _claimed(left, claims, since, taken: list):
    """The runs of ``left`` this runner claims, claimed as they are asked for.

    A run found claimed or done meanwhile means another runner works nearby: the
    rest is spread again around the others' claims (:func:`_spread`).
    """
    queue = _spread(left, claims.others())[::-1]
    while queue:
        run = queue.pop()
        if claims.take(run.key, since):
            taken.append(run.key)
            yield run
        else:
            queue = _spread(queue[::-1], claims.others())[::-1]


@contextmanager
def _backend(jobs, scheduler, dask_local):
    """``results(runs) -> records``, as the runs end, with one pool for the invocation."""
    if scheduler is not None or dask_local:
        with _dask_client(scheduler, dask_local) as client:
            yield lambda source: _dask_results(client, source)
    elif jobs == 1:
        yield lambda source: (execute(r) for r in source)
    else:
        from joblib import Parallel, delayed

        # claimed one at a time, as a worker frees up: none waits claimed and idle
        parallel = Parallel(n_jobs=jobs, return_as="generator_unordered", pre_dispatch="n_jobs",
                            batch_size=1)
        yield lambda source: parallel(delayed(execute)(r) for r in source)


@contextmanager
def _dask_client(scheduler, dask_local):
    distributed = require("distributed", "running on Dask needs")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=int(dask_local), threads_per_worker=1, processes=True,
                               dashboard_address=None)
    client = Client(cluster if cluster is not None else scheduler)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _dask_results(client, source):
    """Keep every Dask worker busy with one run, claiming the next as one ends."""
    from distributed import as_completed

    def submit(run):
        key = f"symid-run-{next(serial)}-{run.key.rsplit('|', 1)[-1]}"
        return client.submit(execute, run, key=key, pure=False, retries=2)

    serial = itertools.count()
    width = max(1, sum(client.nthreads().values()))
    pending = as_completed([submit(r) for r in itertools.islice(source, width)])
    for future in pending:
        record = future.result()
        following = next(source, None)
        if following is not None:
            pending.add(submit(following))
        yield record


@contextmanager
def _progress(n_todo: int, skipped: int, quiet: bool, workers: int):
    """A rich progress bar: done / running / failed counts and an ETA; ``advance(status)``."""
    if quiet or n_todo == 0:
        yield lambda status: None
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("runs"), BarColumn(), MofNCompleteColumn(),
               TextColumn("running {task.fields[running]}"),
               TextColumn("failed {task.fields[failed]}"),
               TextColumn("skipped {task.fields[skipped]}"),
               TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    running = (lambda left: min(workers, left)) if workers else (lambda left: "?")
    with Progress(*columns, transient=False) as bar:
        task = bar.add_task("runs", total=n_todo, failed=0, skipped=skipped,
                            running=running(n_todo))
        failed = finished = 0

        def advance(status: str) -> None:
            nonlocal failed, finished
            failed += status == "failed"
            finished += 1
            bar.update(task, advance=1, failed=failed, running=running(n_todo - finished))

        yield advance

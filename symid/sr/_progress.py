"""Progress reporting of long fits with rich."""

from __future__ import annotations

import threading
from contextlib import contextmanager


@contextmanager
def epoch_progress(verbose: int, total: int, label: str = "SNGP", unit: str = "epochs"):
    """Yield ``advance(step, n_steps, rmse)`` for a rich bar, or ``None`` when quiet."""
    if not verbose:
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    lock = threading.Lock()
    columns = (TextColumn(label), BarColumn(),
               TextColumn("{task.completed}/{task.total} " + unit),
               TextColumn("best RMSE {task.fields[rmse]:.3e}"), TimeElapsedColumn())
    with Progress(*columns, transient=False) as bar:
        task = bar.add_task("fit", total=total, rmse=float("nan"))
        best = [float("inf")]

        def advance(epoch, n_epochs, rmse):
            with lock:
                best[0] = min(best[0], rmse)
                bar.update(task, advance=1, rmse=best[0])

        yield advance
        bar.update(task, completed=total)

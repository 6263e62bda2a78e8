"""Progress reporting of long fits with rich, on stderr, and whether the engine is compiled.

symid's search kernels are compiled by numba on first use (tens of seconds) and cached
next to the sources; :func:`needs_compiling` tells whether an engine's main kernel is
neither compiled in this process nor in the cache, so that a progress display can say
:data:`COMPILE_NOTICE` instead of looking stuck, and :func:`while_compiling` tells a display
when numba is compiling, so that it says so for as long as it lasts.
"""

from __future__ import annotations

import importlib
import threading
from contextlib import contextmanager
from pathlib import Path

COMPILE_NOTICE = "compiling the engine, once"
"""Shown while numba compiles an engine's kernels for the first time."""

ENGINE_KERNELS = {
    "SNGP": ("symid.sr.sngp._kernels", "run_generations"),
    "MGGP": ("symid.sr.mggp._breeding", "breed"),
    "BOSNGP": ("symid.sr.bosngp._kernels", "iterate_child"),
}
"""The compiled function at the heart of each engine's search, by progress label."""


def kernel_compiled(dispatcher) -> bool:
    """Whether a numba dispatcher is compiled in this process or has a cache index file.

    Something that is not a numba dispatcher (or whose cache numba does not expose)
    counts as compiled: no notice is better than a wrong one.
    """
    if getattr(dispatcher, "signatures", None):
        return True
    try:
        index = dispatcher._cache._cache_file._index_path
    except AttributeError:
        return not hasattr(dispatcher, "signatures")
    return Path(index).exists()


def needs_compiling(engine: str = "SNGP") -> bool:
    """Whether the first fit with ``engine`` (a key of :data:`ENGINE_KERNELS`) compiles."""
    if engine not in ENGINE_KERNELS:
        return False
    module, name = ENGINE_KERNELS[engine]
    return not kernel_compiled(getattr(importlib.import_module(module), name))


def compile_message(engine: str) -> str:
    """The line that announces the first compilation of ``engine``."""
    return (f"{engine}: {COMPILE_NOTICE} (tens of seconds; later runs load it from the "
            "cache) ...")


@contextmanager
def while_compiling(show):
    """Call ``show(True)`` when numba starts compiling in the block, ``show(False)`` when done.

    Only the outermost compilation counts (a kernel's callees compile inside it).  numba
    reports no compilation for a kernel it loads from its cache, so a warm run never
    calls ``show``.  A display that raises is not allowed to break the compilation.
    """
    from numba.core import event

    class Compiling(event.Listener):
        depth = 0

        def _show(self, active: bool) -> None:
            try:
                show(active)
            except Exception:  # a progress display must not stop a fit
                pass

        def on_start(self, ev) -> None:
            self.depth += 1
            if self.depth == 1:
                self._show(True)

        def on_end(self, ev) -> None:
            self.depth -= 1
            if self.depth == 0:
                self._show(False)

    with event.install_listener("numba:compile", Compiling()):
        yield


def stderr_console():
    """A rich console on stderr (progress must not mix with the results on stdout)."""
    from rich.console import Console

    return Console(stderr=True, highlight=False, soft_wrap=True)


@contextmanager
def epoch_progress(verbose: int, total: int, label: str = "SNGP", unit: str = "epochs"):
    """Yield ``advance(step, n_steps, rmse)`` for a rich bar on stderr, or ``None`` when quiet.

    ``total`` is the most steps the fit may run; when it ends the bar shows the steps run.

    When the engine of ``label`` still has to be compiled, a line says so first.
    """
    if not verbose:
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = stderr_console()
    if needs_compiling(label):
        console.print(compile_message(label))
    lock = threading.Lock()
    columns = (TextColumn(label), BarColumn(),
               TextColumn("{task.completed}/{task.total} " + unit),
               TextColumn("best RMSE {task.fields[rmse]:.3e}"), TimeElapsedColumn(),
               TextColumn("{task.fields[note]}"))
    with Progress(*columns, transient=False, console=console) as bar:
        task = bar.add_task("fit", total=total, rmse=float("nan"), note="")
        best, done = [float("inf")], [0]

        def advance(epoch, n_epochs, rmse):
            with lock:
                best[0] = min(best[0], rmse)
                done[0] += 1
                bar.update(task, advance=1, rmse=best[0])

        def compiling(active: bool) -> None:
            bar.update(task, note=f"[yellow]{COMPILE_NOTICE} ...[/yellow]" if active else "")
            bar.refresh()

        with while_compiling(compiling):
            yield advance
        # the total is an upper bound: a search that stopped early shows what it ran
        bar.update(task, total=max(done[0], 1), completed=max(done[0], 1))

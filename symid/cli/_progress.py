"""Progress of the long commands on stderr: stages with a spinner, the compile notice, and
the library's control warnings as one-line ``warning:`` messages.

Results go to stdout (:data:`symid.cli._common.out`); everything here goes to stderr, so
that a piped or redirected result stays clean.  rich draws the spinner only on a
terminal; ``--quiet`` turns the stages and the compile notice off (never the warnings).
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager

from rich.markup import escape

from symid.sr import (
    COMPILE_NOTICE,
    compile_message,
    needs_compiling,
    stderr_console,
    while_compiling,
)

err = stderr_console()
"""The console of progress and warnings (stderr)."""


def _noop(text: str) -> None:
    """A stage display that shows nothing (``--quiet``)."""


@contextmanager
def stages(quiet: bool = False):
    """Yield ``stage(text)``: a spinner on stderr with the current stage and elapsed time.

    While numba compiles (the first fit after an install), the stage says
    :data:`~symid.sr.COMPILE_NOTICE` after its text.  The spinner is
    transient (gone when the block ends) and drawn only on a terminal; elsewhere (a log
    file, a pipe) and with ``quiet`` nothing is shown.
    """
    if quiet or not err.is_terminal:
        yield _noop
        return
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task("starting ...", total=None)
        shown = {"text": "starting", "compiling": False}

        def show() -> None:
            text = escape(str(shown["text"]))   # the dict holds a flag too
            if shown["compiling"]:
                text += f": [yellow]{COMPILE_NOTICE}[/yellow]"
            bar.update(task, description=f"{text} ...")

        def stage(text: str) -> None:
            shown["text"] = text
            show()

        def compiling(active: bool) -> None:
            shown["compiling"] = active
            show()
            bar.refresh()

        with while_compiling(compiling):
            yield stage


def compile_notice(engine: str = "SNGP", quiet: bool = False) -> bool:
    """Say on stderr that ``engine``'s kernels are about to be compiled, if they are.

    Returns True when the notice was shown.
    """
    if quiet or not needs_compiling(engine):
        return False
    err.print(compile_message(engine))
    return True


def print_warning(text: str) -> None:
    """One ``warning:`` line on stderr."""
    err.print(f"[yellow]warning:[/yellow] {escape(text)}")


@contextmanager
def warnings_as_lines(*categories: type[Warning]):
    """Show the warnings of ``categories`` raised in the block as ``warning:`` lines.

    Each is shown once, when it is raised; other warnings go to the usual display.
    """
    with warnings.catch_warnings():
        for category in categories:
            warnings.simplefilter("always", category)
        default = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, categories):
                print_warning(" ".join(str(message).split()))
            else:
                default(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield

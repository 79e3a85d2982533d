"""Rich progress bars for long robotics work (reproduction stages, fleet verification), on stderr."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

COLUMNS = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
           TimeElapsedColumn(), TextColumn("{task.fields[detail]}"))


@contextmanager
def counting_bar(description: str, console: Console | None = None
                 ) -> Iterator[Callable[[int, int], None]]:
    """A bar that disappears when done; yields ``update(done, total)`` for the work to call.
    Off a terminal (a pipe, a log file) nothing is drawn."""
    console = console or Console(stderr=True)
    if not console.is_terminal:
        yield lambda done, total: None
        return
    with Progress(*COLUMNS, console=console, transient=True) as bars:
        task = bars.add_task(description, total=None, detail="")

        def update(done: int, total: int) -> None:
            bars.update(task, completed=done, total=total)

        yield update

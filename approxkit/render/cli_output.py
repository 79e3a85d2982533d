"""What the CLI prints: a rich progress bar while a study runs, then the table and files."""

from __future__ import annotations

from pathlib import Path
from types import TracebackType

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from approxkit.explore.explorer import ProgressEvent
from approxkit.explore.model import Study
from approxkit.render.jsonfmt import write_json
from approxkit.render.plots import plot_study
from approxkit.render.table import recommendation_text, study_table


class ProgressBar:
    """A rich progress bar fed by `explore`'s progress events; counts stored evaluations."""

    def __init__(self, console: Console, enabled: bool = True) -> None:
        self.stored = 0  # evaluations in the store for this study (measured now or before)
        self._progress = Progress(
            TextColumn("[bold]{task.fields[split]}"), BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn(), TextColumn("{task.description}"),
            console=console, disable=not enabled, transient=False,
        )
        self._task = self._progress.add_task("starting", total=None, split="")
        self._started = False

    def __enter__(self) -> ProgressBar:
        return self  # the bar starts with the first event, so early errors print alone

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._started:
            self._progress.stop()

    def update(self, event: ProgressEvent) -> None:
        if not self._started:
            self._progress.start()
            self._started = True
        if event.finished and event.label != "done":
            self.stored += 1
        verb = "stored" if event.reused else "measured" if event.finished else "measuring"
        self._progress.update(
            self._task, completed=event.done, total=event.total, split=event.split,
            description=f"{verb} {event.label}",
        )


def stdout_console() -> Console:
    """A console for results: the terminal's width, or 160 columns when piped (not 80)."""
    import sys

    return Console() if sys.stdout.isatty() else Console(width=160)


def show_study(
    study: Study, console: Console, *, json_path: str | None = None, plot_path: str | None = None
) -> None:
    """Print the table and the recommendation; write JSON and PNG when asked."""
    console.print(study_table(study))
    console.print(recommendation_text(study))
    if study.resumed:
        console.print(f"resumed: {study.resumed} evaluations were read from the store, not re-measured")
    if json_path:
        console.print(f"JSON written to {write_json(study, json_path)}")
    if plot_path:
        console.print(f"plots written to {plot_study(study, Path(plot_path))}")

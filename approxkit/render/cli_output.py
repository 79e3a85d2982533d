"""What the CLI prints: a rich progress bar while a study runs, then the table and files."""

from __future__ import annotations

import time
from pathlib import Path
from types import TracebackType

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from approxkit.explore.explorer import ProgressEvent
from approxkit.explore.model import Study
from approxkit.explore.plan import Plan, fmt_duration
from approxkit.render.csvfmt import write_csv
from approxkit.render.hotspots import fmt_seconds, left_out_text
from approxkit.render.jsonfmt import write_json
from approxkit.render.plots import plot_study
from approxkit.render.table import recommendation_text, study_table

PLAIN_EVERY_S = 15.0  # seconds between progress lines when stderr is not a terminal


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
        # without a terminal rich draws nothing until the end: a plain line now and then instead
        self._plain = console if enabled and not console.is_terminal else None
        self._last_line = 0.0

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
        # a search that may finish sooner (greedy) has no total yet, only its upper bound
        of = f" of up to {event.total}" if event.bound else f"/{event.total}"
        if self._plain is not None and event.finished:
            now = time.monotonic()
            if now - self._last_line >= PLAIN_EVERY_S or event.label == "done":
                self._last_line = now
                self._plain.print(f"approxkit: {event.done}{of} evaluations "
                                  f"({event.split}), last {verb} {event.label}", highlight=False,
                                  soft_wrap=True)
        self._progress.update(
            self._task, completed=event.done, total=None if event.bound else event.total,
            split=event.split,
            description=f"{verb} {event.label}" + (f" (up to {event.total} evaluations)" if event.bound else ""),
        )


def stdout_console() -> Console:
    """A console for results: the terminal's width, or 160 columns when piped (not 80)."""
    import sys

    return Console() if sys.stdout.isatty() else Console(width=160)


def show_study(
    study: Study, console: Console, *, json_path: str | None = None, plot_path: str | None = None,
    csv_path: str | None = None,
) -> None:
    """Print the table and the recommendation; write JSON, CSV and PNG when asked."""
    console.print(study_table(study))
    if study.stopped:
        console.print(f"approxkit: {study.stopped}", highlight=False)
    console.print(recommendation_text(study), soft_wrap=True, highlight=False)
    if study.resumed:
        console.print(f"resumed: {study.resumed} evaluations were read from the store, not re-measured")
    if json_path:
        console.print(f"JSON written to {write_json(study, json_path)}")
    if csv_path:
        console.print(f"CSV written to {write_csv(study, csv_path)}")
    if plot_path:
        console.print(f"plots written to {plot_study(study, Path(plot_path))}")


def plan_lines(plan: Plan, min_share: float | None) -> list[str]:
    """What profile says before it measures: sites kept and left out, levels that cannot pay,
    the strategy, the number of versions and the estimated time."""
    report = plan.hotspots
    lines = [
        f"approxkit: exact run of the {report.n_cases} {report.split} cases: "
        f"{fmt_seconds(report.seconds)} per sweep (instrumentation overhead "
        f"{100 * report.overhead:+.0f} %, see approxkit hotspots)"
    ]
    shares = []
    for dim in plan.space.dimensions:
        row = report.site(dim.site)
        share = "not timed" if row is None or row.share is None else f"{100 * row.share:.1f} %"
        shares.append(f"{dim.site} ({share})")
    rule = "named with --sites" if min_share is None else (
        f"(those the workload names, or taking >= {100 * min_share:g} % of the exact run's time)")
    n = len(plan.space.dimensions)
    lines.append(f"approxkit: exploring {n} site{'' if n == 1 else 's'} {rule}: {', '.join(shares)}")
    if plan.left_out:
        lines.append(f"approxkit: left out: {left_out_text(list(plan.left_out))}; "
                     "name them with --sites (or lower --min-share) to explore them anyway")
    notes = [f"{d.site.rpartition(':')[2]}={level}: {reason}"
             for d in plan.space.dimensions for level, reason in d.notes]
    if notes:
        lines.append("approxkit: levels that cannot pay (measured and shown, never combined or "
                     f"recommended): {'; '.join(notes)}")
    if plan.switched:
        lines.append(f"approxkit: {plan.switched}")
    est = plan.estimate
    budget = "" if plan.budget is None else f"; budget {plan.budget}, enforced"
    load = (f"at this machine's load: {report.contention:.1f}x wall time per CPU second"
            if report.contention >= 1.1 else "longer if the machine gets busier")
    lines.append(
        f"approxkit: {plan.strategy.name} search: {'up to ' if plan.strategy.name != 'grid' else ''}"
        f"{est.versions:,} version{'' if est.versions == 1 else 's'}, estimated {fmt_duration(est.seconds)} (timing and quality; "
        f"constraint checks not included; {load}){budget}"
    )
    return lines

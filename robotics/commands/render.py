"""Rich renderings of robotics results for the terminal, 80 columns wide without breaking words."""

from __future__ import annotations

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from robotics.fleets.safety import CONFIDENCE, SafetyReport, ScenarioConflict
from robotics.wording import plural


def conflict_rows(table: Table, conflicts: tuple[ScenarioConflict, ...], limit: int) -> None:
    for sc in conflicts[:limit]:
        c = sc.conflict
        cells = (str(c.cells[0]) if len(set(c.cells)) == 1
                 else " -> ".join(str(cell) for cell in c.cells))
        table.add_row(sc.scenario, c.kind, " & ".join(c.robots), str(c.t), cells)


def safety_table(report: SafetyReport, limit: int = 20) -> Group:
    """The verdict, its numbers, how the scenarios were drawn, and the conflicts behind it."""
    verdict = Text("accepted" if report.accepted else "REJECTED",
                   style="bold green" if report.accepted else "bold red")
    head = Table(show_header=False, box=box.SIMPLE)
    head.add_column("what", no_wrap=True)
    head.add_column("value")
    head.add_row("verdict", verdict)
    head.add_row("scenarios verified", f"{report.n_scenarios:,}")
    head.add_row("scenarios with an induced collision",
                 f"{report.n_colliding:,} ({report.collision_rate:.1%})")
    head.add_row(f"collision probability ({CONFIDENCE:.0%} upper bound)",
                 f"{report.collision_rate_upper95:.2%}")
    head.add_row("induced conflicts", f"{len(report.conflicts):,}")
    head.add_row("conflicts of the exact plans", f"{len(report.baseline_conflicts):,} (not counted)")
    head.add_row("scenarios that could not be planned", f"{len(report.failures):,}")
    head.add_row("conflict kinds checked", ", ".join(report.kinds))
    parts: list[Table | Text] = [Text("fleet safety", style="bold"),
                                 Text(f"config: {report.config or 'exact'}"), head]
    if report.drawing():
        parts.append(Text(f"Scenarios: {report.drawing()}."))
    if report.conflicts:
        shown = min(limit, len(report.conflicts))
        title = (f"the {plural(shown, 'induced conflict')}" if shown == len(report.conflicts)
                 else f"the first {shown:,} of {len(report.conflicts):,} induced conflicts")
        table = Table(title=title, box=box.SIMPLE_HEAD)
        for col in ("scenario", "kind", "robots", "t", "cells"):
            table.add_column(col, overflow="fold" if col == "scenario" else "ellipsis")
        conflict_rows(table, report.conflicts, limit)
        parts.append(table)
    if report.failures:
        scenario, error = report.failures[0]
        parts.append(Text(f"First planning failure: {scenario}: {error}"))
    return Group(*parts)

"""Rich renderings of robotics results, shared by the verify and reproduce commands."""

from __future__ import annotations

from rich.console import Group
from rich.table import Table
from rich.text import Text

from robotics.fleets.safety import CONFIDENCE, SafetyReport, ScenarioConflict


def conflict_rows(table: Table, conflicts: tuple[ScenarioConflict, ...], limit: int) -> None:
    for sc in conflicts[:limit]:
        c = sc.conflict
        cells = (str(c.cells[0]) if len(set(c.cells)) == 1
                 else " -> ".join(str(cell) for cell in c.cells))
        table.add_row(sc.scenario, c.kind, " & ".join(c.robots), str(c.t), cells)


def safety_table(report: SafetyReport, limit: int = 20) -> Group:
    """The verdict, its numbers, and the conflicts that caused it."""
    verdict = Text("accepted" if report.accepted else "REJECTED",
                   style="bold green" if report.accepted else "bold red")
    head = Table(title="fleet safety", show_header=False)
    head.add_column("what")
    head.add_column("value", overflow="fold")
    head.add_row("verdict", verdict)
    head.add_row("config", report.config or "exact")
    head.add_row("scenarios", str(report.n_scenarios))
    head.add_row("scenarios with an induced collision", f"{report.n_colliding} ({report.collision_rate:.1%})")
    head.add_row(f"collision probability, {CONFIDENCE:.0%} upper bound", f"{report.collision_rate_upper95:.2%}")
    head.add_row("induced conflicts", str(len(report.conflicts)))
    head.add_row("conflicts of the exact plans (not counted)", str(len(report.baseline_conflicts)))
    head.add_row("scenarios that could not be planned", str(len(report.failures)))
    head.add_row("conflict kinds checked", ", ".join(report.kinds))
    parts: list[Table | Text] = [head]
    if report.conflicts:
        table = Table(title=f"induced conflicts (first {min(limit, len(report.conflicts))} of {len(report.conflicts)})")
        for col in ("scenario", "kind", "robots", "t", "cells"):
            table.add_column(col)
        conflict_rows(table, report.conflicts, limit)
        parts.append(table)
    if report.failures:
        parts.append(Text(f"first planning failure: {report.failures[0][0]}: {report.failures[0][1]}"))
    return Group(*parts)

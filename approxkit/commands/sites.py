"""``approxkit sites TARGET [--json]``: the approximation sites of a module, a function or a workload."""

from __future__ import annotations

import argparse
import json

from approxkit.cli import EXIT_OK, Command


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", metavar="TARGET", help="a module, module:function or module:workload (or ./file.py, ./file.py:name)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _run(args: argparse.Namespace) -> int:
    from rich.table import Table

    from approxkit.render.cli_output import stdout_console
    from approxkit.sites import sites

    found = sites(args.target)
    if args.json:
        print(json.dumps([
            {"id": s.id, "kind": s.kind, "where": s.where,
             "levels": [str(k) for k in s.levels], "blockers": list(s.blockers)}
            for s in found
        ], indent=2))
        return EXIT_OK
    console = stdout_console()
    if not found:
        console.print(f"no approximation sites in {args.target}")
        return EXIT_OK
    table = Table(title=f"approximation sites in {args.target}")
    table.add_column("site", no_wrap=True, style="bold")
    for column in ("kind", "where", "levels", "blockers"):
        table.add_column(column, overflow="fold")
    for s in found:
        table.add_row(s.id, s.kind, s.where, _levels_text([str(k) for k in s.levels]),
                      ", ".join(s.blockers) or "-")
    console.print(table)
    return EXIT_OK


def _levels_text(levels: list[str]) -> str:
    """Short form of a level ladder: the first two, the last, and how many."""
    if len(levels) <= 3:
        return ", ".join(levels) or "-"
    return f"{levels[0]}, {levels[1]}, ..., {levels[-1]} ({len(levels)} levels)"


command = Command("sites", _configure, _run)

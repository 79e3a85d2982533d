"""``approxkit hotspots WORKLOAD [--json PATH]``: where an exact run spends time and energy, per site.

Runs the workload's cases exactly, plainly (timed and metered) and then instrumented (every
loop entry timed, native sites observed through ``ak.active``/``ak.record``), and prints each
site's share of the time and energy, entries, iterations, time per iteration and potential;
sites that never ran are listed last. The instrumentation's overhead is stated.
"""

from __future__ import annotations

import argparse

from approxkit.cli import EXIT_OK, Command, output_path


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("workload", metavar="WORKLOAD",
                        help="module:attribute (or ./file.py:attribute) naming an ak.Workload")
    parser.add_argument("--json", metavar="PATH", type=output_path, help="also write the hotspots as JSON")
    parser.add_argument("--meter", default="auto", metavar="NAME",
                        help="energy meter: auto, powercap, pyrapl, model, none (default: auto)")
    parser.add_argument("--cases", default="train", choices=("train", "test"),
                        help="which of the workload's cases to run (default: train, what "
                             "profile searches on)")


def _run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from approxkit.explore.hotspots import hotspots
    from approxkit.explore.study import resolve_meter
    from approxkit.explore.target import load_workload
    from approxkit.render.cli_output import stdout_console
    from approxkit.render.hotspots import hotspots_table

    workload = load_workload(args.workload)
    meter = resolve_meter(args.meter)
    report = hotspots(workload, meter=meter, split=args.cases)
    console = stdout_console()
    console.print(hotspots_table(report))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report.to_dict(), indent=2) + "\n", encoding="utf-8")
        console.print(f"JSON written to {out}")
    return EXIT_OK


command = Command("hotspots", _configure, _run)

"""``approxkit reproduce [--quick] [--out DIR]``: the paper's experiment end to end."""

from __future__ import annotations

import argparse
from pathlib import Path

from approxkit.cli import EXIT_INTERRUPTED, EXIT_OK, Command


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="a smaller run (about a minute)")
    parser.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                        help="where report.md, the figures and the study go (default: results/)")
    parser.add_argument("--meter", default="auto", metavar="NAME",
                        help="energy meter: auto, powercap, pyrapl, model, none (default auto)")
    parser.add_argument("--executor", default=None, metavar="SPEC",
                        help="where quality and fleet-safety checks run: serial (default), "
                             "processes:N, local[:N] (a Dask LocalCluster), dask://HOST:PORT; "
                             "timing and energy always run here, alone")


def _run(args: argparse.Namespace) -> int:
    import sys

    from rich.console import Console

    import energy
    from approxkit.explore import describe_executor as describe
    from approxkit.explore import open_executor
    from robotics.reproduce.run import reproduce
    from robotics.reproduce.settings import FULL, QUICK

    meter = energy.auto() if args.meter == "auto" else energy.get_meter(args.meter)
    console = Console()
    try:
        with open_executor(args.executor) as executor:
            if executor is not None:
                console.print(f"timing and energy measured on this machine, alone; quality and "
                              f"fleet-safety checks on {describe(executor)}")
            result = reproduce(args.out, QUICK if args.quick else FULL, meter=meter,
                               executor=executor)
    except KeyboardInterrupt:
        print(f"approxkit: interrupted; what was measured is in {args.out}/ (study.sqlite, "
              "results.json); run the same command again to resume Table 1 from the store",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    from rich.markup import escape

    from robotics.reproduce.summary import terminal_summary

    for line in terminal_summary(result, args.out):
        console.print(escape(line))
    return EXIT_OK


command = Command("reproduce", _configure, _run)

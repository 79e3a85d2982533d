"""``approxkit report DB``: re-render a stored study (table, JSON, plots) without measuring."""

from __future__ import annotations

import argparse

from approxkit.cli import EXIT_OK, Command, output_path


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("db", metavar="DB", help="an approxkit SQLite study store")
    parser.add_argument("--study", type=int, default=None, metavar="ID",
                        help="which stored study (default: the most recent)")
    parser.add_argument("--json", metavar="PATH", type=output_path, help="also write the study as JSON")
    parser.add_argument("--plot", metavar="PATH", type=output_path, help="also write the plots as PNG")
    parser.add_argument("--csv", metavar="PATH", type=output_path, help="also write one row per version and split as CSV")


def _run(args: argparse.Namespace) -> int:
    from approxkit.explore.store import Store
    from approxkit.explore.study import load_study
    from approxkit.render.cli_output import show_study, stdout_console

    with Store(args.db, create=False) as store:
        others = [row.id for row in store.studies()]
        study = load_study(store, args.study)
    console = stdout_console()
    show_study(study, console, json_path=args.json, plot_path=args.plot, csv_path=args.csv)
    if len(others) > 1:
        console.print(f"(the store holds studies {', '.join(map(str, others))}; pick one with --study ID)")
    return EXIT_OK


command = Command("report", _configure, _run)

"""``approxkit compare DB_A DB_B``: two stored studies side by side, matched by config.

For every version measured on the same split in both (before/after a code change, two
machines), the speedup and energy saving of each and the difference B - A with its 95 %
interval (each study's repeats resampled on their own), and the change in mean error.
"""

from __future__ import annotations

import argparse

from approxkit.cli import EXIT_OK, Command, output_path


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("db_a", metavar="DB_A", help="the first approxkit SQLite study store (A)")
    parser.add_argument("db_b", metavar="DB_B", help="the second store (B); differences are B - A")
    parser.add_argument("--study-a", type=int, default=None, metavar="ID",
                        help="which study of DB_A (default: the most recent)")
    parser.add_argument("--study-b", type=int, default=None, metavar="ID",
                        help="which study of DB_B (default: the most recent)")
    parser.add_argument("--json", metavar="PATH", type=output_path, help="also write the comparison as JSON")


def _run(args: argparse.Namespace) -> int:
    from approxkit.explore.compare import compare_stores
    from approxkit.render.cli_output import stdout_console
    from approxkit.render.compare import comparison_table, write_comparison_json

    comparison = compare_stores(args.db_a, args.db_b, args.study_a, args.study_b)
    console = stdout_console()
    console.print(comparison_table(comparison, args.db_a, args.db_b))
    for warning in comparison.warnings:
        console.print(f"note: {warning}")
    if comparison.only_a or comparison.only_b:
        console.print(f"unmatched: {len(comparison.only_a)} versions only in A, "
                      f"{len(comparison.only_b)} only in B")
    if args.json:
        console.print(f"JSON written to {write_comparison_json(comparison, args.json)}")
    return EXIT_OK


command = Command("compare", _configure, _run)

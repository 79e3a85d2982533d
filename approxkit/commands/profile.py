"""``approxkit profile WORKLOAD``: explore the approximate versions of a workload.

Measures every version the strategy picks (time, energy, quality, constraint verdicts), stores
each in the SQLite study store as it completes, prints the table and the recommended version.
"""

from __future__ import annotations

import argparse

from approxkit.cli import EXIT_INTERRUPTED, EXIT_OK, Command, output_path

DEFAULT_DB = ".approxkit/results.sqlite"
DEFAULT_BUDGET = "15m"  # = approxkit.explore.plan.DEFAULT_BUDGET (kept here: --help loads no explorer)
DEFAULT_MIN_SHARE = 0.02  # = approxkit.explore.plan.DEFAULT_MIN_SHARE


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("workload", metavar="WORKLOAD",
                        help="module:attribute (or ./file.py:attribute) naming an ak.Workload")
    parser.add_argument("--strategy", default="auto", choices=("auto", "grid", "greedy"),
                        help="grid: every combination; greedy: each site's levels, then hill "
                             "climbing over combinations; auto (default): grid when it fits "
                             "--budget, else greedy")
    parser.add_argument("--budget", default=None, metavar="N|TIME",
                        help="most versions (e.g. 200) or time (90s, 15m, 2h) the search may "
                             f"spend (default with --strategy auto: {DEFAULT_BUDGET})")
    parser.add_argument("--min-share", type=float, default=None, metavar="S",
                        help="explore only sites taking at least this fraction of the exact "
                             f"run's time (default {DEFAULT_MIN_SHARE:g}; sites named with "
                             "--sites are always kept)")
    parser.add_argument("--csv", metavar="PATH", type=output_path, help="also write one row per version and split as CSV")
    parser.add_argument("--sites", metavar="ID,..", help="site ids to vary (default: the workload's)")
    parser.add_argument("--levels", metavar="KNOB,..",
                        help="levels for every site, e.g. modulo:0.2,modulo:0.5 (default: each site's)")
    parser.add_argument("--meter", default="auto", metavar="NAME",
                        help="energy meter: auto, powercap, pyrapl, model, none (default: auto)")
    parser.add_argument("--repeat", type=int, default=5, metavar="N",
                        help="interleaved measured repeats per case (default: 5)")
    parser.add_argument("--min-window", type=float, default=0.1, metavar="S",
                        help="shortest measuring window in seconds (default: 0.1)")
    parser.add_argument("--max-error", type=float, default=None, metavar="E",
                        help="error budget of the recommended version (mean error)")
    parser.add_argument("--max-failed", type=float, default=0.0, metavar="F",
                        help="largest fraction of failed cases a recommended version may have (default 0)")
    parser.add_argument("--objective", default="energy", choices=("energy", "time"),
                        help="what the search minimises (default: energy; time with meter none)")
    parser.add_argument("--report-on", default="all", choices=("all", "front"),
                        help="which versions to measure on the test cases (default: all)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (recorded)")
    parser.add_argument("--db", default=DEFAULT_DB, metavar="PATH",
                        help=f"SQLite study store (default: {DEFAULT_DB})")
    parser.add_argument("--json", metavar="PATH", type=output_path, help="also write the study as JSON")
    parser.add_argument("--plot", metavar="PATH", type=output_path, help="also write the plots as PNG")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="worker processes for quality and constraint checks (default: 1); "
                             "shorthand for --executor processes:N")
    parser.add_argument("--executor", metavar="SPEC",
                        help="where quality and constraint checks run: serial, processes:N, local "
                             "(a fresh Dask LocalCluster), local:N, dask://HOST:PORT (a running "
                             "Dask scheduler); timing and energy always run here, alone")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def executor_spec(executor: str | None, jobs: int) -> str | None:
    """The ``--executor`` spec, with ``--jobs N`` as a shorthand for ``processes:N``."""
    from approxkit.executors import ExecutorError

    if jobs < 1:
        raise ExecutorError(f"--jobs {jobs} is not allowed; allowed: an integer >= 1")
    if executor is not None and jobs > 1:
        raise ExecutorError(f"--jobs {jobs} and --executor {executor!r} are alternatives; give one")
    return executor if executor is not None else (f"processes:{jobs}" if jobs > 1 else None)


def where_message(executor_text: str) -> str:
    """What the CLI says about where the work runs."""
    return (f"approxkit: timing and energy measured on this machine, alone; "
            f"quality and constraint checks on {executor_text}")


def _run(args: argparse.Namespace) -> int:
    import sys

    from rich.console import Console

    from approxkit.executors import ExecutorSpec, describe, open_executor
    from approxkit.explore.plan import Budget, check_min_share, plan_study
    from approxkit.explore.space import build_space, parse_list
    from approxkit.explore.study import check_settings, explore, resolve_meter
    from approxkit.explore.target import load_workload
    from approxkit.render.cli_output import ProgressBar, plan_lines, show_study, stdout_console
    from approxkit.sites import check_site_id

    spec = ExecutorSpec.parse(executor_spec(args.executor, args.jobs))
    budget = None if args.budget is None else Budget.parse(args.budget)
    named = parse_list(args.sites, "--sites")
    for site_id in named or ():
        check_site_id(site_id)
    min_share = None if named else check_min_share(
        DEFAULT_MIN_SHARE if args.min_share is None else args.min_share)
    check_settings(args.objective, args.max_error, args.max_failed, args.repeat, args.min_window,
                   args.report_on)
    workload = load_workload(args.workload)
    space = build_space(workload, named, parse_list(args.levels, "--levels"))
    meter = resolve_meter(args.meter)
    out = stdout_console()
    out.print(f"approxkit: measuring where an exact run of {workload.name!r} spends its time ...",
              highlight=False)
    plan = plan_study(workload, space, meter=meter, strategy=args.strategy, budget=budget,
                      min_share=min_share, repeats=args.repeat, min_window_s=args.min_window,
                      report_on=args.report_on)
    for line in plan_lines(plan, min_share):
        out.print(line, soft_wrap=True, highlight=False)
    err = Console(stderr=True)
    bar = ProgressBar(err, enabled=not args.no_progress)
    with open_executor(spec) as executor:
        if executor is not None:
            print(where_message(describe(executor)), file=sys.stderr)
        try:
            with bar:
                study = explore(
                    args.workload, space=plan.space, strategy=plan.strategy, budget=plan.budget,
                    objective=args.objective, max_error=args.max_error, max_failed=args.max_failed,
                    meter=meter, repeats=args.repeat, min_window_s=args.min_window, store=args.db,
                    executor=executor, progress=bar.update, seed=args.seed, report_on=args.report_on,
                )
        except KeyboardInterrupt:
            print(
                f"approxkit: interrupted; {bar.stored} evaluations of workload {workload.name!r} "
                f"are stored in {args.db}; rerun the same command (same options and --db) to resume",
                file=sys.stderr,
            )
            return EXIT_INTERRUPTED
    show_study(study, out, json_path=args.json, plot_path=args.plot, csv_path=args.csv)
    return EXIT_OK


command = Command("profile", _configure, _run)

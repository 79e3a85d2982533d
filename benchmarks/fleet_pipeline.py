"""Where a fleet's energy goes: the fastest exact task pipeline beside the recommended one.

For each fleet size, one seeded test fleet of `robotics.workloads:warehouse_fleet` on the
500 x 500 random warehouse (robots and tasks on 2n distinct free cells) runs through
`robotics.plan_tasks` exactly and under the recommended config
(`robotics.task_workload.RECOMMENDED`), interleaved: each repeat runs both, alternating which
goes first, after one warm-up run of each (compiled kernels loaded, not timed;
`robotics.reproduce.pipeline.interleaved_plans`). Per stage the wall time and energy of every
run, and the per-run ratios exact / recommended, are kept (median, min, max); energy is the
`energy` meter's (on a machine without RAPL an estimate from CPU time, labelled). The machine
may be shared: compare the ratios of one run.

Run: ``.venv/bin/python benchmarks/fleet_pipeline.py`` (``--robots 50,200,1000``,
``--repeat 3``, ``--config JSON``); writes ``benchmarks/results/fleet_pipeline.json``, which
``benchmarks/render_docs.py`` turns into the table in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rich.console import Console

import approxkit as ak
import energy
from robotics.fleets.tasks import STAGES, TaskPlan
from robotics.reproduce.pipeline import interleaved_plans, summary
from robotics.task_workload import RECOMMENDED, TEST_SEED, WAREHOUSE, TaskFleet

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import MIN_RUNS, console_table, ratio, record, spread  # noqa: E402

TOTAL = "whole pipeline"


def per_run(plans: list[TaskPlan], stage: str, what: str) -> list[float]:
    """Seconds or joules of one stage (or the whole pipeline) in every run."""
    if stage == TOTAL:
        return [p.seconds if what == "s" else (p.joules or 0.0) for p in plans]
    return [p.stage(stage).seconds if what == "s" else (p.stage(stage).joules or 0.0)
            for p in plans]


def rows_of(robots: int, plans: dict[str, list[TaskPlan]]) -> list[dict[str, Any]]:
    """One result row per stage and the whole pipeline: spreads and per-run ratios."""
    rows = []
    for stage in (*STAGES, TOTAL):
        e_s, a_s = per_run(plans["exact"], stage, "s"), per_run(plans["approx"], stage, "s")
        e_j, a_j = per_run(plans["exact"], stage, "j"), per_run(plans["approx"], stage, "j")
        rows.append({"robots": robots, "stage": stage, "exact s": spread(e_s),
                     "recommended s": spread(a_s), "time ratio": ratio(e_s, a_s),
                     "exact J": spread(e_j), "recommended J": spread(a_j),
                     "energy ratio": ratio(e_j, a_j)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="50,200,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--repeat", type=int, default=MIN_RUNS,
                        help=f"interleaved runs per version, at least {MIN_RUNS}")
    parser.add_argument("--config", default=RECOMMENDED.to_json(),
                        help="the approximate config (JSON; default: the recommended one)")
    args = parser.parse_args()
    if args.repeat < MIN_RUNS:
        parser.error(f"--repeat must be at least {MIN_RUNS}, got {args.repeat}")
    config = ak.Config.from_json(args.config)
    meter = energy.auto()
    console = Console(width=150)
    rows: list[dict[str, Any]] = []
    outcomes = []
    for n in [int(x) for x in args.robots.split(",") if x]:
        fleet = TaskFleet(WAREHOUSE, n, TEST_SEED + n)
        console.print(f"running {fleet} ...")
        plans = interleaved_plans(fleet, config, args.repeat, meter)
        run = summary(fleet, config, plans)
        rows += rows_of(n, plans)
        console.print(console_table(f"{n:,} robots", rows_of(n, plans), {}))
        line = (f"{n:,} robots: total path cost {run.exact_cost:,} exact, {run.approx_cost:,} "
                f"recommended ({run.cost_increase:+.2%}); makespan {run.exact_makespan} / "
                f"{run.approx_makespan}; conflicts before repair {run.exact_conflicts_before} / "
                f"{run.approx_conflicts_before}, after repair {run.exact_conflicts} / "
                f"{run.approx_conflicts}")
        console.print(line)
        outcomes.append({"robots": n, "fleet": str(fleet), "exact cost": run.exact_cost,
                         "recommended cost": run.approx_cost,
                         "cost increase %": 100 * run.cost_increase,
                         "exact makespan": run.exact_makespan,
                         "recommended makespan": run.approx_makespan,
                         "conflicts after repair": run.approx_conflicts,
                         "conflicts before repair (exact / recommended)":
                             f"{run.exact_conflicts_before} / {run.approx_conflicts_before}"})
    source = meter.status().reason
    console.print(f"energy: {source}; config: {config.to_json(indent=None)}")
    units = {"time ratio": "×", "energy ratio": "×"}
    formats = {"exact s": ".4f", "recommended s": ".4f", "exact J": ".3f",
               "recommended J": ".3f", "time ratio": ".1f", "energy ratio": ".1f"}
    console.print(f"wrote {record('fleet_pipeline', rows, {'config': config.to_dict(), 'energy': source, 'formats': formats, 'units': units})}")
    console.print(f"wrote {record('fleet_pipeline_quality', outcomes, {'config': config.to_dict(), 'formats': {'cost increase %': '+.2f'}})}")


if __name__ == "__main__":
    main()

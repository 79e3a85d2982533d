"""Where a fleet's energy goes: the fastest exact task pipeline beside the recommended one.

For each fleet size, one seeded test fleet of `robotics.workloads:warehouse_fleet` on the
500 x 500 random warehouse (robots and tasks on 2n distinct free cells) runs through
`robotics.plan_tasks` with both exact assignments (the lazy method, `robotics.plan_tasks`'
default, and the verified one, `robotics.fleets.assign.VERIFIED`) and under the recommended
config (`robotics.task_workload.RECOMMENDED`), interleaved: each repeat runs all three, the
order rotating, after one warm-up run of each (compiled kernels loaded, not timed;
`robotics.reproduce.pipeline.interleaved_plans`). The baseline is the faster exact pipeline on
that fleet (least median energy): per stage the wall time and energy of its runs and the
recommended one's, and the per-run ratios, are kept (median, min, max); a second table gives
both exact pipelines' whole energy and which one is the baseline. Energy is the `energy`
meter's (on a machine without RAPL an estimate from CPU time, labelled). The machine may be
shared: compare the ratios of one run.

Quality, per fleet (these and the MovingAI map's test fleets of 50 and 200 robots): the
assignment's true total (the exact costs of the pairs it chose, `robotics.cost_matrix`)
against the optimum before repair, and the path cost after repair against the exact
pipeline's (repair's waits depend on which of near-optimal assignments is chosen, so both are
shown). The map's landmark fields (`robotics.planning.fields.map_landmarks`), which the exact
and the recommended assignment both bound with, are searched once per map and kept with it:
the warm-up run pays for them; their one-time
CPU cost on a fresh copy of the map is printed and recorded.


One fleet decides little: which exact pipeline is faster, how many conflicts repair meets and
where its waits land all vary from fleet to fleet. So each size also runs ``--fleets`` seeded
test fleets of the workload (the first is the fleet above) the same way and gives, per fleet,
the fastest exact pipeline's and the recommended one's whole energy, their ratio and the path
cost after repair, then per size the median (min–max) ratio and the mean and max cost
increase: the targets are judged on those.

Run: ``.venv/bin/python benchmarks/fleet_pipeline.py`` (``--robots 50,200,1000``,
``--repeat 3``, ``--fleets 5``, ``--config JSON``); writes ``benchmarks/results/fleet_pipeline*.json``, which
``benchmarks/render_docs.py`` turns into the table in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from rich.console import Console

import approxkit as ak
import energy
from robotics.fleets.assign import assign_tasks, cost_matrix
from robotics.fleets.tasks import STAGES, TaskPlan, plan_tasks
from robotics.planning import maps
from robotics.planning.fields import map_landmarks
from robotics.reproduce.pipeline import APPROX, TARGET_RATIO, interleaved_plans, summary
from robotics.reproduce.results import FleetFamily, PipelineRun
from robotics.task_workload import (
    MOVINGAI,
    RECOMMENDED,
    TEST_SEED,
    WAREHOUSE,
    TaskFleet,
    fleet_map,
    fleets,
    movingai_skipped,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import MIN_RUNS, console_table, ratio, record, spread  # noqa: E402

TOTAL = "whole pipeline"


def per_run(plans: list[TaskPlan], stage: str, what: str) -> list[float]:
    """Seconds or joules of one stage (or the whole pipeline) in every run."""
    if stage == TOTAL:
        return [p.seconds if what == "s" else (p.joules or 0.0) for p in plans]
    return [p.stage(stage).seconds if what == "s" else (p.stage(stage).joules or 0.0)
            for p in plans]


def rows_of(robots: int, plans: dict[str, list[TaskPlan]], exact: str) -> list[dict[str, Any]]:
    """One result row per stage and the whole pipeline, the ``exact`` pipeline beside the
    recommended one: spreads and per-run ratios."""
    rows = []
    for stage in (*STAGES, TOTAL):
        e_s, a_s = per_run(plans[exact], stage, "s"), per_run(plans[APPROX], stage, "s")
        e_j, a_j = per_run(plans[exact], stage, "j"), per_run(plans[APPROX], stage, "j")
        rows.append({"robots": robots, "stage": stage, "exact s": spread(e_s),
                     "recommended s": spread(a_s), "time ratio": ratio(e_s, a_s),
                     "exact J": spread(e_j), "recommended J": spread(a_j),
                     "energy ratio": ratio(e_j, a_j)})
    return rows


def exact_pipelines(robots: int, plans: dict[str, list[TaskPlan]], exact: str) -> dict[str, Any]:
    """Whole-pipeline energy of the two exact assignments and the recommended version, all
    timed interleaved, and the recommended version's saving against the faster exact one
    (``exact``)."""
    lazy, checked = per_run(plans["lazy"], TOTAL, "j"), per_run(plans["verified"], TOTAL, "j")
    approx = per_run(plans[APPROX], TOTAL, "j")
    return {"robots": robots, "exact (lazy) J": spread(lazy), "exact (verified) J": spread(checked),
            "verified / lazy": ratio(checked, lazy), "fastest exact": exact,
            "recommended J": spread(approx),
            "energy ratio": ratio(per_run(plans[exact], TOTAL, "j"), approx)}


def before_repair(fleet: TaskFleet, config: ak.Config) -> dict[str, Any]:
    """The optimum and the ``config`` assignment's true total on ``fleet``, before repair."""
    grid = fleet_map(fleet.map)
    starts, goals = fleet.tasks()
    exact = cost_matrix(grid, starts, goals)
    optimum = assign_tasks(grid, starts, goals).cost
    with ak.use(config):
        chosen = assign_tasks(grid, starts, goals)
    true = float(sum(exact[i, j] for i, j in chosen.items()))
    return {"optimum before repair": int(optimum), "recommended before repair": int(true),
            "before repair %": 100 * (true / optimum - 1)}


def fleet_row(run: PipelineRun) -> dict[str, Any]:
    """One fleet's whole-pipeline energy, fastest exact against recommended, and its outcome."""
    return {"robots": run.robots, "seed": run.seed, "fastest exact": run.exact_method,
            "exact (lazy) J": run.exact_by_method["lazy"],
            "exact (verified) J": run.exact_by_method["verified"],
            "recommended J": run.total.approx_j, "energy ratio": run.energy_ratio,
            "cost increase %": 100 * run.cost_increase,
            "conflicts before repair (exact / recommended)":
                f"{run.exact_conflicts_before} / {run.approx_conflicts_before}",
            "conflicts after repair": run.approx_conflicts}


def size_summary(robots: int, runs: list[PipelineRun]) -> dict[str, Any]:
    """Per size over its fleets: the energy ratio's median (min–max), the cost increase's mean
    and max, and every fleet's conflicts after repair."""
    family = FleetFamily(tuple(runs))
    ratios = family.savings
    return {"robots": robots, "fleets": len(runs),
            "energy ratio (median)": family.saving,
            "energy ratio (min)": min(ratios), "energy ratio (max)": max(ratios),
            "fleets at target": (f"{sum(x >= TARGET_RATIO[robots] for x in ratios)} of {len(runs)}"
                                 if robots in TARGET_RATIO else "–"),
            "cost increase % (mean)": 100 * family.mean_cost,
            "cost increase % (max)": 100 * family.worst_cost,
            "conflicts after repair": family.conflicts}


def landmark_seconds() -> float:
    """CPU seconds of the 500 x 500 warehouse's landmark fields on a fresh copy of the map."""
    c0 = time.process_time()
    map_landmarks(maps.random_warehouse(500, 500, seed=0))
    return time.process_time() - c0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="50,200,1000", help="fleet sizes, comma-separated")
    parser.add_argument("--repeat", type=int, default=MIN_RUNS,
                        help=f"interleaved runs per version, at least {MIN_RUNS}")
    parser.add_argument("--fleets", type=int, default=5,
                        help="seeded test fleets per size for the per-fleet table (at least 1)")
    parser.add_argument("--config", default=RECOMMENDED.to_json(),
                        help="the approximate config (JSON; default: the recommended one)")
    args = parser.parse_args()
    if args.repeat < MIN_RUNS:
        parser.error(f"--repeat must be at least {MIN_RUNS}, got {args.repeat}")
    if args.fleets < 1:
        parser.error(f"--fleets must be at least 1, got {args.fleets}")
    config = ak.Config.from_json(args.config)
    meter = energy.auto()
    console = Console(width=150)
    rows: list[dict[str, Any]] = []
    fastest: list[dict[str, Any]] = []
    outcomes = []
    per_fleet: list[dict[str, Any]] = []
    per_size: list[dict[str, Any]] = []
    for n in [int(x) for x in args.robots.split(",") if x]:
        fleet, *others = fleets((n,), TEST_SEED, per_size=args.fleets, maps=(WAREHOUSE,))
        console.print(f"running {fleet} ...")
        plans = interleaved_plans(fleet, config, args.repeat, meter)
        run = summary(fleet, config, plans)
        rows += rows_of(n, plans, run.exact_method)
        console.print(console_table(f"{n:,} robots: the fastest exact pipeline "
                                    f"({run.exact_method}) beside the recommended one",
                                    rows[-len(STAGES) - 1:], {}))
        fastest.append(exact_pipelines(n, plans, run.exact_method))
        console.print(console_table(f"{n:,} robots: the exact pipelines", fastest[-1:], {}))
        line = (f"{n:,} robots: total path cost {run.exact_cost:,} exact, {run.approx_cost:,} "
                f"recommended ({run.cost_increase:+.2%}); makespan {run.exact_makespan} / "
                f"{run.approx_makespan}; conflicts before repair {run.exact_conflicts_before} / "
                f"{run.approx_conflicts_before}, after repair {run.exact_conflicts} / "
                f"{run.approx_conflicts}")
        console.print(line)
        runs = [run]
        for other in others:
            console.print(f"running {other} ...")
            runs.append(summary(other, config, interleaved_plans(other, config, args.repeat, meter)))
        per_fleet += [fleet_row(r) for r in runs]
        per_size.append(size_summary(n, runs))
        console.print(console_table(f"{n:,} robots: {len(runs)} test fleets",
                                    per_fleet[-len(runs):], {}))
        console.print(console_table(f"{n:,} robots over its test fleets", per_size[-1:], {}))
        outcomes.append({"robots": n, "fleet": str(fleet), **before_repair(fleet, config),
                         "exact cost": run.exact_cost,
                         "recommended cost": run.approx_cost,
                         "cost increase %": 100 * run.cost_increase,
                         "exact makespan": run.exact_makespan,
                         "recommended makespan": run.approx_makespan,
                         "conflicts after repair": run.approx_conflicts,
                         "conflicts before repair (exact / recommended)":
                             f"{run.exact_conflicts_before} / {run.approx_conflicts_before}"})
    for n in [] if movingai_skipped() else [50, 200]:
        fleet = TaskFleet(MOVINGAI, n, TEST_SEED + n)
        starts, goals = fleet.tasks()
        exact, approx = (plan_tasks(fleet_map(MOVINGAI), starts, goals, config=c)
                         for c in (None, config))
        outcomes.append({"robots": n, "fleet": str(fleet), **before_repair(fleet, config),
                         "exact cost": exact.cost, "recommended cost": approx.cost,
                         "cost increase %": 100 * (approx.cost / exact.cost - 1),
                         "exact makespan": exact.makespan,
                         "recommended makespan": approx.makespan,
                         "conflicts after repair": len(approx.conflicts),
                         "conflicts before repair (exact / recommended)":
                             f"{len(exact.plan.conflicts_before or [])} / "
                             f"{len(approx.plan.conflicts_before or [])}"})
    for row in outcomes:
        console.print(f"{row['fleet']}: before repair {row['recommended before repair']:,} vs "
                      f"optimum {row['optimum before repair']:,} ({row['before repair %']:+.2f}%);"
                      f" after repair {row['recommended cost']:,} vs exact {row['exact cost']:,} "
                      f"({row['cost increase %']:+.2f}%); conflicts {row['conflicts after repair']}")
    once = landmark_seconds()
    console.print(f"landmark fields of the 500 x 500 warehouse, once per map: {once:.2f} s CPU")
    source = meter.status().reason
    console.print(f"energy: {source}; config: {config.to_json(indent=None)}")
    units = {"time ratio": "×", "energy ratio": "×"}
    formats = {"exact s": ".4f", "recommended s": ".4f", "exact J": ".3f",
               "recommended J": ".3f", "time ratio": ".1f", "energy ratio": ".1f"}
    console.print(f"wrote {record('fleet_pipeline', rows, {'config': config.to_dict(), 'energy': source, 'formats': formats, 'units': units})}")
    console.print(f"wrote {record('fleet_pipeline_fastest', fastest, {'config': config.to_dict(), 'energy': source, 'formats': {'exact (lazy) J': '.3f', 'exact (verified) J': '.3f', 'recommended J': '.3f', 'verified / lazy': '.2f', 'energy ratio': '.1f'}, 'units': {'verified / lazy': '×', 'energy ratio': '×'}})}")
    ratios = [f"energy ratio ({x})" for x in ("median", "min", "max")]
    joules = {k: ".3f" for k in ("exact (lazy) J", "exact (verified) J", "recommended J")}
    console.print(f"wrote {record('fleet_pipeline_fleets', per_fleet, {'config': config.to_dict(), 'energy': source, 'formats': {**joules, 'energy ratio': '.1f', 'cost increase %': '+.2f'}, 'units': {'energy ratio': '×'}})}")
    console.print(f"wrote {record('fleet_pipeline_sizes', per_size, {'config': config.to_dict(), 'energy': source, 'formats': {**dict.fromkeys(ratios, '.1f'), 'cost increase % (mean)': '+.2f', 'cost increase % (max)': '+.2f'}, 'units': dict.fromkeys(ratios, '×')})}")
    console.print(f"wrote {record('fleet_pipeline_quality', outcomes, {'config': config.to_dict(), 'landmark fields once per map, CPU s': round(once, 3), 'formats': {'cost increase %': '+.2f', 'before repair %': '+.2f'}})}")


if __name__ == "__main__":
    main()

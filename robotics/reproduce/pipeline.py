"""Where a fleet's energy goes: the task pipeline per stage, the fastest exact beside the
recommended approximation (the reproduction's section of that name, and
``benchmarks/fleet_pipeline.py``).

One fleet of `robotics.task_workload` per size runs through `robotics.plan_tasks` with each
exact assignment (`EXACT`: the lazy method and the verified one) and under the recommended
config, interleaved (each repeat runs every version, the order rotating, after a warm-up run of
each); per stage the median seconds and joules are kept. The baseline is the faster of the
exact pipelines on that fleet: every saving is stated against the fastest exact method. The
recommended config is also checked by the workload's `TaskSafety` constraint (zero conflicts
over a seeded family of fleets).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence

import approxkit as ak
import energy
from robotics.fleets.assign import VERIFIED
from robotics.fleets.tasks import STAGES, TaskPlan, plan_tasks
from robotics.reproduce.results import (
    FleetFamily,
    PipelineRun,
    PipelineSafety,
    StageCost,
    families,
)
from robotics.task_workload import (
    RECOMMENDED,
    SAFETY_SEED,
    TEST_SEED,
    WAREHOUSE,
    TaskFleet,
    TaskSafety,
    fleet_map,
    fleets,
    outcome,
)
from robotics.wording import plural

#: issue 11's targets: the whole pipeline's energy saving per fleet size, and the path cost
TARGET_RATIO = {200: 5.0, 1000: 10.0}
TARGET_COST = 0.01

PAPER_FRAMING = (
    "The paper approximates A* by loop perforation and finds that each robot's path stays fine "
    "while the fleet collides. In a warehouse fleet with tasks to assign, A* is a small part of "
    "the work: the assignment is where the energy goes. So the exact assignment is made lazy "
    "first (exact costs only where its LP duals need them: the same optimum as the dense cost "
    "matrix and Hungarian method, for a fraction of the searches), then approximated where "
    "it still costs: the recommended cost model searches nothing, every pair costs its lower "
    "bound from the Manhattan distance and the map's landmark fields (searched once per map). "
    "The planner stays exact, repair removes every conflict and verification checks the "
    "result. Two exact assignments are timed, the lazy method and the verified one (every "
    "pair's bound, then one exact search per chosen pair until none is left at its bound); "
    "each saving below is against the faster of the two on that fleet.")
ASSIGNMENT = ("cost matrix", "assignment solve")  # the stages the assignment's sites approximate
#: the exact pipelines, by their assignment: `robotics.plan_tasks`' lazy method (no config) and
#: the verified one (`robotics.fleets.assign.VERIFIED`); the faster is each fleet's baseline
EXACT: dict[str, ak.Config | None] = {"lazy": None, "verified": VERIFIED}
APPROX = "approx"


def interleaved_plans(fleet: TaskFleet, config: ak.Config, repeats: int,
                      meter: energy.Meter) -> dict[str, list[TaskPlan]]:
    """``repeats`` runs of each exact pipeline (keys of `EXACT`) and of the ``config`` one
    (`APPROX`) on one fleet, taking turns (the order rotates, so each goes first as often),
    after a warm-up run of each."""
    grid = fleet_map(fleet.map)
    starts, goals = fleet.tasks()
    versions = [*EXACT.items(), (APPROX, config)]
    plans: dict[str, list[TaskPlan]] = {name: [] for name, _ in versions}
    for _, cfg in versions:  # warm-up: compiled kernels loaded, not timed
        plan_tasks(grid, starts, goals, config=cfg, meter=meter)
    for r in range(repeats):
        for name, cfg in versions[r % len(versions):] + versions[:r % len(versions)]:
            plans[name].append(plan_tasks(grid, starts, goals, config=cfg, meter=meter))
    return plans


def cost(plan: TaskPlan) -> float:
    """A run's energy, or its seconds where the meter measures time only."""
    return plan.joules if plan.joules is not None else plan.seconds


def fastest_exact(plans: dict[str, list[TaskPlan]]) -> str:
    """The exact pipeline (a key of `EXACT`) with the least median energy in ``plans``."""
    return min(EXACT, key=lambda name: statistics.median(cost(p) for p in plans[name]))


def measure_pipeline(fleet: TaskFleet, config: ak.Config, repeats: int,
                     meter: energy.Meter) -> PipelineRun:
    """The exact and the ``config`` pipeline on one fleet, interleaved, per stage (medians)."""
    return summary(fleet, config, interleaved_plans(fleet, config, repeats, meter))


def summary(fleet: TaskFleet, config: ak.Config, plans: dict[str, list[TaskPlan]]) -> PipelineRun:
    """Per-stage medians and the last runs' outcomes of `interleaved_plans`, the fastest exact
    pipeline (`fastest_exact`) beside the ``config`` one."""
    method = fastest_exact(plans)
    exact_by_method = {name: statistics.median(cost(p) for p in plans[name]) for name in EXACT}
    plans = {"exact": plans[method], "approx": plans[APPROX]}

    def median(name: str, stage: str, what: Callable[[TaskPlan, str], float]) -> float:
        return statistics.median(what(p, stage) for p in plans[name])

    def seconds(p: TaskPlan, stage: str) -> float:
        return p.stage(stage).seconds

    def joules(p: TaskPlan, stage: str) -> float:
        return p.stage(stage).joules or 0.0

    stages = tuple(StageCost(s, median("exact", s, seconds), median("exact", s, joules),
                             median("approx", s, seconds), median("approx", s, joules))
                   for s in STAGES)
    exact, approx = outcome(plans["exact"][-1]), outcome(plans["approx"][-1])
    return PipelineRun(
        fleet=str(fleet), map=fleet.map, robots=fleet.robots, seed=fleet.seed,
        config=config.to_json(indent=None), repeats=len(plans["exact"]), stages=stages,
        exact_cost=exact.cost, approx_cost=approx.cost, exact_makespan=exact.makespan,
        approx_makespan=approx.makespan, exact_conflicts=exact.conflicts,
        approx_conflicts=approx.conflicts,
        exact_conflicts_before=len(plans["exact"][-1].plan.conflicts_before or []),
        approx_conflicts_before=len(plans["approx"][-1].plan.conflicts_before or []),
        energy_source=plans["exact"][-1].stages[0].source, exact_method=method,
        exact_by_method=exact_by_method)


def pipeline_runs(sizes: tuple[int, ...], repeats: int, per_size: int, meter: energy.Meter,
                  advance: Callable[[str], None]) -> tuple[list[PipelineRun], list[PipelineRun]]:
    """`measure_pipeline` of the recommended config on the first ``per_size`` seeded test
    fleets of each size: each size's first fleet's runs, and the other fleets' runs."""
    first: list[PipelineRun] = []
    others: list[PipelineRun] = []
    for n in sizes:
        for k, fleet in enumerate(fleets((n,), TEST_SEED, per_size=per_size, maps=(WAREHOUSE,))):
            (others if k else first).append(measure_pipeline(fleet, RECOMMENDED, repeats, meter))
            advance(str(fleet))
    return first, others


def pipeline_safety(per_size: int) -> PipelineSafety:
    """The recommended config against `TaskSafety` over a seeded family of 50-robot fleets."""
    family = fleets((50,), SAFETY_SEED, per_size=per_size)
    verdict = TaskSafety(family)(RECOMMENDED)
    return PipelineSafety(config=RECOMMENDED.to_json(indent=None), fleets=len(family),
                          conflicts=verdict.evidence["conflicts"],
                          unserved=verdict.evidence["unserved"], accepted=verdict.accepted)


def _table(run: PipelineRun) -> str:
    rows = ["| stage | exact s | exact J | recommended s | recommended J | energy, exact / recommended |",
            "|---|---:|---:|---:|---:|---:|"]
    total = run.total
    for s in (*run.stages, total):
        ratio = f"{s.exact_j / s.approx_j:.1f}×" if s.approx_j > 0 else "–"
        cells = [s.name, f"{s.exact_s:.4f}", f"{s.exact_j:.3f}", f"{s.approx_s:.4f}",
                 f"{s.approx_j:.3f}", ratio]
        if s is total:
            cells = [f"**{c}**" for c in cells]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def held_back(run: PipelineRun, family: Sequence[PipelineRun] = ()) -> str:
    """Which targets the run meets and, where the saving falls short, the stages that hold it
    back: what the recommended version still spends on the assignment and after it. With the
    size's other test fleets (``family``) the targets are judged on all of them: the median
    saving and the mean cost increase (the fleets above the limit are counted)."""
    judged = FleetFamily((run, *family))
    where = f" (median of {len(judged.runs)} test fleets)" if family else ""
    rest = [s for s in run.stages if s.name not in ASSIGNMENT]
    after = sum(s.approx_j for s in rest)
    assignment = run.total.approx_j - after
    biggest = max(rest, key=lambda s: s.approx_j)
    parts = []
    target = TARGET_RATIO.get(run.robots)
    if target is not None:
        met = judged.saving >= target
        parts.append(f"Target ≥ {target:.0f}× less energy than the fastest exact pipeline"
                     f"{where}: {'met' if met else '**missed**'} ({judged.saving:.1f}×).")
        if not met:
            total = run.total.approx_j
            parts.append(
                f"What holds it back: of the recommended {total:.3f} J the assignment still "
                f"takes {assignment:.3f} J ({100 * assignment / total:.0f} %) and the stages "
                f"after it {after:.3f} J ({100 * after / total:.0f} %; the largest, the "
                f"{biggest.name}, {biggest.approx_j:.3f} J), which the config does not "
                f"approximate; with a free assignment the saving would still be at most "
                f"{run.total.exact_j / after:.1f}×.")
    over = sum(r.cost_increase > TARGET_COST for r in judged.runs)
    met = judged.mean_cost <= TARGET_COST
    parts.append(f"Target ≤ {TARGET_COST:.0%} more path cost"
                 f"{' (mean of the test fleets)' if family else ''}: "
                 f"{'met' if met else '**missed**'}"
                 + (f" ({judged.mean_cost:+.2%}; above {TARGET_COST:.0%} on {over} of "
                    f"{len(judged.runs)} fleets, at most {judged.worst_cost:+.2%})"
                    if family else "") + ".")
    return " ".join(parts)


def _baseline(run: PipelineRun) -> str:
    """Which exact pipeline is the baseline, and what each exact one cost."""
    each = ", ".join(f"{name} {j:.3f} J" for name, j in run.exact_by_method.items())
    return f"Exact here is the fastest exact pipeline, the {run.exact_method} one ({each})."


def family_table(runs: Sequence[PipelineRun]) -> str:
    """One size's test fleets, a row each: the fastest exact pipeline and the recommended one's
    whole energy, the saving, the path cost after repair and the conflicts left."""
    family = FleetFamily(tuple(runs))
    rows = ["| seed | fastest exact | exact J | recommended J | saving | path cost after repair "
            "| conflicts after repair |", "|---:|---|---:|---:|---:|---:|---:|"]
    rows += [f"| {r.seed} | {r.exact_method} | {r.total.exact_j:.3f} | {r.total.approx_j:.3f} | "
             f"{r.energy_ratio:.1f}× | {r.cost_increase:+.2%} | {r.approx_conflicts} |"
             for r in runs]
    rows.append(f"| **median** | | | | **{family.saving:.1f}×** "
                f"({min(family.savings):.1f}–{max(family.savings):.1f}×) | mean "
                f"{family.mean_cost:+.2%}, max {family.worst_cost:+.2%} | {family.conflicts} |")
    return "\n".join(rows)


def markdown(runs: list[PipelineRun], safety: PipelineSafety | None,
             others: Sequence[PipelineRun] = ()) -> str:
    """The section "Where a fleet's energy goes": per size the first test fleet's stages and,
    with the size's ``others``, every test fleet's saving and cost."""
    if not runs:
        return ""
    parts = ["## Where a fleet's energy goes", PAPER_FRAMING,
             f"Recommended config (`robotics.task_workload.RECOMMENDED`, from the studies of "
             f"`approxkit profile robotics.workloads:warehouse500_fleet --max-error 0.01`; how "
             f"it was chosen: docs/benchmarks.md): `{runs[0].config}`. Energy: "
             f"{runs[0].energy_source}. Medians of "
             f"{plural(runs[0].repeats, 'interleaved run')} per version; the machine may be "
             "shared, so compare the ratios."]
    for group in families(runs, others):
        run, family = group.runs[0], list(group.runs[1:])
        exact = run.total
        biggest = max(run.stages, key=lambda s: s.exact_j)
        parts += [f"### {run.robots:,} robots ({run.fleet})", _table(run),
                  f"{_baseline(run)} Exact: the {biggest.name} takes "
                  f"{100 * biggest.exact_j / max(exact.exact_j, 1e-12):.0f} % of the energy. "
                  f"Recommended: {run.energy_ratio:.1f}× less energy and "
                  f"{run.time_ratio:.1f}× less time for the whole pipeline; total path cost "
                  f"{run.cost_increase:+.2%} ({run.exact_cost:,} → {run.approx_cost:,}), makespan "
                  f"{run.exact_makespan} → {run.approx_makespan}. Conflicts before repair: "
                  f"{run.exact_conflicts_before} exact, {run.approx_conflicts_before} recommended; "
                  f"after repair {run.exact_conflicts} and {run.approx_conflicts}, so "
                  f"{plural(run.approx_conflicts, 'collision')}."]
        if family:
            parts += [f"The same measurement on the first {len(family) + 1} seeded test fleets "
                      f"of {run.robots:,} robots (the first is the fleet above): which exact "
                      "pipeline is faster, how many conflicts repair meets and where its waits "
                      "land vary from fleet to fleet, so the targets are judged on all of them.",
                      family_table([run, *family])]
        parts.append(held_back(run, family))
    if safety is not None:
        parts.append(f"Safety of the recommended config over {safety.fleets} seeded fleets of 50 "
                     f"robots: {safety.conflicts} conflicts, {safety.unserved} tasks unserved — "
                     f"{'accepted' if safety.accepted else '**rejected**'}.")
    return "\n\n".join(parts)

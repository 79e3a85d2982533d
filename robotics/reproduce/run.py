"""The reproduction end to end: stages with progress bars, results saved as each stage ends."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

import approxkit as ak
import energy
from approxkit.explore.space import Dimension, Space
from approxkit.explore.store import Store
from approxkit.explore.study import ProgressEvent, machine
from robotics.astar import OPEN_SCAN, WEIGHT
from robotics.fleet import Scenario
from robotics.reproduce import figures
from robotics.reproduce.cases import run_case
from robotics.reproduce.controlled import fleet_aware, repair_rows
from robotics.reproduce.results import CaseRun, ControlledRow, FleetAware, Table1, Table2Row
from robotics.reproduce.settings import CASE_RATE, Settings
from robotics.reproduce.table1 import PERFORATED, perforation_space, table1
from robotics.reproduce.table2 import table2
from robotics.scenarios import Family, family, paper_room_case, paper_warehouse_case

VARIANTS = ("textbook", "tuned")
LARGE_FLEETS = (4, 8, 12, 16)  # robots per scenario on the large warehouse
REPAIR_REPEATS = 3  # each window plans a whole scenario family; the best of three is reported


@dataclass
class Reproduction:
    """Everything a reproduction measured; `report.markdown` renders it."""

    settings: Settings
    machine: dict[str, Any]
    meter: str
    table1: list[Table1] = field(default_factory=list)
    table1_large: list[Table1] = field(default_factory=list)
    table2: list[Table2Row] = field(default_factory=list)
    cases: list[CaseRun] = field(default_factory=list)
    controlled: list[ControlledRow] = field(default_factory=list)
    fleet_aware: list[FleetAware] = field(default_factory=list)
    families: dict[str, dict[str, int]] = field(default_factory=dict)
    stage_seconds: dict[str, float] = field(default_factory=dict)
    figures: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"schema": 1, **asdict(self)}


def reproduce(out: Path, settings: Settings, *, meter: energy.Meter | None = None,
              console: Console | None = None, executor: Executor | None = None) -> Reproduction:
    """Run every stage into ``out`` (report.md, results.json, figures, study.sqlite).

    With an ``executor`` the explorer's quality checks and the fleet verifications run there;
    timing and energy always run in this process, alone."""
    from robotics.reproduce.report import markdown

    out.mkdir(parents=True, exist_ok=True)
    meter = meter or energy.auto()
    console = console or Console(stderr=True)
    result = Reproduction(settings, machine(), meter.status().reason)

    def save() -> None:
        (out / "results.json").write_text(json.dumps(result.to_dict(), indent=1, default=str))

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("{task.fields[detail]}"))
    store = Store(out / "study.sqlite")
    try:
        with Progress(*columns, console=console) as bars:
            def stage(name: str, total: int) -> tuple[Callable[..., None], Callable[[], None]]:
                task = bars.add_task(name, total=total, detail="")
                started = time.perf_counter()

                def advance(detail: str = "") -> None:
                    bars.update(task, advance=1, detail=detail)

                def done() -> None:
                    bars.update(task, completed=bars.tasks[task].total, detail="done")
                    result.stage_seconds[name] = round(time.perf_counter() - started, 2)
                    save()

                return advance, done

            def explorer_stage(name: str, variant: str, space: Space, scene: str) -> Table1:
                task = bars.add_task(name, total=None, detail="")
                started = time.perf_counter()

                def on_event(e: ProgressEvent) -> None:
                    bars.update(task, completed=e.done, total=e.total, detail=e.label[-40:])

                table = table1(variant, settings, space=space, scene=scene, store=store,
                               meter=meter, progress=on_event, executor=executor)
                result.stage_seconds[name] = round(time.perf_counter() - started, 2)
                save()
                return table

            for variant in VARIANTS:
                result.table1.append(explorer_stage(
                    f"Table 1, {variant} A*", variant, perforation_space(variant, settings.rates),
                    "warehouse"))
            weights = tuple(ak.Value(w) for w in settings.weights)
            large_spaces = {
                "textbook": Space((Dimension(OPEN_SCAN, tuple(ak.Modulo(r) for r in settings.large_rates)),
                                   Dimension(WEIGHT, weights))),
                "tuned": Space((Dimension(WEIGHT, weights),)),
            }
            for variant, space in large_spaces.items():
                result.table1_large.append(explorer_stage(
                    f"Table 1 on the large warehouse, {variant} A*", variant, space, "large-warehouse"))

            advance, done = stage("fleet scenarios", 4)
            families: dict[str, Family] = {}
            for scene, n in (("warehouse", settings.n_warehouse), ("room", settings.n_room)):
                families[scene] = family(scene, n, seed=settings.seed)
                advance(scene)
            # big fleets, drawn without the exact-safety filter: exact independent planning
            # collides here too, and the repair stage must fix both kinds of conflict
            large = family("large-warehouse", settings.n_large, robots=LARGE_FLEETS,
                           seed=settings.seed, exact_safe=False)
            advance("large-warehouse")
            large_train = family("large-warehouse", settings.n_large, robots=LARGE_FLEETS,
                                 seed=settings.seed + 1, exact_safe=False)
            advance("large-warehouse, training")
            result.families = {s: {"scenarios": len(f.scenarios), "drawn": f.drawn, "seed": f.seed}
                               for s, f in (*families.items(), ("large-warehouse", large),
                                            ("large-warehouse (training)", large_train))}
            done()

            rates = settings.table2_rates
            advance, done = stage("Table 2: fleet safety", len(VARIANTS) * len(families) * len(rates))
            for variant in VARIANTS:
                result.table2 += table2(variant, families, rates, advance=advance, executor=executor)
            done()

            scenes = (paper_warehouse_case(), paper_room_case())
            advance, done = stage("the paper's two cases", len(scenes) * len(VARIANTS) * 2)
            for scenario in scenes:
                for variant in VARIANTS:
                    for rate in (0.0, CASE_RATE):
                        result.cases.append(run_case(scenario, variant, rate))
                        advance(f"{scenario.name} {variant} {rate}")
            done()

            paper_scenes = [s for f in families.values() for s in f.scenarios]
            window = settings.min_window_s * 5
            repairs: list[tuple[str, Sequence[Scenario], str, list[ak.Config]]] = [
                ("paper scenes", paper_scenes, variant,
                 [ak.Config({PERFORATED[variant]: ak.Modulo(r)}) for r in rates])
                for variant in settings.repair_variants]
            repairs.append(("large warehouse", large.scenarios, "textbook",
                            [ak.Config({WEIGHT: w}) for w in weights]))
            advance, done = stage("controlled approximation: repair",
                                  sum(len(configs) for *_, configs in repairs))
            for scene, scenarios, variant, configs in repairs:
                result.controlled += repair_rows(scene, scenarios, variant, configs, meter,
                                                 window, REPAIR_REPEATS, advance=advance)
            done()

            candidates = [ak.Config({WEIGHT: w}) for w in weights]
            candidates += [ak.Config({OPEN_SCAN: ak.Modulo(r)}) for r in settings.large_rates]
            n_classes = len(LARGE_FLEETS)
            advance, done = stage("controlled approximation: fleet-aware levels",
                                  n_classes * (len(candidates) + 1) + 2 * n_classes)
            result.fleet_aware.append(fleet_aware(large_train.scenarios, large.scenarios, "textbook",
                                                  candidates, meter, window, settings.repeats,
                                                  advance=advance, executor=executor))
            done()
    finally:
        store.close()
        save()

    result.figures = make_figures(result, out)
    save()
    (out / "report.md").write_text(markdown(result))
    return result


def make_figures(result: Reproduction, out: Path) -> dict[str, str]:
    made = {}
    if result.table1:
        made["speedup"] = figures.speedup_figure(result.table1, out / "fig_speedup.png").name
        made["errors"] = figures.error_figure(result.table1, out / "fig_errors.png").name
    if result.table2:
        made["collisions"] = figures.collision_figure(result.table2, out / "fig_collisions.png").name
    for scenario in (paper_warehouse_case(), paper_room_case()):
        runs = [c for c in result.cases if c.case == scenario.name and c.variant == "textbook"]
        if runs:
            name = f"fig_case_{scenario.name}.png"
            made[scenario.name] = figures.case_figure(scenario.grid, runs, out / name).name
    return made

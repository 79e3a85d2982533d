"""The reproduction end to end: stages with progress bars, results saved as each stage ends.

`reproduce` runs the stages in order, one function each: Table 1 (the paper's warehouse, then
the large one), the fleet scenario families, Table 2, the paper's two cases, repair and
fleet-aware levels, where a fleet's energy goes (the task pipeline per stage); then the
figures and report.md.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

import approxkit as ak
import energy
from approxkit.explore import Dimension, ProgressEvent, Space, Store, machine
from robotics.fleets.fleet import Scenario
from robotics.fleets.scenarios import Family, family, paper_room_case, paper_warehouse_case
from robotics.planning.astar import OPEN_SCAN, WEIGHT
from robotics.progress import COLUMNS
from robotics.reproduce import figures, paper, style
from robotics.reproduce.cases import run_case
from robotics.reproduce.controlled import fleet_aware, repair_rows
from robotics.reproduce.pipeline import pipeline_runs, pipeline_safety
from robotics.reproduce.report import markdown
from robotics.reproduce.results import Reproduction
from robotics.reproduce.settings import CASE_RATE, Settings
from robotics.reproduce.table1 import PERFORATED, perforation_space, table1
from robotics.reproduce.table2 import table2

VARIANTS = ("textbook", "tuned")
LARGE_FLEETS = (4, 8, 12, 16)  # robots per scenario on the large warehouse
REPAIR_REPEATS = 3  # each window plans a whole scenario family; the best of three is reported


def reproduce(out: Path, settings: Settings, *, meter: energy.Meter | None = None,
              console: Console | None = None, executor: Executor | None = None) -> Reproduction:
    """Run every stage into ``out`` (report.md, results.json, figures, study.sqlite).

    With an ``executor`` the explorer's quality checks and the fleet verifications run there;
    timing and energy always run in this process, alone."""
    out.mkdir(parents=True, exist_ok=True)
    meter = meter or energy.auto()
    result = Reproduction(settings, machine(), meter.status().reason)
    store = Store(out / "study.sqlite")
    try:
        with Progress(*COLUMNS, console=console or Console(stderr=True)) as bars:
            run = _Run(out, settings, meter, executor, store, bars, result)
            table1_stage(run)
            families = families_stage(run)
            table2_stage(run, families)
            cases_stage(run)
            repair_stage(run, families)
            fleet_aware_stage(run, families)
            pipeline_stage(run)
    finally:
        store.close()
        save(out, result)
    result.figures = make_figures(result, out)
    save(out, result)
    (out / "report.md").write_text(markdown(result))
    return result


def save(out: Path, result: Reproduction) -> None:
    """Write what has been measured so far to ``out/results.json``."""
    (out / "results.json").write_text(json.dumps(result.to_dict(), indent=1, default=str))


class _Bar:
    """One stage's progress bar."""

    def __init__(self, bars: Progress, name: str, total: int | None) -> None:
        self.bars, self.task = bars, bars.add_task(name, total=total, detail="")

    def advance(self, detail: str = "") -> None:
        self.bars.update(self.task, advance=1, detail=detail)

    def explorer_event(self, e: ProgressEvent) -> None:
        self.bars.update(self.task, completed=e.done, total=e.total, detail=e.label[-40:])

    def done(self) -> None:
        self.bars.update(self.task, completed=self.bars.tasks[self.task].total, detail="done")


@dataclass
class _Run:
    """What the stages share: where results go, the sizes, the meter, the executor, the study
    store, the progress bars and the results so far."""

    out: Path
    settings: Settings
    meter: energy.Meter
    executor: Executor | None
    store: Store
    bars: Progress
    result: Reproduction

    @property
    def weights(self) -> tuple[ak.Value, ...]:
        """The heuristic weights tried beyond the paper, as knobs."""
        return tuple(ak.Value(w) for w in self.settings.weights)

    @contextmanager
    def stage(self, name: str, total: int | None) -> Iterator[_Bar]:
        """A progress bar for one stage; when the stage ends its time is recorded and the
        results are saved (``total=None``: the explorer sets the total as it goes)."""
        bar = _Bar(self.bars, name, total)
        started = time.perf_counter()
        yield bar
        if total is not None:
            bar.done()
        self.result.stage_seconds[name] = round(time.perf_counter() - started, 2)
        save(self.out, self.result)


@dataclass(frozen=True)
class _Families:
    """The scenario families the fleet stages share."""

    paper: dict[str, Family]  # the paper's two scenes, exact plans collision-free
    large: Family  # the large warehouse, drawn without the exact-safety filter
    large_train: Family  # the same, another seed: where fleet-aware levels are chosen


def table1_stage(run: _Run) -> None:
    """Table 1 by the explorer: perforation on the paper's warehouse for both planners, then
    perforation and the heuristic weight on the large warehouse."""
    s = run.settings

    def explore(name: str, variant: str, space: Space, scene: str) -> None:
        with run.stage(name, None) as bar:
            table = table1(variant, s, space=space, scene=scene, store=run.store,
                           meter=run.meter, progress=bar.explorer_event, executor=run.executor)
            (run.result.table1 if scene == "warehouse" else run.result.table1_large).append(table)

    for variant in VARIANTS:
        explore(f"Table 1, {variant} A*", variant, perforation_space(variant, s.rates),
                "warehouse")
    large_spaces = {
        "textbook": Space((Dimension(OPEN_SCAN, tuple(ak.Modulo(r) for r in s.large_rates)),
                           Dimension(WEIGHT, run.weights))),
        "tuned": Space((Dimension(WEIGHT, run.weights),)),
    }
    for variant, space in large_spaces.items():
        explore(f"Table 1 on the large warehouse, {variant} A*", variant, space,
                "large-warehouse")


def families_stage(run: _Run) -> _Families:
    """Draw the fleet scenarios: the paper's scenes and the large warehouse (test and train)."""
    s = run.settings
    with run.stage("fleet scenarios", 4) as bar:
        paper: dict[str, Family] = {}
        for scene, n in (("warehouse", s.n_warehouse), ("room", s.n_room)):
            paper[scene] = family(scene, n, seed=s.seed)
            bar.advance(scene)
        # big fleets, drawn without the exact-safety filter: exact independent planning
        # collides here too, and the repair stage must fix both kinds of conflict
        large = family("large-warehouse", s.n_large, robots=LARGE_FLEETS, seed=s.seed,
                       exact_safe=False)
        bar.advance("large-warehouse")
        large_train = family("large-warehouse", s.n_large, robots=LARGE_FLEETS,
                             seed=s.seed + 1, exact_safe=False)
        bar.advance("large-warehouse, training")
        run.result.families = {
            name: {"scenarios": len(f.scenarios), "drawn": f.drawn, "seed": f.seed}
            for name, f in (*paper.items(), ("large-warehouse", large),
                            ("large-warehouse (training)", large_train))}
    return _Families(paper, large, large_train)


def table2_stage(run: _Run, families: _Families) -> None:
    """Table 2: the fleet-safety verdict at the paper's rates on its two scenes."""
    rates = run.settings.table2_rates
    with run.stage("Table 2: fleet safety", len(VARIANTS) * len(families.paper) * len(rates)) as bar:
        for variant in VARIANTS:
            run.result.table2 += table2(variant, families.paper, rates, advance=bar.advance,
                                        executor=run.executor)


def cases_stage(run: _Run) -> None:
    """The paper's two cases, exact and at its rate, by both planners."""
    scenes = (paper_warehouse_case(), paper_room_case())
    with run.stage("the paper's two cases", len(scenes) * len(VARIANTS) * 2) as bar:
        for scenario in scenes:
            for variant in VARIANTS:
                for rate in (0.0, CASE_RATE):
                    run.result.cases.append(run_case(scenario, variant, rate))
                    bar.advance(f"{scenario.name} {variant} {rate}")


def repair_stage(run: _Run, families: _Families) -> None:
    """Controlled approximation by repair: perforation on the paper's scenes, the heuristic
    weight on the large warehouse."""
    s = run.settings
    paper_scenes = [sc for f in families.paper.values() for sc in f.scenarios]
    repairs: list[tuple[str, Sequence[Scenario], str, list[ak.Config]]] = [
        ("paper scenes", paper_scenes, variant,
         [ak.Config({PERFORATED[variant]: ak.Modulo(r)}) for r in s.table2_rates])
        for variant in s.repair_variants]
    repairs.append(("large warehouse", families.large.scenarios, "textbook",
                    [ak.Config({WEIGHT: w}) for w in run.weights]))
    with run.stage("controlled approximation: repair",
                   sum(len(configs) for *_, configs in repairs)) as bar:
        for scene, scenarios, variant, configs in repairs:
            run.result.controlled += repair_rows(scene, scenarios, variant, configs, run.meter,
                                                 s.min_window_s * 5, REPAIR_REPEATS,
                                                 advance=bar.advance)


def fleet_aware_stage(run: _Run, families: _Families) -> None:
    """Controlled approximation by fleet-aware levels: one level per scenario class, chosen on
    the training scenarios of the large warehouse, checked on its test scenarios."""
    s = run.settings
    candidates = [ak.Config({WEIGHT: w}) for w in run.weights]
    candidates += [ak.Config({OPEN_SCAN: ak.Modulo(r)}) for r in s.large_rates]
    n_classes = len(LARGE_FLEETS)
    with run.stage("controlled approximation: fleet-aware levels",
                   n_classes * (len(candidates) + 1) + 2 * n_classes) as bar:
        run.result.fleet_aware.append(fleet_aware(
            families.large_train.scenarios, families.large.scenarios, "textbook", candidates,
            run.meter, s.min_window_s * 5, s.repeats, advance=bar.advance,
            executor=run.executor))


def pipeline_stage(run: _Run) -> None:
    """Where a fleet's energy goes: the task pipeline per stage, the fastest exact beside the
    recommended config, at each fleet size; and the recommended config's safety check."""
    s = run.settings
    with run.stage("where a fleet's energy goes",
                   len(s.pipeline_robots) * s.pipeline_fleets + 1) as bar:
        run.result.pipeline, run.result.pipeline_fleets = pipeline_runs(
            s.pipeline_robots, s.pipeline_repeats, s.pipeline_fleets, run.meter, bar.advance)
        run.result.pipeline_safety = pipeline_safety(s.pipeline_safety)
        bar.advance("safety")


def make_figures(result: Reproduction, out: Path) -> dict[str, str]:
    """Draw every figure the results so far support; returns figure key -> PNG file name."""
    made = {}
    if result.table1:
        made["speedup"] = style.save(figures.speedup_figure(result.table1), out / "fig_speedup.png").name
        made["errors"] = style.save(figures.error_figure(result.table1), out / "fig_errors.png").name
    if result.table2:
        made["collisions"] = style.save(figures.collision_figure(result.table2),
                                        out / "fig_collisions.png").name
    if result.pipeline:
        made["pipeline"] = style.save(figures.pipeline_figure(result.pipeline),
                                      out / "fig_pipeline.png").name
    for scenario, title, reported in (
            (paper_warehouse_case(), "The paper's warehouse case", paper.WAREHOUSE_CASE),
            (paper_room_case(), "The paper's room case", paper.ROOM_CASE)):
        runs = [c for c in result.cases if c.case == scenario.name and c.variant == "textbook"]
        if runs:
            figure = figures.case_figure(scenario.grid, runs, title, int(reported["t"]))
            made[scenario.name] = style.save(figure, out / f"fig_case_{scenario.name}.png").name
    return made

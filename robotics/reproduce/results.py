"""Plain result objects of a reproduction (JSON-able through `asdict`): the rows each stage
produces and `Reproduction`, which holds them all."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from robotics.reproduce.settings import Settings


@dataclass(frozen=True)
class Table1Row:
    """One version of one planner (the paper's Table 1, plus what it leaves out)."""

    level: str  # e.g. "open_scan=modulo:0.75" or "weight=value:1.5"
    rate: float | None  # the perforation rate when the version is a single Modulo knob
    speedup: float | None  # against this planner's own exact version
    speedup_low: float | None
    speedup_high: float | None
    speedup_vs_fastest: float | None  # against the fastest exact planner (the tuned A*)
    pct_longer: float
    pct_failed: float
    mean_increase_pct: float | None  # the paper's E_p over the cases that found a path
    energy_saving: float | None
    work_ratio: float | None  # mean expansions / cells of the returned path (>= 1)
    fallbacks: int


@dataclass(frozen=True)
class Table1:
    variant: str
    scene: str
    sites: tuple[str, ...]
    rows: tuple[Table1Row, ...]
    exact_ms_per_query: float
    exact_work_ratio: float
    fastest_exact_ms_per_query: float
    n_cases: int
    repeats: int
    energy_source: str


@dataclass(frozen=True)
class Table2Row:
    """Fleet safety at one rate on one scene: the paper's Table 2, with the verifier's verdict."""

    variant: str
    scene: str
    rate: float
    n_scenarios: int
    n_colliding: int
    pct_colliding: float
    upper95: float
    n_failed: int
    accepted: bool
    first_conflict: str = ""


@dataclass(frozen=True)
class RobotPath:
    name: str
    cells: tuple[tuple[int, int], ...]
    waypoints: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class CaseRun:
    """One of the paper's two cases planned by one planner at one rate (0 = exact)."""

    case: str
    variant: str
    rate: float
    paths: tuple[RobotPath, ...]
    lengths: dict[str, int]
    conflicts: tuple[str, ...]
    first_collision_t: int | None
    first_collision_cell: tuple[int, int] | None
    error: str = ""


@dataclass(frozen=True)
class ControlledRow:
    """Repair (plan approximately, verify, replan the conflicting robots) at one level."""

    variant: str
    scene: str
    level: str
    n_scenarios: int
    n_robots: int
    conflicts_before: int
    scenarios_colliding_before: int
    conflicts_after: int
    robots_repaired: int
    robots_lost: int
    cost_change_pct: float  # total path steps against exact independent planning
    time_saving: float  # 1 - t(approximate + verify + repair) / t(exact independent planning)
    energy_saving: float | None
    time_saving_unrepaired: float  # 1 - t(approximate independent planning) / t(exact)
    time_saving_vs_exact_repaired: float  # against exact planning made conflict-free the same way
    exact_conflicts: int  # conflicts of exact independent planning (not the approximation's doing)


@dataclass(frozen=True)
class FleetAware:
    """Per-scenario-class levels chosen on training scenarios, checked on test scenarios."""

    variant: str
    levels: dict[str, str]  # class -> the chosen config ("exact" when none was safe and saving)
    uniform_level: str
    saving: float  # planning-time saving of the per-class policy on the test scenarios
    uniform_saving: float
    test_scenarios: int
    test_colliding: int
    uniform_test_colliding: int
    upper95: float
    class_savings: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class StageCost:
    """One stage of the task pipeline: median seconds and joules, exact and approximate."""

    name: str
    exact_s: float
    exact_j: float
    approx_s: float
    approx_j: float


@dataclass(frozen=True)
class PipelineRun:
    """The task pipeline on one fleet, exact beside an approximate config, per stage."""

    fleet: str
    map: str
    robots: int
    seed: int
    config: str
    repeats: int
    stages: tuple[StageCost, ...]
    exact_cost: int
    approx_cost: int
    exact_makespan: int
    approx_makespan: int
    exact_conflicts: int  # after repair (0)
    approx_conflicts: int
    exact_conflicts_before: int
    approx_conflicts_before: int
    energy_source: str
    exact_method: str = "lazy"  # the faster exact pipeline, the baseline (a key of pipeline.EXACT)
    exact_by_method: dict[str, float] = field(default_factory=dict)  # median energy per exact method

    @property
    def total(self) -> StageCost:
        return StageCost("whole pipeline", *(sum(getattr(s, f) for s in self.stages)
                                             for f in ("exact_s", "exact_j", "approx_s",
                                                       "approx_j")))

    @property
    def energy_ratio(self) -> float:
        t = self.total
        return t.exact_j / t.approx_j if t.approx_j > 0 else float("nan")

    @property
    def time_ratio(self) -> float:
        t = self.total
        return t.exact_s / t.approx_s if t.approx_s > 0 else float("nan")

    @property
    def cost_increase(self) -> float:
        return (self.approx_cost - self.exact_cost) / max(self.exact_cost, 1)


@dataclass(frozen=True)
class FleetFamily:
    """One size's test fleets, judged together: the median saving and its range, the mean and
    the largest cost increase, the conflicts left (the first run is the size's first fleet)."""

    runs: tuple[PipelineRun, ...]

    @property
    def savings(self) -> list[float]:
        return [r.energy_ratio for r in self.runs]

    @property
    def saving(self) -> float:
        return statistics.median(self.savings)

    @property
    def mean_cost(self) -> float:
        return statistics.mean(r.cost_increase for r in self.runs)

    @property
    def worst_cost(self) -> float:
        return max(r.cost_increase for r in self.runs)

    @property
    def conflicts(self) -> int:
        return sum(r.approx_conflicts for r in self.runs)


def families(first: Sequence[PipelineRun], others: Sequence[PipelineRun]) -> list[FleetFamily]:
    """Each of ``first`` (a size's first fleet) with the runs of ``others`` of its size."""
    return [FleetFamily((run, *(o for o in others if o.robots == run.robots))) for run in first]


@dataclass(frozen=True)
class PipelineSafety:
    """A config against the task workload's safety constraint over a seeded family."""

    config: str
    fleets: int
    conflicts: int
    unserved: int
    accepted: bool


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
    pipeline: list[PipelineRun] = field(default_factory=list)  # each size's first test fleet
    pipeline_fleets: list[PipelineRun] = field(default_factory=list)  # its other test fleets
    pipeline_safety: PipelineSafety | None = None
    families: dict[str, dict[str, int]] = field(default_factory=dict)
    stage_seconds: dict[str, float] = field(default_factory=dict)
    figures: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"schema": 1, **asdict(self)}

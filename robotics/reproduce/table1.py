"""Table 1: speedup, longer paths and failures of approximated A*.

Measured by the approxkit explorer (grid strategy, interleaved timing, energy through
`energy.measure`) for the textbook A* (the paper's setting: its open-list scan is perforated)
and for the tuned A* (its neighbour loop is perforated); beyond the paper, the same on a larger
warehouse with the heuristic-weight knob beside perforation. Every speedup is given against the
planner's own exact version and against the fastest exact planner, beside the work ratio:
expansions over the cells of the returned path, which no search can go below 1.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from concurrent.futures import Executor

import approxkit as ak
import energy
from approxkit.explore import Dimension, Progress, Space, Store, explore
from robotics.errors import NoPathError
from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN, astar
from robotics.reproduce.results import Table1, Table1Row
from robotics.reproduce.settings import Settings
from robotics.workloads import Query, astar_workload, scene_grid

PERFORATED = {"textbook": OPEN_SCAN, "tuned": NEIGHBOURS}


def work_ratio(config: ak.Config, cases: Sequence[Query]) -> float | None:
    """Mean expansions per cell of the returned path, over the cases that find one."""
    ratios = []
    with ak.use(config):
        for q in cases:
            try:
                path = astar(scene_grid(q.scene), q.start, q.goal, variant=q.variant)
            except NoPathError:
                continue
            ratios.append(path.expansions / len(path.cells))
    return statistics.fmean(ratios) if ratios else None


def exact_ms_per_query(variant: str, cases: Sequence[Query], meter: energy.Meter, repeats: int) -> float:
    """Median milliseconds per query of an exact planner over ``cases``."""
    def all_queries() -> None:
        with ak.exact():
            for q in cases:
                astar(scene_grid(q.scene), q.start, q.goal, variant=variant)

    m = energy.measure(all_queries, meter=meter, min_window_s=0.05, repeats=repeats)
    return 1e3 * m.seconds / len(cases)


def perforation_space(variant: str, rates: Sequence[float]) -> Space:
    return Space((Dimension(PERFORATED[variant], tuple(ak.Modulo(r) for r in rates)),))


def table1(variant: str, settings: Settings, *, space: Space, scene: str = "warehouse",
           store: Store | None, meter: energy.Meter, progress: Progress | None = None,
           executor: Executor | None = None) -> Table1:
    """Measure one Table 1: every version of ``space`` for one planner on one scene."""
    workload = astar_workload(variant, n_train=0, n_test=settings.n_test, scene=scene)
    study = explore(workload, space=space, strategy="grid", objective="time", meter=meter,
                    repeats=settings.repeats, min_window_s=settings.min_window_s, store=store,
                    progress=progress, seed=settings.seed, executor=executor)
    cases = list(workload.cases)
    own_ms = exact_ms_per_query(variant, cases, meter, settings.repeats)
    fast_ms = own_ms if variant == "tuned" else exact_ms_per_query(
        "tuned", [Query(q.start, q.goal, "tuned", q.scene) for q in cases], meter, settings.repeats)
    factor = fast_ms / own_ms
    rows = []
    for config in space.grid():
        version = study.version(config)
        assert version is not None, f"the study has no version {config}"
        m = version.metrics
        knobs = list(config.values())
        rows.append(Table1Row(
            level=", ".join(f"{site.rpartition(':')[2]}={knob}" for site, knob in config.items()),
            rate=knobs[0].rate if len(knobs) == 1 and isinstance(knobs[0], ak.Modulo) else None,
            speedup=m.speedup,
            speedup_low=m.speedup_interval[0] if m.speedup_interval else None,
            speedup_high=m.speedup_interval[1] if m.speedup_interval else None,
            speedup_vs_fastest=None if m.speedup is None else m.speedup * factor,
            pct_longer=m.pct_degraded,
            pct_failed=m.pct_failed,
            mean_increase_pct=None if m.mean_error is None else 100.0 * m.mean_error,
            energy_saving=m.energy_saving,
            work_ratio=work_ratio(config, cases),
            fallbacks=m.fallbacks,
        ))
    return Table1(
        variant=variant, scene=scene, sites=space.sites, rows=tuple(rows),
        exact_ms_per_query=own_ms, exact_work_ratio=work_ratio(ak.Config({}), cases) or 0.0,
        fastest_exact_ms_per_query=fast_ms, n_cases=len(cases), repeats=settings.repeats,
        energy_source=study.meter.source or study.meter.name,
    )

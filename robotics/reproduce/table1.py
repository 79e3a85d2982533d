"""Table 1: speedup, longer paths and failures of perforated A* across the paper's rates.

Measured by the approxkit explorer (grid strategy over the rates, interleaved timing, energy
through `energy.measure`), for the textbook A* (the paper's setting: its open-list scan is
perforated) and for the tuned A* (its neighbour loop is perforated). Every speedup is given
against the planner's own exact version and against the fastest exact planner, beside the
work ratio: expansions over the cells of the returned path, which no search can go below 1.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable

import approxkit as ak
import energy
from approxkit.explore.store import Store
from approxkit.explore.study import Progress, explore
from robotics.astar import NEIGHBOURS, OPEN_SCAN, astar
from robotics.errors import NoPathError
from robotics.reproduce.results import Table1, Table1Row
from robotics.reproduce.settings import Settings
from robotics.workloads import Query, _grid, astar_workload

PERFORATED = {"textbook": OPEN_SCAN, "tuned": NEIGHBOURS}


def work_ratio(config: ak.Config, cases: list[Query]) -> float | None:
    """Mean expansions per cell of the returned path, over the cases that find one."""
    ratios = []
    with ak.use(config):
        for q in cases:
            try:
                path = astar(_grid(), q.start, q.goal, variant=q.variant)
            except NoPathError:
                continue
            ratios.append(path.expansions / len(path.cells))
    return statistics.fmean(ratios) if ratios else None


def exact_ms_per_query(variant: str, cases: list[Query], meter: energy.Meter, repeats: int) -> float:
    def all_queries() -> None:
        with ak.exact():
            for q in cases:
                astar(_grid(), q.start, q.goal, variant=variant)

    m = energy.measure(all_queries, meter=meter, min_window_s=0.05, repeats=repeats)
    return 1e3 * m.seconds / len(cases)


def table1(variant: str, settings: Settings, *, store: Store | None, meter: energy.Meter,
           progress: Progress | None = None,
           fastest_ms: Callable[[], float] | None = None) -> Table1:
    """Measure Table 1 for one planner variant ("textbook" or "tuned")."""
    site = PERFORATED[variant]
    workload = astar_workload(variant, n_train=0, n_test=settings.n_test)
    levels = [ak.Modulo(r) for r in settings.rates]
    study = explore(workload, sites=[site], levels=levels, strategy="grid", objective="time",
                    meter=meter, repeats=settings.repeats, min_window_s=settings.min_window_s,
                    store=store, progress=progress, seed=settings.seed)
    cases = list(workload.cases)
    own_ms = exact_ms_per_query(variant, cases, meter, settings.repeats)
    tuned_cases = [Query(q.start, q.goal, "tuned") for q in cases]
    fast_ms = own_ms if variant == "tuned" else (
        fastest_ms() if fastest_ms else exact_ms_per_query("tuned", tuned_cases, meter, settings.repeats))
    factor = fast_ms / own_ms
    rows = []
    for rate, level in zip(settings.rates, levels, strict=True):
        config = ak.Config({site: level})
        version = study.version(config)
        assert version is not None, f"the study has no version {config}"
        m = version.metrics
        rows.append(Table1Row(
            rate=rate,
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
        variant=variant, site=site, rows=tuple(rows), exact_ms_per_query=own_ms,
        exact_work_ratio=work_ratio(ak.Config({}), cases) or 0.0,
        fastest_exact_ms_per_query=fast_ms, n_cases=len(cases), repeats=settings.repeats,
        energy_source=study.meter.source or study.meter.name,
    )

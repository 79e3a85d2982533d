"""Table 2: how often perforated A* makes robots collide, with the verifier's verdict."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from concurrent.futures import Executor

import approxkit as ak
from robotics.fleets.safety import verify
from robotics.fleets.scenarios import Family
from robotics.reproduce.results import Table2Row
from robotics.reproduce.table1 import PERFORATED


def table2(variant: str, families: Mapping[str, Family], rates: tuple[float, ...],
           advance: Callable[[], None] = lambda: None,
           executor: Executor | None = None) -> list[Table2Row]:
    """One row per (scene, rate): scenarios with an induced collision and the verdict."""
    rows = []
    for scene, fam in families.items():
        for rate in rates:
            report = verify(ak.Config({PERFORATED[variant]: ak.Modulo(rate)}), fam.scenarios,
                            variant=variant, executor=executor)
            first = str(report.conflicts[0]) if report.conflicts else ""
            rows.append(Table2Row(
                variant=variant, scene=scene, rate=rate, n_scenarios=report.n_scenarios,
                n_colliding=report.n_colliding, pct_colliding=100.0 * report.collision_rate,
                upper95=report.collision_rate_upper95, n_failed=len(report.failures),
                accepted=report.accepted, first_conflict=first,
            ))
            advance()
    return rows

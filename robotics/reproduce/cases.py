"""The paper's two cases (warehouse and room), planned exactly and at the paper's rate."""

from __future__ import annotations

import approxkit as ak
from robotics.errors import NoPathError
from robotics.fleets.fleet import Scenario, plan_fleet
from robotics.reproduce.results import CaseRun, RobotPath
from robotics.reproduce.table1 import PERFORATED


def run_case(scenario: Scenario, variant: str, rate: float) -> CaseRun:
    """Plan the case's robots independently at ``rate`` (0: exact) and find every conflict."""
    config = ak.Config({PERFORATED[variant]: ak.Modulo(rate)}) if rate else None
    try:
        plan = plan_fleet(scenario.grid, scenario.robots, config=config, variant=variant)
    except NoPathError as exc:
        return CaseRun(scenario.name, variant, rate, (), {}, (), None, None, error=str(exc))
    conflicts = plan.conflicts(("vertex", "swap", "edge", "following"))
    collisions = [c for c in conflicts if c.kind in ("vertex", "swap")]
    first = collisions[0] if collisions else None
    paths = tuple(RobotPath(r.name, tuple(plan.paths[r.name]), (r.start, *r.waypoints))
                  for r in scenario.robots)
    return CaseRun(
        case=scenario.name, variant=variant, rate=rate, paths=paths, lengths=dict(plan.costs),
        conflicts=tuple(str(c) for c in conflicts),
        first_collision_t=first.t if first else None,
        first_collision_cell=first.cells[0] if first else None,
    )

"""A fleet-safety constraint for your own planner (docs/testing.md): not robotics' A*, any
planner whose approximate versions approxkit makes, checked the way `robotics.FleetSafety`
checks ours. Run it: ``python own_planner_safety.py``; verify a config with
``approxkit verify own_planner_safety:workload --config '{...}'`` from this folder.
"""

import heapq
from itertools import count

import approxkit as ak
from robotics import Conflict, NoPathError, find_conflicts, maps

MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0))


@ak.approximable
def route(grid, start, goal):
    """A* on the grid's 4-connected moves; the heuristic weight is a knob (exact: 1, optimal
    paths; above 1 the search expands less and may return longer paths)."""
    weight = ak.param("weight", 1.0, levels=(1.5, 2.0, 3.0))

    def h(cell):
        return abs(cell[0] - goal[0]) + abs(cell[1] - goal[1])

    came, cost, tie = {start: start}, {start: 0}, count()
    todo = [(weight * h(start), next(tie), start)]
    while todo:
        _, _, cell = heapq.heappop(todo)
        if cell == goal:
            path = [goal]
            while path[-1] != start:
                path.append(came[path[-1]])
            return path[::-1]
        for dr, dc in MOVES:
            nxt = (cell[0] + dr, cell[1] + dc)
            if grid.is_free(nxt) and cost[cell] + 1 < cost.get(nxt, 1 << 30):
                came[nxt], cost[nxt] = cell, cost[cell] + 1
                heapq.heappush(todo, (cost[nxt] + weight * h(nxt), next(tie), nxt))
    raise NoPathError(f"no route from {start} to {goal}")


def plan(grid, missions):
    """Every robot routed on its own, as the fleet runs them: robot name -> cell per time step."""
    return {name: route(grid, start, goal) for name, (start, goal) in missions.items()}


class MyFleetSafety:
    """Accept a config when no fleet collides under it that does not collide exactly; reject it
    too when a robot cannot be routed at all (a plan that does not exist is not safe)."""

    __name__ = "MyFleetSafety"

    def __init__(self, grid, fleets):
        self.grid, self.fleets = grid, fleets

    def __call__(self, config: ak.Config) -> ak.Verdict:
        induced: list[Conflict] = []
        lost = 0
        for missions in self.fleets:
            with ak.exact():
                known = set(find_conflicts(plan(self.grid, missions)))
            try:
                with ak.use(config):
                    paths = plan(self.grid, missions)
            except NoPathError:
                lost += 1
                continue
            induced += [c for c in find_conflicts(paths) if c not in known]
        evidence = {"fleets": len(self.fleets), "induced conflicts": len(induced),
                    "fleets not routed": lost, "first": str(induced[0]) if induced else None}
        return ak.Verdict(not induced and not lost, evidence)


GRID = maps.warehouse()
FLEETS = [  # robot name -> (start, goal): the missions this project's robots run
    {"picker": ((4, 5), (19, 21)), "loader": ((7, 2), (19, 14))},
    {"picker": ((16, 2), (12, 19)), "loader": ((15, 0), (10, 22))},
    {"picker": ((17, 2), (1, 12)), "loader": ((20, 21), (1, 14))},
]
CASES = [(start, goal) for missions in FLEETS for start, goal in missions.values()]
workload = ak.Workload(
    name="my-routes",
    run=lambda case: route(GRID, *case),
    cases=CASES,
    quality=lambda exact, approx, case: (len(approx) - len(exact)) / len(exact),  # E_p
    constraints=(MyFleetSafety(GRID, FLEETS),),
)

if __name__ == "__main__":
    safety = MyFleetSafety(GRID, FLEETS)
    for knob in ("exact", "value:1.5", "value:3.0"):
        verdict = safety(ak.Config({"__main__.route:weight": knob}))
        print(knob, "accepted" if verdict.accepted else "REJECTED", verdict.evidence["first"])

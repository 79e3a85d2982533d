"""Fleet scenarios on the paper's scenes: its two cases, and seeded random families of them.

Warehouse scenarios are the paper's setting: robots at random free cells, pick locations drawn
at random, each robot given one task by the Hungarian method on true path costs. Room scenarios
are its handshake missions: pairs of robots come from the walls to two neighbouring cells beside
the table, wait there (``dwell``) and leave for the far side. By default a family keeps only the
scenarios whose *exact* independent plans (by both planners) are conflict-free (the paper's premise: exact paths do
not collide), so that every collision seen under approximation is one the approximation made;
how many were drawn to get them is recorded.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import approxkit as ak
from robotics.errors import OptionError
from robotics.fleets.assign import assign
from robotics.fleets.conflicts import has_conflicts
from robotics.fleets.fleet import Robot, Scenario, plan_fleet
from robotics.planning.astar import VARIANTS
from robotics.planning.grid import Cell, GridMap
from robotics.planning.maps import (
    PAPER_ROOM_ROUTES,
    PAPER_WAREHOUSE_ROUTES,
    random_warehouse,
    room,
    warehouse,
)

HANDSHAKE_DWELL = 2
MAX_DRAWS = 50  # draws per scenario index before a family gives up on an exact-safe one


LARGE_WAREHOUSE = (64, 160, 1)  # rows, cols, seed: about the size of MovingAI's warehouse maps


def large_warehouse() -> GridMap:
    """A 64 x 160 warehouse-like map (racks in rows, two-cell aisles), seeded: large enough that
    a search costs more than the fixed cost of a query, unlike the paper's 22 x 24 warehouse."""
    rows, cols, seed = LARGE_WAREHOUSE
    return random_warehouse(rows, cols, seed=seed)


def paper_warehouse_case() -> Scenario:
    """The paper's warehouse case: robot1 grid(5,4) -> grid(21,19), robot2 grid(2,7) -> grid(14,19)."""
    robots = tuple(Robot(name, route[0], tuple(route[1:])) for name, route in PAPER_WAREHOUSE_ROUTES.items())
    return Scenario(warehouse(), robots, name="paper-warehouse")


def paper_room_case() -> Scenario:
    """The paper's room case: two robots meet beside the table, shake hands, and leave."""
    robots = tuple(Robot(name, route[0], tuple(route[1:]), dwell=HANDSHAKE_DWELL)
                   for name, route in PAPER_ROOM_ROUTES.items())
    return Scenario(room(), robots, name="paper-room")


@dataclass(frozen=True)
class Family:
    """A seeded family of scenarios and what it took to draw them."""

    scenarios: tuple[Scenario, ...]
    drawn: int  # scenarios drawn, including those whose exact plans already conflicted
    seed: int


def warehouse_scenario(rng: np.random.Generator, n_robots: int, grid: GridMap | None = None,
                       name: str = "") -> Scenario:
    """Random robots and pick locations on the warehouse; tasks by the Hungarian method."""
    grid = grid or warehouse()
    free = np.argwhere(~grid.blocked)
    picks = rng.choice(len(free), size=2 * n_robots, replace=False)
    starts: list[Cell] = [(int(r), int(c)) for r, c in free[picks[:n_robots]]]
    goals: list[Cell] = [(int(r), int(c)) for r, c in free[picks[n_robots:]]]
    tasks = assign(grid, starts, goals)
    robots = tuple(Robot(f"r{i}", starts[i], (goals[tasks[i]],)) for i in tasks)
    return Scenario(grid, robots, name=name)


def room_scenario(rng: np.random.Generator, n_robots: int, name: str = "") -> Scenario:
    """Handshake missions: pairs meet on two neighbouring cells beside the table, then leave."""
    if n_robots % 2:
        raise OptionError(f"room scenarios pair robots up; n_robots={n_robots} is odd; allowed: 2, 4, ...")
    grid = room()
    meeting = _meeting_pairs(grid)
    if n_robots // 2 > len(meeting):
        raise OptionError(f"the room has {len(meeting)} meeting places; n_robots={n_robots} needs more")
    border = [c for c in grid.free_cells() if c[1] in (0, grid.cols - 1)]
    places = rng.choice(len(meeting), size=n_robots // 2, replace=False)
    ends = rng.choice(len(border), size=2 * n_robots, replace=False)
    robots = []
    for k, place in enumerate(places):
        for side in (0, 1):
            i = 2 * k + side
            start, goal = border[int(ends[2 * i])], border[int(ends[2 * i + 1])]
            robots.append(Robot(f"r{i}", start, (meeting[int(place)][side], goal), dwell=HANDSHAKE_DWELL))
    return Scenario(grid, tuple(robots), name=name)


def _meeting_pairs(grid: GridMap) -> list[tuple[Cell, Cell]]:
    """Pairs of vertically or horizontally neighbouring free cells that both touch the table."""
    def touches(cell: Cell) -> bool:
        r, c = cell
        return any(grid.in_bounds((r + dr, c + dc)) and grid.blocked[r + dr, c + dc]
                   for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)))

    beside = [c for c in grid.free_cells() if touches(c)]
    pairs = []
    for a in beside:
        for b in ((a[0] + 1, a[1]), (a[0], a[1] + 1)):
            if b in beside:
                pairs.append((a, b))
    return pairs


SCENES = {"warehouse": warehouse, "room": room, "large-warehouse": large_warehouse}
#: The fleet sizes a verification cycles through by default, per scene (room missions pair up).
FLEET_SIZES = {"warehouse": (2, 3, 4, 5, 6), "room": (2, 4), "large-warehouse": (2, 3, 4, 5, 6)}


def family(scene: str, n: int, *, robots: Sequence[int] = (2, 4), seed: int = 0,
           exact_safe: bool = True, max_draws_per_scenario: int = MAX_DRAWS) -> Family:
    """``n`` seeded scenarios on ``scene`` (one of `SCENES`), robot counts cycling through
    ``robots``. Scenario i is drawn from its own seed ``(seed, i)``, so a family is the same
    however it is later split into shards (see `family_range`)."""
    if n < 0:
        raise OptionError(f"number of scenarios {n!r} is negative; allowed: n >= 0")
    return family_range(scene, 0, n, robots=robots, seed=seed, exact_safe=exact_safe,
                        max_draws_per_scenario=max_draws_per_scenario)


def family_range(scene: str, start: int, stop: int, *, robots: Sequence[int] = (2, 4),
                 seed: int = 0, exact_safe: bool = True,
                 max_draws_per_scenario: int = MAX_DRAWS) -> Family:
    """Scenarios ``start`` to ``stop - 1`` of the family `family` describes: what one worker
    draws for its shard, so that a family of a million scenarios is never drawn in one place.
    An index whose draws all conflict exactly (``exact_safe``) is left out, and counted."""
    if scene not in SCENES:
        raise OptionError(f"scene {scene!r} is unknown; allowed: {', '.join(SCENES)}")
    if not robots or any(isinstance(k, bool) or not isinstance(k, int) or k < 1 for k in robots):
        raise OptionError(f"robots {robots!r} is not allowed; allowed: fleet sizes >= 1, e.g. (2, 4)")
    grid = SCENES[scene]()
    out, drawn = [], 0
    for i in range(start, stop):
        rng = np.random.default_rng([seed, i])
        n_robots = robots[i % len(robots)]
        for _ in range(max_draws_per_scenario):
            drawn += 1
            name = f"{scene}-{seed}-{i}"
            scenario = (room_scenario(rng, n_robots, name) if scene == "room"
                        else warehouse_scenario(rng, n_robots, grid, name))
            if not exact_safe or _exact_safe(scenario):
                out.append(scenario)
                break
    return Family(tuple(out), drawn, seed)


def _exact_safe(scenario: Scenario) -> bool:
    """True when the exact plans of both planners are conflict-free (exact whatever config an
    outer block has in force: a family must not depend on the approximation it will test)."""
    with ak.exact():
        return not any(
            has_conflicts(plan_fleet(scenario.grid, scenario.robots, variant=variant).paths)
            for variant in VARIANTS
        )

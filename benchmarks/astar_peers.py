"""Exact A* against its peers on real MovingAI scenario queries, measured side by side.

Planners: ours (tuned heap kernel and the textbook open-list scan, through the public
``robotics.astar``), C++ ``pyastar2d``, ``networkx.astar_path`` (Manhattan heuristic) and
``python-pathfinding``'s ``AStarFinder``, all 4-connected. Every planner answers the same
queries (the first N of each scenario file); path lengths are asserted equal across all of
them. In each of ``--runs`` interleaved runs every query is timed once for every planner in
turn (best of ``--repeat`` back-to-back calls); a run's figure is the median over its queries, and the table shows the median and range
over runs of that and of each planner's ratio to the tuned A* in the same run
(benchmarks/results/astar_peers.json, rendered into docs/benchmarks.md).

Peers come from the ``bench`` extra (``pip install -e '.[bench]'``); this script installs
nothing. Graph/grid construction for the peers is done once per map and not timed.

Run: ``.venv/bin/python benchmarks/astar_peers.py [--queries 200] [--runs 5] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path as FilePath

import numpy as np
from results import ratio, record, spread
from rich.console import Console
from rich.table import Table

from robotics import GridMap, astar, load_scen

DATA = FilePath(__file__).resolve().parents[1].parent / "shared/data/movingai"
SCENES = (
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-random-1"),
    ("random-32-32-20", "random-32-32-20-random-1"),
)
Planner = Callable[[tuple[int, int], tuple[int, int]], int]  # returns the number of moves


def peers(grid: GridMap) -> dict[str, Planner]:
    """Every planner for one map, each returning the number of moves of its path."""
    import networkx as nx
    import pyastar2d
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid
    from pathfinding.finder.a_star import AStarFinder

    weights = np.where(grid.blocked, np.inf, 1.0).astype(np.float32)
    graph = nx.grid_2d_graph(grid.rows, grid.cols)
    graph.remove_nodes_from(map(tuple, np.argwhere(grid.blocked).tolist()))
    pf_grid = Grid(matrix=(~grid.blocked).astype(int).tolist())
    finder = AStarFinder(diagonal_movement=DiagonalMovement.never)

    def manhattan(a: tuple[int, int], b: tuple[int, int]) -> int:
        return abs(a[0] - b[0]) + abs(a[1] - b[1])

    def pathfinding_moves(s: tuple[int, int], t: tuple[int, int]) -> int:
        pf_grid.cleanup()
        path, _ = finder.find_path(pf_grid.node(s[1], s[0]), pf_grid.node(t[1], t[0]), pf_grid)
        return len(path) - 1

    return {
        "robotics.astar (tuned)": lambda s, t: astar(grid, s, t).moves,
        "robotics.astar (tuned) + cells list": lambda s, t: len(astar(grid, s, t).cells) - 1,
        "robotics.astar (textbook)": lambda s, t: astar(grid, s, t, variant="textbook").moves,
        "pyastar2d (C++)": lambda s, t: len(pyastar2d.astar_path(weights, s, t, allow_diagonal=False)) - 1,
        "networkx.astar_path": lambda s, t: len(nx.astar_path(graph, s, t, heuristic=manhattan)) - 1,
        "python-pathfinding": pathfinding_moves,
    }


def measure(map_name: str, scen_name: str, n: int, runs: int, repeat: int) -> dict[str, list[float]]:
    """Median ms/query of every planner in each run; within a run each query is planned by
    every planner in turn (best of ``repeat`` calls, so no planner pays for the caches the
    previous one cooled), the order rotated by one per query (so load hits all alike)."""
    grid = GridMap.load_movingai(DATA / f"maps/{map_name}.map")
    queries = [(q.start, q.goal) for q in load_scen(DATA / f"scen/{scen_name}.scen")[:n]]
    planners = peers(grid)
    names = list(planners)
    for plan in planners.values():  # warm up: numba's cached kernels, caches of the peers
        plan(*queries[0])
    medians: dict[str, list[float]] = {name: [] for name in planners}
    for _ in range(runs):
        times: dict[str, list[float]] = {name: [] for name in planners}
        for i, (s, t) in enumerate(queries):
            lengths = {}
            for name in names[i % len(names):] + names[:i % len(names)]:
                best = float("inf")
                for _ in range(repeat):  # best of a few back-to-back calls: warm caches for all
                    t0 = time.perf_counter()
                    lengths[name] = planners[name](s, t)
                    best = min(best, time.perf_counter() - t0)
                times[name].append(best)
            if len(set(lengths.values())) != 1:
                raise AssertionError(f"path lengths differ for {s} -> {t} on {map_name}: {lengths}")
        for name, ts in times.items():
            medians[name].append(statistics.median(ts) * 1e3)
    return medians


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--runs", type=int, default=5, help="interleaved runs (at least 3)")
    parser.add_argument("--repeat", type=int, default=3, help="calls per query and planner")
    args = parser.parse_args(argv)
    if not DATA.is_dir():
        print(f"MovingAI data not found at {DATA}", file=sys.stderr)
        return 2
    try:
        results = {m: measure(m, s, args.queries, args.runs, args.repeat) for m, s in SCENES}
    except ImportError as exc:
        print(f"a peer is missing ({exc}); install them with: pip install -e '.[bench]'",
              file=sys.stderr)
        return 2
    table = Table(title=f"exact 4-connected A*, median ms/query over {args.queries} MovingAI "
                        f"queries per map; median (min-max) of {args.runs} interleaved runs; "
                        "ratio = time / tuned A* in the same run")
    table.add_column("planner")
    for map_name, _ in SCENES:
        table.add_column(f"{map_name} ms", justify="right")
        table.add_column("ratio", justify="right")
    base = "robotics.astar (tuned)"
    rows = []
    for name in results[SCENES[0][0]]:
        row: dict[str, object] = {"planner": name}
        for map_name, _ in SCENES:
            row[f"{map_name} ms"] = spread(results[map_name][name])
            row[f"{map_name} ratio"] = ratio(results[map_name][name], results[map_name][base])
        rows.append(row)
        table.add_row(*[cell(v) for v in row.values()])
    Console(width=160).print(table)
    formats = {f"{m} ms": ".4f" for m, _ in SCENES} | {f"{m} ratio": ".2f" for m, _ in SCENES}
    units = {f"{m} ratio": "×" for m, _ in SCENES}
    print(record("astar_peers", rows, {"queries": args.queries, "runs": args.runs, "repeat": args.repeat,
                                       "formats": formats, "units": units,
                                       "peers": peer_versions()}))
    return 0


def peer_versions() -> dict[str, str]:
    from importlib.metadata import version

    return {name: version(name) for name in ("networkx", "pyastar2d", "pathfinding", "numba")}


def cell(value: object) -> str:
    if isinstance(value, dict):
        return f"{value['median']:.4g} ({value['min']:.4g}-{value['max']:.4g})"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())

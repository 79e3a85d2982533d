"""The assignment's cost matrix: the landed per-goal heap Dijkstra against the fastest exact method.

On ``robotics.maps.random_warehouse(500, 500, seed=0)`` with n robots and n tasks on 2n
distinct seeded free cells, for 4-connected and octile moves:

- ``heap Dijkstra``: what `robotics.cost_matrix` ran before issue 11 — one heap Dijkstra per
  goal (the tuned A* kernel with no goal and heuristic weight 0), the column read from the
  full field;
- ``field_matrix``: `robotics.cost_matrix` now — breadth-first (4-connected) or two-queue
  Dijkstra (octile) per goal, all goals in one compiled call, each search stopped once every
  start is settled, ``--workers`` threads.

The two matrices are compared for identity (``np.array_equal``, float64). Runs interleave
(each repeat times both, alternating which goes first, after a warm-up); the table shows
the median and range of wall time and of CPU time (all threads: the energy model's basis, and
less disturbed by other load than wall time) and their per-run ratios. The machine may be
shared: compare the ratios of one run.

Run: ``.venv/bin/python benchmarks/cost_matrix.py`` (``--robots 200``, ``--repeat 3``); writes
``benchmarks/results/cost_matrix.json``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from results import MIN_RUNS, console_table, ratio, record, spread
from rich.console import Console

from robotics import GridMap, cost_matrix, maps
from robotics.planning import astar_kernels
from robotics.planning.astar import workspace
from robotics.planning.grid import Cell


def heap_dijkstra_matrix(grid: GridMap, starts: list[Cell], goals: list[Cell],
                         diagonal: bool) -> np.ndarray:
    """The landed method: one heap Dijkstra per goal over the whole map."""
    ws = workspace(grid)
    rows = np.array([grid.cell_index(s) for s in starts])
    out = np.empty((len(starts), len(goals)))
    for j, goal in enumerate(goals):
        while True:
            gen = ws.next_gen()
            n, *_ = astar_kernels.astar_heap(
                grid.padded_free, ws.ints, ws.floats, ws.heap_capacity, grid.padded_width,
                grid.cell_index(goal), -1, diagonal, 0.0, astar_kernels.EXACT_KNOB,
                astar_kernels.EXACT_KNOB, 0, gen)
            if n == 0:
                break
            ws.grow(2 * ws.heap_capacity)
        out[:, j] = np.where(ws.ints[0, rows] == gen, ws.floats[0, rows], np.inf)
    return out


def timed(fn: Callable[[], np.ndarray]) -> tuple[float, float, np.ndarray]:
    """(wall seconds, CPU seconds of this process, all threads) of one call, and its output."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=MIN_RUNS,
                        help=f"interleaved runs, at least {MIN_RUNS}")
    args = parser.parse_args()
    if args.repeat < MIN_RUNS:
        parser.error(f"--repeat must be at least {MIN_RUNS}, got {args.repeat}")
    grid = maps.random_warehouse(500, 500, seed=0)
    free = np.argwhere(~grid.blocked)
    cells = [(int(r), int(c)) for r, c in free[np.random.default_rng(1).choice(
        len(free), 2 * args.robots, replace=False)]]
    starts, goals = cells[:args.robots], cells[args.robots:]
    rows = []
    for diagonal in (False, True):
        methods = {"heap": lambda d=diagonal: heap_dijkstra_matrix(grid, starts, goals, d),
                   "fields": lambda d=diagonal: cost_matrix(grid, starts, goals, diagonal=d)}
        methods["fields"]()  # warm-up: compiled kernels loaded
        heap_dijkstra_matrix(grid, starts[:2], goals[:2], diagonal)
        times: dict[str, list[float]] = {name: [] for name in methods}
        cpu: dict[str, list[float]] = {name: [] for name in methods}
        outs: dict[str, np.ndarray] = {}
        for r in range(args.repeat):
            for name in (list(methods) if r % 2 == 0 else list(methods)[::-1]):
                seconds, cpu_seconds, outs[name] = timed(methods[name])
                times[name].append(seconds)
                cpu[name].append(cpu_seconds)
        rows.append({
            "moves": "octile" if diagonal else "4-connected",
            "heap Dijkstra s": spread(times["heap"]), "field_matrix s": spread(times["fields"]),
            "speed-up": ratio(times["heap"], times["fields"]),
            "heap CPU s": spread(cpu["heap"]), "field_matrix CPU s": spread(cpu["fields"]),
            "CPU ratio": ratio(cpu["heap"], cpu["fields"]),
            "identical": "yes" if np.array_equal(outs["heap"], outs["fields"]) else "NO",
        })
    meta = {"robots": args.robots, "map": grid.name,
            "formats": {c: ".3f" for c in rows[0] if c.endswith(" s")}
            | {"speed-up": ".1f", "CPU ratio": ".1f"},
            "units": {"speed-up": "×", "CPU ratio": "×"}}
    Console(width=160).print(console_table(
        f"cost matrix, {args.robots} robots x {args.robots} tasks on {grid.name}", rows, meta))
    print(record("cost_matrix", rows, meta))


if __name__ == "__main__":
    main()

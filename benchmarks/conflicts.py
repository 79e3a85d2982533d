"""Conflict detection: vectorised `robotics.find_conflicts` against a brute-force pairwise check.

Fleets are seeded random walks (wait or one 4-connected step per time step) on an open
256 x 256 floor, every robot starting on a random cell. The reference checks every pair of
robots, comparing their whole (steps x 2) arrays with numpy at once per pair; both must find
the same conflicts. Target: 1,000 robots x 1,000 steps checked in <= 0.2 s.

Run: ``.venv/bin/python benchmarks/conflicts.py`` (``--quick`` skips the 1,000-robot reference).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import TypeVar

import numpy as np
from rich.console import Console
from rich.table import Table

from robotics import find_conflicts

T = TypeVar("T")
TARGET_S = 0.2
SIDE = 256
MOVES = np.array([[0, 0], [0, 1], [0, -1], [1, 0], [-1, 0]])


def random_walks(robots: int, steps: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    start = rng.integers(0, SIDE, (robots, 1, 2))
    walk = start + np.cumsum(MOVES[rng.integers(0, 5, (robots, steps - 1))], axis=1)
    pos = np.clip(np.concatenate([start, walk], axis=1), 0, SIDE - 1)
    return {f"r{i:04d}": pos[i] for i in range(robots)}


def pairwise(paths: dict[str, np.ndarray]) -> set[tuple]:
    """Vertex and swap conflicts of every pair of robots (all paths have the same length)."""
    names = sorted(paths)
    found: set[tuple] = set()
    for i, a in enumerate(names):
        pa = paths[a]
        for b in names[i + 1:]:
            pb = paths[b]
            same = (pa == pb).all(axis=1)
            for t in np.flatnonzero(same).tolist():
                found.add(("vertex", (a, b), t))
            moved = (pa[1:] != pa[:-1]).any(axis=1)
            swap = moved & (pa[:-1] == pb[1:]).all(axis=1) & (pa[1:] == pb[:-1]).all(axis=1)
            for t in np.flatnonzero(swap).tolist():
                found.add(("swap", (a, b), t))
    return found


def timed(fn: Callable[[], T], repeat: int) -> tuple[float, float, T]:
    """Median and best wall-clock seconds of ``repeat`` runs, and the last result."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the slowest reference run")
    parser.add_argument("--repeat", type=int, default=7, help="runs per vectorised timing")
    args = parser.parse_args()
    console = Console(width=150)

    table = Table(title="Conflict detection, vertex + swap (median seconds; best in brackets)")
    for col in ("robots x steps", "conflicts", "vectorised, arrays", "vectorised, lists",
                "pairwise reference", "reference / vectorised", "median vs 0.2 s target"):
        table.add_column(col, justify="right")
    sizes = [(100, 1000), (300, 1000), (1000, 1000)]
    for robots, steps in sizes:
        arrays = random_walks(robots, steps)
        lists = {n: [tuple(c) for c in p.tolist()] for n, p in arrays.items()}
        t_arr, best_arr, got = timed(partial(find_conflicts, arrays), args.repeat)
        t_list, best_list, _ = timed(partial(find_conflicts, lists), args.repeat)
        found = {(c.kind, c.robots, c.t) for c in got}
        if args.quick and robots >= 1000:
            ref_cell, ratio = "skipped (--quick)", "-"
        else:
            t_ref, _, ref = timed(partial(pairwise, arrays), 1)
            if ref != found:
                raise SystemExit(f"mismatch at {robots} x {steps}: {len(ref ^ found)} differ")
            ref_cell, ratio = f"{t_ref:.2f}", f"{t_ref / t_arr:.0f}x"
        target = f"{t_arr / TARGET_S:.2f} of it" if robots == 1000 else "-"
        table.add_row(f"{robots:,} x {steps:,}", f"{len(found):,}",
                      f"{t_arr:.3f} ({best_arr:.3f})", f"{t_list:.3f} ({best_list:.3f})",
                      ref_cell, ratio, target)
    console.print(table)

    more = Table(title="1,000 robots x 1,000 steps, other options (arrays; median, best)")
    for col in ("kinds", "clearance", "at_goal", "conflicts", "seconds", "median vs 0.2 s"):
        more.add_column(col, justify="right")
    arrays = random_walks(1000, 1000)
    for kinds, clearance, at_goal in (
        (("vertex", "swap"), 0, "vanish"),
        (("vertex", "swap", "edge", "following"), 0, "stay"),
        (("vertex", "swap"), 1, "stay"),
    ):
        t, best, got = timed(
            partial(find_conflicts, arrays, kinds=kinds, clearance=clearance, at_goal=at_goal),
            args.repeat,
        )
        more.add_row(", ".join(kinds), str(clearance), at_goal, f"{len(got):,}",
                     f"{t:.3f} ({best:.3f})", f"{t / TARGET_S:.2f} of it")
    console.print(more)


if __name__ == "__main__":
    main()

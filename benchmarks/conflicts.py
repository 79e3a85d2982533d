"""Conflict detection: compiled `robotics.find_conflicts`, checked against a pairwise reference.

Fleets are seeded random walks (wait or one 4-connected step per time step) on an open
256 x 256 floor, every robot starting on a random cell. The reference checks every pair of
robots, comparing their whole (steps x 2) arrays with numpy at once per pair; both must find
the same conflicts. The reference is a correctness check, not a peer, so it is not timed.
Target: 1,000 robots x 1,000 steps checked in <= 0.2 s. Input as a `TimedPaths` (the flat form
the fleet pipeline hands on), as arrays and as lists of tuples, and the other options, are timed
interleaved in each run (CPU time of this process, since the machine is shared); ratios are per
run.

Run: ``.venv/bin/python benchmarks/conflicts.py [--runs 5] [--check-1000]``
(writes benchmarks/results/conflicts_sizes.json and conflicts_options.json).
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np
from results import console_table, interleaved, ratio, record, spread
from rich.console import Console

from robotics import find_conflicts
from robotics.fleets.paths import TimedPaths

TARGET_S = 0.2
#: CPU seconds of this process: on a machine shared with other work, wall time measures the others
CLOCK = time.process_time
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="interleaved runs (at least 3)")
    parser.add_argument("--check-1000", action="store_true",
                        help="also check the 1,000-robot fleet against the reference (~40 s)")
    args = parser.parse_args()
    console = Console(width=150)

    sizes, rows = [(100, 1000), (300, 1000), (1000, 1000)], []
    for robots, steps in sizes:
        arrays = random_walks(robots, steps)
        lists = {n: [tuple(c) for c in p.tolist()] for n, p in arrays.items()}
        found = {(c.kind, c.robots, c.t) for c in find_conflicts(arrays)}
        if robots < 1000 or args.check_1000:
            if pairwise(arrays) != found:  # a correctness check, not a peer: it is not timed
                raise SystemExit(f"mismatch with the pairwise reference at {robots} x {steps}")
            checked = "same conflicts"
        else:
            checked = "not run (--check-1000)"
        flat = TimedPaths.of(arrays)
        t = interleaved({"flat": partial(find_conflicts, flat),
                         "arrays": partial(find_conflicts, arrays),
                         "lists": partial(find_conflicts, lists)}, args.runs, CLOCK)
        rows.append({"robots × steps": f"{robots:,} × {steps:,}", "conflicts": len(found),
                     "TimedPaths s": spread(t["flat"]),
                     "arrays s": spread(t["arrays"]), "lists of tuples s": spread(t["lists"]),
                     "arrays / TimedPaths": ratio(t["arrays"], t["flat"]),
                     "lists / arrays": ratio(t["lists"], t["arrays"]),
                     "pairwise reference": checked,
                     "arrays vs 0.2 s target": spread([x / TARGET_S for x in t["arrays"]])
                     if robots == 1000 else None})
    show(console, "Conflict detection, vertex + swap", rows)
    print(record("conflicts_sizes", rows, {
        "runs": args.runs, "clock": "CPU seconds of the process",
        "formats": {"TimedPaths s": ".4f", "arrays s": ".4f", "lists of tuples s": ".3f",
                    "arrays / TimedPaths": ".1f", "lists / arrays": ".1f",
                    "arrays vs 0.2 s target": ".3f"},
        "units": {"arrays / TimedPaths": "×", "lists / arrays": "×"}}))

    arrays = random_walks(1000, 1000)
    options = {
        "vertex, swap | 0 | stay": dict(kinds=("vertex", "swap"), clearance=0, at_goal="stay"),
        "vertex, swap | 0 | vanish": dict(kinds=("vertex", "swap"), clearance=0, at_goal="vanish"),
        "vertex, swap, edge, following | 0 | stay": dict(
            kinds=("vertex", "swap", "edge", "following"), clearance=0, at_goal="stay"),
        "vertex, swap | 1 | stay": dict(kinds=("vertex", "swap"), clearance=1, at_goal="stay"),
    }
    t = interleaved({k: partial(find_conflicts, arrays, **kw) for k, kw in options.items()},
                    args.runs, CLOCK)
    base = "vertex, swap | 0 | stay"
    rows = []
    for key, kw in options.items():
        kinds, clearance, at_goal = key.split(" | ")
        rows.append({"kinds": kinds, "clearance": int(clearance), "at_goal": at_goal,
                     "conflicts": len(find_conflicts(arrays, **kw)), "seconds": spread(t[key]),
                     "vs default options": ratio(t[key], t[base]),
                     "vs 0.2 s target": spread([x / TARGET_S for x in t[key]])})
    show(console, "1,000 robots x 1,000 steps, other options (arrays)", rows)
    print(record("conflicts_options", rows, {
        "runs": args.runs, "clock": "CPU seconds of the process",
        "formats": {"seconds": ".4f", "vs default options": ".2f", "vs 0.2 s target": ".3f"},
        "units": {"vs default options": "×"}}))


def show(console: Console, title: str, rows: list[dict]) -> None:
    console.print(console_table(title, rows, {}))


if __name__ == "__main__":
    main()

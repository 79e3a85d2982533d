"""What approxkit costs, and what perforation saves, measured side by side in one run.

1. Exact mode: a pure-Python A* undecorated vs the same function under ``@ak.approximable``
   with no config active (target: within 3 %).
2. Perforation: a loop whose body dominates, exact vs ``modulo:RATE`` through approxkit, beside
   two hand-written skips (a counter with ``continue``, and a slice), over a list and over a
   generator (target: at least 90 % of the ideal speedup 1/(1 - rate)).

Run: ``.venv/bin/python benchmarks/overhead.py`` (``--quick`` for fewer repeats).
"""

from __future__ import annotations

import argparse
import heapq
import math
import time
from collections.abc import Callable

import numpy as np
from rich.console import Console
from rich.table import Table

import approxkit as ak


# -- 1. exact-mode overhead on A* -------------------------------------------------------------
def astar_grid(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> int:
    """A textbook 4-connected A* on a numpy grid; returns the path cost (no decorator here)."""
    rows, cols = blocked.shape
    gr, gc = goal
    g = {start: 0}
    heap = [(abs(start[0] - gr) + abs(start[1] - gc), 0, start)]
    closed = set()
    while heap:
        _, cost, node = heapq.heappop(heap)
        if node == goal:
            return cost
        if node in closed:
            continue
        closed.add(node)
        r, c = node
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            nr, nc = r + dr, c + dc
            if 0 <= nr < rows and 0 <= nc < cols and not blocked[nr, nc]:
                nxt = (nr, nc)
                ng = cost + 1
                if ng < g.get(nxt, 1 << 30):
                    g[nxt] = ng
                    heapq.heappush(heap, (ng + abs(nr - gr) + abs(nc - gc), ng, nxt))
    return -1


astar_decorated = ak.approximable(astar_grid)


def queries(seed: int = 1, size: int = 64, n: int = 40):
    rng = np.random.default_rng(seed)
    blocked = rng.random((size, size)) < 0.2
    free = np.argwhere(~blocked)
    picks = rng.choice(len(free), size=(n, 2))
    return blocked, [(tuple(map(int, free[a])), tuple(map(int, free[b]))) for a, b in picks]


def time_call(fn: Callable[[], object], number: int = 1) -> float:
    """CPU seconds of this process per call: other processes on the machine do not count."""
    t0 = time.process_time()
    for _ in range(number):
        fn()
    return (time.process_time() - t0) / number


def calls_for(fn: Callable[[], object], min_seconds: float = 0.02) -> int:
    """How many calls make one sample at least ``min_seconds`` long."""
    return max(1, math.ceil(min_seconds / max(time_call(fn), 1e-6)))


def interleaved(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Lowest CPU seconds of each function over ``repeats`` rounds, the functions alternating
    within each round so that drift hits all of them alike (the minimum is the estimate least
    disturbed by interrupts and frequency changes)."""
    samples: dict[str, list[float]] = {name: [] for name in fns}
    numbers = {name: calls_for(fn) for name, fn in fns.items()}  # also the warm-up
    for _ in range(repeats):
        for name, fn in fns.items():
            samples[name].append(time_call(fn, numbers[name]))
    return {name: min(s) for name, s in samples.items()}


# -- 2. perforation ---------------------------------------------------------------------------
def work(x: int) -> float:
    """A loop body of a few microseconds (so that the body dominates)."""
    s = 0.0
    for k in range(40):
        s += math.sqrt(x + k)
    return s


@ak.approximable
def perforated(xs) -> float:
    total = 0.0
    for x in xs:
        total += work(x)
    return total


def hand_continue(xs, n: int) -> float:
    total = 0.0
    for i, x in enumerate(xs):
        if i % n:
            continue
        total += work(x)
    return total


def hand_slice(xs: list[int], n: int) -> float:
    total = 0.0
    for x in xs[::n]:
        total += work(x)
    return total


SITE = f"{__name__}.perforated:for_x"


def perforation_rows(m: int, repeats: int) -> list[tuple[str, ...]]:
    data = list(range(m))
    rows = []
    for rate in (0.5, 0.75, 0.8, 0.88):
        n = round(1 / (1 - rate))  # the hand-written skips keep 1 of n (0.88 -> 8: 0.875)
        cfg = ak.Config({SITE: ak.Modulo(rate)})
        ideal = 1 / (1 - rate)

        def under(source: Callable[[], object], config: ak.Config = cfg) -> float:
            with ak.use(config):
                return perforated(source())

        t = interleaved({
            "exact": lambda: perforated(data),
            "exact_gen": lambda: perforated(x for x in data),
            "drain_gen": lambda: sum(1 for _ in (x for x in data)),
            "ak_list": lambda: under(lambda: data),
            "ak_gen": lambda: under(lambda: (x for x in data)),
            "continue": lambda n=n: hand_continue(data, n),
            "slice": lambda n=n: hand_slice(data, n),
        }, repeats)
        ak_list, ak_gen = t["exact"] / t["ak_list"], t["exact_gen"] / t["ak_gen"]
        # a generator still produces every item in Python: that part cannot be skipped
        attainable_gen = t["exact_gen"] / ((t["exact_gen"] - t["drain_gen"]) / ideal + t["drain_gen"])
        rows.append((
            f"{rate}", f"{ideal:.2f}x",
            f"{ak_list:.2f}x", f"{ak_list / ideal:.0%}",
            f"{ak_gen:.2f}x", f"{ak_gen / ideal:.0%}", f"{ak_gen / attainable_gen:.0%}",
            f"{t['exact'] / t['continue']:.2f}x (1/{n})", f"{t['exact'] / t['slice']:.2f}x (1/{n})",
        ))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    repeats = 5 if args.quick else 15
    console = Console()

    blocked, qs = queries()

    def run_all(fn: Callable[..., int]) -> Callable[[], list[int]]:
        return lambda: [fn(blocked, s, g) for s, g in qs]

    assert run_all(astar_grid)() == run_all(astar_decorated)()
    t = interleaved({"plain": run_all(astar_grid), "decorated": run_all(astar_decorated)}, repeats)
    table = Table(title="exact mode: pure-Python A*, 40 queries on a 64x64 grid (best of "
                        f"{repeats}, interleaved, CPU time)")
    for col in ("version", "best ms", "ratio to undecorated", "target"):
        table.add_column(col)
    table.add_row("undecorated", f"{t['plain'] * 1e3:.2f}", "1.000", "")
    ratio = t["decorated"] / t["plain"]
    table.add_row("@ak.approximable, no config", f"{t['decorated'] * 1e3:.2f}", f"{ratio:.3f}",
                  "<= 1.03 " + ("ok" if ratio <= 1.03 else "MISSED"))
    console.print(table)

    table = Table(title=f"perforation of a loop whose body dominates (2000 iterations, best of {repeats}, CPU time)")
    for col in ("rate", "ideal", "approxkit list", "of ideal", "approxkit generator", "of ideal",
                "of attainable", "hand-written continue", "hand-written slice"):
        table.add_column(col)
    for row in perforation_rows(2000, repeats):
        table.add_row(*row)
    console.print(table)
    console.print("target: approxkit reaches >= 90% of the ideal speedup 1/(1-rate). For a generator, "
                  "'attainable' deducts the generator's own cost of producing the skipped items.")


if __name__ == "__main__":
    main()

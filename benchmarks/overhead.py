"""What approxkit's mechanism costs, and what perforation saves, measured side by side in one run.

1. Exact mode: a pure-Python A* undecorated vs the same function under ``@ak.approximable``
   with no config active (target: within 3 %).
2. An active config whose knobs are all exact, on ``robotics.astar`` queries of about 10 µs
   (target: at most 1 µs added per call).
3. Perforation of a loop whose body is cheap (about 50 ns) over a list and over a range, with
   the config in force around 10 calls (target: at least 80 % of the ideal speedup
   1/(1 - rate) at 0.5, 0.75 and 0.88), beside the same iterations selected by hand (the
   fastest of three ways in each run, `by_hand`) and the body alone over the kept items
   selected beforehand (what no selection can beat); activating a config is timed on its own.
4. Perforation of a loop whose body dominates (a few µs), over a list and a generator, beside
   two hand-written skips (target: at least 90 % of the ideal speedup).

Every peer is timed in every run, interleaved (``results.interleaved``), in CPU time of this
process; each table is written to ``benchmarks/results/overhead_*.json`` for docs/benchmarks.md.
Run: ``.venv/bin/python benchmarks/overhead.py`` (``--quick`` for fewer runs).
"""

from __future__ import annotations

import argparse
import collections
import heapq
import itertools
import math
import operator
import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from results import console_table, interleaved, ratio, record, spread
from rich.console import Console

import approxkit as ak
from approxkit.perforation import modulo_pattern

RATES = (0.5, 0.75, 0.88)
SAMPLE_SECONDS = 0.02


# -- timing -----------------------------------------------------------------------------------
def calls_for(fn: Callable[[], object], seconds: float = SAMPLE_SECONDS) -> int:
    """How many calls make one sample at least ``seconds`` of CPU time long (also a warm-up)."""
    t0 = time.process_time()
    fn()
    once = max(time.process_time() - t0, 1e-6)
    return max(1, math.ceil(seconds / once))


def timed(fns: dict[str, Callable[[], object]], runs: int) -> dict[str, list[float]]:
    """CPU seconds per call of each function in each of ``runs`` interleaved runs."""
    number = {name: calls_for(fn) for name, fn in fns.items()}
    return interleaved(fns, runs=runs, timer=time.process_time, number=number)


def scaled(values: Sequence[float], factor: float) -> list[float]:
    return [v * factor for v in values]


# -- 1. exact-mode overhead on a pure-Python A* -------------------------------------------------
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


def exact_mode_rows(runs: int) -> list[dict]:
    blocked, qs = queries()

    def run_all(fn: Callable[..., int]) -> Callable[[], list[int]]:
        return lambda: [fn(blocked, s, g) for s, g in qs]

    assert run_all(astar_grid)() == run_all(astar_decorated)()
    t = timed({"plain": run_all(astar_grid), "decorated": run_all(astar_decorated)}, runs)
    decorated = ratio(t["decorated"], t["plain"])
    return [
        {"version": "undecorated", "ms per 40 queries": spread(scaled(t["plain"], 1e3)),
         "ratio to undecorated": 1.0, "target": ""},
        {"version": "`@ak.approximable`, no config",
         "ms per 40 queries": spread(scaled(t["decorated"], 1e3)),
         "ratio to undecorated": decorated,
         "target": "≤ 1.03 " + ("ok" if decorated["median"] <= 1.03 else "MISSED")},
    ]


# -- 2. an active all-exact config on robotics.astar -------------------------------------------
def exact_config_rows(runs: int, n_queries: int = 200) -> list[dict]:
    from robotics import astar, maps
    from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN, WEIGHT

    grid = maps.warehouse()
    free = grid.free_cells()
    rng = np.random.default_rng(7)
    picks = rng.choice(len(free), size=(n_queries, 2))
    qs = [(free[a], free[b]) for a, b in picks if a != b]
    config = ak.Config({NEIGHBOURS: "exact", OPEN_SCAN: "exact", WEIGHT: "exact",
                        "robotics.astar.astar:endorse": "exact"}).validate()

    def plain() -> None:
        for s, g in qs:
            astar(grid, s, g)

    def under() -> None:
        with ak.use(config):
            for s, g in qs:
                astar(grid, s, g)

    def activate() -> None:
        with ak.use(config):
            pass

    t = timed({"no config": plain, "all exact": under, "activate": activate}, runs)
    per_call = 1e6 / len(qs)
    added = [(u - p) * per_call for u, p in zip(t["all exact"], t["no config"], strict=True)]
    median_added = statistics.median(added)
    return [
        {"version": "no config active", "µs per query": spread(scaled(t["no config"], per_call)),
         "added µs per call": None, "target": ""},
        {"version": "config of 4 exact knobs active",
         "µs per query": spread(scaled(t["all exact"], per_call)),
         "added µs per call": spread(added),
         "target": "≤ 1 µs " + ("ok" if median_added <= 1.0 else "MISSED")},
        {"version": "activating it: `with ak.use(config): pass`", "µs per query": None,
         "added µs per call": spread(scaled(t["activate"], 1e6)),
         "target": "once per activation"},
    ]


# -- 3. perforation of a cheap loop body --------------------------------------------------------
@ak.approximable
def cheap(xs) -> int:
    total = 0
    for x in xs:
        total += (x * x) % 7 + x
    return total


def hand_slice_cheap(xs: Sequence[int], n: int) -> int:
    total = 0
    for x in xs[::n]:
        total += (x * x) % 7 + x
    return total


def cheap_body(kept: Iterable[int]) -> int:
    """The cheap loop's body over items already selected (what every by-hand version runs)."""
    total = 0
    for x in kept:
        total += (x * x) % 7 + x
    return total


def by_hand(rate: float, m: int) -> dict[str, Callable[[Sequence[int]], int]]:
    """The cheap loop over exactly the iterations ``Modulo(rate)`` keeps of an ``m``-item
    list, selected by hand without approxkit, in each way CPython selects at C speed (the
    benchmark takes the fastest in each run): by slicing (one slice when a period keeps one
    iteration, else one per kept offset, interleaved), by ``operator.itemgetter`` over the
    kept indices, and by ``itertools.compress`` over a keep mask (both made beforehand, for
    this length)."""
    pattern = modulo_pattern(rate)
    q = len(pattern)
    offsets = [i for i, keep in enumerate(pattern) if keep]
    k = len(offsets)
    indices = [i for i in range(m) if pattern[i % q]]
    getter = operator.itemgetter(*indices)
    mask = (pattern * (m // q + 1))[:m]

    def slices(xs: Sequence[int]) -> int:
        if k == 1:
            return cheap_body(xs[::q])
        kept: list[Any] = [None] * len(indices)
        for j, offset in enumerate(offsets):
            kept[j::k] = xs[offset::q]
        return cheap_body(kept)

    return {"slices": slices, "itemgetter": lambda xs: cheap_body(getter(xs)),
            "compress": lambda xs: cheap_body(itertools.compress(xs, mask))}


CHEAP = f"{__name__}.cheap:for_x"
CALLS = 10  # calls per activation of the config in the cheap-body table


def cheap_rows(m: int, runs: int) -> list[dict]:
    data = list(range(m))
    rows = []
    for rate in RATES:
        config = ak.Config({CHEAP: ak.Modulo(rate)}).validate()
        ideal = 1 / (1 - rate)
        n = round(ideal)

        def under(source: Callable[[], Sequence[int]],
                  config: ak.Config = config) -> Callable[[], object]:
            def calls() -> object:  # the config is in force around the calls, as deployed
                with ak.use(config):
                    return [cheap(source()) for _ in range(CALLS)]
            return calls

        def exact(source: Callable[[], Sequence[int]]) -> Callable[[], object]:
            return lambda: [cheap(source()) for _ in range(CALLS)]

        hands = by_hand(rate, m)
        pattern = modulo_pattern(rate)
        kept = [x for i, x in enumerate(data) if pattern[i % len(pattern)]]
        with ak.use(config):
            assert all(cheap(data) == hand(data) == cheap_body(kept) for hand in hands.values())
        t = timed({
            "exact list": exact(lambda: data),
            "exact range": exact(lambda: range(m)),
            "ak list": under(lambda: data),
            "ak range": under(lambda: range(m)),
            "slice": lambda n=n: [hand_slice_cheap(data, n) for _ in range(CALLS)],
            **{f"by hand, {way}": lambda hand=hand: [hand(data) for _ in range(CALLS)]
               for way, hand in hands.items()},
            "selected": lambda kept=kept: [cheap_body(kept) for _ in range(CALLS)],
        }, runs)
        best = [min(times) for times in zip(*(t[f"by hand, {way}"] for way in hands), strict=True)]
        fastest = collections.Counter(min(hands, key=lambda way, i=i: t[f"by hand, {way}"][i])
                                      for i in range(runs)).most_common(1)[0][0]
        body_ns = statistics.median(t["exact list"]) / (m * CALLS) * 1e9
        for source in ("list", "range"):
            speedup = ratio(t[f"exact {source}"], t[f"ak {source}"])
            of_ideal = spread([v / ideal for v in
                               (a / b for a, b in zip(t[f"exact {source}"], t[f"ak {source}"],
                                                      strict=True))])
            rows.append({
                "iterations": m, "rate": rate, "over": source,
                "ns per exact iteration": round(body_ns),
                "ideal": ideal, "approxkit": speedup, "of ideal": of_ideal,
                "target ≥ 80 %": "ok" if of_ideal["median"] >= 0.8 else "MISSED",
                "hand-written slice 1/n, list": ratio(t["exact list"], t["slice"])
                if source == "list" else None,
                "same iterations by hand, list (fastest way)": ratio(t["exact list"], best)
                if source == "list" else None,
                "fastest way": fastest if source == "list" else None,
                "approxkit of by hand": ratio(best, t["ak list"]) if source == "list" else None,
                "kept items given, no selection": ratio(t["exact list"], t["selected"])
                if source == "list" else None,
            })
    return rows


# -- 4. perforation of a loop whose body dominates ----------------------------------------------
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


HEAVY = f"{__name__}.perforated:for_x"


def heavy_rows(m: int, runs: int) -> list[dict]:
    data = list(range(m))
    rows = []
    for rate in RATES:
        n = round(1 / (1 - rate))  # the hand-written skips keep 1 of n (0.88 -> 8: 0.875)
        config = ak.Config({HEAVY: ak.Modulo(rate)}).validate()
        ideal = 1 / (1 - rate)

        def under(source: Callable[[], object], config: ak.Config = config) -> float:
            with ak.use(config):
                return perforated(source())

        t = timed({
            "exact": lambda: perforated(data),
            "exact_gen": lambda: perforated(x for x in data),
            "drain_gen": lambda: sum(1 for _ in (x for x in data)),
            "ak_list": lambda: under(lambda: data),
            "ak_gen": lambda: under(lambda: (x for x in data)),
            "continue": lambda n=n: hand_continue(data, n),
            "slice": lambda n=n: hand_slice(data, n),
        }, runs)
        ak_list = ratio(t["exact"], t["ak_list"])
        ak_gen = ratio(t["exact_gen"], t["ak_gen"])
        # a generator still produces every item in Python: that part cannot be skipped
        attainable = [e / ((e - d) / ideal + d) for e, d in
                      zip(t["exact_gen"], t["drain_gen"], strict=True)]
        rows.append({
            "rate": rate, "ideal": ideal, "approxkit, list": ak_list,
            "of ideal": ak_list["median"] / ideal,
            "approxkit, generator": ak_gen, "generator of attainable":
                ak_gen["median"] / statistics.median(attainable),
            "hand-written `continue` 1/n": ratio(t["exact"], t["continue"]),
            "hand-written slice 1/n": ratio(t["exact"], t["slice"]),
        })
    return rows


# -- output -------------------------------------------------------------------------------------
FORMATS = {"ratio to undecorated": ".3f", "ms per 40 queries": ".2f", "µs per query": ".2f",
           "added µs per call": ".2f", "ideal": ".2f", "approxkit": ".2f", "of ideal": ".0%",
           "hand-written slice 1/n, list": ".2f", "same iterations by hand, list (fastest way)": ".2f",
           "approxkit of by hand": ".0%", "kept items given, no selection": ".2f",
           "approxkit, list": ".2f",
           "approxkit, generator": ".2f", "generator of attainable": ".0%",
           "hand-written `continue` 1/n": ".2f", "hand-written slice 1/n": ".2f"}
UNITS = {"ideal": "×", "approxkit": "×", "hand-written slice 1/n, list": "×",
         "same iterations by hand, list (fastest way)": "×", "kept items given, no selection": "×",
         "approxkit, list": "×", "approxkit, generator": "×",
         "hand-written `continue` 1/n": "×", "hand-written slice 1/n": "×"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 runs instead of 15")
    args = parser.parse_args()
    runs = 5 if args.quick else 15
    console = Console()
    tables = {
        "overhead_exact_mode": ("exact mode: pure-Python A*, 40 queries on a 64x64 grid",
                                exact_mode_rows(runs)),
        "overhead_exact_config": ("an active all-exact config: robotics.astar, ~200 warehouse "
                                  "queries", exact_config_rows(runs)),
        "overhead_perforation_cheap": ("perforation of a loop with a cheap body",
                                       cheap_rows(2000, runs) + cheap_rows(10_000, runs)),
        "overhead_perforation_heavy": ("perforation of a 2,000-iteration loop whose body "
                                       "dominates", heavy_rows(2000, runs)),
    }
    for name, (title, rows) in tables.items():
        console.print(console_table(title, rows, {"formats": FORMATS, "units": UNITS}))
        record(name, rows, {"formats": FORMATS, "units": UNITS, "runs": runs,
                            "timer": "CPU time of this process"})


if __name__ == "__main__":
    main()

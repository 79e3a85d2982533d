"""The A* kernels of this tree against the same kernels at another commit, call for call.

Both versions of `robotics.planning.astar_kernels` are loaded into one process (the older one
from ``git show REF:...``) and run the same MovingAI queries with the same knob records, exact
and perforated; their results (path length, expansions, loop counts) are asserted equal. Each
run times every (version, case) once, interleaved with the order rotated (`results.interleaved`),
so the ratio after / before of one run saw the same machine load on both sides; the time is
this process's CPU time (the machine may be shared).

Run: ``.venv/bin/python benchmarks/astar_kernels.py --base REF [--queries 100] [--runs 15]``;
writes ``benchmarks/results/astar_kernels.json``.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
from results import interleaved, ratio, record, spread

import approxkit as ak
from robotics import GridMap, load_scen
from robotics.planning import astar_kernels
from robotics.planning.astar import encode_knob, workspace

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared/data/movingai"
MODULE = "robotics/planning/astar_kernels.py"
SCENES = (("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-random-1"),
          ("random-32-32-20", "random-32-32-20-random-1"))
# (planner, neighbour knob, open-scan knob): exact, and the perforations the study explores
CASES = (
    ("tuned", "exact", "exact"),
    ("tuned", "modulo:0.75", "exact"),
    ("tuned", "modulo:0.33:global", "exact"),
    ("textbook", "exact", "exact"),
    ("textbook", "exact", "modulo:0.75"),
    ("textbook", "exact", "modulo:0.88:global"),
    ("textbook", "truncate:0.5", "random:0.2"),
)
Kernel = Callable[..., tuple[int, ...]]


def load_at(ref: str) -> ModuleType:
    """`astar_kernels` as it was at commit ``ref``, imported from a temporary file."""
    source = subprocess.run(["git", "show", f"{ref}:{MODULE}"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp(prefix="astar_kernels_")) / "astar_kernels_base.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("astar_kernels_base", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def caller(module: ModuleType, tuned: bool) -> Kernel:
    """The module's planner as ``f(free, ints, floats, cap, w, s, t, nb, sc, seed, gen)``,
    whatever that version's signature was (its result as that version returns it)."""
    kernel = module.astar_heap if tuned else module.astar_scan
    params = inspect.signature(kernel.py_func).parameters
    if "sc" in params and "cap" in params:  # one signature for both planners
        return lambda free, ints, floats, cap, w, s, t, nb, sc, seed, gen: kernel(
            free, ints, floats, cap, w, s, t, False, 1.0, nb, sc, seed, gen)
    if tuned:  # before: the heap kernel took no scan knob (and returned four counts)
        return lambda free, ints, floats, cap, w, s, t, nb, sc, seed, gen: kernel(
            free, ints, floats, cap, w, s, t, False, 1.0, nb, seed, gen)
    return lambda free, ints, floats, cap, w, s, t, nb, sc, seed, gen: kernel(
        free, ints, floats, w, s, t, False, 1.0, nb, sc, seed, gen)


def queries_of(grid: GridMap, scen: str, n: int) -> list[tuple[int, int]]:
    found = load_scen(DATA / f"scen/{scen}.scen")[:n]
    return [(grid.index_of(q.start, "start"), grid.index_of(q.goal, "goal")) for q in found]


def runner(kernel: Kernel, grid: GridMap, queries: list[tuple[int, int]],
           nb: tuple[int, int, int, float, int], sc: tuple[int, int, int, float, int],
           out: list[tuple[int, ...]]) -> Callable[[], None]:
    """All queries through one kernel; the last pass's results are left in ``out``."""
    ws = workspace(grid)
    free, w = grid.padded_free, grid.padded_width

    def run() -> None:
        out.clear()
        for seed, (s, t) in enumerate(queries):
            while True:
                res = kernel(free, ws.ints, ws.floats, ws.heap_capacity, w, s, t, nb, sc, seed,
                             ws.next_gen())
                if res[0] >= 0:
                    break
                ws.grow(2 * ws.heap_capacity)
            out.append(res)
    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", required=True, help="the commit to compare against")
    parser.add_argument("--queries", type=int, default=100)
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args(argv)
    if not DATA.is_dir():
        print(f"MovingAI data not found at {DATA}", file=sys.stderr)
        return 2
    versions = {"before": load_at(args.base), "after": astar_kernels}
    rows = []
    for map_name, scen in SCENES:
        grid = GridMap.load_movingai(DATA / f"maps/{map_name}.map")
        queries = queries_of(grid, scen, args.queries)
        fns: dict[str, Callable[[], None]] = {}
        outputs: dict[str, list[tuple[int, ...]]] = {}
        for case in CASES:
            planner, nb_text, sc_text = case
            nb = encode_knob(ak.Knob.parse(nb_text), "neighbours")
            sc = encode_knob(ak.Knob.parse(sc_text), "open_scan")
            for version, module in versions.items():
                key = f"{version} {case}"
                outputs[key] = []
                fns[key] = runner(caller(module, planner == "tuned"), grid, queries, nb, sc,
                                  outputs[key])
                fns[key]()  # compile / load from cache, outside the timing
        times = interleaved(fns, runs=args.runs, timer=time.process_time)
        for case in CASES:
            planner, nb_text, sc_text = case
            before, after = times[f"before {case}"], times[f"after {case}"]
            counts = 4 if planner == "tuned" else 7  # the heap kernel's scan counts are zeros
            if [r[:counts] for r in outputs[f"before {case}"]] != [
                    r[:counts] for r in outputs[f"after {case}"]]:
                raise AssertionError(f"results differ on {map_name} for {case}")
            rows.append({
                "map": map_name, "planner": planner, "neighbours": nb_text, "open_scan": sc_text,
                "before µs/query": spread(list(np.array(before) * 1e6 / len(queries))),
                "after µs/query": spread(list(np.array(after) * 1e6 / len(queries))),
                "after / before": ratio(after, before),
            })
            print(f"{map_name:24} {planner:8} nb={nb_text:18} sc={sc_text:18} "
                  f"after/before {rows[-1]['after / before']['median']:.3f} "
                  f"({rows[-1]['after / before']['min']:.3f}-{rows[-1]['after / before']['max']:.3f})")
    record("astar_kernels", rows, {
        "base": args.base, "queries": args.queries,
        "formats": {"before µs/query": ".1f", "after µs/query": ".1f", "after / before": ".3f"},
        "units": {"after / before": "×"},
    })
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

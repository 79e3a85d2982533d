"""Fleet verification throughput: scenarios per minute, serial against 1 and 2 workers.

Exact-vs-approximate verification (`robotics.verify`: every scenario planned exactly and under
the config, planning included, every conflict of both found and compared) of a seeded family
of two-to-six-robot warehouse scenarios (`robotics.fleets.scenarios.family("warehouse", N,
robots=(2, 3, 4, 5, 6))`), run side by side on the same scenarios: in this process (serial),
in a `ProcessPoolExecutor` and on a Dask `LocalCluster` (worker processes, one thread each)
with 1 and 2 workers, in shards of ``--shard-size`` scenarios.

Every executor is started and warmed up (one shard per worker: imports, numba's cached
kernels) first; start-up and warm-up are reported but not timed. Then ``--rounds`` rounds each
time every executor once, in turn, the order rotated by one each round, and the table shows
each executor's median round and the range. Two rates per core: wall-clock scenarios per minute divided by the worker count (each worker has a core when
the machine is otherwise idle), and scenarios per CPU-minute the workers actually used (read
from the worker processes with psutil: robust to other load on a shared machine, and it
includes the workers' own task overhead). "cores used" is the workers' CPU time over the wall
time: below the worker count, other load on the machine took the rest. The client's CPU time
(shipping shards, gathering verdicts) is shown apart. Every run must return the same report,
whatever the executor: the script fails otherwise. Scenario generation (with the exact-safety
filter) happens once, before, in this process, and is timed separately.

Run: ``.venv/bin/python benchmarks/verify_scale.py [--n 20000] [--variant textbook] [--level
modulo:0.5] [--shard-size 256]`` (needs ``pip install 'approxkit[distributed]'``); writes
``benchmarks/results/verify_scale.json`` and ``verify_scale_verdict.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import Executor
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any

import psutil
from results import MIN_RUNS, console_table, ratio, record, spread
from rich.console import Console

import approxkit as ak
from approxkit.explore import describe_executor, open_executor
from robotics.fleets.safety import DEFAULT_SHARD, SafetyReport, verify
from robotics.fleets.scenarios import family
from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN

ROBOTS = (2, 3, 4, 5, 6)
SITE = {"tuned": NEIGHBOURS, "textbook": OPEN_SCAN}
EXECUTORS = (("serial", "serial", 1), ("ProcessPool", "processes:1", 1),
             ("Dask LocalCluster", "local:1", 1), ("ProcessPool", "processes:2", 2),
             ("Dask LocalCluster", "local:2", 2))
TARGET_PER_CORE = 10_000


@dataclass(frozen=True)
class Run:
    """One executor's timed verification of the whole family."""

    executor: str
    spec: str
    workers: int
    where: str
    startup_s: float
    seconds: float
    worker_cpu_s: float
    client_cpu_s: float
    report: SafetyReport

    @property
    def per_minute(self) -> float:
        return self.report.n_scenarios / self.seconds * 60

    @property
    def per_worker(self) -> float:
        return self.per_minute / self.workers

    @property
    def per_cpu_minute(self) -> float:
        return self.report.n_scenarios / self.worker_cpu_s * 60


def worker_pids(executor: Executor | None) -> list[int]:
    """The processes that run ``executor``'s tasks (this one when serial)."""
    if executor is None:
        return [os.getpid()]
    client = getattr(executor, "_client", None)
    if client is not None:
        return sorted(client.run(os.getpid).values())
    return sorted(executor._processes)  # type: ignore[attr-defined]  # ProcessPoolExecutor


def cpu_seconds(pids: list[int]) -> float:
    total = 0.0
    for pid in pids:
        t = psutil.Process(pid).cpu_times()
        total += t.user + t.system
    return total


@dataclass
class Contender:
    """One open, warmed-up executor and its timed runs."""

    name: str
    spec: str
    workers: int
    executor: Executor | None
    pids: list[int]
    startup_s: float
    runs: list[Run]


def start(stack: ExitStack, name: str, spec: str, workers: int, config: ak.Config,
          scenarios: tuple, variant: str, shard_size: int) -> Contender:
    """Open ``spec`` (closed with ``stack``) and warm it up: one shard per worker."""
    started = time.perf_counter()
    executor = stack.enter_context(open_executor(spec))
    verify(config, scenarios[:shard_size * workers], variant=variant, executor=executor,
           shard_size=shard_size)
    pids = worker_pids(executor)
    assert len(pids) == workers, f"{spec}: {len(pids)} worker processes"
    return Contender(name, spec, workers, executor, pids, time.perf_counter() - started, [])


def timed_run(c: Contender, config: ak.Config, scenarios: tuple, variant: str,
              shard_size: int) -> Run:
    cpu0, client0 = cpu_seconds(c.pids), time.process_time()
    ready = time.perf_counter()
    report = verify(config, scenarios, variant=variant, executor=c.executor, shard_size=shard_size)
    seconds = time.perf_counter() - ready
    client_cpu = time.process_time() - client0
    worker_cpu = cpu_seconds(c.pids) - cpu0
    if c.executor is None:  # the client is the worker
        worker_cpu, client_cpu = client_cpu, 0.0
    return Run(c.name, c.spec, c.workers, describe_executor(c.executor), c.startup_s, seconds, worker_cpu,
               client_cpu, report)


def rows_of(contenders: list[Contender]) -> list[dict[str, Any]]:
    """One row per executor: every timed round kept, ratios to serial paired by round."""
    serial = [r.seconds for r in contenders[0].runs]
    rows = []
    for c in contenders:
        per_worker = [r.per_worker for r in c.runs]
        per_cpu = [r.per_cpu_minute for r in c.runs]
        rows.append({
            "executor": c.name, "workers": c.workers, "start-up s": c.startup_s,
            "verify s": spread([r.seconds for r in c.runs]),
            "scenarios / min": spread([r.per_minute for r in c.runs]),
            "per worker / min": spread(per_worker),
            "per worker CPU-minute": spread(per_cpu),
            "cores used": spread([r.worker_cpu_s / r.seconds for r in c.runs]),
            "client CPU s": None if c.executor is None else spread([r.client_cpu_s for r in c.runs]),
            "vs serial": ratio(serial, [r.seconds for r in c.runs]),
            f"≥ {TARGET_PER_CORE:,} / core": "yes" if min(statistics.median(per_worker),
                                                       statistics.median(per_cpu))
                                               >= TARGET_PER_CORE else "NO",
        })
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20_000, help="scenarios (default 20000)")
    parser.add_argument("--variant", default="textbook", choices=sorted(SITE),
                        help="planner (default: textbook, the paper's A*, its open-list scan perforated)")
    parser.add_argument("--level", default="modulo:0.5", help="knob of the planner's loop site")
    parser.add_argument("--shard-size", type=int, default=DEFAULT_SHARD,
                        help=f"scenarios per task (default {DEFAULT_SHARD}, the verifier's)")
    parser.add_argument("--rounds", type=int, default=3,
                        help="timed runs per executor, interleaved, at least 3 (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.rounds < MIN_RUNS:
        parser.error(f"--rounds must be at least {MIN_RUNS}, got {args.rounds}")
    console = Console(width=200)
    load = os.getloadavg()[0]
    config = ak.Config({SITE[args.variant]: args.level})
    t0 = time.perf_counter()
    fam = family("warehouse", args.n, robots=ROBOTS, seed=args.seed)
    gen_s = time.perf_counter() - t0
    with ExitStack() as stack:
        contenders = [start(stack, name, spec, workers, config, fam.scenarios, args.variant,
                            args.shard_size) for name, spec, workers in EXECUTORS]
        for i in range(args.rounds):  # interleaved, so that changing load hits every executor
            for c in contenders[i % len(contenders):] + contenders[:i % len(contenders)]:
                c.runs.append(timed_run(c, config, fam.scenarios, args.variant, args.shard_size))
    rows = rows_of(contenders)
    all_runs = [r for c in contenders for r in c.runs]
    report = all_runs[0].report
    same = all(r.report.to_dict(None) == report.to_dict(None) for r in all_runs)
    meta = {"n": report.n_scenarios, "variant": args.variant, "config": config.to_dict(),
            "shard_size": args.shard_size, "rounds": args.rounds,
            "load_average_1min_before": load,
            "formats": {"start-up s": ".2f", "verify s": ".2f", "scenarios / min": ",.0f",
                        "per worker / min": ",.0f", "per worker CPU-minute": ",.0f",
                        "cores used": ".2f", "client CPU s": ".2f", "vs serial": ".2f"},
            "units": {"vs serial": "×"}}
    console.print(console_table(
        f"fleet verification of {report.n_scenarios:,} warehouse scenarios ({ROBOTS[0]}-"
        f"{ROBOTS[-1]} robots), {args.variant} A*, {config}", rows, meta))
    verdict = [{"scenarios run": report.n_scenarios, "drawn": fam.drawn,
                "drawing s (client, serial)": gen_s, "colliding": report.n_colliding,
                "collision rate, 95 % upper bound": f"{100 * report.collision_rate_upper95:.2f} %",
                "verdict": "accepted" if report.accepted else "rejected",
                "same report from every executor and round": "yes" if same else "NO"}]
    console.print(console_table("verdict", verdict, {}))
    console.print(f"machine: {os.cpu_count()} cores; shards of {args.shard_size} scenarios; "
                  f"family seed {args.seed}; load average before: {load:.2f}")
    console.print(f"wrote {record('verify_scale', rows, meta)}")
    console.print(f"wrote {record('verify_scale_verdict', verdict, {'formats': {'drawing s (client, serial)': '.1f'}})}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

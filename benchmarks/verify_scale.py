"""Fleet verification throughput: scenarios per minute, serial against 1 and 2 workers.

Exact-vs-approximate verification (`robotics.verify`: every scenario planned exactly and under
the config, planning included, every conflict of both found and compared) of a seeded family
of two-to-six-robot warehouse scenarios (`robotics.fleets.scenarios.family("warehouse", N,
robots=(2, 3, 4, 5, 6))`), run side by side on the same scenarios: in this process (serial),
in a `ProcessPoolExecutor` and on a Dask `LocalCluster` (worker processes, one thread each)
with 1 and 2 workers, in shards of ``--shard-size`` scenarios.

Every executor is started and warmed up (one shard per worker: imports, numba's cached
kernels) first; start-up and warm-up are reported but not timed. Then ``--rounds`` rounds each
time every executor once, in turn, and the table shows each executor's fastest round (other
work on a shared machine only ever slows a round down). Two rates per
core: wall-clock scenarios per minute divided by the worker count (each worker has a core when
the machine is otherwise idle), and scenarios per CPU-minute the workers actually used (read
from the worker processes with psutil: robust to other load on a shared machine, and it
includes the workers' own task overhead). "cores used" is the workers' CPU time over the wall
time: below the worker count, other load on the machine took the rest. The client's CPU time
(shipping shards, gathering verdicts) is shown apart. Every run must return the same report,
whatever the executor: the script fails otherwise. Scenario generation (with the exact-safety
filter) happens once, before, in this process, and is timed separately.

Run: ``.venv/bin/python benchmarks/verify_scale.py [--n 20000] [--variant textbook] [--level
modulo:0.5] [--shard-size 256] [--json PATH]`` (needs ``pip install 'approxkit[distributed]'``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import Executor
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import psutil
from rich.console import Console
from rich.table import Table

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


def table(runs: list[Run], n: int, variant: str, config: ak.Config, gen_s: float,
          load: float, rounds: int) -> Table:
    base = runs[0]
    t = Table(title=f"fleet verification of {n:,} warehouse scenarios ({ROBOTS[0]}-{ROBOTS[-1]} "
                    f"robots), {variant} A*, {config}")
    for col in ("executor", "workers", "start-up s", "verify s", "scenarios / min",
                "/ min / worker", "/ worker CPU-min", "cores used", "client CPU s", "vs serial",
                f">= {TARGET_PER_CORE:,} / core"):
        t.add_column(col, justify="left" if col == "executor" else "right")
    for r in runs:
        t.add_row(r.executor, str(r.workers), f"{r.startup_s:.2f}", f"{r.seconds:.2f}",
                  f"{r.per_minute:,.0f}", f"{r.per_worker:,.0f}", f"{r.per_cpu_minute:,.0f}",
                  f"{r.worker_cpu_s / r.seconds:.2f}", f"{r.client_cpu_s:.2f}", f"{base.seconds / r.seconds:.2f}×",
                  "yes" if min(r.per_worker, r.per_cpu_minute) >= TARGET_PER_CORE else "NO")
    t.caption = (f"scenario generation (exact-safety filter, this process): {gen_s:.1f} s; "
                 f"start-up (with warm-up) is not in 'verify s', the fastest of {rounds} interleaved "
                 f"rounds is; load average before: {load:.2f}")
    return t


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20_000, help="scenarios (default 20000)")
    parser.add_argument("--variant", default="textbook", choices=sorted(SITE),
                        help="planner (default: textbook, the paper's A*, its open-list scan perforated)")
    parser.add_argument("--level", default="modulo:0.5", help="knob of the planner's loop site")
    parser.add_argument("--shard-size", type=int, default=DEFAULT_SHARD,
                        help=f"scenarios per task (default {DEFAULT_SHARD}, the verifier's)")
    parser.add_argument("--rounds", type=int, default=3,
                        help="timed runs per executor, interleaved; the fastest is shown (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    args = parser.parse_args(argv)
    console = Console()
    load = os.getloadavg()[0]
    config = ak.Config({SITE[args.variant]: args.level})
    t0 = time.perf_counter()
    fam = family("warehouse", args.n, robots=ROBOTS, seed=args.seed)
    gen_s = time.perf_counter() - t0
    with ExitStack() as stack:
        contenders = [start(stack, name, spec, workers, config, fam.scenarios, args.variant,
                            args.shard_size) for name, spec, workers in EXECUTORS]
        for _ in range(args.rounds):  # interleaved, so that changing load hits every executor
            for c in contenders:
                c.runs.append(timed_run(c, config, fam.scenarios, args.variant, args.shard_size))
    runs = [min(c.runs, key=lambda r: r.seconds) for c in contenders]
    all_runs = [r for c in contenders for r in c.runs]
    reference = runs[0].report.to_dict(None)
    same = all(r.report.to_dict(None) == reference for r in all_runs)
    console.print(table(runs, len(fam.scenarios), args.variant, config, gen_s, load, args.rounds))
    report = runs[0].report
    console.print(f"verdict: {report.summary()}")
    console.print(f"collision bound: <= {report.collision_rate_upper95:.4%} per scenario at 95 % "
                  f"confidence over N = {report.n_scenarios:,} scenarios actually run "
                  f"({report.n_colliding} colliding; family seed {args.seed}, {fam.drawn:,} drawn)")
    console.print(f"same report from every executor: {'yes' if same else 'NO'}; machine: "
                  f"{os.cpu_count()} cores; shards of {args.shard_size} scenarios")
    if args.json:
        args.json.write_text(json.dumps({
            "n": report.n_scenarios, "variant": args.variant, "config": config.to_dict(),
            "shard_size": args.shard_size, "rounds": args.rounds, "generation_s": gen_s,
            "same_report": same,
            "collision_rate_upper95": report.collision_rate_upper95,
            "n_colliding": report.n_colliding, "accepted": report.accepted,
            "load_average_1min_before": load,
            "runs": [{"executor": r.executor, "spec": r.spec, "workers": r.workers, "where": r.where,
                      "startup_s": r.startup_s, "seconds": r.seconds, "per_minute": r.per_minute,
                      "per_worker_per_minute": r.per_worker, "worker_cpu_s": r.worker_cpu_s,
                      "per_worker_cpu_minute": r.per_cpu_minute, "client_cpu_s": r.client_cpu_s,
                      "all_seconds": [x.seconds for x in c.runs]}
                     for r, c in zip(runs, contenders, strict=True)],
        }, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

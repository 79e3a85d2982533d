"""Overhead of one ``with meter.measure():`` begin/end pair, per backend, side by side.

Targets (issue 3): <= 50 µs with powercap (on a sysfs-shaped tree in a temporary directory,
as this machine has no RAPL) and <= 20 µs with the model. Peers for scale: the same pair of
CPU-time reads done with psutil (what the model would cost on psutil) and an empty block.
Every backend and peer runs ``--pairs`` pairs in each of ``--rounds`` interleaved rounds
(after one warm-up round), timed in CPU time of this process (user + system: the sysfs reads
are system time; a busy machine then slows the rows much less than in wall time), and the result goes to ``benchmarks/results/meters.json``.

    .venv/bin/python benchmarks/meters.py [--pairs N] [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable

import psutil
from results import console_table, interleaved, record, spread
from rich.console import Console

import energy
from energy.testing import build_powercap, laptop, server

TARGET_US = {"powercap": 50.0, "model": 20.0}


def meter_pair(meter: energy.Meter) -> Callable[[], None]:
    def pair() -> None:
        with meter.measure():
            pass
    return pair


def psutil_pair() -> Callable[[], None]:
    process = psutil.Process()

    def pair() -> None:
        process.cpu_times()
        process.cpu_times()
    return pair


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20_000, help="pairs per round (default 20000)")
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds, at least 3")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        lap = build_powercap(f"{tmp}/laptop", laptop())
        two = build_powercap(f"{tmp}/server", server(2, core=True))
        peers: dict[tuple[str, str], Callable[[], None]] = {
            ("powercap", "laptop tree: 4 zones + mmio duplicate"): meter_pair(energy.PowercapMeter(lap)),
            ("powercap", "2-socket tree: 6 zones"): meter_pair(energy.PowercapMeter(two)),
            ("model", "`time.process_time` × W"): meter_pair(energy.ModelMeter()),
            ("none", "time only"): meter_pair(energy.NullMeter()),
            ("peer", "2 × `psutil.Process().cpu_times()`"): psutil_pair(),
            ("peer", "empty call"): lambda: None,
        }
        names = {f"{kind}: {setup}": fn for (kind, setup), fn in peers.items()}
        interleaved(names, runs=3, number=dict.fromkeys(names, args.pairs // 10),
                    timer=time.process_time)  # warm-up
        seconds = interleaved(names, runs=args.rounds, number=dict.fromkeys(names, args.pairs),
                              timer=time.process_time)
    rows = []
    for (kind, setup), name in zip(peers, names, strict=True):
        us = [s * 1e6 for s in seconds[name]]
        target = TARGET_US.get(kind)
        rows.append({"meter": kind, "setup": setup, "µs per pair": spread(us),
                     "target µs": target,
                     "median / target": None if target is None else statistics.median(us) / target})
    meta = {"pairs": args.pairs, "rounds": args.rounds,
            "formats": {"µs per pair": ".2f", "target µs": "g", "median / target": ".2f"}}
    Console(width=120).print(console_table(
        f"measure() begin/end pair overhead, {args.pairs:,} pairs per round, CPU time", rows, meta))
    print(record("meters", rows, meta))


if __name__ == "__main__":
    main()

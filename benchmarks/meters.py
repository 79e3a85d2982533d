"""Overhead of one ``with meter.measure():`` begin/end pair, per backend, side by side.

Targets (issue 3): <= 50 µs with powercap (on a sysfs-shaped tree in a temporary directory,
as this machine has no RAPL) and <= 20 µs with the model. Peers for scale: the same pair of
CPU-time reads done with psutil (what the model would cost on psutil) and an empty block.

    .venv/bin/python benchmarks/meters.py [--pairs N] [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable

import psutil
from rich.console import Console
from rich.table import Table

import energy
from energy.testing import build_powercap, laptop, server

TARGET_US = {"powercap": 50.0, "model": 20.0}


def per_pair_us(pair: Callable[[], None], pairs: int, rounds: int) -> tuple[float, float]:
    """(median, min) over `rounds` of the mean µs per call of `pair`, after one warm-up round."""
    results = []
    for r in range(rounds + 1):
        t0 = time.perf_counter()
        for _ in range(pairs):
            pair()
        if r:
            results.append((time.perf_counter() - t0) / pairs * 1e6)
    return statistics.median(results), min(results)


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
    parser.add_argument("--pairs", type=int, default=20_000)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    rows: list[tuple[str, str, Callable[[], None]]] = []
    with tempfile.TemporaryDirectory() as tmp:
        lap = build_powercap(f"{tmp}/laptop", laptop())
        two = build_powercap(f"{tmp}/server", server(2, core=True))
        for label, root in (("laptop tree: 4 zones + mmio dup", lap),
                            ("2-socket tree: 6 zones", two)):
            rows.append(("powercap", label, meter_pair(energy.PowercapMeter(root))))
        rows.append(("model", "time.process_time x W", meter_pair(energy.ModelMeter())))
        rows.append(("none", "time only", meter_pair(energy.NullMeter())))
        rows.append(("peer", "2 x psutil.Process().cpu_times()", psutil_pair()))
        rows.append(("peer", "empty call", lambda: None))
        table = Table(title=f"measure() begin/end pair overhead ({args.pairs} pairs x "
                            f"{args.rounds} rounds, median of round means)")
        for column in ("meter", "setup", "median µs", "min µs", "target µs", "median / target"):
            table.add_column(column, justify="right" if "µs" in column or "/" in column else "left")
        for name, label, pair in rows:
            median, fastest = per_pair_us(pair, args.pairs, args.rounds)
            target = TARGET_US.get(name)
            ratio = "-" if target is None else (
                f"[{'green' if median <= target else 'red'}]{median / target:.2f}[/]")
            table.add_row(name, label, f"{median:.2f}", f"{fastest:.2f}",
                          "-" if target is None else f"{target:g}", ratio)
    Console(width=110).print(table)


if __name__ == "__main__":
    main()

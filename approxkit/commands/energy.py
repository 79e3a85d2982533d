"""``approxkit energy [--json] [--probe] [--csv PATH] [--cpu-watts W]``: which meters work here.

A table (or JSON) of every energy backend in preference order, available or not and why, and
the one ``energy.auto()`` picks; ``--probe`` measures a short busy loop with that meter and
shows joules, watts and the provenance label (``measured: ...`` or ``estimated: ...``);
``--csv PATH`` (implies ``--probe``) appends the probe's windows to a CSV log, one row each,
with the columns of `energy.write_csv` (``-``: the CSV alone on standard output).
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from approxkit.cli import EXIT_OK, Command, output_path

if TYPE_CHECKING:
    import energy

PROBE_LOOP = 20_000  # iterations of the probe's busy loop per call (about a millisecond)


def _csv_target(text: str) -> str:
    """``-`` (standard output) or a path `output_path` accepts, checked before the probe runs."""
    return text if text == "-" else str(output_path(text))


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--probe", action="store_true",
        help="measure a short busy loop with the chosen meter (about a second)",
    )
    parser.add_argument(
        "--csv", metavar="PATH", default=None, type=_csv_target,
        help="append the probe's windows to this CSV energy log, one row each (implies --probe; "
             "'-' prints the CSV instead of the table)",
    )
    parser.add_argument(
        "--cpu-watts", type=float, default=None, metavar="W",
        help="the model meter's power of one busy hardware thread, in watts "
             "(default: the CPU's TDP per thread where known, else 4 W)",
    )


def _busy() -> int:
    total = 0
    for i in range(PROBE_LOOP):
        total += i * i
    return total


def _run(args: argparse.Namespace) -> int:
    import energy
    from energy.status import report, table

    statuses = energy.meters(watts_per_thread=args.cpu_watts)
    meter = energy.auto(watts_per_thread=args.cpu_watts)
    probe = energy.measure(_busy, meter=meter, repeats=3) if args.probe or args.csv else None
    if args.csv is not None and probe is not None:
        _log_windows(meter, probe.calls_per_window, probe.repeats, args.csv)
        if args.csv == "-":
            return EXIT_OK
    if args.json:
        out = report(statuses, meter.name)
        if probe is not None:
            out["probe"] = {**probe.to_dict(), "watts": probe.watts}
        print(json.dumps(out, indent=2))
        return EXIT_OK

    from rich.console import Console
    from rich.markup import escape

    console = Console()
    console.print(table(statuses, meter.name))
    console.print(f"auto() picks [bold]{meter.name}[/]")
    if probe is not None:
        kind = "time only" if probe.joules is None else (
            "estimated" if probe.estimated else "measured")
        joules = "-" if probe.joules is None else f"{probe.joules * 1e3:.4g} mJ"
        spread = "" if probe.joules_spread is None else (
            f" (min {probe.joules_spread[0] * 1e3:.4g}, max {probe.joules_spread[1] * 1e3:.4g})")
        watts = "-" if probe.watts is None else f"{probe.watts:.2f} W"
        console.print(
            f"probe ({kind}): busy loop of {PROBE_LOOP} iterations, {probe.calls_per_window} "
            f"calls per window x {probe.repeats} windows: {joules} per call{spread}, {watts}, "
            f"{probe.seconds * 1e3:.3g} ms per call"
        )
        console.print(f"source: {escape(probe.source)}")
    return EXIT_OK


def _log_windows(meter: energy.Meter, calls: int, windows: int, path: str) -> None:
    """Measure `windows` windows of `calls` busy loops each and append them to the CSV log."""
    import energy

    @energy.measured(meter=meter)
    def busy_window() -> None:
        for _ in range(calls):
            _busy()

    for _ in range(windows):
        busy_window()
    busy_window.samples.name = f"busy loop of {PROBE_LOOP} iterations x {calls}"
    busy_window.samples.to_csv(path)


command = Command("energy", _configure, _run)

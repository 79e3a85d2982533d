"""A CSV log of measured windows, one row per `Sample`, in the style of CodeCarbon's emissions.csv.

Rows are appended, so a log grows across runs; a new file gets the header first. The columns
are fixed (the per-domain joules go in one ``domains`` column, ``package-0=1.2;dram=0.3``), so
samples from any meter append to the same file.
"""

from __future__ import annotations

import csv
import os
import sys
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import TextIO

from energy.errors import EnergyError
from energy.meter import Sample

COLUMNS = ("timestamp", "name", "seconds", "cpu_seconds", "joules", "watts", "meter", "source",
           "estimated", "domains")


def row(sample: Sample, name: str = "") -> dict[str, str]:
    """One sample as a CSV row: ISO-8601 UTC start time, what was measured, the numbers and
    where they came from (joules and watts are empty for the time-only meter)."""
    watts = (None if sample.joules is None or sample.seconds <= 0
             else sample.joules / sample.seconds)
    started = datetime.fromtimestamp(sample.started_at, UTC).isoformat(timespec="microseconds")
    return {
        "timestamp": started,
        "name": name,
        "seconds": repr(sample.seconds),
        "cpu_seconds": repr(sample.cpu_seconds),
        "joules": "" if sample.joules is None else repr(sample.joules),
        "watts": "" if watts is None else repr(watts),
        "meter": sample.meter,
        "source": sample.source,
        "estimated": str(sample.estimated).lower(),
        "domains": ";".join(f"{k}={v!r}" for k, v in sample.domains.items()),
    }


def write_csv(samples: Iterable[Sample], path: str | os.PathLike[str], name: str = "") -> int:
    """Append one row per sample to the CSV file ``path`` (``-``: standard output), writing
    the header first when the file is new or empty. Returns the number of rows written.

    An existing file whose header is not this log's raises `EnergyError` (nothing is written).
    """
    rows = [row(s, name) for s in samples]
    if os.fspath(path) == "-":
        _write(sys.stdout, rows, header=True)
        return len(rows)
    target = Path(path)
    header = not target.exists() or target.stat().st_size == 0
    if not header:
        with target.open(newline="") as existing:
            found = next(csv.reader(existing), [])
        if tuple(found) != COLUMNS:
            raise EnergyError(f"{target} is not an energy log: its header is {','.join(found)!r}, "
                              f"expected {','.join(COLUMNS)!r}; choose another file")
    target.parent.mkdir(parents=True, exist_ok=True)
    with target.open("a", newline="") as out:
        _write(out, rows, header=header)
    return len(rows)


def _write(out: TextIO, rows: list[dict[str, str]], *, header: bool) -> None:
    writer = csv.DictWriter(out, fieldnames=COLUMNS)
    if header:
        writer.writeheader()
    writer.writerows(rows)

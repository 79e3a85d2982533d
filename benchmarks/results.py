"""One shape for benchmark results, so docs/benchmarks.md is generated, never typed.

A benchmark times its peers *interleaved* (every peer once per run, the order rotated from run
to run, so load from other work on a shared machine hits all of them alike), keeps every run,
and calls ``record(name, rows, meta)``. That writes ``benchmarks/results/<name>.json``; then
``benchmarks/render_docs.py`` rewrites each table of docs/benchmarks.md between
``<!-- results: <name> -->`` and ``<!-- /results -->`` from it.

A row is a dict, column title -> value, in column order. A value is a label (str, int,
float, bool, None) or a ``spread(...)`` of at least ``MIN_RUNS`` runs: median, min, max. Ratios
between peers are computed per run (``ratio(a, b)``), so both sides of each ratio saw the same
load. ``meta["formats"]`` may map a column title to a format spec (``".3f"``, ``".2f"`` for a
ratio); ``meta["units"]`` maps titles to a suffix such as ``"×"``.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rich.table import Table

RESULTS = Path(__file__).resolve().parent / "results"
MIN_RUNS = 3


def spread(values: Sequence[float]) -> dict[str, float | int]:
    """Median, min and max of at least ``MIN_RUNS`` runs of one measurement."""
    if len(values) < MIN_RUNS:
        raise ValueError(f"a spread needs at least {MIN_RUNS} runs, got {len(values)}")
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "runs": len(values)}


def ratio(numerator: Sequence[float], denominator: Sequence[float]) -> dict[str, float | int]:
    """The spread of per-run ratios ``numerator[i] / denominator[i]`` (runs paired in time)."""
    if len(numerator) != len(denominator):
        raise ValueError(f"runs differ in number: {len(numerator)} and {len(denominator)}")
    return spread([a / b for a, b in zip(numerator, denominator, strict=True)])


def interleaved(fns: Mapping[str, Callable[[], object]], runs: int = 5,
                timer: Callable[[], float] = time.perf_counter,
                number: Mapping[str, int] | None = None) -> dict[str, list[float]]:
    """Seconds per call of every function in every run, the functions taking turns within a
    run and the order rotated by one each run. ``number[name]`` calls make one sample."""
    if runs < MIN_RUNS:
        raise ValueError(f"runs must be at least {MIN_RUNS}, got {runs}")
    names = list(fns)
    samples: dict[str, list[float]] = {name: [] for name in names}
    for run in range(runs):
        for name in names[run % len(names):] + names[:run % len(names)]:
            calls = (number or {}).get(name, 1)
            t0 = timer()
            for _ in range(calls):
                fns[name]()
            samples[name].append((timer() - t0) / calls)
    return samples


def machine() -> dict[str, Any]:
    """What the numbers were measured on, and how busy it was when they were."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"cpus": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(), "load_average": load}


def _commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).parent, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def command_line() -> str:
    """The command that ran this benchmark, as one would type it in the repository root."""
    script = Path(sys.argv[0])
    with contextlib.suppress(ValueError):
        script = script.resolve().relative_to(Path(__file__).resolve().parents[1])
    return shlex.join([".venv/bin/python", str(script), *sys.argv[1:]])


def record(name: str, rows: list[dict[str, Any]], meta: dict[str, Any]) -> Path:
    """Write ``benchmarks/results/<name>.json``: the rows, the meta given, and where, when and
    by which command they were measured. Returns the file written."""
    if not name.replace("_", "").replace("-", "").isalnum():
        raise ValueError(f"result name must be letters, digits, '_' or '-', got {name!r}")
    if not rows:
        raise ValueError(f"result {name!r} has no rows")
    meta = dict(meta)
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    doc = {
        "name": name,
        "command": meta.pop("command", None) or command_line(),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": _commit(),
        "machine": machine(),
        "meta": meta,
        "rows": rows,
    }
    path.write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    return path


def is_spread(value: Any) -> bool:
    return isinstance(value, dict) and {"median", "min", "max", "runs"} <= value.keys()


def number(x: float, spec: str | None) -> str:
    """``spec`` when given, else three significant digits with thousands separators."""
    if spec:
        return format(x, spec)
    if isinstance(x, int):
        return f"{x:,}"
    if x == 0 or abs(x) >= 100:
        return f"{x:,.0f}"
    digits = max(0, 2 - int(f"{abs(x):e}".split("e")[1]))
    return f"{x:,.{digits}f}"


def cell(value: Any, spec: str | None, unit: str) -> str:
    if is_spread(value):
        lo, hi = number(value["min"], spec), number(value["max"], spec)
        mid = number(value["median"], spec)
        return f"{mid}{unit} ({lo}–{hi})" if lo != hi else f"{mid}{unit}"
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return "–" if value is None else str(value)
    return number(value, spec) + unit


def console_table(title: str, rows: list[dict[str, Any]], meta: Mapping[str, Any]) -> Table:
    """The rows as a rich table for the terminal, every cell as docs/benchmarks.md shows it."""
    formats, units = meta.get("formats", {}), meta.get("units", {})
    table = Table(title=f"{title} (median (min–max) over interleaved runs)")
    for col in rows[0]:
        table.add_column(col, justify="left" if isinstance(rows[0][col], str) else "right")
    for row in rows:
        table.add_row(*(cell(v, formats.get(c), units.get(c, "")) for c, v in row.items()))
    return table

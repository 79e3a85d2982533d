"""Regenerate the tables of docs/benchmarks.md from benchmarks/results/*.json.

Each table sits between ``<!-- results: NAME -->`` and ``<!-- /results -->``; everything
outside those markers is hand-written prose and is left alone. A measured value is shown as
``median (min–max)``, followed by a line saying which command, commit, date and how many
interleaved runs produced it.

Run: ``.venv/bin/python benchmarks/render_docs.py`` (``--check``: exit 1 if the docs are stale).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

from results import cell, is_spread

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
DOC = ROOT / "docs" / "benchmarks.md"
BLOCK = re.compile(r"(<!-- results: ([\w-]+) -->\n)(.*?)(<!-- /results -->)", re.S)


def table(result: dict[str, Any]) -> str:
    """The markdown table of one result file, and the line that says where it came from."""
    rows, meta = result["rows"], result["meta"]
    formats, units = meta.get("formats", {}), meta.get("units", {})
    columns = list(rows[0])
    for row in rows[1:]:
        columns += [c for c in row if c not in columns]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(
            cell(row.get(c), formats.get(c), units.get(c, "")) for c in columns) + " |")
    runs = sorted({v["runs"] for row in rows for v in row.values() if is_spread(v)})
    shown = "median (min–max) of " + "/".join(map(str, runs)) + " interleaved runs" if runs else ""
    load = result["machine"].get("load_average")
    source = ", ".join(filter(None, [
        f"`{result['command']}`",
        f"commit {result['commit']}" if result.get("commit") else "",
        result["date"],
        shown,
        f"{result['machine']['cpus']} cores, load average {load[0]:.1f} at the end" if load else "",
    ]))
    return "\n".join(lines) + f"\n\nFrom `benchmarks/results/{result['name']}.json`: {source}.\n"


def render(text: str, results: Path = RESULTS) -> str:
    """``text`` with every marked table regenerated; a marker naming no result file is an error."""
    def replace(m: re.Match[str]) -> str:
        path = results / f"{m.group(2)}.json"
        if not path.exists():
            raise SystemExit(f"{DOC.name}: no results file {path} for table "
                             f"{m.group(2)!r}; run its benchmark first")
        return m.group(1) + table(json.loads(path.read_text())) + m.group(4)
    return BLOCK.sub(replace, text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the docs are stale")
    args = parser.parse_args()
    old = DOC.read_text()
    new = render(old)
    if args.check:
        if new != old:
            sys.exit(f"{DOC.relative_to(ROOT)} is stale: run benchmarks/render_docs.py")
        return
    DOC.write_text(new)
    print(f"{DOC.relative_to(ROOT)}: {len(BLOCK.findall(new))} tables from {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

"""Regenerate the results tables of README.md and docs/*.md from benchmarks/results/*.json.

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
#: the files whose marked tables are generated (a file without markers is left as it is)
DOCS = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))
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
            raise SystemExit(f"no results file {path} for table "
                             f"{m.group(2)!r}; run its benchmark first")
        return m.group(1) + table(json.loads(path.read_text())) + m.group(4)
    return BLOCK.sub(replace, text)


def stale() -> list[tuple[Path, str]]:
    """Every file of ``DOCS`` whose marked tables differ from the JSON, with its new text."""
    return [(doc, new) for doc in DOCS if (new := render(old := doc.read_text())) != old]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the docs are stale")
    args = parser.parse_args()
    changed = stale()
    if args.check:
        if changed:
            names = ", ".join(str(doc.relative_to(ROOT)) for doc, _ in changed)
            sys.exit(f"stale results tables in {names}: run benchmarks/render_docs.py")
        return
    for doc, new in changed:
        doc.write_text(new)
    tables = sum(len(BLOCK.findall(doc.read_text())) for doc in DOCS)
    print(f"{len(changed)} files rewritten; {tables} tables from {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

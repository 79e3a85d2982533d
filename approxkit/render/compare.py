"""A `Comparison` of two studies as a rich table and as JSON."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rich.markup import escape
from rich.table import Table

from approxkit.config import Config
from approxkit.explore.compare import Comparison, Delta
from approxkit.render.labels import fmt_error, fmt_saving, fmt_speedup


def _signed(delta: Delta, scale: float, unit: str) -> str:
    if delta.delta is None:
        return "-"
    text = f"{scale * delta.delta:+.2f}{unit}"
    if delta.interval is None:
        return text
    low, high = delta.interval
    return f"{text}\n[{scale * low:+.2f}–{scale * high:+.2f}]"


def _two_lines(text: str) -> str:
    """A number over its ``[low–high]`` interval, so narrow columns never cut an interval."""
    return text.replace(" [", "\n[", 1)


def _short(config_key: str) -> str:
    """``label=knob`` per site (the site's label after the colon)."""
    config = Config.from_json(config_key)
    return ", ".join(f"{site.rpartition(':')[2]}={knob}" for site, knob in config.items()) or "exact"


def _versions(n: int) -> str:
    return f"{n} version{'' if n == 1 else 's'}"


def comparison_table(c: Comparison, name_a: str, name_b: str) -> Table:
    table = Table(
        title=f"A = study {c.a.id} of {escape(name_a)} ({escape(c.a.workload)}), "
              f"B = study {c.b.id} of {escape(name_b)} ({escape(c.b.workload)}): "
              f"{_versions(len({m.config for m in c.matches}))} matched",
        caption="B - A with a 95 % bootstrap interval (each study's repeat sweeps resampled on "
                "their own); an interval that excludes 0 is a real difference",
        caption_justify="left",
    )
    table.add_column("version", overflow="fold", style="bold")
    table.add_column("cases")
    for name in ("speedup\nA", "speedup\nB", "Δ speedup\n[95 %]", "energy\nsaving A",
                 "energy\nsaving B", "Δ saving\n(points)\n[95 %]", "mean\nerror A", "mean\nerror B"):
        table.add_column(name, justify="right", no_wrap=True)
    for m in c.matches:
        table.add_row(
            escape(_short(m.config)), m.split,
            _two_lines(fmt_speedup(m.a.speedup, m.a.speedup_interval)),
            _two_lines(fmt_speedup(m.b.speedup, m.b.speedup_interval)),
            _signed(m.speedup, 1.0, "×"),
            _two_lines(fmt_saving(m.a.energy_saving, m.a.energy_saving_interval)),
            _two_lines(fmt_saving(m.b.energy_saving, m.b.energy_saving_interval)),
            _signed(m.energy_saving, 100.0, ""),
            fmt_error(m.a.mean_error), fmt_error(m.b.mean_error),
        )
    return table


def comparison_to_dict(c: Comparison) -> dict[str, Any]:
    def delta(d: Delta) -> dict[str, Any]:
        return {"a": d.a, "b": d.b, "delta": d.delta,
                "interval": None if d.interval is None else list(d.interval)}

    return {
        "schema": "approxkit.comparison", "schema_version": 1,
        "a": {"study": c.a.id, "workload": c.a.workload, "key": c.a.key},
        "b": {"study": c.b.id, "workload": c.b.workload, "key": c.b.key},
        "matches": [
            {"config": json.loads(m.config), "split": m.split, "speedup": delta(m.speedup),
             "energy_saving": delta(m.energy_saving), "mean_error": delta(m.mean_error),
             "a": m.a.to_dict(), "b": m.b.to_dict()}
            for m in c.matches
        ],
        "only_a": [json.loads(k) for k in c.only_a], "only_b": [json.loads(k) for k in c.only_b],
        "warnings": list(c.warnings),
    }


def write_comparison_json(c: Comparison, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(comparison_to_dict(c), indent=2) + "\n", encoding="utf-8")
    return out




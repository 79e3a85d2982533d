"""The study as CSV: one row per version and split (train, test), for spreadsheets and pandas."""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from approxkit.explore.model import Study, VersionResult
from approxkit.explore.summary import Metrics

COLUMNS = (
    "version", "config", "split", "n_cases", "speedup", "speedup_low", "speedup_high",
    "energy_saving", "energy_saving_low", "energy_saving_high", "mean_error", "max_error",
    "pct_degraded", "pct_failed", "fallbacks", "seconds_exact", "seconds_approx",
    "joules_exact", "joules_approx", "rejected", "on_front", "recommended", "notes",
)


def study_rows(study: Study) -> Iterator[dict[str, Any]]:
    """One dict per version and split it was measured on, with `COLUMNS` as keys."""
    for version in study.versions:
        for metrics in (version.train, version.test):
            if metrics is not None:
                yield _row(version, metrics)


def _row(version: VersionResult, m: Metrics) -> dict[str, Any]:
    speed = m.speedup_interval or (None, None)
    saving = m.energy_saving_interval or (None, None)
    return {
        "version": version.label, "config": version.config.to_json(indent=None), "split": m.split,
        "n_cases": m.n_cases, "speedup": m.speedup, "speedup_low": speed[0],
        "speedup_high": speed[1], "energy_saving": m.energy_saving,
        "energy_saving_low": saving[0], "energy_saving_high": saving[1],
        "mean_error": m.mean_error, "max_error": m.max_error, "pct_degraded": m.pct_degraded,
        "pct_failed": m.pct_failed, "fallbacks": m.fallbacks, "seconds_exact": m.seconds_exact,
        "seconds_approx": m.seconds_approx, "joules_exact": m.joules_exact,
        "joules_approx": m.joules_approx, "rejected": int(version.rejected),
        "on_front": int(version.on_front), "recommended": int(version.recommended),
        "notes": "; ".join(version.notes),
    }


def write_csv(study: Study, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in study_rows(study):
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return out

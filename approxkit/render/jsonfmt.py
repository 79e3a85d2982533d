"""The study as stable JSON (documented in docs/profiling.md; ``schema_version`` bumps on any
incompatible change)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from approxkit.explore.model import Study, VersionResult

SCHEMA = "approxkit.study"
SCHEMA_VERSION = 1


def study_to_dict(study: Study) -> dict[str, Any]:
    best = study.recommended
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "study": {
            "id": study.id,
            "key": study.key,
            "workload": study.workload,
            "strategy": study.strategy,
            "goal": study.goal.to_dict(),
            "seed": study.seed,
            "created": study.created,
            "finished": study.finished,
            "complete": study.complete,
            "settings": study.settings,
            "machine": study.machine,
            "meter": study.meter.to_dict(),
            "space": study.space.to_dict(),
        },
        "stopped": study.stopped,
        "versions": [version_to_dict(v) for v in study.versions],
        "recommended": None if best is None else best.config.to_dict(),
    }


def version_to_dict(version: VersionResult) -> dict[str, Any]:
    return {
        "config": version.config.to_dict(),
        "label": version.label,
        "rejected": version.rejected,
        "on_front": version.on_front,
        "recommended": version.recommended,
        "notes": list(version.notes),
        "verdicts": [
            {"name": v.name, "accepted": v.accepted, "evidence": v.evidence} for v in version.verdicts
        ],
        "train": version.train.to_dict(),
        "test": None if version.test is None else version.test.to_dict(),
    }


def write_json(study: Study, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(study_to_dict(study), indent=2, sort_keys=False) + "\n", encoding="utf-8")
    return out

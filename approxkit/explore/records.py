"""The raw facts a study stores: per-case quality outcomes, timing/energy samples, verdicts."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

EXACT = "exact"
APPROX = "approx"
TRAIN = "train"
TEST = "test"


@dataclass(frozen=True)
class CaseOutcome:
    """The quality of one case under one version.

    ``failed`` covers an exception, a quality that says failed, and an endorse fallback (the
    exact re-run hid an unusable approximate result); ``error`` is None when the case raised.
    """

    index: int
    error: float | None
    degraded: bool
    failed: bool
    fallbacks: int = 0
    message: str = ""


@dataclass(frozen=True)
class TimingSample:
    """One measurement window of one case: per-call seconds, CPU seconds and joules."""

    case: int
    repeat: int
    role: str  # EXACT or APPROX
    seconds: float
    cpu_seconds: float | None
    joules: float | None
    calls: int


@dataclass(frozen=True)
class VerdictRecord:
    """A constraint's verdict on one version; ``evidence`` is JSON-able (text, dict, list...)."""

    name: str
    accepted: bool
    evidence: Any = ""


@dataclass(frozen=True)
class MeterInfo:
    """The energy backend behind a study's joules: its name and the provenance it reports."""

    name: str
    source: str = ""
    estimated: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "source": self.source, "estimated": self.estimated}


@dataclass(frozen=True)
class Evaluation:
    """Everything measured for one version on one split of the cases."""

    split: str
    outcomes: tuple[CaseOutcome, ...]
    samples: tuple[TimingSample, ...]
    meter: MeterInfo

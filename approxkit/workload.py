"""What the explorer explores: a workload, the quality of one approximate output, a verdict."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from approxkit.errors import ApproxkitError


@dataclass(frozen=True)
class Quality:
    """The quality of one approximate output against the exact one.

    ``error`` is >= 0 (0 means as good as exact). ``degraded`` defaults to ``error > 0``;
    ``failed`` marks an output that is unusable (no result, an exception, an endorse fallback).
    """

    error: float
    degraded: bool | None = None
    failed: bool = False

    def __post_init__(self) -> None:
        if not (isinstance(self.error, int | float) and self.error >= 0) or math.isnan(self.error):
            raise ApproxkitError(f"quality error {self.error!r} is not allowed; allowed: a number >= 0")
        if self.degraded is None:
            object.__setattr__(self, "degraded", self.error > 0)

    @staticmethod
    def of(value: Quality | float) -> Quality:
        """A workload's quality function may return a float; this normalises it."""
        return value if isinstance(value, Quality) else Quality(float(value))


@dataclass(frozen=True)
class Verdict:
    """A system-level check's answer for one config: accepted or not, and the evidence why."""

    accepted: bool
    evidence: Any = ""


@dataclass(frozen=True)
class Workload:
    """A computation to approximate, the cases to run it on, and how to judge its outputs.

    ``run(case)`` computes one output; ``quality(exact_output, approx_output, case)`` returns a
    float error or a `Quality`; each constraint takes a `Config` and returns a `Verdict`.
    ``train`` cases drive the search; ``cases`` are the test cases of the final report
    (when ``train`` is None the search uses ``cases`` too). ``sites`` optionally names the site
    ids the explorer should vary (default: the sites of the module that defines ``run``).
    ``max_error`` is the error bound a recommendation stays within when the profiler is given
    none (without either, nothing is recommended).
    """

    name: str
    run: Callable[[Any], Any]
    cases: Sequence[Any]
    quality: Callable[[Any, Any, Any], Quality | float]
    constraints: Sequence[Callable[[Any], Verdict]] = field(default_factory=tuple)
    train: Sequence[Any] | None = None
    sites: Sequence[str] | None = None
    max_error: float | None = None

    def __post_init__(self) -> None:
        if not callable(self.run) or not callable(self.quality):
            raise ApproxkitError(f"workload {self.name!r}: run and quality must be callables")
        if len(self.cases) == 0:
            raise ApproxkitError(f"workload {self.name!r} has no cases; allowed: one case or more")
        if self.train is not None and len(self.train) == 0:
            raise ApproxkitError(f"workload {self.name!r} has an empty train set; use None or cases")
        if self.max_error is not None and (
                isinstance(self.max_error, bool) or not isinstance(self.max_error, int | float)
                or not self.max_error >= 0):
            raise ApproxkitError(
                f"workload {self.name!r}: max_error {self.max_error!r} is not allowed; allowed: "
                "None or a number >= 0"
            )
        if isinstance(self.sites, str):
            raise ApproxkitError(
                f"workload {self.name!r}: sites must be a sequence of site ids, not the text {self.sites!r}"
            )

    @property
    def train_cases(self) -> Sequence[Any]:
        return self.cases if self.train is None else self.train

    @property
    def has_separate_train(self) -> bool:
        """True when the search runs on cases other than those of the final report."""
        return self.train is not None

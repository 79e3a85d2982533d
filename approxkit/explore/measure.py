"""Measuring one version: quality of every case (parallel-safe) and time/energy (alone).

Quality and constraint checks are pure functions of (workload, config, case), so they may run
in any `concurrent.futures.Executor`; a worker re-imports the workload from its
``module:attribute`` reference (or unpickles it) and keeps its own exact outputs. Timing and
energy always run here, in the calling process, after the parallel work is finished, so no
measured window overlaps other work of the study.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from typing import Any

import energy
from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.records import (
    APPROX,
    EXACT,
    TRAIN,
    CaseOutcome,
    MeterInfo,
    Sample,
    VerdictRecord,
)
from approxkit.runtime import exact, use
from approxkit.workload import Quality, Workload

#: What a worker receives to find the workload: ``"module:attribute"`` or the workload itself.
WorkloadPayload = str | Workload

_WORKLOADS: dict[str, Workload] = {}
_EXACT_OUTPUTS: dict[tuple[str, str, int], Any] = {}


def cases_of(workload: Workload, split: str) -> Sequence[Any]:
    return workload.train_cases if split == TRAIN else workload.cases


def run_exact(workload: Workload, split: str, index: int) -> Any:
    """The exact output of one case; a workload whose exact run fails cannot be studied."""
    case = cases_of(workload, split)[index]
    try:
        with exact():
            return workload.run(case)
    except Exception as exc:  # noqa: BLE001 - reported as the user's workload error
        raise ExploreError(
            f"workload {workload.name!r}: {split} case {index} fails under exact execution: "
            f"{describe_exception(exc)}"
        ) from exc


def case_outcome(
    workload: Workload, config: Config, split: str, index: int, exact_output: Any
) -> CaseOutcome:
    """Run one case under ``config`` and judge it; an exception or fallback is a failed case."""
    case = cases_of(workload, split)[index]
    try:
        with use(config) as run:
            output = workload.run(case)
        fallbacks = sum(s.fallbacks for s in run.stats.values())
        quality = Quality.of(workload.quality(exact_output, output, case))
    except Exception as exc:  # noqa: BLE001 - an approximate run may fail; that is data
        return CaseOutcome(index, None, False, True, 0, describe_exception(exc))
    message = "endorse fallback" if fallbacks and not quality.failed else ""
    return CaseOutcome(
        index, quality.error, bool(quality.degraded), quality.failed or fallbacks > 0, fallbacks, message
    )


def describe_exception(exc: BaseException, limit: int = 200) -> str:
    """``Type: first line of the message``, cut to ``limit`` characters (for one-line reports)."""
    lines = str(exc).strip().splitlines()
    text = f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")
    return text if len(text) <= limit else text[: limit - 1] + "…"


def constraint_name(constraint: Callable[[Any], Any]) -> str:
    name = getattr(constraint, "name", None) or getattr(constraint, "__name__", None)
    return str(name or type(constraint).__name__)


def check_constraint(workload: Workload, index: int, config: Config) -> VerdictRecord:
    """One constraint's verdict; a constraint that raises rejects the version, with the reason."""
    constraint = workload.constraints[index]
    name = constraint_name(constraint)
    try:
        verdict = constraint(config)
        accepted, evidence = bool(verdict.accepted), verdict.evidence
    except Exception as exc:  # noqa: BLE001 - a failing check is a rejection, not a crash
        return VerdictRecord(name, False, f"constraint raised {describe_exception(exc)}")
    return VerdictRecord(name, accepted, jsonable(evidence))


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data (dataclasses become dicts, unknown objects their text)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    return json.loads(json.dumps(value, default=str))


# --- worker side -------------------------------------------------------------------------

def _workload(payload: WorkloadPayload) -> tuple[str, Workload]:
    if isinstance(payload, Workload):
        return f"object:{payload.name}", payload
    if payload not in _WORKLOADS:
        from approxkit.explore.target import load_workload

        _WORKLOADS[payload] = load_workload(payload)
    return payload, _WORKLOADS[payload]


def outcome_task(payload: WorkloadPayload, config_json: str, split: str, index: int) -> CaseOutcome:
    """Executor task: the outcome of one case (exact outputs are cached per process)."""
    key, workload = _workload(payload)
    slot = (key, split, index)
    if slot not in _EXACT_OUTPUTS:
        _EXACT_OUTPUTS[slot] = run_exact(workload, split, index)
    return case_outcome(workload, Config.from_json(config_json), split, index, _EXACT_OUTPUTS[slot])


def verdict_task(payload: WorkloadPayload, config_json: str, index: int) -> VerdictRecord:
    """Executor task: one constraint's verdict on one config."""
    _, workload = _workload(payload)
    return check_constraint(workload, index, Config.from_json(config_json))


# --- main-process side -------------------------------------------------------------------

class Judge:
    """Evaluates quality and constraints of versions, serially or through an executor."""

    def __init__(
        self, workload: Workload, payload: WorkloadPayload | None = None,
        executor: Executor | None = None,
    ) -> None:
        self.workload = workload
        self.executor = executor
        self.payload: WorkloadPayload = payload if payload is not None else workload
        self._exact: dict[tuple[str, int], Any] = {}

    def exact_output(self, split: str, index: int) -> Any:
        if (split, index) not in self._exact:
            self._exact[(split, index)] = run_exact(self.workload, split, index)
        return self._exact[(split, index)]

    def judge(
        self, config: Config, split: str, with_constraints: bool
    ) -> tuple[list[CaseOutcome], list[VerdictRecord]]:
        n_cases = len(cases_of(self.workload, split))
        n_constraints = len(self.workload.constraints) if with_constraints else 0
        if self.executor is None:
            outcomes = [
                case_outcome(self.workload, config, split, i, self.exact_output(split, i))
                for i in range(n_cases)
            ]
            verdicts = [check_constraint(self.workload, i, config) for i in range(n_constraints)]
            return outcomes, verdicts
        text = config.to_json(indent=None)
        futures = [self.executor.submit(outcome_task, self.payload, text, split, i) for i in range(n_cases)]
        checks = [self.executor.submit(verdict_task, self.payload, text, i) for i in range(n_constraints)]
        try:
            return [f.result() for f in futures], [f.result() for f in checks]
        except BaseException:
            for f in futures + checks:
                f.cancel()
            raise


def time_version(
    workload: Workload,
    config: Config,
    split: str,
    indices: Sequence[int],
    *,
    meter: energy.Meter,
    repeats: int,
    min_window_s: float,
    warmup: bool = True,
) -> tuple[list[Sample], MeterInfo]:
    """Time and meter the exact and the approximate run of each case, interleaved.

    Each repeat is one sweep over the cases; within a case the two runs alternate which goes
    first, so slow drift (thermal, frequency) hits both alike. A case whose run raises here is
    left untimed (its quality outcome already records the failure).
    """
    cases = cases_of(workload, split)

    def exact_call(case: Any) -> Any:
        with exact():
            return workload.run(case)

    def approx_call(case: Any) -> Any:
        with use(config):
            return workload.run(case)

    timed = list(indices)
    if warmup:
        timed = [i for i in timed if _runs(exact_call, cases[i]) and _runs(approx_call, cases[i])]
    samples: list[Sample] = []
    info = MeterInfo(meter.name)
    broken: set[int] = set()
    calls: dict[tuple[int, str], int] = {}  # calibrated once per case and role, then reused
    for r in range(repeats):
        for i in timed:
            if i in broken:
                continue
            order = [(EXACT, exact_call), (APPROX, approx_call)]
            if (r + i) % 2:
                order.reverse()
            for role, fn in order:
                try:
                    m = energy.measure(
                        fn, cases[i], meter=meter, min_window_s=min_window_s, repeats=1, warmup=0,
                        calls=calls.get((i, role)),
                    )
                    calls[i, role] = m.calls_per_window
                except Exception:  # noqa: BLE001 - nondeterministic failure: leave the case untimed
                    broken.add(i)
                    break
                if not info.source:
                    info = MeterInfo(m.meter, m.source, m.estimated)
                samples.append(Sample(i, r, role, m.seconds, m.cpu_seconds, m.joules, m.calls_per_window))
    return [s for s in samples if s.case not in broken], info


def _runs(fn: Callable[[Any], Any], case: Any) -> bool:
    try:
        fn(case)
    except Exception:  # noqa: BLE001 - such a case is left untimed
        return False
    return True

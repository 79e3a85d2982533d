"""Judging versions: the quality of every case and the constraints' verdicts (parallel-safe).

Quality and constraint checks are pure functions of (workload, config, case), so they may run
in any `concurrent.futures.Executor` (a process pool, a Dask cluster): the `Judge` sends cases
out in shards, a few per worker, and a `ShardedConstraint` (the fleet verifier) as its shards; a
worker re-imports the workload from its ``module:attribute`` reference (or unpickles it) and
keeps its own exact outputs. Tasks store nothing, so a shard retried after a worker died cannot
duplicate a result; the client stores each evaluation once. Timing is `approxkit.explore.timing`.
"""

from __future__ import annotations

import dataclasses
import json
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.records import TRAIN, CaseOutcome, VerdictRecord
from approxkit.runtime import exact, use
from approxkit.workload import Quality, Verdict, Workload

#: What a worker receives to find the workload: ``"module:attribute"``, or the workload itself
#: with a token naming it in the workers' caches.
WorkloadPayload = str | tuple[str, Workload]
#: Tasks per worker and split or constraint: enough to balance load, few enough to amortise
#: the cost of a task (a case is often well under a millisecond).
TASKS_PER_WORKER = 4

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
    """The workload a task names, loaded once per worker process; and its cache key."""
    if isinstance(payload, tuple):
        return payload
    if payload not in _WORKLOADS:
        from approxkit.explore.target import load_workload

        _WORKLOADS[payload] = load_workload(payload)
    return payload, _WORKLOADS[payload]


def outcomes_task(
    payload: WorkloadPayload, config_json: str, split: str, indices: Sequence[int]
) -> list[CaseOutcome]:
    """Executor task: the outcomes of a shard of cases (exact outputs are cached per process).

    Pure: a retried shard (after a worker died) returns the same outcomes; nothing is stored
    here, the client stores each evaluation once.
    """
    key, workload = _workload(payload)
    config = Config.from_json(config_json)
    out = []
    for index in indices:
        slot = (key, split, index)
        if slot not in _EXACT_OUTPUTS:
            _EXACT_OUTPUTS[slot] = run_exact(workload, split, index)
        out.append(case_outcome(workload, config, split, index, _EXACT_OUTPUTS[slot]))
    return out


def verdict_task(payload: WorkloadPayload, config_json: str, index: int) -> VerdictRecord:
    """Executor task: one constraint's verdict on one config."""
    _, workload = _workload(payload)
    return check_constraint(workload, index, Config.from_json(config_json))


@dataclass(frozen=True)
class ShardFailure:
    """What a constraint shard that raised returns instead of its result (it rejects)."""

    message: str


def constraint_shard_task(payload: WorkloadPayload, config_json: str, index: int, shard: Any) -> Any:
    """Executor task: one shard of a `ShardedConstraint` (a `ShardFailure` if it raises)."""
    _, workload = _workload(payload)
    constraint = workload.constraints[index]
    assert isinstance(constraint, ShardedConstraint)
    try:
        return constraint.check_shard(Config.from_json(config_json), shard)
    except Exception as exc:  # noqa: BLE001 - a failing check is a rejection, not a crash
        return ShardFailure(describe_exception(exc))


# --- main-process side -------------------------------------------------------------------

@runtime_checkable
class ShardedConstraint(Protocol):
    """A constraint whose check splits into independent shards (e.g. `robotics.FleetSafety`).

    Through an executor the `Judge` runs ``check_shard(config, shard)`` for each of
    ``shards(n)`` (about ``n`` picklable descriptors, independent of the config) on the
    workers and ``combine(config, results)`` here, results in shard order; the verdict must
    equal ``constraint(config)``, however many shards there are.
    """

    def __call__(self, config: Config) -> Verdict: ...
    def shards(self, n: int) -> Sequence[Any]: ...
    def check_shard(self, config: Config, shard: Any) -> Any: ...
    def combine(self, config: Config, results: Sequence[Any]) -> Verdict: ...


def shard_ranges(n_items: int, workers: int, per_worker: int = TASKS_PER_WORKER) -> list[range]:
    """``range(n_items)`` cut into consecutive shards of ``max(1, n_items // (per_worker *
    workers))`` items: a few tasks per worker (load balance) without one task per item."""
    size = max(1, n_items // (per_worker * max(1, workers)))
    return [range(a, min(a + size, n_items)) for a in range(0, n_items, size)]


class Judge:
    """Evaluates quality and constraints of versions, serially or through an executor.

    Through an executor, cases go out in shards (`shard_ranges`), each constraint as one task
    or, if it is a `ShardedConstraint`, as its shards; results are gathered in submission
    order, so the outcome does not depend on the executor or the number of workers.
    """

    def __init__(
        self, workload: Workload, payload: WorkloadPayload | None = None,
        executor: Executor | None = None,
    ) -> None:
        self.workload = workload
        self.executor = executor
        # an object payload travels with a token unique to this judge, which keys the
        # workers' caches of exact outputs (two workloads may share a name)
        self.payload: WorkloadPayload = (
            payload if payload is not None else (f"object:{workload.name}:{uuid.uuid4().hex}", workload)
        )
        self._exact: dict[tuple[str, int], Any] = {}

    def exact_output(self, split: str, index: int) -> Any:
        if (split, index) not in self._exact:
            self._exact[(split, index)] = run_exact(self.workload, split, index)
        return self._exact[(split, index)]

    def judge(
        self, config: Config, split: str, with_constraints: bool
    ) -> tuple[list[CaseOutcome], list[VerdictRecord]]:
        n_cases = len(cases_of(self.workload, split))
        constraints = self.workload.constraints if with_constraints else ()
        if self.executor is None:
            outcomes = [
                case_outcome(self.workload, config, split, i, self.exact_output(split, i))
                for i in range(n_cases)
            ]
            verdicts = [check_constraint(self.workload, i, config) for i in range(len(constraints))]
            return outcomes, verdicts
        from approxkit.executors import worker_count

        workers = max(1, worker_count(self.executor))  # 0 while a cluster has no workers yet
        text = config.to_json(indent=None)
        submit = self.executor.submit
        cases = [submit(outcomes_task, self.payload, text, split, r) for r in shard_ranges(n_cases, workers)]
        checks: list[list[Future[Any]]] = []
        for i, constraint in enumerate(constraints):
            if isinstance(constraint, ShardedConstraint):
                parts = constraint.shards(TASKS_PER_WORKER * workers)
                checks.append([submit(constraint_shard_task, self.payload, text, i, p) for p in parts])
            else:
                checks.append([submit(verdict_task, self.payload, text, i)])
        try:
            outcomes = [o for f in cases for o in f.result()]
            verdicts = [
                self._verdict(constraints[i], config, [f.result() for f in futures])
                for i, futures in enumerate(checks)
            ]
        except BaseException:
            for f in cases + [f for futures in checks for f in futures]:
                f.cancel()
            raise
        return outcomes, verdicts

    @staticmethod
    def _verdict(constraint: Callable[[Any], Any], config: Config, results: list[Any]) -> VerdictRecord:
        """A constraint's record from its task results: one record, or shards to combine."""
        if not isinstance(constraint, ShardedConstraint):
            record: VerdictRecord = results[0]
            return record
        name = constraint_name(constraint)
        failed = next((r for r in results if isinstance(r, ShardFailure)), None)
        if failed is not None:
            return VerdictRecord(name, False, f"constraint raised {failed.message}")
        try:
            verdict = constraint.combine(config, results)
        except Exception as exc:  # noqa: BLE001 - as in check_constraint
            return VerdictRecord(name, False, f"constraint raised {describe_exception(exc)}")
        return VerdictRecord(name, bool(verdict.accepted), jsonable(verdict.evidence))

"""Distributed execution: studies and fleet verification on a real Dask cluster.

A `dask.distributed.LocalCluster` with two worker processes on loopback is started for this
module and stopped after it. Against it: the same stored study and the same verdict as a
local run, a worker killed (SIGKILL) mid-study without losing anything, an interrupted study
that resumes, and the CLI's ``--executor`` for ``profile`` and ``verify``.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest
from dask.distributed import Client, LocalCluster
from hypothesis import given, settings
from hypothesis import strategies as st

import approxkit as ak
from approxkit.cli import main
from approxkit.executors import (
    INSTALL_HINT,
    ExecutorError,
    ExecutorSpec,
    describe,
    local_cluster_options,
    open_executor,
    worker_count,
)
from approxkit.explore import explore
from approxkit.explore.judging import TASKS_PER_WORKER, Judge, outcomes_task, shard_ranges
from robotics.fleets.safety import FleetSafety, verify
from robotics.planning.astar import NEIGHBOURS
from robotics.workloads import fleet_workload
from tests.approxkit import workloads_fixture as fx

ROOT = Path(__file__).resolve().parents[2]
ME = "tests.approxkit.test_distributed"
FAST: dict[str, Any] = {"meter": "none", "repeats": 1, "min_window_s": 0.0}
UNSAFE = ak.Config({NEIGHBOURS: "modulo:0.5"})


# --- workloads the workers import by name ----------------------------------------------------

def _slow_on_workers(exact: int, approx: int, case: Any) -> float:
    """The counting workload's quality, slowed down on Dask workers only (so that a worker can
    be killed while its tasks run; the local reference run stays quick)."""
    from distributed import get_worker

    try:
        get_worker()
    except ValueError:  # not on a worker
        pass
    else:
        time.sleep(0.15)
    return fx.relative_shortfall(exact, approx, case)


#: 24 cases: 3 per task on two workers, each task ~0.45 s on a worker
slow_counting = ak.Workload("slow_counting", run=fx.compute, cases=[200 + 10 * i for i in range(24)],
                            quality=_slow_on_workers, sites=[fx.SITE_A])
#: the fleet workload, small: 8 quality cases and a FleetSafety constraint over 26 scenarios
small_fleet = fleet_workload("tuned", n_cases=(6, 2), n_safety=(20, 6))


# --- fixtures --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    cluster = LocalCluster(**local_cluster_options(2))  # 2 processes, 1 thread each, no dashboard
    with Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture
def dask_executor(client: Client) -> Iterator[Executor]:
    client.wait_for_workers(2, timeout=60)  # a killed worker is restarted by its nanny
    executor = client.get_executor(pure=False)
    yield executor
    executor.shutdown(wait=False)


def stored(db: Path) -> dict[str, Any]:
    """Everything a study stores except the clock: outcomes, verdicts, versions, which samples."""
    with sqlite3.connect(db) as con:
        q = con.execute
        return {
            "studies": q("SELECT key, workload, strategy, settings, space, seed FROM studies").fetchall(),
            "versions": q("SELECT config, ordinal FROM versions ORDER BY ordinal").fetchall(),
            "verdicts": q("SELECT v.config, d.constraint_index, d.name, d.accepted, d.evidence FROM "
                          "verdicts d JOIN versions v ON v.id = d.version_id ORDER BY v.ordinal, "
                          "d.constraint_index").fetchall(),
            "outcomes": q("SELECT v.config, e.split, o.case_index, o.error, o.degraded, o.failed, "
                          "o.fallbacks, o.message FROM outcomes o JOIN evaluations e ON "
                          "e.id = o.evaluation_id JOIN versions v ON v.id = e.version_id ORDER BY "
                          "v.ordinal, e.split, o.case_index").fetchall(),
            "samples": q("SELECT v.config, e.split, m.case_index, m.repeat, m.role FROM measurements m "
                         "JOIN evaluations e ON e.id = m.evaluation_id JOIN versions v ON "
                         "v.id = e.version_id ORDER BY v.ordinal, e.split, m.case_index, m.repeat, "
                         "m.role").fetchall(),
        }


# --- executor specs ----------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "expected"), [
    (None, ExecutorSpec("serial")),
    ("serial", ExecutorSpec("serial")),
    ("processes:3", ExecutorSpec("processes", workers=3)),
    ("local", ExecutorSpec("local")),
    ("local:2", ExecutorSpec("local", workers=2)),
    ("dask://10.0.0.5:8786", ExecutorSpec("dask", address="tcp://10.0.0.5:8786")),
    ("dask://scheduler.example-1:8786", ExecutorSpec("dask", address="tcp://scheduler.example-1:8786")),
])
def test_executor_specs_parse(text: str | None, expected: ExecutorSpec) -> None:
    assert ExecutorSpec.parse(text) == expected


@pytest.mark.parametrize("text", ["threads", "processes", "processes:0", "processes:two", "local:",
                                  "dask://host", "dask://host:99999", "tcp://host:8786", "dask:/h:1"])
def test_malformed_executor_specs_name_the_value_and_the_forms(text: str) -> None:
    with pytest.raises(ExecutorError) as info:
        ExecutorSpec.parse(text)
    message = str(info.value)
    assert repr(text) in message
    assert "allowed" in message or "out of range" in message


def test_without_dask_the_error_says_exactly_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    for spec in ("local", "dask://127.0.0.1:8786"):
        with pytest.raises(ExecutorError, match=INSTALL_HINT.replace("[", r"\[").replace("]", r"\]")), \
                open_executor(spec):
            pass
    with open_executor("processes:2") as pool:  # needs no Dask
        assert pool is not None and worker_count(pool) == 2
        assert pool.submit(os.getpid).result() != os.getpid()


def test_without_dask_the_cli_exits_2_with_the_install_hint(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    code = main(["profile", "tests.approxkit.workloads_fixture:counting", "--no-progress", "--executor", "local"])
    err = capsys.readouterr().err
    assert code == 2 and INSTALL_HINT in err and len(err.strip().splitlines()) == 1


def test_unreachable_scheduler_is_a_user_error() -> None:
    import socket

    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ExecutorError, match=f"tcp://127.0.0.1:{port}.*dask scheduler"), \
            open_executor(f"dask://127.0.0.1:{port}", connect_timeout_s=1):
        pass


# --- sharding ---------------------------------------------------------------------------------

@settings(max_examples=200)
@given(st.integers(0, 5000), st.integers(1, 64))
def test_shard_ranges_cover_every_item_once_in_order(n: int, workers: int) -> None:
    shards = shard_ranges(n, workers)
    assert [i for r in shards for i in r] == list(range(n))
    size = max(1, n // (TASKS_PER_WORKER * workers))
    assert all(len(r) == size for r in shards[:-1]) and all(0 < len(r) <= size for r in shards)
    # a few tasks per worker, never one task per item once there are enough items
    assert len(shards) < 2 * TASKS_PER_WORKER * workers
    if n >= 2 * TASKS_PER_WORKER * workers:
        assert len(shards) < n


class RecordingExecutor(ThreadPoolExecutor):
    """A thread pool that records what it is asked to run."""

    def __init__(self, workers: int) -> None:
        super().__init__(workers)
        self.calls: list[tuple[Any, tuple[Any, ...]]] = []

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Future[Any]:
        self.calls.append((fn, args))
        return super().submit(fn, *args, **kwargs)


def test_judge_sends_cases_in_shards_and_fleet_safety_as_its_shards() -> None:
    config = ak.Config({fx.SITE_A: "modulo:0.5"})
    serial = Judge(slow_counting).judge(config, "test", with_constraints=True)
    with RecordingExecutor(2) as pool:
        judged = Judge(slow_counting, executor=pool).judge(config, "test", with_constraints=True)
    assert judged == serial  # outcomes in case order
    case_tasks = [args[3] for fn, args in pool.calls if fn is outcomes_task]
    assert case_tasks == shard_ranges(24, 2) and len(case_tasks) == 8  # 3 cases per task

    serial = Judge(small_fleet).judge(UNSAFE, "test", with_constraints=True)
    with RecordingExecutor(2) as pool:
        judged = Judge(small_fleet, executor=pool).judge(UNSAFE, "test", with_constraints=True)
    assert judged == serial and not judged[1][0].accepted  # the same (rejecting) verdict
    constraint_tasks = [args[3] for fn, args in pool.calls if fn is not outcomes_task]
    (safety,) = small_fleet.constraints
    assert isinstance(safety, FleetSafety)
    assert constraint_tasks == safety.shards(TASKS_PER_WORKER * 2) and len(constraint_tasks) > 1


@settings(max_examples=15, deadline=None)
@given(st.integers(1, 40))
def test_fleet_safety_verdict_does_not_depend_on_its_shards(n: int) -> None:
    (safety,) = small_fleet.constraints
    assert isinstance(safety, FleetSafety)
    shards = safety.shards(n)
    assert [i for r in shards for i in r] == list(range(len(safety.scenarios)))
    combined = safety.combine(UNSAFE, [safety.check_shard(UNSAFE, s) for s in shards])
    assert combined == _whole_verdict()


@functools.cache
def _whole_verdict() -> ak.Verdict:
    (safety,) = small_fleet.constraints
    return safety(UNSAFE)


class HalfBroken:
    """A `ShardedConstraint` whose second shard raises (and so does its serial check)."""

    __name__ = "half_broken"

    def __call__(self, config: ak.Config) -> ak.Verdict:
        raise RuntimeError("shard 1 broke")

    def shards(self, n: int) -> list[int]:
        return [0, 1]

    def check_shard(self, config: ak.Config, shard: int) -> int:
        if shard:
            raise RuntimeError("shard 1 broke")
        return shard

    def combine(self, config: ak.Config, results: list[int]) -> ak.Verdict:
        return ak.Verdict(True, results)


def test_a_raising_shard_rejects_like_a_raising_constraint() -> None:
    workload = ak.Workload("broken", run=fx.compute, cases=[100], quality=fx.relative_shortfall,
                           constraints=(HalfBroken(),), sites=[fx.SITE_A])
    config = ak.Config({fx.SITE_A: "modulo:0.5"})
    (serial,) = Judge(workload).judge(config, "test", with_constraints=True)[1]
    with RecordingExecutor(2) as pool:
        (sharded,) = Judge(workload, executor=pool).judge(config, "test", with_constraints=True)[1]
    assert sharded == serial
    assert not sharded.accepted and sharded.evidence == "constraint raised RuntimeError: shard 1 broke"


def test_grids_and_scenarios_pickle_for_workers() -> None:
    import pickle

    (safety,) = small_fleet.constraints
    assert isinstance(safety, FleetSafety)
    back = pickle.loads(pickle.dumps(safety.scenarios))
    assert [s.name for s in back] == [s.name for s in safety.scenarios]
    assert verify(UNSAFE, back).to_dict(None) == verify(UNSAFE, safety.scenarios).to_dict(None)


# --- on the Dask cluster -----------------------------------------------------------------------

def test_executor_reports_its_dask_workers(dask_executor: Executor, client: Client) -> None:
    assert worker_count(dask_executor) == 2
    assert sorted(client.nthreads().values()) == [1, 1]  # two workers of one thread each
    assert client.scheduler.address in describe(dask_executor)
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids


def test_dask_study_stores_the_same_study_as_a_local_run(tmp_path: Path, dask_executor: Executor) -> None:
    levels = ["modulo:0.3", "modulo:0.6"]
    local_db, dask_db = tmp_path / "local.sqlite", tmp_path / "dask.sqlite"
    local = explore(f"{ME}:small_fleet", levels=levels, store=local_db, **FAST)
    remote = explore(f"{ME}:small_fleet", levels=levels, store=dask_db, executor=dask_executor, **FAST)
    assert stored(dask_db) == stored(local_db)
    assert [v.verdicts for v in remote.versions] == [v.verdicts for v in local.versions]
    assert any(v.rejected for v in remote.versions)  # FleetSafety really judged something
    assert [(v.mean_error, v.pct_failed) for v in remote.versions] == \
        [(v.mean_error, v.pct_failed) for v in local.versions]


def test_verify_gives_the_same_verdict_on_any_number_of_workers(dask_executor: Executor) -> None:
    (safety,) = small_fleet.constraints
    assert isinstance(safety, FleetSafety)
    serial = safety.report(UNSAFE)
    for shard_size in (1, 5, 64):
        sharded = verify(UNSAFE, safety.scenarios, variant="tuned", executor=dask_executor,
                         shard_size=shard_size)
        assert sharded.to_dict(None) == serial.to_dict(None)
    assert not serial.accepted and serial.n_scenarios == len(safety.scenarios)


def test_a_worker_killed_mid_study_loses_nothing(tmp_path: Path, client: Client,
                                                 dask_executor: Executor) -> None:
    levels = ["modulo:0.2", "modulo:0.4", "modulo:0.6"]
    reference_db, db = tmp_path / "reference.sqlite", tmp_path / "killed.sqlite"
    explore(f"{ME}:slow_counting", levels=levels, store=reference_db, **FAST)
    first_stored = threading.Event()
    killed: dict[str, Any] = {}

    def progress(event: Any) -> None:
        if event.finished and event.done >= 1:
            first_stored.set()

    def killer() -> None:
        first_stored.wait(60)
        killed["before"] = stored(db)
        pids = client.run(os.getpid)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # wait until a worker is running our tasks
            busy = [w for w, tasks in client.processing().items() if tasks and w in pids]
            if busy:
                killed["pid"] = pids[busy[0]]
                os.kill(pids[busy[0]], signal.SIGKILL)
                return
            time.sleep(0.01)

    thread = threading.Thread(target=killer)
    thread.start()
    study = explore(f"{ME}:slow_counting", levels=levels, store=db, executor=dask_executor,
                    progress=progress, **FAST)
    thread.join()
    assert "pid" in killed, "no worker was busy to kill"
    assert killed["pid"] not in client.run(os.getpid).values()  # it really died
    after = stored(db)
    assert after == stored(reference_db)  # complete, and nothing duplicated (one row per case)
    assert len(after["outcomes"]) == 3 * len(slow_counting.cases)
    before = killed["before"]
    assert before["outcomes"] and set(before["outcomes"]) <= set(after["outcomes"])
    assert study.finished is not None and len(study.versions) == 3


def test_an_interrupted_dask_study_resumes(tmp_path: Path, dask_executor: Executor) -> None:
    levels = ["modulo:0.3", "modulo:0.6"]
    db = tmp_path / "s.sqlite"

    def stop_after_first(event: Any) -> None:
        if event.finished and event.done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        explore(f"{ME}:small_fleet", levels=levels, store=db, executor=dask_executor,
                progress=stop_after_first, **FAST)
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0] == 1
    study = explore(f"{ME}:small_fleet", levels=levels, store=db, executor=dask_executor, **FAST)
    assert study.resumed == 1 and len(study.versions) == 2 and study.finished is not None
    reference = tmp_path / "reference.sqlite"
    explore(f"{ME}:small_fleet", levels=levels, store=reference, **FAST)
    assert stored(db) == stored(reference)


# --- the command line --------------------------------------------------------------------------

def _env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="200")
    env.pop("APPROXKIT_DEBUG", None)
    return env


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "approxkit", *args], capture_output=True,
                          text=True, timeout=180, cwd=ROOT, env=_env())


def test_cli_verify_on_the_cluster_matches_the_local_verdict(tmp_path: Path, client: Client) -> None:
    address = client.scheduler.address.removeprefix("tcp://")
    config = json.dumps(UNSAFE.to_dict())
    local = cli("verify", f"{ME}:small_fleet", "--config", config, "--json", str(tmp_path / "l.json"))
    remote = cli("verify", f"{ME}:small_fleet", "--config", config, "--json", str(tmp_path / "d.json"),
                 "--executor", f"dask://{address}")
    assert local.returncode == remote.returncode == 1, remote.stderr  # rejected
    assert "fleet verification on 2 workers (Dask scheduler" in remote.stderr
    assert json.loads((tmp_path / "d.json").read_text()) == json.loads((tmp_path / "l.json").read_text())


def test_cli_profile_on_the_cluster_says_what_runs_where(tmp_path: Path, client: Client) -> None:
    address = client.scheduler.address.removeprefix("tcp://")
    common = ["profile", f"{ME}:small_fleet", "--levels", "modulo:0.3", "--meter", "none",
              "--repeat", "1", "--min-window", "0", "--no-progress"]
    remote = cli(*common, "--db", str(tmp_path / "d.sqlite"), "--executor", f"dask://{address}")
    assert remote.returncode == 0, remote.stderr
    assert ("timing and energy measured on this machine, alone; quality and constraint checks on "
            "2 workers (Dask scheduler") in remote.stderr
    local = cli(*common, "--db", str(tmp_path / "l.sqlite"), "--jobs", "2")
    assert local.returncode == 0, local.stderr
    assert "on 2 worker processes on this machine" in local.stderr
    assert stored(tmp_path / "d.sqlite") == stored(tmp_path / "l.sqlite")


def test_cli_ctrl_c_on_a_local_cluster_stores_and_resumes(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    args = [sys.executable, "-m", "approxkit", "profile", f"{ME}:slow_counting", "--levels",
            "modulo:0.2,modulo:0.4", "--meter", "none", "--repeat", "1", "--min-window", "0",
            "--no-progress", "--db", str(db)]
    proc = subprocess.Popen([*args, "--executor", "local:2"], cwd=ROOT, env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 90
    while _evaluations(db) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole group, workers included
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 130, err
    assert "1 evaluations" in err and "to resume" in err
    assert "Dask Worker process" not in err, err  # no traceback from the workers: they ignore it
    resumed = subprocess.run(args, cwd=ROOT, env=_env(), text=True, capture_output=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed: 1 evaluation" in resumed.stdout + resumed.stderr
    assert _evaluations(db) == 2


def _evaluations(db: Path) -> int:
    if not db.exists():  # connecting would create it
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as con:
            return int(con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0])
    except sqlite3.OperationalError:  # not created yet
        return 0


@pytest.mark.parametrize(("args", "message"), [
    (["--executor", "threads:2"], "--executor 'threads:2' is not a known executor; allowed: serial, "),
    (["--executor", "local", "--jobs", "2"], "are alternatives; give one"),
    (["--jobs", "0"], "--jobs 0 is not allowed"),
])
def test_cli_bad_executor_is_exit_2(args: list[str], message: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    for command in (["profile", "tests.approxkit.workloads_fixture:counting", "--no-progress"],
                    ["verify", f"{ME}:small_fleet", "--config", "{}"]):
        if command[0] == "verify" and "--jobs" in args:
            continue  # verify has no --jobs
        code = main([*command, *args])
        err = capsys.readouterr().err
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1

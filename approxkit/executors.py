"""Where the parallel work of a study runs: ``--executor SPEC`` to a `concurrent.futures.Executor`.

The explorer and the fleet verifier take any `concurrent.futures.Executor`; this module turns
the command line's text form into one and closes whatever it opened:

- ``serial`` (or no spec): no executor, everything runs in this process;
- ``processes:N``: a `ProcessPoolExecutor` of N worker processes on this machine (workers
  ignore Ctrl-C: the client stops them);
- ``local`` / ``local:N``: a fresh `dask.distributed.LocalCluster` (N worker processes, one
  thread each; default one per core) and a `Client` on it;
- ``dask://HOST:PORT``: a `Client` of the running Dask scheduler ``tcp://HOST:PORT`` (started
  with ``dask scheduler``; workers with ``dask worker tcp://HOST:PORT``).

Dask is optional (``pip install 'approxkit[distributed]'``); asking for it without it installed
is an `ApproxkitError` saying so. Usage: ``with open_executor(spec) as executor: ...``.
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from approxkit.errors import ApproxkitError

SERIAL, PROCESSES, LOCAL, DASK = "serial", "processes", "local", "dask"
FORMS = "serial, processes:N, local, local:N, dask://HOST:PORT"
INSTALL_HINT = "pip install 'approxkit[distributed]'"
CONNECT_TIMEOUT_S = 10

_DASK_RE = re.compile(r"^dask://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]+)$")


class ExecutorError(ApproxkitError):
    """An ``--executor`` spec is malformed, needs Dask where it is not installed, or cannot connect."""


@dataclass(frozen=True)
class ExecutorSpec:
    """A parsed ``--executor`` value: its kind, a worker count (processes, local) or an address."""

    kind: str
    workers: int | None = None
    address: str | None = None

    @classmethod
    def parse(cls, text: str | None) -> ExecutorSpec:
        """``text`` (see the module docstring) as a spec; `ExecutorError` names a bad one."""
        if text is None or text.strip() in ("", SERIAL):
            return cls(SERIAL)
        value = text.strip()
        match = _DASK_RE.match(value)
        if match:
            port = int(match["port"])
            if not 0 < port < 65536:
                raise ExecutorError(f"--executor {text!r}: port {port} is out of range 1..65535")
            return cls(DASK, address=f"tcp://{match['host']}:{port}")
        kind, sep, count = value.partition(":")
        if kind == LOCAL and not sep:
            return cls(LOCAL)
        if kind in (LOCAL, PROCESSES) and sep:
            if count.isdigit() and int(count) >= 1:
                return cls(kind, workers=int(count))
            raise ExecutorError(
                f"--executor {text!r}: worker count {count!r} is not allowed; allowed: an integer >= 1"
            )
        raise ExecutorError(f"--executor {text!r} is not a known executor; allowed: {FORMS}")


@contextmanager
def open_executor(
    spec: str | ExecutorSpec | None, *, connect_timeout_s: float = CONNECT_TIMEOUT_S
) -> Iterator[Executor | None]:
    """The executor ``spec`` asks for (None for serial), closed again on exit.

    For ``local`` the cluster is started here and shut down on exit; for ``dask://`` only the
    client is closed (the cluster is someone else's), and a scheduler that does not answer
    within ``connect_timeout_s`` is an `ExecutorError`.
    """
    parsed = spec if isinstance(spec, ExecutorSpec) else ExecutorSpec.parse(spec)
    if parsed.kind == SERIAL:
        yield None
    elif parsed.kind == PROCESSES:
        pool = ProcessPoolExecutor(max_workers=parsed.workers, initializer=ignore_sigint)
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        with _dask_client(parsed, connect_timeout_s) as client:
            executor = client.get_executor(pure=False)
            try:
                yield executor
            finally:
                executor.shutdown(wait=False)


@contextmanager
def _dask_client(spec: ExecutorSpec, connect_timeout_s: float) -> Iterator[Any]:
    distributed = import_distributed()
    if spec.kind == LOCAL:
        with _children_ignore_sigint():
            cluster = distributed.LocalCluster(**local_cluster_options(spec.workers or os.cpu_count() or 1))
        try:
            with distributed.Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = distributed.Client(spec.address, timeout=connect_timeout_s)
    except (OSError, TimeoutError) as exc:
        raise ExecutorError(
            f"cannot reach the Dask scheduler at {spec.address} within {connect_timeout_s:g} s "
            f"({type(exc).__name__}); start one with `dask scheduler` and workers with "
            f"`dask worker {spec.address}`"
        ) from None
    with client:
        yield client


def local_cluster_options(n_workers: int) -> dict[str, Any]:
    """`LocalCluster` arguments: worker processes of one thread each (the planners hold the
    GIL), on loopback, no dashboard, only errors logged, and the scheduler's small HTTP server
    (health checks) on a free port rather than 8787, which another cluster may hold."""
    return {"n_workers": n_workers, "threads_per_worker": 1, "processes": True,
            "host": "127.0.0.1", "dashboard_address": None, "silence_logs": logging.ERROR,
            "scheduler_kwargs": {"dashboard_address": "127.0.0.1:0"}}


def import_distributed() -> Any:
    """The `dask.distributed` module, or an `ExecutorError` saying exactly what to install."""
    try:
        import dask.distributed as distributed
    except ImportError:
        raise ExecutorError(f"Dask executors need dask.distributed: {INSTALL_HINT}") from None
    return distributed


@contextmanager
def _children_ignore_sigint() -> Iterator[None]:
    """Processes started inside ignore Ctrl-C (an ignored signal stays ignored across exec, and
    Python then installs no KeyboardInterrupt handler): the client stops them, without a
    traceback from every worker. Only the main thread may touch signal handlers."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the client's business (it stops the pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def worker_count(executor: Executor | None) -> int:
    """How many tasks ``executor`` runs at once: 1 for None, a Dask client's worker threads now
    (0 while no worker has joined), a pool's ``max_workers``, else the number of CPUs."""
    if executor is None:
        return 1
    client = _client_of(executor)
    if client is not None:
        return int(sum(client.nthreads().values()))
    max_workers = getattr(executor, "_max_workers", None)  # ProcessPool/ThreadPoolExecutor
    return int(max_workers) if isinstance(max_workers, int) else os.cpu_count() or 1


def describe(executor: Executor | None) -> str:
    """One phrase saying where ``executor`` runs tasks, e.g. ``2 workers (Dask scheduler ...)``."""
    if executor is None:
        return "this process"
    n = worker_count(executor)
    workers = f"{n} worker{'' if n == 1 else 's'}"
    client = _client_of(executor)
    if client is not None:
        waiting = "; tasks wait until workers join" if n == 0 else ""
        return f"{workers} (Dask scheduler {client.scheduler.address}{waiting})"
    if isinstance(executor, ProcessPoolExecutor):
        return f"{n} worker process{'' if n == 1 else 'es'} on this machine"
    return f"{workers} ({type(executor).__name__})"


def _client_of(executor: Executor) -> Any:
    """The Dask client behind a ``Client.get_executor()`` executor, else None."""
    client = getattr(executor, "_client", None)
    return client if client is not None and hasattr(client, "nthreads") else None

"""Ctrl-C at any moment of an ``approxkit`` command — while Python imports the CLI, while it
imports a command's modules, while the command works, while the process exits — ends with one
line on stderr and exit code 130, never a traceback or death by the signal. (Any moment from
the entry point on: before it, Python is starting and importing the lazy approxkit package,
a few milliseconds no Python code can guard.)

Each case starts the real command in its own session, waits for a line that says where it has
got to (``-X importtime`` reports every finished import on stderr; the plugin commands of
`cli_plugins_fixture` print what they do), and sends SIGINT to the whole process group, as a
terminal's Ctrl-C does.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from tests.approxkit import cli_plugins_fixture

SCRIPT = str(Path(sys.executable).parent / "approxkit")
VERIFY = ["verify", "robotics.workloads:fleet", "--config", "{}"]


def imported(module: str) -> str:
    return f"import:{module}"


def interrupt(argv: list[str], env: dict[str, str], moment: str) -> tuple[int, list[str]]:
    """Run ``python -X importtime ARGV``; send SIGINT once ``moment`` is seen (a line of output,
    or ``import:MODULE`` once MODULE is imported); the exit code and the stderr lines that are
    not import timings."""
    proc = subprocess.Popen([sys.executable, "-X", "importtime", *argv], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    seen = threading.Event()
    stderr: list[str] = []

    def watch(stream: object, keep: list[str] | None) -> None:
        for line in stream:  # type: ignore[attr-defined]
            if line.startswith("import time:"):
                if moment == imported(line.rsplit("|", 1)[1].strip()):
                    seen.set()
                continue
            if keep is not None:
                keep.append(line.rstrip("\n"))
            if line.rstrip("\n") == moment:
                seen.set()

    readers = [threading.Thread(target=watch, args=(proc.stdout, None)),
               threading.Thread(target=watch, args=(proc.stderr, stderr))]
    for reader in readers:
        reader.start()
    try:
        assert seen.wait(timeout=240), f"{moment!r} never came; stderr: {stderr}"
        os.killpg(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        for reader in readers:
            reader.join(timeout=10)
    return code, stderr


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    return cli_plugins_fixture.install(tmp_path / "plugin")


@pytest.mark.parametrize("entry", [["-m", "approxkit"], [SCRIPT]], ids=["python-m", "script"])
@pytest.mark.parametrize("argv, moment", [
    (VERIFY, imported("argparse")),              # inside approxkit.cli's imports
    (VERIFY, imported("approxkit.cli")),         # finding the commands' entry points
    (VERIFY, imported("numpy")),                 # the command's modules: robotics, scipy, numba
    (VERIFY, imported("approxkit.explore")),
    (["slowimport"], "loading slowimport"),      # a plugin command's module is importing
    (["slowrun"], "running"),                    # the command works
    (["slowexit"], "exiting"),                   # the command is done; Python is shutting down
], ids=["cli-imports", "entry-points", "command-imports", "command-imports-later",
        "plugin-import", "work", "exit"])
def test_ctrl_c_at_any_moment_is_one_line_and_exit_130(env, entry, argv, moment):
    code, stderr = interrupt([*entry, *argv], env, moment)
    assert (code, stderr) == (130, ["approxkit: interrupted"])

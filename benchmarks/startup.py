"""What starting approxkit costs: the CLI's ``--help``, the pytest plugins, a pytest session.

Every measurement is a fresh process, timed from outside (wall clock) unless it says
in-process; all of them take turns in each of ``--runs`` interleaved rounds (median of 10 by
default), so load from other work hits them alike.

- ``approxkit --help`` (target <= 0.3 s) and ``approxkit --version``, beside ``python -c pass``
  (what starting Python alone costs here).
- Importing both pytest plugins, in-process after ``import pytest`` (target <= 0.1 s).
- ``pytest`` on one plain test in a scratch folder, where approxkit is installed (its plugins
  load) and in a venv without approxkit that has every other package of this one (target: within
  0.1 s; the difference is taken per round).
- ``import approxkit`` and ``import robotics``, in-process.
- ``--before REF``: the same measurements with the code of commit REF (a throwaway worktree put
  first on PYTHONPATH), so the savings are measured in the same rounds.

Run: ``.venv/bin/python benchmarks/startup.py --before 8c337b4`` (the peer venv is made once, in
``--peer-venv``, from this venv's ``pip freeze`` without approxkit; ``--quick``: 3 rounds).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from results import MIN_RUNS, interleaved, record, spread

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent
PLUGINS = "approxkit.pytest_plugin", "robotics.pytest_plugin"
IN_PROCESS = """
import time, sys
{setup}
t0 = time.perf_counter()
{statement}
sys.stdout.write(repr(time.perf_counter() - t0))
"""
TEST_FILE = "def test_plain():\n    assert 1 + 1 == 2\n"


class Clock:
    """The seconds measured so far. `interleaved` reads it as its timer and each measurement
    adds what it measured, so an in-process time counts, not the process around it."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def __call__(self) -> float:
        return self.seconds


CLOCK = Clock()


def wall(argv: list[str], env: dict[str, str], cwd: Path) -> Callable[[], None]:
    """A fresh process's wall time."""
    def run() -> None:
        t0 = time.perf_counter()
        subprocess.run(argv, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        CLOCK.seconds += time.perf_counter() - t0
    return run


def in_process(python: str, setup: str, statement: str, env: dict[str, str],
               cwd: Path) -> Callable[[], None]:
    """The time ``statement`` takes in a fresh process, after ``setup``."""
    code = IN_PROCESS.format(setup=setup, statement=statement)

    def run() -> None:
        out = subprocess.run([python, "-c", code], env=env, cwd=cwd, check=True,
                             capture_output=True, text=True)
        CLOCK.seconds += float(out.stdout)
    return run


def peer_venv(path: Path) -> Path:
    """A venv with every package of this one except approxkit (made once, reused)."""
    python = path / "bin" / "python"
    if python.exists():
        return python
    frozen = subprocess.run([sys.executable, "-m", "pip", "freeze", "--exclude-editable"],
                            check=True, capture_output=True, text=True).stdout
    requirements = [line for line in frozen.splitlines()
                    if line and not line.startswith("#") and not line.lower().startswith("approxkit")]
    subprocess.run([sys.executable, "-m", "venv", str(path)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", *requirements], check=True)
    return python


def before_checkout(ref: str, scratch: Path) -> Path:
    """The code of commit ``ref`` in a throwaway worktree."""
    where = scratch / f"before-{ref}"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), ref],
                   check=True, capture_output=True)
    return where


def measurements(scratch: Path, peer: Path, before: Path | None) -> dict[str, Callable[[], None]]:
    project = scratch / "project"
    project.mkdir()
    (project / "test_plain.py").write_text(TEST_FILE)
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    peer_env = dict(env, VIRTUAL_ENV=str(peer.parent.parent))
    python, approxkit = sys.executable, str(VENV_BIN / "approxkit")
    pytest = [python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_plain.py"]
    found = {
        "python -c pass": wall([python, "-c", "pass"], env, project),
        "approxkit --help": wall([approxkit, "--help"], env, project),
        "approxkit --version": wall([approxkit, "--version"], env, project),
        "import both pytest plugins": in_process(python, "import pytest",
                                                 "import " + ", ".join(PLUGINS), env, project),
        "import approxkit": in_process(python, "", "import approxkit", env, project),
        "import robotics": in_process(python, "", "import robotics", env, project),
        "pytest session, approxkit installed": wall(pytest, env, project),
        "pytest session, no approxkit": wall([str(peer), *pytest[1:]], peer_env, project),
    }
    if before is not None:
        old = dict(env, PYTHONPATH=str(before))  # ahead of the editable install's finder
        cli = "from approxkit.cli import run; run()"
        found |= {
            "before: approxkit --help": wall([python, "-c", cli, "--help"], old, project),
            "before: import both pytest plugins": in_process(
                python, "import pytest", "import " + ", ".join(PLUGINS), old, project),
            "before: import approxkit": in_process(python, "", "import approxkit", old, project),
            "before: import robotics": in_process(python, "", "import robotics", old, project),
            "before: pytest session, approxkit installed": wall(pytest, old, project),
        }
    return found


TARGETS = {
    "approxkit --help": "<= 0.3 s",
    "import both pytest plugins": "<= 0.1 s",
    "pytest session: installed - without approxkit": "<= 0.1 s",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="interleaved rounds (default 10)")
    parser.add_argument("--quick", action="store_true", help=f"{MIN_RUNS} rounds")
    parser.add_argument("--before", metavar="REF", help="also measure the code of commit REF")
    parser.add_argument("--peer-venv", type=Path, default=Path("/tmp/approxkit-startup-peer"),
                        help="the venv without approxkit (made once; default %(default)s)")
    args = parser.parse_args()
    runs = MIN_RUNS if args.quick else args.runs
    peer = peer_venv(args.peer_venv)
    scratch = Path(tempfile.mkdtemp(prefix="approxkit-startup-"))
    before = before_checkout(args.before, scratch) if args.before else None
    try:
        fns = measurements(scratch, peer, before)
        for fn in fns.values():  # warm up: bytecode caches written, files in the page cache
            fn()
        samples = interleaved(fns, runs=runs, timer=CLOCK)
    finally:
        if before is not None:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(before)],
                           check=False, capture_output=True)
        shutil.rmtree(scratch, ignore_errors=True)
    installed, without = (samples["pytest session, approxkit installed"],
                          samples["pytest session, no approxkit"])
    samples["pytest session: installed - without approxkit"] = [
        a - b for a, b in zip(installed, without, strict=True)]
    rows = [{"measurement": name, "seconds": spread(values), "target": TARGETS.get(name, "")}
            for name, values in samples.items()]
    width = max(len(row["measurement"]) for row in rows)
    print(f"{'measurement':<{width}}  median s  (min - max)      target   [{runs} rounds]")
    for row in rows:
        s = row["seconds"]
        print(f"{row['measurement']:<{width}}  {s['median']:8.3f}  ({s['min']:.3f} - {s['max']:.3f})"
              f"  {row['target']}")
    print(f"load average {os.getloadavg()[0]:.1f}; median of python -c pass "
          f"{statistics.median(samples['python -c pass']):.3f} s")
    path = record("startup", rows, {"formats": {"seconds": ".3f"}, "before": args.before,
                                     "rounds": runs})
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

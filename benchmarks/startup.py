"""What starting approxkit costs: the CLI's ``--help``, the pytest plugins, a pytest session.

Every measurement is a fresh process. All of them take turns in each of ``--runs`` interleaved
rounds (median of 10 by default), so load from other work hits them alike; each is taken as
wall time and as CPU time (user + system: what the process itself used, far less disturbed by a
shared machine than wall time).

- ``approxkit --help`` (target <= 0.3 s) and ``approxkit --version``, beside ``python -c pass``
  (starting Python alone), timed from outside.
- Importing both pytest plugins, in-process after ``import pytest`` (target <= 0.1 s).
- ``pytest`` on one plain test in a scratch folder where approxkit is installed (its plugins
  load), and the same in a venv with every other package of this one but not approxkit (target:
  within 0.1 s; the difference is taken per round).
- In-process: ``import approxkit``, ``import robotics``, ``import approxkit.explore`` (what the
  ``profile``, ``report`` and ``verify`` commands load first) and ``import robotics.fleets.safety``
  (what ``robotics.verify`` and ``approxkit verify`` need).
- ``--before REF``: the same with the code of commit REF (a throwaway worktree first on
  PYTHONPATH, ahead of the editable install), in the same rounds, so the savings are paired.
- ``--jit`` instead (result ``startup_jit``): what the first ``robotics.astar`` call costs, in
  process: importing the planner (numba and the kernels), then the first call with numba's
  on-disk cache warm (``cache=True``: the kernels are loaded) and cold (an empty
  ``NUMBA_CACHE_DIR``: they are compiled, as on a fresh clone).

Run: ``.venv/bin/python benchmarks/startup.py --before 8c337b4`` (the venv without approxkit
is made once, in ``--peer-venv``, from this venv's ``pip freeze``; ``--quick``: 3 rounds).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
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
w, c = time.perf_counter(), time.process_time()
{statement}
sys.stdout.write(f"{{time.perf_counter() - w!r}} {{time.process_time() - c!r}}")
"""
TEST_FILE = "def test_plain():\n    assert 1 + 1 == 2\n"
PYTEST_GAP = "pytest session: installed - without approxkit"
TARGETS = {
    "approxkit --help": "<= 0.3 s",
    "import both pytest plugins": "<= 0.1 s",
    PYTEST_GAP: "<= 0.1 s",
}


class Clock:
    """Wall seconds measured so far. `interleaved` reads it as its timer and each measurement
    adds what it measured (an in-process time counts, not the process around it); CPU seconds
    are kept beside, per measurement, in the same order."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.cpu: dict[str, list[float]] = {}

    def __call__(self) -> float:
        return self.seconds

    def add(self, name: str, wall: float, cpu: float) -> None:
        self.seconds += wall
        self.cpu.setdefault(name, []).append(cpu)


CLOCK = Clock()
Measurement = Callable[[], None]


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def fresh(name: str, argv: list[str], env: dict[str, str], cwd: Path) -> Measurement:
    """A fresh process, timed from outside."""
    def run() -> None:
        w, c = time.perf_counter(), children_cpu()
        subprocess.run(argv, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        CLOCK.add(name, time.perf_counter() - w, children_cpu() - c)
    return run


def inside(name: str, setup: str, statement: str, env: dict[str, str], cwd: Path) -> Measurement:
    """``statement`` in a fresh process after ``setup``, timed in that process."""
    code = IN_PROCESS.format(setup=setup, statement=statement)

    def run() -> None:
        out = subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, check=True,
                             capture_output=True, text=True)
        wall, cpu = map(float, out.stdout.split())
        CLOCK.add(name, wall, cpu)
    return run


def peer_venv(path: Path) -> Path:
    """A venv with every package of this one except approxkit (made once, then reused)."""
    python = path / "bin" / "python"
    if python.exists():
        return python
    frozen = subprocess.run([sys.executable, "-m", "pip", "freeze", "--exclude-editable"],
                            check=True, capture_output=True, text=True).stdout
    requirements = [line for line in frozen.splitlines() if line and not line.startswith("#")
                    and not line.lower().startswith("approxkit")]
    subprocess.run([sys.executable, "-m", "venv", str(path)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", *requirements], check=True)
    return python


def code_measurements(prefix: str, env: dict[str, str], project: Path,
                      cli: list[str]) -> dict[str, Measurement]:
    """What depends on approxkit's code: run against this checkout or an older one."""
    pytest = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_plain.py"]
    found = {
        "approxkit --help": ("fresh", [*cli, "--help"]),
        "import both pytest plugins": ("inside", "import pytest", "import " + ", ".join(PLUGINS)),
        "import approxkit": ("inside", "", "import approxkit"),
        "import robotics": ("inside", "", "import robotics"),
        "import approxkit.explore": ("inside", "", "import approxkit.explore"),
        "import robotics.fleets.safety": ("inside", "", "import robotics.fleets.safety"),
        "pytest session, approxkit installed": ("fresh", pytest),
    }
    out: dict[str, Measurement] = {}
    for name, (kind, *spec) in found.items():
        key = prefix + name
        out[key] = (fresh(key, spec[0], env, project) if kind == "fresh"
                    else inside(key, spec[0], spec[1], env, project))
    return out


def measurements(project: Path, peer: Path, before: Path | None) -> dict[str, Measurement]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    approxkit = str(VENV_BIN / "approxkit")
    pytest = [str(peer), "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_plain.py"]
    found = {
        "python -c pass": fresh("python -c pass", [sys.executable, "-c", "pass"], env, project),
        "approxkit --version": fresh("approxkit --version", [approxkit, "--version"], env, project),
        **code_measurements("", env, project, [approxkit]),
        "pytest session, no approxkit": fresh(
            "pytest session, no approxkit", pytest,
            dict(env, VIRTUAL_ENV=str(peer.parent.parent)), project),
    }
    if before is not None:
        old = dict(env, PYTHONPATH=str(before))
        found |= code_measurements("before: ", old, project,
                                   [sys.executable, "-c", "from approxkit.cli import run; run()"])
    return found


ASTAR_SETUP = """
import robotics
grid = robotics.maps.warehouse()
free = [tuple(map(int, c)) for c in zip(*(~grid.blocked).nonzero())]
"""


def jit_measurements(project: Path, scratch: Path) -> dict[str, Measurement]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    call = "robotics.astar(grid, free[0], free[-1])"
    warm = inside("first robotics.astar call, numba cache warm",
                  ASTAR_SETUP + "from robotics.planning import astar", call, env, project)

    def cold() -> None:
        cache = Path(tempfile.mkdtemp(dir=scratch))
        inside("first robotics.astar call, numba cache cold", ASTAR_SETUP
               + "from robotics.planning import astar", call,
               dict(env, NUMBA_CACHE_DIR=str(cache)), project)()
        shutil.rmtree(cache)
    return {
        "import robotics.planning.astar (numba, kernels)": inside(
            "import robotics.planning.astar (numba, kernels)", ASTAR_SETUP,
            "from robotics.planning import astar", env, project),
        "first robotics.astar call, numba cache warm": warm,
        "first robotics.astar call, numba cache cold": cold,
    }


def rows(wall: dict[str, list[float]], cpu: dict[str, list[float]]) -> list[dict[str, object]]:
    """One row per measurement, its before beside it."""
    for samples in (wall, cpu):
        if "pytest session, no approxkit" in samples:
            samples[PYTEST_GAP] = [a - b for a, b in zip(
                samples["pytest session, approxkit installed"],
                samples["pytest session, no approxkit"], strict=True)]
    out = []
    for name in wall:
        if name.startswith("before: "):
            continue
        row: dict[str, object] = {"measurement": name, "wall s": spread(wall[name]),
                                  "CPU s": spread(cpu[name])}
        old = "before: " + name
        if old in wall:
            row |= {"before: wall s": spread(wall[old]), "before: CPU s": spread(cpu[old])}
        row["target (wall)"] = TARGETS.get(name, "")
        out.append(row)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="interleaved rounds (default 10)")
    parser.add_argument("--quick", action="store_true", help=f"{MIN_RUNS} rounds")
    parser.add_argument("--before", metavar="REF", help="also measure the code of commit REF")
    parser.add_argument("--jit", action="store_true",
                        help="measure the first A* call instead (numba cache warm and cold)")
    parser.add_argument("--peer-venv", type=Path, default=Path("/tmp/approxkit-startup-peer"),
                        help="the venv without approxkit (made once; default %(default)s)")
    args = parser.parse_args()
    runs = MIN_RUNS if args.quick else args.runs
    scratch = Path(tempfile.mkdtemp(prefix="approxkit-startup-"))
    project = scratch / "project"
    project.mkdir()
    (project / "test_plain.py").write_text(TEST_FILE)
    before = scratch / "before" if args.before else None
    if before is not None:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(before),
                        args.before], check=True, capture_output=True)
    try:
        fns = (jit_measurements(project, scratch) if args.jit
               else measurements(project, peer_venv(args.peer_venv), before))
        for fn in fns.values():  # warm up: bytecode and numba caches written, files cached
            fn()
        CLOCK.cpu.clear()
        wall = interleaved(fns, runs=runs, timer=CLOCK)
    finally:
        if before is not None:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(before)],
                           check=False, capture_output=True)
        shutil.rmtree(scratch, ignore_errors=True)
    table = rows(wall, dict(CLOCK.cpu))
    for row in table:
        cells = [f"{row['measurement']:<46}"]
        for column in ("wall s", "CPU s", "before: wall s", "before: CPU s"):
            value = row.get(column)
            cells.append(f"{column} {value['median']:.3f}" if isinstance(value, dict) else "")
        print("  ".join(cells), row["target (wall)"])
    print(f"[{runs} interleaved rounds; load average {os.getloadavg()[0]:.1f}]")
    formats = {c: ".3f" for c in ("wall s", "CPU s", "before: wall s", "before: CPU s")}
    path = record("startup_jit" if args.jit else "startup", table, {"formats": formats, "before": args.before, "rounds": runs})
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

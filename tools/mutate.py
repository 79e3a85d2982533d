"""Mutation testing (mutmut 3) of the modules where a silent bug costs most: ``make mutate``.

Each suite mutates a few modules and runs only the tests written for them, in a scratch copy
of the repository (``.mutants/<suite>/``, so the checkout is never touched), and writes its
score and survivors to ``.mutants/<suite>.json``. mutmut 3 mutates through trampolines, so it
skips functions under a decorator (other than staticmethod/classmethod): numba kernels and
``@ak.approximable`` functions are not mutated (docs/testing.md, "Mutation testing").

Run: ``.venv/bin/python tools/mutate.py [SUITE ...] [--jobs N] [--fresh]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from equivalents import judge

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / ".mutants"
MUTMUT = Path(sys.executable).parent / "mutmut"
COPIED = ("approxkit", "energy", "robotics", "tests", "pyproject.toml")

#: suite -> (modules to mutate, the tests that exercise them)
SUITES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "knobs": (("approxkit/knobs.py", "approxkit/perforation.py"),
              ("tests/approxkit/test_knobs.py", "tests/approxkit/test_perforation.py",
               "tests/approxkit/test_perforation_fast.py")),
    "approximable": (("approxkit/approximable.py",),
                     ("tests/approxkit/test_approximable.py", "tests/approxkit/test_native_api.py")),
    "runtime": (("approxkit/runtime.py",),
                ("tests/approxkit/test_config.py", "tests/approxkit/test_perforation.py",
                 "tests/approxkit/test_native_api.py", "tests/approxkit/test_memo_precision.py",
                 "tests/approxkit/test_approximable.py")),
    "store": (("approxkit/explore/store.py", "approxkit/explore/explorer.py"),
              ("tests/approxkit/test_store.py", "tests/approxkit/test_explore.py",
               "tests/approxkit/test_search.py")),
    "astar": (("robotics/planning/astar.py",), ("tests/robotics/test_astar.py",)),
    "conflicts": (("robotics/fleets/conflicts.py",),
                  ("tests/robotics/test_conflicts.py", "tests/robotics/test_has_conflicts.py")),
    "repair": (("robotics/fleets/repair.py",),
               ("tests/robotics/test_fleet.py", "tests/robotics/test_fleet_scale.py",
                "tests/robotics/test_tasks.py", "tests/robotics/test_lazy_repair.py")),
    "safety": (("robotics/fleets/safety.py",), ("tests/robotics/test_safety.py",)),
}


def prepare(suite: str, fresh: bool) -> Path:
    """A scratch copy of the repository with a setup.cfg that scopes mutmut to the suite."""
    work = WORK / suite
    if fresh and work.exists():
        shutil.rmtree(work)
    if not work.exists():
        ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", ".hypothesis")
        for name in COPIED:
            src = ROOT / name
            if src.is_dir():
                shutil.copytree(src, work / name, ignore=ignore)
            else:
                work.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, work / name)
    modules, tests = SUITES[suite]
    lines = ["[mutmut]", "source_paths =", "    approxkit", "    energy", "    robotics",
             "only_mutate =", *(f"    {m}" for m in modules),
             "pytest_add_cli_args_test_selection =", *(f"    {t}" for t in tests),
             "pytest_add_cli_args =", "    -p", "    no:cacheprovider",
             "also_copy =", "    tests", "    pyproject.toml"]
    (work / "setup.cfg").write_text("\n".join(lines) + "\n")
    return work


def survivors(work: Path) -> list[str]:
    out = subprocess.run([str(MUTMUT), "results"], cwd=work, capture_output=True, text=True)
    return [line.split(":")[0].strip() for line in out.stdout.splitlines()
            if line.strip().endswith(": survived")]


#: prints {mutant: diff} for the mutant names on stdin (run in a suite's scratch copy)
_DIFFS = ("import json, sys\nfrom mutmut.mutation.diff_apply import find_mutant, get_diff_for_mutant\n"
          "print(json.dumps({n: get_diff_for_mutant(n, path=find_mutant(n).path) for n in json.load(sys.stdin)}))")


def equivalents(work: Path, names: list[str]) -> dict[str, str]:
    """The survivors judged equivalent (tools/equivalents.py): mutant -> why."""
    out = subprocess.run([sys.executable, "-c", _DIFFS], cwd=work, input=json.dumps(names),
                         capture_output=True, text=True, check=True)
    diffs: dict[str, str] = json.loads(out.stdout)
    return {name: reason for name, diff in diffs.items() if (reason := judge(name, diff))}


def scored(result: dict[str, object], work: Path) -> dict[str, object]:
    """``result`` with its equivalent survivors and the score over the others."""
    names = survivors(work)
    equivalent = equivalents(work, names)
    killed = int(result["killed"]) + int(result.get("timeout", 0))  # type: ignore[call-overload]
    # a "suspicious" mutant (its tests died of a signal) is not counted as caught
    counted = killed + len(names) - len(equivalent) + int(result.get("suspicious", 0))  # type: ignore[call-overload]
    return {**result, "score": round(killed / counted, 3) if counted else None,
            "equivalent": equivalent, "survivors": [n for n in names if n not in equivalent]}


def run(suite: str, jobs: int, fresh: bool) -> dict[str, object]:
    work = prepare(suite, fresh)
    # mutmut forks a worker per mutant; numba's OpenMP layer, once used, kills a forked child
    # that runs a parallel kernel (SIGTERM, "suspicious" in mutmut): use the fork-safe layer
    env = {**os.environ, "HYPOTHESIS_PROFILE": "mutate", "NUMBA_THREADING_LAYER": "workqueue"}
    t0 = time.perf_counter()
    proc = subprocess.run([str(MUTMUT), "run", "--max-children", str(jobs)], cwd=work, env=env,
                          capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    (WORK / f"{suite}.log").write_text(proc.stdout + proc.stderr)
    subprocess.run([str(MUTMUT), "export-cicd-stats"], cwd=work, capture_output=True)
    stats_file = work / "mutants" / "mutmut-cicd-stats.json"
    if proc.returncode != 0 or not stats_file.exists():
        raise SystemExit(f"mutmut failed for {suite} (exit {proc.returncode}); see "
                         f"{WORK / f'{suite}.log'}")
    stats = json.loads(stats_file.read_text())
    result = scored({"suite": suite, "modules": SUITES[suite][0], "tests": SUITES[suite][1],
                     "seconds": round(seconds, 1), "jobs": jobs, **stats}, work)
    (WORK / f"{suite}.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def rejudge(suite: str) -> dict[str, object]:
    """The last result of ``suite`` judged again (after tools/equivalents.py changed)."""
    path = WORK / f"{suite}.json"
    result = scored(json.loads(path.read_text()), WORK / suite)
    path.write_text(json.dumps(result, indent=1) + "\n")
    return result


def table() -> str:
    """The markdown table of every suite's last result (for docs/testing.md)."""
    lines = ["| suite | modules | mutants | killed | survived | equivalent | timeout | no tests | score | minutes |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for suite in SUITES:
        path = WORK / f"{suite}.json"
        if not path.exists():
            lines.append(f"| {suite} | {', '.join(f'`{m}`' for m in SUITES[suite][0])} | not run |"
                         " | | | | | | |")
            continue
        r = json.loads(path.read_text())
        score = "–" if r["score"] is None else f"{r['score']:.1%}".replace("%", " %")
        lines.append(f"| {suite} | {', '.join(f'`{m}`' for m in r['modules'])} | {r['total']} | "
                     f"{r['killed']} | {len(r['survivors'])} | {len(r.get('equivalent', {}))} | {r.get('timeout', 0)} | "
                     f"{r.get('no_tests', 0)} | {score} | {r['seconds'] / 60:.1f} |")
    return "\n".join(lines)


def equivalent_list() -> str:
    """The equivalent survivors of every suite's last result, counted by module and reason."""
    lines = []
    for suite in SUITES:
        path = WORK / f"{suite}.json"
        if not path.exists():
            continue
        counts: dict[tuple[str, str], int] = {}
        for name, reason in json.loads(path.read_text()).get("equivalent", {}).items():
            module = name.split(".x", 1)[0]
            counts[module, reason] = counts.get((module, reason), 0) + 1
        lines += [f"- {suite}, `{module}` ({n}): {reason}" for (module, reason), n in sorted(counts.items())]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suites", nargs="*", choices=[*SUITES, []], default=[])
    parser.add_argument("--jobs", type=int, default=2, help="mutants tested at once")
    parser.add_argument("--fresh", action="store_true", help="forget earlier results")
    parser.add_argument("--table", action="store_true", help="print the last results as markdown")
    parser.add_argument("--rejudge", action="store_true",
                        help="judge the last survivors again (tools/equivalents.py) without a rerun")
    args = parser.parse_args()
    if args.table:
        print(table(), equivalent_list(), sep="\n\n")
        return
    if args.rejudge:
        for suite in args.suites or [s for s in SUITES if (WORK / f"{s}.json").exists()]:
            r = rejudge(suite)
            print(f"{suite:13} equivalent {len(r['equivalent']):4}  survived {len(r['survivors']):4}  "
                  f"score {r['score']}", flush=True)
        return
    failed = []
    for suite in args.suites or SUITES:
        try:
            r = run(suite, args.jobs, args.fresh)
        except SystemExit as exc:  # go on with the other suites; say which failed at the end
            print(exc, flush=True)
            failed.append(suite)
            continue
        print(f"{suite:13} killed {r['killed']:4}  survived {len(r['survivors']):4}  "
              f"equivalent {len(r['equivalent']):4}  "
              f"no tests {r.get('no_tests', 0):3}  timeout {r.get('timeout', 0):3}  "
              f"suspicious {r.get('suspicious', 0):3}  "
              f"score {r['score']}  {r['seconds']:.0f} s", flush=True)
    if failed:
        sys.exit(f"mutmut failed for: {', '.join(failed)}")


if __name__ == "__main__":
    main()

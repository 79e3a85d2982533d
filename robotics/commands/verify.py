"""``approxkit verify WORKLOAD --config CFG [--json PATH]``: the fleet-safety verdict on one config.

Runs every constraint of the workload under the config; a `FleetSafety` constraint prints its
full report (induced conflicts, the exact plans' own conflicts, the collision bound). Exit 0
when every constraint accepts, 1 when one rejects, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json

import approxkit as ak
from approxkit.cli import EXIT_OK, EXIT_REJECTED, Command, output_path

SERIAL_SHARD = 32  # scenarios per progress step when verifying a drawn family in this process
DEFAULT_SCENE = "warehouse"  # the scene of a drawn family (--scenarios) when --scene is not given
FAMILY_OPTIONS = ("scene", "robots", "seed")  # options that only shape a drawn family


def _configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("workload", metavar="WORKLOAD", help="module:attribute naming an ak.Workload")
    parser.add_argument("--config", required=True, metavar="CFG",
                        help="the config: a JSON file or inline JSON {site: knob}")
    parser.add_argument("--json", metavar="PATH", type=output_path, help="also write the report as JSON")
    parser.add_argument("--max-listed", type=int, default=20, metavar="N",
                        help="conflicts listed in the table (default 20; the JSON lists all)")
    parser.add_argument("--scenarios", type=int, metavar="N",
                        help="verify a fresh seeded family of N scenarios instead of the "
                             "workload's own set (each shard drawn on the worker that checks it)")
    parser.add_argument("--scene", metavar="SCENE",
                        help="with --scenarios: warehouse (default), room, large-warehouse")
    parser.add_argument("--robots", default=None, metavar="K,..",
                        help="with --scenarios: fleet sizes to cycle through (default per scene: "
                             "2,3,4,5,6; room 2,4, its robots meet in pairs)")
    parser.add_argument("--seed", type=int, metavar="N",
                        help="with --scenarios: the family's seed (default 0)")
    parser.add_argument("--executor", metavar="SPEC",
                        help="where fleet verification runs, in shards: serial (default), "
                             "processes:N, local (a fresh Dask LocalCluster), local:N, "
                             "dask://HOST:PORT (a running Dask scheduler)")


def _run(args: argparse.Namespace) -> int:
    import sys

    from rich.console import Console

    from approxkit.explore import ExecutorSpec, load_workload, open_executor
    from approxkit.explore import describe_executor as describe
    from robotics.commands.render import safety_table
    from robotics.fleets.safety import DEFAULT_SHARD, FleetSafety, verify_family
    from robotics.progress import counting_bar

    spec = ExecutorSpec.parse(args.executor)  # checked first; opened once the input is valid
    _check_counts(args)
    workload = load_workload(args.workload)
    config = ak.Config.from_json(args.config).validate()
    if not workload.constraints:
        raise ak.ApproxkitError(f"workload {args.workload!r} has no constraints to verify; "
                             "allowed: a workload with e.g. robotics.FleetSafety among its constraints")
    console = Console()
    results = []
    with open_executor(spec) as executor:
        if executor is not None:
            print(f"approxkit: fleet verification on {describe(executor)}; other constraints "
                  "checked on this machine", file=sys.stderr)
        for constraint in workload.constraints:
            if isinstance(constraint, FleetSafety):
                with counting_bar("verifying fleet scenarios") as progress:
                    report = (constraint.report(config, executor=executor, progress=progress)
                              if args.scenarios is None else
                              verify_family(config, args.scene or DEFAULT_SCENE, args.scenarios,
                                            robots=_fleet_sizes(args.robots),
                                            seed=args.seed or 0,
                                            kinds=constraint.kinds, clearance=constraint.clearance,
                                            variant=constraint.variant, executor=executor,
                                            shard_size=DEFAULT_SHARD if executor else SERIAL_SHARD,
                                            progress=progress))
                console.print(safety_table(report, args.max_listed))
                results.append({"constraint": "FleetSafety", **report.to_dict(max_conflicts=None)})
            else:
                verdict = constraint(config)
                name = getattr(constraint, "__name__", type(constraint).__name__)
                console.print(f"{name}: {'accepted' if verdict.accepted else 'REJECTED'}"
                              f"{_evidence(verdict.evidence)}", markup=False)
                results.append({"constraint": name, "accepted": verdict.accepted,
                                "evidence": verdict.evidence})
    accepted = all(r["accepted"] for r in results)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"schema": 1, "workload": args.workload,
                                         "config": config.to_dict(), "accepted": accepted,
                                         "constraints": results}, indent=2))
    console.print(f"[bold]{'accepted' if accepted else 'REJECTED'}[/bold]: {config}")
    return EXIT_OK if accepted else EXIT_REJECTED


def _evidence(evidence: object) -> str:
    """A constraint's evidence as words: ``; fleets: 3, induced conflicts: 2`` (no dict repr)."""
    if isinstance(evidence, dict):
        items = [f"{k}: {v}" for k, v in evidence.items() if v is not None]
        return "; " + ", ".join(items) if items else ""
    return f"; {evidence}" if evidence else ""


def _check_counts(args: argparse.Namespace) -> None:
    """A verdict needs evidence: at least one scenario; fleets the scene can hold."""
    if args.max_listed < 0:
        raise ak.ApproxkitError(f"--max-listed {args.max_listed} is not allowed; allowed: 0 or more")
    if args.scenarios is None:
        given = [f"--{name}" for name in FAMILY_OPTIONS if getattr(args, name) is not None]
        if given:
            raise ak.ApproxkitError(f"{given[0]} is only used with --scenarios N (a fresh family "
                                    "of N scenarios); allowed: add --scenarios N, or leave "
                                    f"{given[0]} out to verify the workload's own scenarios")
        return
    if args.scenarios < 1:
        raise ak.ApproxkitError(f"--scenarios {args.scenarios} is not allowed; allowed: 1 or more "
                                "(a safety verdict needs at least one scenario)")
    from robotics.fleets.scenarios import SCENES

    scene = args.scene or DEFAULT_SCENE
    if scene in SCENES:
        room = len(SCENES[scene]().free_cells()) // 2  # a start and a goal per robot
        too_many = [k for k in _fleet_sizes(args.robots) or () if k > room]
        if too_many:
            raise ak.ApproxkitError(f"--robots {too_many[0]} is more than the {scene} scene "
                                    f"holds; allowed: 1 to {room}")


def _fleet_sizes(text: str | None) -> tuple[int, ...] | None:
    if text is None:
        return None  # the scene's own default
    try:
        sizes = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise ak.ApproxkitError(f"--robots {text!r} is not a list of fleet sizes; expected e.g. 2,3,4") from None
    if any(k < 1 for k in sizes):
        raise ak.ApproxkitError(f"--robots {text!r} is not allowed; allowed: fleet sizes of 1 or more")
    return sizes


command = Command("verify", _configure, _run)

"""The fleet-safety verifier: every conflict found, induced separated from baseline, verdicts."""

import itertools
import json
import os
import subprocess
import sys

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics.fleets.fleet import plan_fleet
from robotics.fleets.safety import collision_upper_bound, verify, verify_scenario
from robotics.fleets.scenarios import family, paper_room_case, paper_warehouse_case
from robotics.planning.astar import NEIGHBOURS, OPEN_SCAN
from robotics.testing import fleets

COLLIDING = ak.Config({OPEN_SCAN: "modulo:0.75"})


def brute_force_vertex_swap(paths):
    """Every vertex and swap conflict by checking each pair of robots at each time step, as
    (kind, robots, t, cells): a conflict is the same one only if all four agree."""
    horizon = max(len(p) for p in paths.values())
    at = {n: (lambda t, p=p: p[min(t, len(p) - 1)]) for n, p in paths.items()}
    found = set()
    for a, b in itertools.combinations(sorted(paths), 2):
        for t in range(horizon):
            if at[a](t) == at[b](t):
                found.add(("vertex", (a, b), t, (at[a](t), at[b](t))))
            if t + 1 < horizon and at[a](t) == at[b](t + 1) and at[a](t + 1) == at[b](t) and at[a](t) != at[a](t + 1):
                found.add(("swap", (a, b), t, (at[a](t), at[a](t + 1))))
    return found


@settings(max_examples=40)
@given(fleets(max_robots=4), st.sampled_from([0.5, 0.75, 0.88]))
def test_verifier_finds_every_conflict_brute_force_finds(scenario, rate):
    config = ak.Config({OPEN_SCAN: ak.Modulo(rate)})
    verdict = verify_scenario(config, scenario, variant="textbook")
    assume(not verdict.failed)  # a lost path has no conflicts to compare (0 of 100 examples)
    approx = plan_fleet(scenario.grid, scenario.robots, config=config, variant="textbook").paths
    exact = plan_fleet(scenario.grid, scenario.robots, variant="textbook").paths
    truth_approx, truth_exact = brute_force_vertex_swap(approx), brute_force_vertex_swap(exact)
    assert {(c.kind, c.robots, c.t, c.cells) for c in verdict.baseline} == truth_exact
    assert {(c.kind, c.robots, c.t, c.cells) for c in verdict.induced} == truth_approx - truth_exact


@pytest.fixture(scope="module")
def room_family():
    return family("room", 40, seed=5)


def test_a_colliding_config_is_rejected_and_exact_accepted(room_family):
    rejected = verify(COLLIDING, room_family.scenarios, variant="textbook")
    assert not rejected.accepted and rejected.n_colliding > 0
    assert all(sc.conflict.kind in ("vertex", "swap") for sc in rejected.conflicts)
    accepted = verify(ak.Config({OPEN_SCAN: "exact"}), room_family.scenarios, variant="textbook")
    assert accepted.accepted and accepted.n_colliding == 0 and not accepted.conflicts
    # the exact family is exact-safe by construction: nothing is a baseline conflict
    assert not accepted.baseline_conflicts
    assert accepted.collision_rate_upper95 == pytest.approx(1 - 0.05 ** (1 / accepted.n_scenarios))


def test_lost_paths_reject_a_config_even_without_collisions(room_family):
    report = verify(ak.Config({NEIGHBOURS: "modulo:0.8"}), room_family.scenarios[:5], variant="tuned")
    assert report.failures and not report.accepted


def test_verdict_does_not_depend_on_sharding(room_family):
    from concurrent.futures import ThreadPoolExecutor

    serial = verify(COLLIDING, room_family.scenarios, variant="textbook")
    with ThreadPoolExecutor(3) as pool:
        sharded = verify(COLLIDING, room_family.scenarios, variant="textbook", executor=pool, shard_size=7)
    assert sharded.to_dict(None) == serial.to_dict(None)


@given(st.integers(1, 2000), st.data())
def test_upper_bound_is_the_exact_clopper_pearson_bound(n, data):
    k = data.draw(st.integers(0, n))
    bound = collision_upper_bound(k, n)
    if k == n:
        assert bound == 1.0
        return
    from scipy import stats
    # at the bound, seeing k or fewer collisions has probability 5 %
    assert stats.binom.cdf(k, n, bound) == pytest.approx(0.05, abs=1e-6)
    assert k / n <= bound <= 1


def test_families_are_seeded_exact_safe_and_shard_independent():
    a = family("warehouse", 12, seed=9)
    b = family("warehouse", 12, seed=9)
    assert [s.robots for s in a.scenarios] == [s.robots for s in b.scenarios]
    assert a.drawn >= len(a.scenarios) == 12
    head = family("warehouse", 5, seed=9)
    assert [s.robots for s in head.scenarios] == [s.robots for s in a.scenarios[:5]]
    for s in a.scenarios:
        for variant in ("tuned", "textbook"):
            assert not plan_fleet(s.grid, s.robots, variant=variant).conflicts()


def test_the_paper_cases_have_the_papers_cells():
    warehouse, room = paper_warehouse_case(), paper_room_case()
    assert [(r.start, r.goal) for r in warehouse.robots] == [((4, 5), (19, 21)), ((7, 2), (19, 14))]
    assert [r.waypoints[0] for r in room.robots] == [(10, 12), (11, 12)]
    assert all(r.dwell > 0 for r in room.robots)


def run_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "approxkit", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "COLUMNS": "160"})


def test_verify_cli_exit_codes_and_json(tmp_path):
    colliding = tmp_path / "colliding.json"
    colliding.write_text(COLLIDING.to_json())
    out = tmp_path / "report.json"
    result = run_cli("verify", "robotics.workloads:fleet", "--config", str(colliding), "--json", str(out), cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert "REJECTED" in result.stdout
    report = json.loads(out.read_text())
    assert report["accepted"] is False and report["constraints"][0]["n_colliding"] > 0
    exact = run_cli("verify", "robotics.workloads:fleet", "--config", json.dumps({OPEN_SCAN: "exact"}), cwd=tmp_path)
    assert exact.returncode == 0, exact.stderr
    bad = run_cli("verify", "robotics.workloads:fleet", "--config", json.dumps({OPEN_SCAN: "modulo:1.5"}), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "out of range" in bad.stderr


def test_fleet_safety_evidence_is_summarised_in_the_study_table(room_family):
    from approxkit.render.table import _short
    from robotics.fleets.safety import FleetSafety

    verdict = FleetSafety(room_family.scenarios, variant="textbook")(COLLIDING)
    assert not verdict.accepted
    assert verdict.evidence["n_colliding"] > 0
    assert _short(verdict.evidence).startswith("REJECTED: ")
    assert json.loads(json.dumps(verdict.evidence)) == verdict.evidence  # JSON-able for the store


def test_families_drawn_on_the_workers_give_the_same_report():
    from concurrent.futures import ProcessPoolExecutor

    from robotics.fleets.safety import verify_family

    drawn = family("room", 60, robots=(2, 4), seed=3)
    here = verify(COLLIDING, drawn.scenarios, variant="textbook")
    serial = verify_family(COLLIDING, "room", 60, robots=(2, 4), seed=3, variant="textbook", shard_size=7)
    with ProcessPoolExecutor(2) as pool:
        remote = verify_family(COLLIDING, "room", 60, robots=(2, 4), seed=3, variant="textbook",
                               executor=pool, shard_size=16)
    assert serial.to_dict(None) == remote.to_dict(None)
    family_only = {"requested", "drawn", "drawing"}
    assert ({k: v for k, v in here.to_dict(None).items() if k not in family_only}
            == {k: v for k, v in remote.to_dict(None).items() if k not in family_only})
    assert remote.n_scenarios == 60 and not remote.accepted
    assert (remote.requested, remote.drawn) == (60, drawn.drawn) and here.drawn is None


def test_verify_cli_on_a_fresh_family(tmp_path):
    out = tmp_path / "family.json"
    result = run_cli("verify", "robotics.workloads:fleet", "--config", COLLIDING.to_json(indent=None),
                     "--scenarios", "80", "--scene", "room", "--robots", "2,4", "--seed", "3",
                     "--executor", "processes:2", "--json", str(out), cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    report = json.loads(out.read_text())["constraints"][0]
    assert report["n_scenarios"] == 80 and report["n_colliding"] > 0
    bad = run_cli("verify", "robotics.workloads:fleet", "--config", "{}", "--scenarios", "5",
                  "--robots", "0", cwd=tmp_path)
    assert bad.returncode == 2 and "robots" in bad.stderr

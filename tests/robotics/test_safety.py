"""The fleet-safety verifier: every conflict found, induced separated from baseline, verdicts."""

import itertools
import json
import math
import os
import subprocess
import sys
from dataclasses import replace

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics import Conflict, OptionError
from robotics.fleets.fleet import plan_fleet
from robotics.fleets.safety import (
    ScenarioConflict,
    ScenarioVerdict,
    collision_upper_bound,
    report_of,
    shards,
    verify,
    verify_family,
    verify_scenario,
)
from robotics.fleets.scenarios import MAX_DRAWS, family, paper_room_case, paper_warehouse_case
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


# -- the report: verdict, counts, bound and words, from hand-made per-scenario verdicts ---------
def upper_bound_by_root(k, n, confidence=0.95):
    """The Clopper-Pearson bound from its definition: the p at which k or fewer collisions in n
    scenarios have probability 1 - confidence (the binomial tail summed term by term)."""
    from scipy.optimize import brentq

    def tail(p):
        return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))

    return brentq(lambda p: tail(p) - (1 - confidence), k / n, 1.0, xtol=1e-14)


def conflict(kind, t, a="a", b="b"):
    return Conflict(kind, (a, b), t, ((t, 0), (t, 1)))


def hand_made_verdicts():
    return [
        ScenarioVerdict("s0", induced=(conflict("vertex", 1), conflict("swap", 2)), baseline=()),
        ScenarioVerdict("s1", induced=(), baseline=(conflict("vertex", 3, "c", "d"),)),
        ScenarioVerdict("s2", induced=(), baseline=(), failed=("robot 'a': no path",)),
        ScenarioVerdict("s3", induced=(conflict("vertex", 4, "b", "c"),), baseline=()),
        ScenarioVerdict("s4", induced=(), baseline=()),
    ]


def test_report_of_counts_every_verdict_and_words_it():
    verdicts = hand_made_verdicts()
    report = report_of(COLLIDING, verdicts, kinds=("vertex", "swap", "edge"))
    assert report.accepted is False
    assert report.conflicts == (ScenarioConflict("s0", conflict("vertex", 1)),
                                ScenarioConflict("s0", conflict("swap", 2)),
                                ScenarioConflict("s3", conflict("vertex", 4, "b", "c")))
    assert report.baseline_conflicts == (ScenarioConflict("s1", conflict("vertex", 3, "c", "d")),)
    assert report.failures == (("s2", "robot 'a': no path"),)
    assert (report.n_scenarios, report.n_colliding, report.collision_rate) == (5, 2, 0.4)
    bound = upper_bound_by_root(2, 5)
    assert report.collision_rate_upper95 == pytest.approx(bound, abs=1e-9)
    assert report.config == str(COLLIDING) and report.kinds == ("vertex", "swap", "edge")
    assert report.details == tuple(verdicts)
    assert report.summary() == (
        f"REJECTED: 2 of 5 scenarios collide under the approximation (3 induced conflicts); "
        f"collision probability <= {bound:.3%} at 95% confidence; 1 scenario could not be "
        "planned under it; the exact plans already have 1 conflict")
    one = report_of(COLLIDING, verdicts[3:4])
    assert one.summary() == (
        "REJECTED: 1 of 1 scenario collides under the approximation (1 induced conflict); "
        "collision probability <= 100.000% at 95% confidence")
    assert one.kinds == ("vertex", "swap")  # the default kinds


def test_a_report_is_accepted_only_without_induced_conflicts_and_failures():
    verdicts = hand_made_verdicts()
    clean = report_of(COLLIDING, [verdicts[1], verdicts[4]])
    assert clean.accepted is True and clean.n_colliding == 0 and clean.collision_rate == 0
    assert clean.collision_rate_upper95 == pytest.approx(1 - 0.05 ** (1 / 2), abs=1e-12)
    assert clean.summary() == (
        "accepted: 0 of 2 scenarios collide under the approximation (0 induced conflicts); "
        f"collision probability <= {1 - 0.05 ** 0.5:.3%} at 95% confidence; the exact plans "
        "already have 1 conflict")
    assert report_of(COLLIDING, verdicts[2:3]).accepted is False  # a failure alone rejects
    assert report_of(COLLIDING, verdicts[3:4]).accepted is False  # an induced conflict alone
    empty = report_of(COLLIDING, [])
    assert empty.accepted and empty.n_scenarios == 0 and empty.collision_rate == 0.0
    assert empty.collision_rate_upper95 == 1.0


def test_report_as_dict_caps_the_lists_but_not_the_counts():
    report = report_of(COLLIDING, hand_made_verdicts(), kinds=("vertex", "swap"))
    listed = [{"scenario": "s0", "kind": "vertex", "robots": ["a", "b"], "t": 1,
               "cells": [[1, 0], [1, 1]]},
              {"scenario": "s0", "kind": "swap", "robots": ["a", "b"], "t": 2,
               "cells": [[2, 0], [2, 1]]},
              {"scenario": "s3", "kind": "vertex", "robots": ["b", "c"], "t": 4,
               "cells": [[4, 0], [4, 1]]}]
    baseline = [{"scenario": "s1", "kind": "vertex", "robots": ["c", "d"], "t": 3,
                 "cells": [[3, 0], [3, 1]]}]
    whole = {
        "accepted": False, "summary": report.summary(), "config": str(COLLIDING),
        "n_scenarios": 5, "n_colliding": 2, "collision_rate": 0.4,
        "collision_rate_upper95": report.collision_rate_upper95, "n_conflicts": 3,
        "conflicts": listed, "n_baseline_conflicts": 1, "baseline_conflicts": baseline,
        "failures": [{"scenario": "s2", "error": "robot 'a': no path"}],
        "kinds": ["vertex", "swap"], "requested": None, "drawn": None, "drawing": "",
    }
    assert report.to_dict(None) == whole
    assert report.to_dict(1) == {**whole, "conflicts": listed[:1]}
    assert report.to_dict(0) == {**whole, "conflicts": [], "baseline_conflicts": [], "failures": []}
    assert report.to_dict() == whole  # at most 50 listed by default
    assert json.loads(json.dumps(whole)) == whole
    assert str(report.conflicts[2]) == (
        "s3: vertex conflict between 'b' and 'c' at t=4, cells (4, 0), (4, 1)")


def test_drawing_says_how_a_family_got_its_scenarios():
    report = report_of(COLLIDING, hand_made_verdicts()[:3])
    assert report.drawing() == ""
    assert replace(report, requested=3).drawing() == ""  # both numbers are needed
    assert replace(report, drawn=3).drawing() == ""
    assert replace(report, requested=3, drawn=3).drawing() == (
        "asked for 3 scenarios, all kept: their exact plans are collision-free")
    assert replace(report, requested=3, drawn=4).drawing() == (
        "asked for 3 scenarios; drew 4 and kept the 3 whose exact plans are collision-free: "
        "1 draw already collided when planned exactly, and only collisions the approximation "
        "adds are counted")
    assert replace(report, requested=5, drawn=1203).drawing() == (
        "asked for 5 scenarios; drew 1,203 and kept the 3 whose exact plans are collision-free: "
        "1,200 draws already collided when planned exactly, and only collisions the "
        f"approximation adds are counted. 2 scenarios left out, with no collision-free draw in "
        f"{MAX_DRAWS} tries (smaller fleets, --robots, keep more)")
    assert replace(report, requested=5, drawn=1203).to_dict()["drawing"].startswith("asked for 5")


@given(st.integers(1, 60), st.data(), st.sampled_from([0.9, 0.95, 0.99]))
def test_upper_bound_solves_the_binomial_tail_at_any_confidence(n, data, confidence):
    k = data.draw(st.integers(0, n - 1))
    bound = collision_upper_bound(k, n, confidence)
    assert bound == pytest.approx(upper_bound_by_root(k, n, confidence), abs=1e-9)
    if k == 0:  # the closed form ("rule of three" ~3/n at 95 %)
        assert bound == pytest.approx(1 - (1 - confidence) ** (1 / n), abs=1e-12)
    assert collision_upper_bound(k, n) == pytest.approx(upper_bound_by_root(k, n), abs=1e-9)


def test_upper_bound_of_no_evidence_or_all_collisions_is_one():
    assert collision_upper_bound(0, 0) == 1.0
    assert collision_upper_bound(0, -3) == 1.0
    assert collision_upper_bound(5, 5) == 1.0 and collision_upper_bound(6, 5) == 1.0
    assert collision_upper_bound(4, 5) < 1.0


# -- verify, verify_family and FleetSafety: options, progress, shards ---------------------------
@pytest.fixture(scope="module")
def small_family():
    return family("room", 6, seed=5)


def test_verify_takes_a_dict_validates_it_and_reports_progress(small_family):
    scenarios = small_family.scenarios
    calls = []
    report = verify({OPEN_SCAN: "modulo:0.75"}, scenarios, variant="textbook",
                    progress=lambda done, total: calls.append((done, total)))
    assert calls == [(i, len(scenarios)) for i in range(1, len(scenarios) + 1)]
    assert report.to_dict(None) == verify(COLLIDING, scenarios, variant="textbook").to_dict(None)
    assert report.config == str(COLLIDING)
    with pytest.raises(ak.ConfigError, match="1.5"):
        verify({OPEN_SCAN: "modulo:1.5"}, [])  # checked before any scenario is planned
    assert verify(COLLIDING, []).accepted  # and without a progress callback


def test_verify_with_an_executor_reports_progress_shard_by_shard(small_family):
    from concurrent.futures import ThreadPoolExecutor

    scenarios = small_family.scenarios
    calls = []
    with ThreadPoolExecutor(2) as pool:
        sharded = verify(COLLIDING, scenarios, variant="textbook", executor=pool, shard_size=4,
                         progress=lambda done, total: calls.append((done, total)))
        quiet = verify(COLLIDING, scenarios, variant="textbook", executor=pool, shard_size=4)
    assert sorted(calls) == calls and calls[-1] == (len(scenarios), len(scenarios))
    assert sorted(d for d, _ in calls) in ([4, 6], [2, 6])  # one call per shard of 4 and 2
    serial = verify(COLLIDING, scenarios, variant="textbook")
    assert sharded.to_dict(None) == quiet.to_dict(None) == serial.to_dict(None)
    assert list(shards(list(range(7)), 3)) == [[0, 1, 2], [3, 4, 5], [6]]


def test_verify_passes_kinds_clearance_and_variant_on(small_family):
    scenarios = small_family.scenarios
    wide = verify(COLLIDING, scenarios, variant="textbook", kinds=("vertex",), clearance=1)
    assert wide.kinds == ("vertex",)
    truth = []
    for s in scenarios:
        exact = plan_fleet(s.grid, s.robots, variant="textbook").conflicts(("vertex",), 1)
        approx = plan_fleet(s.grid, s.robots, config=COLLIDING, variant="textbook")
        keys = {(c.kind, c.robots, c.t, c.cells) for c in exact}
        truth += [(s.name, c) for c in approx.conflicts(("vertex",), 1)
                  if (c.kind, c.robots, c.t, c.cells) not in keys]
    assert [(sc.scenario, sc.conflict) for sc in wide.conflicts] == truth
    assert any(c.cells[0] != c.cells[1] for _, c in truth)  # near misses count with clearance 1
    assert verify(COLLIDING, scenarios).accepted  # the tuned planner has no open-list scan


def test_verify_family_checks_n_and_reports_progress_per_shard():
    for bad in (-1, 1.5, True, "3"):
        with pytest.raises(OptionError, match=f"number of scenarios {bad!r} is not allowed"):
            verify_family(COLLIDING, "room", bad)
    with pytest.raises(ak.ConfigError, match="1.5"):
        verify_family({OPEN_SCAN: "modulo:1.5"}, "room", 0)
    calls = []
    report = verify_family({OPEN_SCAN: "modulo:0.75"}, "room", 5, seed=5, variant="textbook",
                           shard_size=2, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(2, 5), (4, 5), (5, 5)]
    drawn = family("room", 5, seed=5)  # the default fleet sizes of the room scene: 2 and 4
    assert [v.scenario for v in report.details] == [s.name for s in drawn.scenarios]
    assert (report.requested, report.drawn, report.n_scenarios) == (5, drawn.drawn, 5)
    assert report.to_dict(None)["conflicts"] == verify(
        COLLIDING, drawn.scenarios, variant="textbook").to_dict(None)["conflicts"]
    raw = verify_family(COLLIDING, "room", 3, seed=5, variant="textbook", exact_safe=False,
                        robots=(4,), kinds=("vertex",), clearance=1)
    assert raw.requested is None and raw.drawn is None and raw.drawing() == ""
    assert raw.kinds == ("vertex",) and raw.n_scenarios == 3
    undrawn = family("room", 3, seed=5, robots=(4,), exact_safe=False)
    assert raw.to_dict(None) == verify(COLLIDING, undrawn.scenarios, variant="textbook",
                                       kinds=("vertex",), clearance=1).to_dict(None)


def test_fleet_safety_shards_partition_the_scenarios_and_combine_to_the_verdict(small_family):
    from robotics.fleets.safety import FleetSafety

    scenarios = small_family.scenarios * 2  # 12
    check = FleetSafety(scenarios, variant="textbook", kinds=("vertex",), clearance=1)
    assert check.__name__ == "FleetSafety"
    for n, sizes in ((1, [12]), (4, [3, 3, 3, 3]), (5, [3, 3, 3, 3]), (7, [2] * 6),
                     (12, [1] * 12), (40, [1] * 12), (0, [12])):
        parts = check.shards(n)
        assert [len(r) for r in parts] == sizes, n
        assert [i for r in parts for i in r] == list(range(12))
    whole = check(COLLIDING)
    combined = check.combine(COLLIDING, [check.check_shard(COLLIDING, r) for r in check.shards(5)])
    assert combined == whole
    assert whole.evidence["kinds"] == ["vertex"] and not whole.accepted
    assert whole.evidence == check.report(COLLIDING).to_dict(max_conflicts=20)
    wide = verify(COLLIDING, scenarios, variant="textbook", kinds=("vertex",), clearance=1)
    assert whole.evidence == wide.to_dict(max_conflicts=20)


def test_fleet_safety_evidence_lists_at_most_twenty_conflicts():
    from robotics.fleets.safety import FleetSafety

    many = [ScenarioVerdict(f"s{i}", (conflict("vertex", i),), ()) for i in range(25)]
    verdict = FleetSafety([]).combine(COLLIDING, [many[:10], many[10:]])
    assert not verdict.accepted
    assert verdict.evidence["n_conflicts"] == 25 and len(verdict.evidence["conflicts"]) == 20
    assert verdict.evidence["conflicts"][19]["scenario"] == "s19"


def test_fleet_safety_uses_its_executor(small_family):
    from concurrent.futures import ThreadPoolExecutor

    from robotics.fleets.safety import FleetSafety

    class Counting(ThreadPoolExecutor):
        submitted = 0

        def submit(self, *args, **kwargs):
            Counting.submitted += 1
            return super().submit(*args, **kwargs)

    with Counting(2) as pool:
        check = FleetSafety(small_family.scenarios, variant="textbook", executor=pool)
        assert check(COLLIDING) == FleetSafety(small_family.scenarios, variant="textbook")(COLLIDING)
        assert Counting.submitted == 1  # one shard of 256
        calls = []
        check.report(COLLIDING, progress=lambda d, t: calls.append((d, t)))
        assert calls == [(6, 6)] and Counting.submitted == 2


def test_a_lost_path_is_a_failure_with_the_planners_words(small_family):
    scenario = small_family.scenarios[0]
    verdict = verify_scenario(ak.Config({NEIGHBOURS: "modulo:0.8"}), scenario)
    assert verdict.scenario == scenario.name and verdict.induced == ()
    assert len(verdict.failed) == 1 and "no path from" in verdict.failed[0]
    assert verdict.baseline == tuple(plan_fleet(scenario.grid, scenario.robots).conflicts())


def test_verify_family_defaults_and_edges():
    exact = ak.Config({NEIGHBOURS: "exact"})
    report = verify_family(exact, "room", 3)  # seed 0, the scene's fleet sizes, the tuned planner
    drawn = family("room", 3, seed=0)
    assert [v.scenario for v in report.details] == [s.name for s in drawn.scenarios]
    assert report.to_dict(None) == replace(verify(exact, drawn.scenarios), requested=3,
                                           drawn=drawn.drawn).to_dict(None)
    assert report.accepted is True
    none = verify_family(COLLIDING, "room", 0)
    assert (none.n_scenarios, none.requested, none.drawn, none.accepted) == (0, 0, 0, True)
    with pytest.raises(OptionError, match="scene 'moon' is unknown"):
        verify_family(COLLIDING, "moon", 3)


def test_verify_family_with_an_executor_reports_progress_per_shard():
    from concurrent.futures import ThreadPoolExecutor

    calls = []
    with ThreadPoolExecutor(2) as pool:
        report = verify_family(COLLIDING, "room", 5, seed=5, variant="textbook", shard_size=2,
                               executor=pool, progress=lambda done, total: calls.append((done, total)))
    assert sorted(calls) == calls and calls[-1] == (5, 5) and len(calls) == 3
    steps = [b - a for (a, _), (b, _) in zip([(0, 5), *calls], calls, strict=False)]
    assert sorted(steps) == [1, 2, 2]  # shards of 2, 2 and 1, in the order they finished
    serial = verify_family(COLLIDING, "room", 5, seed=5, variant="textbook", shard_size=2)
    assert report.to_dict(None) == serial.to_dict(None)


def test_fleet_safety_defaults_are_verifys(small_family):
    from robotics.fleets.safety import FleetSafety

    exact = ak.Config({NEIGHBOURS: "exact"})
    verdict = FleetSafety(small_family.scenarios)(exact)
    assert verdict.accepted is True
    assert verdict.evidence == verify(exact, small_family.scenarios).to_dict(max_conflicts=20)
    check = FleetSafety(small_family.scenarios)
    assert (check.kinds, check.clearance, check.variant, check.executor) == (
        ("vertex", "swap"), 0, "tuned", None)


def test_the_exact_plans_come_from_the_planner_under_test():
    """Where the two exact planners part (equal-cost paths, other ties), the baseline is the one
    of the planner being verified: a robot parked on a cell only the textbook path crosses."""
    from robotics import Robot, Scenario, astar, maps

    grid = maps.random_warehouse(30, 30, seed=0)
    start, goal = (1, 21), (29, 18)
    tuned, textbook = astar(grid, start, goal).cells, astar(grid, start, goal, variant="textbook").cells
    parked = next(c for c in textbook if c not in tuned)
    scenario = Scenario(grid, [Robot("a", start, [goal]), Robot("b", parked, [parked])], name="s")
    exact = ak.Config({OPEN_SCAN: "exact"})
    verdict = verify_scenario(exact, scenario, variant="textbook")
    assert verdict.induced == () and [c.robots for c in verdict.baseline] == [("a", "b")]
    assert verify_scenario(exact, scenario).baseline == ()  # the tuned path passes b by


def test_report_as_dict_lists_fifty_conflicts_by_default():
    many = [ScenarioVerdict(f"s{i}", (conflict("vertex", i),), ()) for i in range(60)]
    listed = report_of(COLLIDING, many).to_dict()
    assert listed["n_conflicts"] == 60 and len(listed["conflicts"]) == 50
    assert listed["conflicts"][-1]["scenario"] == "s49"


def test_the_cheap_check_asks_for_the_kinds_being_verified():
    """b walks ahead of a along a row: following conflicts only, which a check for vertex and
    swap conflicts alone would wave through."""
    from robotics import GridMap, Robot, Scenario

    scenario = Scenario(GridMap.from_ascii("......"),
                        [Robot("a", (0, 0), [(0, 3)]), Robot("b", (0, 1), [(0, 5)])], name="row")
    exact = ak.Config({OPEN_SCAN: "exact"})
    assert verify_scenario(exact, scenario).baseline == ()
    following = verify_scenario(exact, scenario, kinds=("following",)).baseline
    assert [(c.kind, c.t) for c in following] == [("following", 0), ("following", 1), ("following", 2)]

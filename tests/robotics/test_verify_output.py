"""What `approxkit verify` tells its reader: 80 columns, words whole, plurals, drawn vs kept, progress."""

import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

import approxkit as ak
from robotics.fleets.conflicts import Conflict
from robotics.fleets.safety import ScenarioVerdict, report_of, verify, verify_family
from robotics.fleets.scenarios import FLEET_SIZES, MAX_DRAWS, family
from robotics.planning.astar import OPEN_SCAN

COLLIDING = ak.Config({OPEN_SCAN: "modulo:0.75"})
VERTEX = Conflict("vertex", ("r0", "r1"), 3, ((1, 1), (1, 1)))


def run_verify(*args, columns=80):
    return subprocess.run([sys.executable, "-m", "approxkit", "verify", "robotics.workloads:fleet",
                           *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "COLUMNS": str(columns)})


def test_room_with_its_default_fleet_sizes_fits_80_columns_and_explains_the_draws(tmp_path):
    out = tmp_path / "room.json"
    done = run_verify("--config", COLLIDING.to_json(indent=None), "--scenarios", "24", "--scene",
                      "room", "--json", str(out))
    assert done.returncode == 1, done.stderr  # rejected, not a usage error
    lines = done.stdout.splitlines()
    assert max(len(line) for line in lines) <= 80
    text = " ".join(line.strip() for line in lines)
    assert f"config: {OPEN_SCAN}=modulo:0.75" in text  # the config whole, not "modul / o:0.75"
    report = json.loads(out.read_text())["constraints"][0]
    drawn = family("room", 24, robots=FLEET_SIZES["room"], seed=0)
    assert (report["requested"], report["drawn"], report["n_scenarios"]) == (
        24, drawn.drawn, len(drawn.scenarios))
    assert f"asked for 24 scenarios; drew {drawn.drawn:,} and kept the {len(drawn.scenarios)}" in text
    assert "whose exact plans are collision-free" in text
    assert "REJECTED" in text and "induced conflicts" in text


def test_bad_fleet_sizes_for_the_room_are_one_line_and_exit_2():
    done = run_verify("--config", "{}", "--scenarios", "4", "--scene", "room", "--robots", "3")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "n_robots=3 is odd" in done.stderr


def test_counts_of_one_are_singular():
    one = report_of(COLLIDING, [ScenarioVerdict("s", (VERTEX,), ())], ("vertex", "swap"))
    assert "1 of 1 scenario collides" in one.summary() and "(1 induced conflict)" in one.summary()
    two = report_of(COLLIDING, [ScenarioVerdict("s", (VERTEX, VERTEX), (VERTEX,)),
                                ScenarioVerdict("t", (), (), failed=("lost",))])
    text = two.summary()
    assert "1 of 2 scenarios collides" in text and "(2 induced conflicts)" in text
    assert "1 scenario could not be planned" in text and "already have 1 conflict" in text
    assert not re.search(r"\b1 \w+s\b", one.summary())


def test_a_family_that_keeps_fewer_than_asked_says_how_many_and_why():
    report = verify_family(ak.Config({}), "room", 6, robots=(6,), seed=0, variant="textbook")
    drawn = family("room", 6, robots=(6,), seed=0)
    assert report.n_scenarios == len(drawn.scenarios) and report.drawn == drawn.drawn
    if report.n_scenarios < 6:  # six robots in the room rarely plan collision-free exactly
        assert f"{6 - report.n_scenarios:,} scenario" in report.drawing()
        assert f"no collision-free draw in {MAX_DRAWS} tries" in report.drawing()
    assert report.drawing().startswith("asked for 6 scenarios")


@pytest.mark.parametrize("pool", [None, 2])
def test_progress_counts_up_to_every_scenario(room_scenarios, pool):
    calls = []
    if pool is None:
        verify(COLLIDING, room_scenarios, variant="textbook",
               progress=lambda done, total: calls.append((done, total)))
        assert calls == [(i, len(room_scenarios)) for i in range(1, len(room_scenarios) + 1)]
        return
    with ThreadPoolExecutor(pool) as executor:
        verify_family(COLLIDING, "room", 20, robots=(2, 4), seed=1, variant="textbook",
                      executor=executor, shard_size=6,
                      progress=lambda done, total: calls.append((done, total)))
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and calls[-1] == (20, 20)
    assert len(calls) == 4  # one call per shard: 6 + 6 + 6 + 2


@pytest.fixture(scope="module")
def room_scenarios():
    return family("room", 8, robots=(2, 4), seed=2).scenarios


def test_the_bar_draws_on_a_terminal_only():
    import io

    from rich.console import Console

    from robotics.progress import counting_bar

    screen = io.StringIO()
    with counting_bar("verifying", Console(file=screen, force_terminal=True, width=80)) as update:
        update(3, 7)
    assert "verifying" in screen.getvalue() and "3/7" in screen.getvalue()
    piped = io.StringIO()
    with counting_bar("verifying", Console(file=piped, force_terminal=False)) as update:
        update(3, 7)
    assert piped.getvalue() == ""

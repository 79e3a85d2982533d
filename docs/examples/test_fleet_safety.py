"""A project's fleet-safety tests, complete (docs/testing.md). Run them exactly, then under the
config you deploy:

    pytest test_fleet_safety.py
    pytest test_fleet_safety.py --approx-config deployed.json
"""

from hypothesis import given, settings

from robotics import Robot, maps, plan_fleet
from robotics.fleets.scenarios import family
from robotics.testing import assert_fleet_safe, fleets

# The fleets this project runs: seeded handshake missions in the paper's room (exact plans
# collision-free), planned by the textbook A* whose open-list scan the config may perforate.
SCENARIOS = family("room", 40, robots=(2, 4), seed=3).scenarios
DOCK = [Robot("picker", (4, 5), [(19, 21)]), Robot("loader", (7, 2), [(19, 14)])]


def test_the_deployed_config_keeps_our_fleets_collision_free(fleet_verifier):
    report = fleet_verifier.verify(SCENARIOS, variant="textbook")
    assert report.accepted, report.summary()


def test_the_dock_fleet_repaired_under_the_config_never_collides(approx_config):
    # plan_fleet plans under whatever config is in force: --approx-config's, or none (exact)
    plan = plan_fleet(maps.warehouse(), DOCK, variant="textbook", repair=True)
    assert_fleet_safe(plan.paths)
    assert plan.strategy == "independent" or approx_config is not None


@settings(max_examples=25, deadline=None)
@given(fleets(well_formed=True))
def test_repair_makes_any_well_formed_fleet_safe(scenario):
    assert_fleet_safe(scenario.plan(variant="textbook", repair=True).paths)

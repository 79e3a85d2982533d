"""Bad input to the robotics API: a typed error naming the bad value and what is allowed."""

import numpy as np
import pytest

import approxkit as ak
from robotics import GridMap, astar, find_conflicts, load_scen
from robotics.errors import FleetError, InvalidCellError, MapFormatError, OptionError
from robotics.fleets.conflicts import has_conflicts

OPEN = GridMap(np.zeros((4, 4), dtype=bool), name="open")


@pytest.mark.parametrize("cells", [[["a", "b"], ["c", "d"]], [[0, 2], [1, 0]], [[None, 1], [0, 0]]])
def test_grid_cells_that_are_not_booleans_are_refused(cells):
    with pytest.raises(InvalidCellError, match="grid cell value .* is not allowed; allowed: booleans"):
        GridMap(cells)


def test_grid_of_zeros_and_ones_is_a_grid():
    assert GridMap([[0, 1], [1, 0]]).blocked.tolist() == [[False, True], [True, False]]


@pytest.mark.parametrize("diagonal", ["yes", 1, None])
def test_astar_diagonal_must_be_a_bool(diagonal):
    with pytest.raises(OptionError, match=r"diagonal .* is not allowed; allowed: True or False"):
        astar(OPEN, (0, 0), (3, 3), diagonal=diagonal)


def test_heuristic_weight_below_one_is_refused_by_validate():
    with pytest.raises(ak.ConfigError, match=r"value:0.5.*robotics.astar.astar:weight.*>= 1"):
        ak.Config({"robotics.astar.astar:weight": "value:0.5"}).validate()
    ak.Config({"robotics.astar.astar:weight": "value:1.5"}).validate()


SCEN = "version 1\n0\tm.map\t4\t4\t0\t0\t3\t3\t{opt}\n"


def write(tmp_path, text):
    path = tmp_path / "s.scen"
    path.write_text(text)
    return path


def test_scen_optimal_length_nan_is_refused_with_file_and_line(tmp_path):
    path = write(tmp_path, SCEN.format(opt="nan"))
    with pytest.raises(MapFormatError, match=r"s\.scen.*line 2.*optimal length 'nan'"):
        load_scen(path)


def test_scen_against_its_map_checks_size_and_free_cells(tmp_path):
    assert load_scen(write(tmp_path, SCEN.format(opt="4.24")), grid=OPEN)[0].goal == (3, 3)
    small = GridMap(np.zeros((3, 3), dtype=bool))
    with pytest.raises(MapFormatError, match=r"line 2.*declares a 4x4 map.*is 3x3"):
        load_scen(write(tmp_path, SCEN.format(opt="4.24")), grid=small)
    blocked = np.zeros((4, 4), dtype=bool)
    blocked[3, 3] = True
    with pytest.raises(MapFormatError, match=r"line 2.*goal x=3, y=3 is a blocked cell"):
        load_scen(write(tmp_path, SCEN.format(opt="4.24")), grid=GridMap(blocked))


def test_has_conflicts_and_find_conflicts_validate_alike():
    for paths in ({"a": [], "b": [(0, 0)]}, {"a": [(0, 0.5)], "b": [(0, 0)]}):
        with pytest.raises(FleetError, match="robot 'a'"):
            find_conflicts(paths)
        with pytest.raises(FleetError, match="robot 'a'"):
            has_conflicts(paths)


def test_robot_names_must_be_text():
    for check in (find_conflicts, has_conflicts):
        with pytest.raises(FleetError, match=r"robot name 1 is not allowed; allowed: a string"):
            check({1: [(0, 0)], "b": [(0, 0)]})

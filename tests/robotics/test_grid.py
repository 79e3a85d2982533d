"""GridMap: ASCII and MovingAI round trips, the real MovingAI files, and the readers' errors."""

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from approxkit.errors import ApproxkitError
from robotics import GridMap, InvalidCellError, MapFormatError, load_scen
from robotics.planning.grid import parse_scen
from tests.robotics.movingai_data import need_data

blocked_arrays = hnp.arrays(bool, hnp.array_shapes(min_dims=2, max_dims=2, max_side=20))


def movingai(rows: list[str], height: int | None = None, width: int | None = None) -> str:
    h = len(rows) if height is None else height
    w = len(rows[0]) if width is None else width
    return "type octile\nheight {}\nwidth {}\nmap\n{}\n".format(h, w, "\n".join(rows))


@given(blocked_arrays)
def test_ascii_round_trip(blocked):
    grid = GridMap(blocked)
    text = grid.to_ascii()
    assert text.count("#") == blocked.sum()
    assert GridMap.from_ascii(text) == grid


@given(blocked_arrays)
def test_movingai_round_trip_with_crlf(blocked):
    grid = GridMap(blocked)
    text = grid.to_movingai().replace("\n", "\r\n")
    again = GridMap.parse_movingai(text)
    assert np.array_equal(again.blocked, blocked)


def test_from_ascii_ignores_indentation_and_reads_every_blocked_character():
    grid = GridMap.from_ascii("""
        .#@OTSWG
        ........
    """)
    assert grid.shape == (2, 8)
    assert grid.blocked[0].tolist() == [False, True, True, True, True, True, True, False]
    assert not grid.blocked[1].any()


def test_blocked_is_read_only_and_copied():
    src = np.zeros((2, 2), dtype=bool)
    grid = GridMap(src)
    src[0, 0] = True
    assert not grid.blocked[0, 0]
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True


def test_x_is_column_and_y_is_row():
    grid = GridMap.parse_movingai(movingai(["..@", "..."]))
    assert grid.shape == (2, 3)
    assert grid.blocked[0, 2] and grid.blocked.sum() == 1
    queries = parse_scen("version 1\n0\tm.map\t3\t2\t2\t1\t0\t0\t2.5\n")
    assert queries == [((1, 2), (0, 0), 2.5)]
    assert queries[0].start == (1, 2) and queries[0].optimal_length == 2.5


@pytest.mark.parametrize("text, line, words", [
    ("tipe octile\nheight 1\nwidth 1\nmap\n.\n", 1, "expected 'type octile'"),
    ("type octile\nheight x\nwidth 1\nmap\n.\n", 2, "'height N'"),
    ("type octile\nheight 1\nwidth 0\nmap\n.\n", 3, "'width N'"),
    ("type octile\nheight 1\nwidth 1\nmop\n.\n", 4, "expected 'map'"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", 6, "2 characters, expected 3"),
    ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", 7, "expected 3 map rows"),
    ("type octile\nheight 1\nwidth 3\nmap\n.x.\n", 5, "unknown character 'x' at x=1"),
    ("type octile\nheight 1\nwidth 1\n", 4, "expected 'map', found '<end of file>'"),
])
def test_map_errors_name_file_line_and_problem(tmp_path, text, line, words):
    path = tmp_path / "bad.map"
    path.write_text(text)
    with pytest.raises(MapFormatError) as info:
        GridMap.load_movingai(path)
    message = str(info.value)
    assert message.startswith(f"{path}, line {line}: ")
    assert words in message
    assert info.value.line == line
    assert isinstance(info.value, ApproxkitError) and isinstance(info.value, ValueError)


def test_missing_map_file_is_a_map_format_error(tmp_path):
    with pytest.raises(MapFormatError, match="cannot read the file"):
        GridMap.load_movingai(tmp_path / "absent.map")


@pytest.mark.parametrize("text, line, words", [
    ("versio 1\n", 1, "expected 'version 1'"),
    ("version 1\n0\tm.map\t3\t2\t2\t1\t0\n", 2, "expected 9 fields"),
    ("version 1\n0\tm.map\t3\t2\ta\t1\t0\t0\t1\n", 2, "must be integers"),
    ("version 1\n\n0\tm.map\t3\t2\t3\t1\t0\t0\t1\n", 3, "start x=3, y=1 is outside the 3x2 map"),
])
def test_scen_errors_name_file_line_and_problem(tmp_path, text, line, words):
    path = tmp_path / "bad.scen"
    path.write_text(text)
    with pytest.raises(MapFormatError) as info:
        load_scen(path)
    assert str(info.value).startswith(f"{path}, line {line}: ")
    assert words in str(info.value)


@pytest.mark.parametrize("text, words", [
    ("", "empty"),
    ("..\n.", "row has 1 characters, expected 2"),
    ("..\n.?", "unknown character '?' in column 2"),
])
def test_ascii_errors(text, words):
    with pytest.raises(MapFormatError, match=re.escape(words)):
        GridMap.from_ascii(text)


def test_check_cell_names_the_problem():
    grid = GridMap.from_ascii(".#\n..")
    assert grid.check_cell((np.int64(1), 0)) == (1, 0)
    cases = [((0, 1), "blocked"), ((2, 0), "off the map"), ((0, -1), "off the map"),
             ((0,), "not a (row, col) pair"), (5, "not a (row, col) pair"),
             ((0.5, 0), "pair of integers"), ((True, 0), "pair of integers")]
    for cell, words in cases:
        with pytest.raises(InvalidCellError, match=re.escape(words)) as info:
            grid.check_cell(cell, "start")
        assert str(info.value).startswith(f"start {cell!r}")


BAD_OR_GOOD = st.one_of(
    st.tuples(st.integers(-1, 3), st.integers(-1, 3)),  # on the map, blocked or off it
    st.tuples(st.integers(0, 2).map(np.int64), st.integers(0, 1)),
    st.sampled_from([(True, 0), (0, False), (0.5, 0), (0,), (0, 0, 0), 5, "ab", None]))


@given(st.lists(BAD_OR_GOOD, max_size=8))
def test_check_cells_accepts_exactly_what_check_cell_accepts_and_names_the_first_bad_cell(cells):
    grid = GridMap.from_ascii(".#\n..\n#.")
    expected = None
    for i, cell in enumerate(cells):
        try:
            grid.check_cell(cell, f"task {i}")
        except InvalidCellError as error:
            expected = str(error)
            break
    if expected is None:
        got = grid.check_cells(cells, "task")
        assert got.dtype == np.int64 and got.shape == (len(cells), 2)
        assert [tuple(c) for c in got.tolist()] == [grid.check_cell(c) for c in cells]
    else:
        with pytest.raises(InvalidCellError) as info:
            grid.check_cells(cells, "task")
        assert str(info.value) == expected


@given(st.lists(st.tuples(st.integers(-2, 4), st.integers(-2, 3)), max_size=8),
       st.sampled_from([np.int64, np.int32, np.uint16]))
def test_check_cells_takes_an_integer_array_as_its_rows_of_cells(cells, dtype):
    """An integer array (what `robotics.plan_tasks` hands the assignment: cells it checked) is
    checked without a look at each coordinate's type: accepted as its rows would be, the first
    bad row named as that cell would be."""
    grid = GridMap.from_ascii(".#\n..\n#.")
    if dtype is np.uint16:
        cells = [c for c in cells if min(c) >= 0]
    arr = np.array(cells, dtype=dtype).reshape(-1, 2)
    try:
        expected = grid.check_cells(cells, "task")
    except InvalidCellError as error:
        with pytest.raises(InvalidCellError, match=re.escape(str(error))):
            grid.check_cells(arr, "task")
    else:
        got = grid.check_cells(arr, "task")
        assert got.dtype == np.int64 and np.array_equal(got, expected)


def test_every_real_map_loads_like_a_direct_character_read():
    data = need_data()
    maps = sorted((data / "maps").glob("*.map"))
    assert len(maps) >= 30
    for path in maps:
        grid = GridMap.load_movingai(path)
        lines = path.read_text().splitlines()
        height, width = int(lines[1].split()[1]), int(lines[2].split()[1])
        chars = np.array([list(row) for row in lines[4:4 + height]])
        assert grid.shape == (height, width) == chars.shape
        assert np.array_equal(grid.blocked, ~np.isin(chars, [".", "G"])), path.name


def test_real_scenarios_load_with_crlf():
    data = need_data()
    crlf = data / "scen/random-32-32-20-random-1.scen"
    assert b"\r\n" in crlf.read_bytes()
    grid = GridMap.load_movingai(data / "maps/random-32-32-20.map")
    for path, m in ((crlf, grid),
                    (data / "scen/warehouse-10-20-10-2-1-random-1.scen",
                     GridMap.load_movingai(data / "maps/warehouse-10-20-10-2-1.map"))):
        queries = load_scen(path)
        lines = [ln for ln in path.read_text().splitlines()[1:] if ln.strip()]
        assert len(queries) == len(lines)
        first = lines[0].split("\t")
        assert queries[0].start == (int(first[5]), int(first[4]))
        assert queries[0].goal == (int(first[7]), int(first[6]))
        assert all(m.is_free(q.start) and m.is_free(q.goal) for q in queries)


def test_without_the_movingai_data_the_skip_says_where_it_comes_from(tmp_path, monkeypatch):
    from tests.robotics import movingai_data

    monkeypatch.setattr(movingai_data, "DATA", tmp_path / "absent")
    with pytest.raises(pytest.skip.Exception, match=r"movingai\.com/benchmarks/mapf\.html.*absent/maps"):
        movingai_data.need_data()

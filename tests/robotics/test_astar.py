"""A* against an independent shortest-path reference (scipy.sparse.csgraph), on random grids and
on the real MovingAI maps; both planners; 4- and 8-connected; errors; native perforation."""

import contextlib
import heapq
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numba import njit
from scipy.ndimage import label as label_components
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import approxkit as ak
from approxkit.errors import ApproxkitError
from robotics import GridMap, InvalidCellError, NoPathError, OptionError, astar, load_scen, maps
from robotics.planning import astar_kernels
from robotics.planning.astar import (
    NEIGHBOURS,
    OPEN_SCAN,
    WEIGHT,
    astar_batch,
    is_valid_path,
    search,
)
from robotics.planning.fields import distance_field as field
from tests.robotics.movingai_data import need_data

SQRT2 = math.sqrt(2)
VARIANTS = ("tuned", "textbook")


# -- the independent reference ------------------------------------------------------------------
def grid_graph(blocked: np.ndarray, diagonal: bool) -> coo_matrix:
    """The move graph of a grid as a sparse matrix over row-major cell indices."""
    rows, cols = blocked.shape
    free = ~blocked
    src, dst, w = [], [], []
    steps = [(0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0)]
    if diagonal:
        steps += [(dr, dc, SQRT2) for dr in (-1, 1) for dc in (-1, 1)]
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            for dr, dc, cost in steps:
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols) or not free[r2, c2]:
                    continue
                if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                    continue  # no corner cutting
                src.append(r * cols + c)
                dst.append(r2 * cols + c2)
                w.append(cost)
    n = rows * cols
    return coo_matrix((w, (src, dst)), shape=(n, n)).tocsr()


def reference_distances(blocked: np.ndarray, source, diagonal: bool) -> np.ndarray:
    cols = blocked.shape[1]
    graph = grid_graph(blocked, diagonal)
    return dijkstra(graph, indices=source[0] * cols + source[1]).reshape(blocked.shape)


def moves_ok(grid: GridMap, cells, start, goal, diagonal: bool) -> bool:
    """A direct, loop-by-loop validity check (independent of `is_valid_path`)."""
    if cells[0] != start or cells[-1] != goal:
        return False
    for (r, c), (r2, c2) in zip(cells, cells[1:], strict=False):
        if not grid.is_free((r2, c2)):
            return False
        dr, dc = abs(r2 - r), abs(c2 - c)
        if (dr, dc) in ((0, 1), (1, 0)):
            continue
        if not (diagonal and dr == dc == 1 and grid.is_free((r, c2)) and grid.is_free((r2, c))):
            return False
    return grid.is_free(start)


def path_cost(cells) -> float:
    return sum(SQRT2 if r != r2 and c != c2 else 1.0
               for (r, c), (r2, c2) in zip(cells, cells[1:], strict=False))


# -- strategies --------------------------------------------------------------------------------
@st.composite
def grid_and_query(draw, max_side=14, reachable=False):
    rows, cols = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    noise = draw(hnp.arrays(np.float64, (rows, cols), elements=st.floats(0, 1)))
    blocked = noise < density
    free = np.argwhere(~blocked)
    if len(free) == 0:
        blocked[0, 0] = False
        free = np.argwhere(~blocked)
    start = tuple(map(int, free[draw(st.integers(0, len(free) - 1))]))
    if reachable:  # the goal from the start's component (diagonal moves join no other cells)
        components, _ = label_components(~blocked)
        free = np.argwhere(components == components[start])
    return GridMap(blocked), start, tuple(map(int, free[draw(st.integers(0, len(free) - 1))]))


@st.composite
def open_grid_and_queries(draw, n_queries=6):
    """A large, mostly open grid and queries whose goal is reachable from the start (drawn from
    the start's component: with no corner cutting, diagonal moves join no other cells), so no
    example is spent on an unreachable pair. Long open paths are where an inadmissible
    heuristic or a missed cost decrease shows."""
    rows, cols = draw(st.integers(16, 40)), draw(st.integers(16, 40))
    density = draw(st.sampled_from([0.0, 0.1, 0.2, 0.3]))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((rows, cols)) < density
    components, _ = label_components(~blocked)
    free = np.argwhere(~blocked)
    queries = []
    for _ in range(n_queries):
        start = tuple(map(int, free[draw(st.integers(0, len(free) - 1))]))
        mates = np.argwhere(components == components[start])
        goal = tuple(map(int, mates[draw(st.integers(0, len(mates) - 1))]))
        queries.append((start, goal))
    return GridMap(blocked), queries


# -- exact planners against the reference -------------------------------------------------------
@given(grid_and_query(), st.booleans(), st.sampled_from(VARIANTS))
def test_exact_astar_is_optimal_valid_and_deterministic(case, diagonal, variant):
    grid, start, goal = case
    expected = reference_distances(grid.blocked, start, diagonal)[goal]
    if math.isinf(expected):
        with pytest.raises(NoPathError, match="no path"):
            astar(grid, start, goal, diagonal=diagonal, variant=variant)
        return
    path = astar(grid, start, goal, diagonal=diagonal, variant=variant)
    assert path.cost == pytest.approx(expected, abs=1e-9)
    assert path_cost(path.cells) == pytest.approx(path.cost, abs=1e-9)
    assert moves_ok(grid, path.cells, start, goal, diagonal)
    assert is_valid_path(grid, path.cells, start, goal, diagonal)
    assert 1 <= path.expansions <= int((~grid.blocked).sum())
    assert astar(grid, start, goal, diagonal=diagonal, variant=variant) == path


@settings(max_examples=60, deadline=None)
@given(open_grid_and_queries(), st.booleans(), st.sampled_from(VARIANTS))
def test_exact_astar_is_optimal_on_large_open_grids(case, diagonal, variant):
    """Catches an inadmissible heuristic (Manhattan with diagonal moves) and a textbook A* that
    never lowers the cost of a node already open, without the MovingAI files."""
    grid, queries = case
    for start, goal in queries:
        expected = reference_distances(grid.blocked, start, diagonal)[goal]
        path = astar(grid, start, goal, diagonal=diagonal, variant=variant)
        assert path.cost == pytest.approx(expected, abs=1e-9), (start, goal)
        assert path_cost(path.cells) == pytest.approx(path.cost, abs=1e-9)
        assert moves_ok(grid, path.cells, start, goal, diagonal)


@settings(max_examples=60, deadline=None)
@given(open_grid_and_queries(), st.lists(grid_and_query(), max_size=2), st.booleans())
def test_batches_breaking_ties_last_pushed_first_are_optimal(case, small, diagonal):
    """`astar_batch` with ``ties="last"`` (the bucket queue, 4-connected): every path found is
    valid and as short as the reference distance, and a query without one is reported; on
    8-connected grids it is `astar`'s."""
    grid, queries = case
    grids = [(grid, queries)] + [(g, [(s, t), (t, s)]) for g, s, t in small]
    for grid, queries in grids:
        batch = astar_batch(grid, [s for s, _ in queries], [t for _, t in queries],
                            diagonal=diagonal, ties="last")
        for q, (start, goal) in enumerate(queries):
            expected = reference_distances(grid.blocked, start, diagonal)[goal]
            assert batch.found[q] == math.isfinite(expected)
            if not batch.found[q]:
                continue
            cells = [tuple(c) for c in batch.cells[batch.offsets[q]:batch.offsets[q + 1]].tolist()]
            assert path_cost(cells) == pytest.approx(expected, abs=1e-9)
            assert moves_ok(grid, cells, start, goal, diagonal)
            if diagonal:
                assert astar(grid, start, goal, diagonal=True).cells == cells


@given(grid_and_query(max_side=12), st.booleans())
def test_distance_field_equals_the_reference(case, diagonal):
    grid, start, _ = case
    expected = reference_distances(grid.blocked, start, diagonal)
    got = field(grid, start, diagonal=diagonal)
    assert np.array_equal(np.isinf(got), np.isinf(expected))
    assert np.allclose(got[np.isfinite(got)], expected[np.isfinite(expected)])


def test_tuned_ties_towards_larger_g_expand_only_the_path_on_an_open_floor():
    grid = GridMap(np.zeros((30, 40), dtype=bool))
    path = astar(grid, (0, 0), (29, 39))
    assert path.cost == 29 + 39
    assert path.expansions == len(path.cells)  # no tie is explored sideways
    textbook = astar(grid, (0, 0), (29, 39), variant="textbook")
    assert textbook.cost == path.cost and textbook.expansions > 10 * path.expansions


def test_real_scenarios_8_connected_match_the_published_optimum():
    data = need_data()
    for name, scen in (("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-random-1"),
                       ("random-32-32-20", "random-32-32-20-random-1")):
        grid = GridMap.load_movingai(data / f"maps/{name}.map")
        for start, goal, optimal in load_scen(data / f"scen/{scen}.scen")[:150]:
            path = astar(grid, start, goal, diagonal=True)
            assert path.cost == pytest.approx(optimal, abs=1e-6), (name, start, goal)
            assert moves_ok(grid, path.cells, start, goal, True)


def test_real_scenarios_4_connected_match_the_reference_for_both_planners():
    data = need_data()
    for name, scen in (("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-random-2"),
                       ("random-32-32-20", "random-32-32-20-random-1")):
        grid = GridMap.load_movingai(data / f"maps/{name}.map")
        graph = grid_graph(grid.blocked, diagonal=False)
        queries = load_scen(data / f"scen/{scen}.scen")[:40]
        sources = [s[0] * grid.cols + s[1] for s, _, _ in queries]
        dist = dijkstra(graph, indices=sources)
        for k, (start, goal, optimal) in enumerate(queries):
            expected = dist[k, goal[0] * grid.cols + goal[1]]
            assert expected >= optimal - 1e-6  # the published 8-connected optimum is a bound
            for variant in VARIANTS:
                path = astar(grid, start, goal, variant=variant)
                assert path.cost == expected
                assert moves_ok(grid, path.cells, start, goal, False)


# -- errors ---------------------------------------------------------------------------------------
def test_invalid_cells_and_options_raise_typed_errors():
    grid = GridMap.from_ascii(".#.\n...")
    for start, goal, words in (((0, 1), (0, 0), "start (0, 1) is blocked"),
                               ((0, 0), (2, 0), "goal (2, 0) is off the map"),
                               ((0, 0), "a", "goal 'a' is not a (row, col) pair")):
        with pytest.raises(InvalidCellError, match=words.replace("(", r"\(").replace(")", r"\)")):
            astar(grid, start, goal)
    assert issubclass(InvalidCellError, ValueError) and issubclass(InvalidCellError, ApproxkitError)
    with pytest.raises(OptionError, match="variant 'fast' is unknown; allowed: tuned, textbook"):
        astar(grid, (0, 0), (1, 2), variant="fast")
    with pytest.raises(OptionError, match="weight 0.5"):
        search(grid, (0, 0), (1, 2), weight=0.5)


def test_walled_off_goal_raises_no_path_for_both_planners():
    grid = GridMap.from_ascii("..#.\n..#.")
    for variant in VARIANTS:
        with pytest.raises(NoPathError):
            astar(grid, (0, 0), (1, 3), variant=variant)
    assert issubclass(NoPathError, ApproxkitError)


def test_start_equals_goal():
    grid = maps.room()
    path = astar(grid, (3, 3), (3, 3))
    assert path.cells == [(3, 3)] and path.cost == 0 and path.moves == 0


def test_is_valid_path_rejects_every_kind_of_bad_path():
    grid = GridMap.from_ascii("...\n.#.\n...")
    s, g = (0, 0), (2, 2)
    good = [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]
    assert is_valid_path(grid, good, s, g)
    bad = {
        "through the rack": [(0, 0), (1, 0), (1, 1), (1, 2), (2, 2)],
        "jumps": [(0, 0), (0, 2), (1, 2), (2, 2)],
        "stands still": [(0, 0), (0, 0), (0, 1), (0, 2), (1, 2), (2, 2)],
        "leaves the map": [(0, 0), (-1, 0), (-1, 1), (0, 1), (0, 2), (1, 2), (2, 2)],
        "misses the goal": good[:-1],
        "misses the start": good[1:],
        "empty": [],
    }
    for why, cells in bad.items():
        assert not is_valid_path(grid, cells, s, g), why
    diag_cut = [(0, 0), (0, 1), (1, 2), (2, 2)]  # cuts the rack's corner
    assert not is_valid_path(grid, diag_cut, s, g, diagonal=True)
    assert not is_valid_path(grid, [(0, 0), (1, 1), (2, 2)], s, g, diagonal=True)
    assert is_valid_path(grid, [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)], s, g, diagonal=True)
    assert not is_valid_path(GridMap(np.zeros((3, 3), bool)), [(0, 0), (1, 1)], s, (1, 1))


# -- sites and approximation ---------------------------------------------------------------------
def test_the_sites_are_listed_with_their_fixed_ids():
    listed = {s.id: s for s in ak.sites("robotics.astar")}
    assert listed[NEIGHBOURS].kind == "loop" and listed[OPEN_SCAN].kind == "loop"
    assert listed[WEIGHT].kind == "param"
    assert "robotics.astar.astar:endorse" in listed
    paper = [ak.Modulo(r) for r in (0.2, 0.25, 0.33, 0.5, 0.6, 0.75, 0.8, 0.83, 0.85, 0.88)]
    assert list(listed[NEIGHBOURS].levels) == paper == list(listed[OPEN_SCAN].levels)


# rates with up to three decimals: approxkit builds a keep pattern over the rate's denominator
RATES = st.integers(1, 999).map(lambda k: k / 1000)
LOOP_KNOBS = st.one_of(
    st.builds(ak.Modulo, RATES, st.sampled_from(["loop", "global"])),
    st.builds(ak.Truncate, RATES, st.sampled_from(["start", "end"])),
)


@given(st.lists(st.integers(0, 12), max_size=30), LOOP_KNOBS, st.integers(0, 3000))
def test_native_perforation_runs_the_same_iterations_as_approxkit_loops(lengths, knob, before):
    """Kernel loops keep exactly the iterations approxkit's loops keep, for any rate, after
    ``before`` iterations a global count has already seen (the record's base)."""
    from robotics.planning.astar import encode_knob

    @ak.approximable
    def entries(ms):
        out = []
        for m in ms:
            out.append([i for i in ak.loop(range(m), "inner")])
        return out

    site = f"{__name__}.{entries.__qualname__}:inner"
    with ak.use({site: knob}):
        ran = entries([before, *lengths])[1:]
    expected = np.zeros(sum(lengths), dtype=bool)
    base = 0
    for m, kept in zip(lengths, ran, strict=True):
        expected[[base + i for i in kept]] = True
        base += m
    record = (*encode_knob(knob, site)[:4], before)
    got = astar_kernels.perforation_mask(record, 0, np.array(lengths, dtype=np.int64))
    assert np.array_equal(got, expected)


def planner_rules(grid, goal, diagonal):
    """The kernels' heuristic and moves (in their order, no corner cutting), in plain Python."""
    rows, cols = grid.blocked.shape
    free = ~grid.blocked

    def h(cell):
        dr, dc = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
        return float(max(dr, dc)) + (SQRT2 - 1.0) * min(dr, dc) if diagonal else float(dr + dc)

    def ok(r, c):
        return 0 <= r < rows and 0 <= c < cols and free[r, c]

    def moves(r, c):
        up, right, down, left = ok(r - 1, c), ok(r, c + 1), ok(r + 1, c), ok(r, c - 1)
        out = [((r + dr, c + dc), 1.0) for dr, dc, on in
               ((-1, 0, up), (0, 1, right), (1, 0, down), (0, -1, left)) if on]
        if diagonal:
            out += [((r + dr, c + dc), SQRT2) for dr, dc, on in
                    ((-1, 1, up and right), (1, 1, down and right), (1, -1, down and left),
                     (-1, -1, up and left)) if on and ok(r + dr, c + dc)]
        return out

    return h, moves


def traced(parent, start, goal):
    path = [goal]
    while path[-1] != start:
        path.append(parent[path[-1]])
    return path[::-1]


@ak.approximable
def reference_textbook(grid, start, goal, diagonal):
    """The textbook planner in plain Python with approxkit loop sites (``:scan``,
    ``:neighbours``): the kernel's moves, order, heuristic and FIFO ties. Returns (cells or
    None, cost, expansions)."""
    h, moves = planner_rules(grid, goal, diagonal)
    g, f, parent = {start: 0.0}, {start: h(start)}, {start: start}
    open_list, closed, expansions = [start], set(), 0
    while open_list:
        best, best_f = -1, math.inf
        for k in ak.loop(range(len(open_list)), "scan"):
            if f[open_list[k]] < best_f:
                best, best_f = k, f[open_list[k]]
        if best < 0:  # a global count can skip every entry of a short list: scan again
            continue
        u = open_list.pop(best)
        closed.add(u)
        expansions += 1
        if u == goal:
            return traced(parent, start, goal), g[u], expansions
        for v, c in ak.loop(moves(*u), "neighbours"):
            ng = g[u] + c
            if v not in g:
                open_list.append(v)
            elif v in closed or ng >= g[v]:
                continue
            g[v], f[v], parent[v] = ng, ng + h(v), u
    return None, math.inf, expansions


REFERENCE = f"{__name__}.{reference_textbook.__qualname__}"


class LastPushedFirst:
    """The open list of (f, g, item) entries by smallest f, then larger g, then the entry
    pushed last (Python's heapq on (f, -g, -push number)): `astar_kernels.astar_bucket`'s."""

    def __init__(self) -> None:
        self.heap: list[tuple] = []
        self.pushed = 0

    def push(self, entry):
        self.pushed += 1
        heapq.heappush(self.heap, (entry[0], -entry[1], -self.pushed, entry))

    def pop(self):
        return heapq.heappop(self.heap)[3]


class TextbookHeap:
    """A binary heap of (f, g, item) sifted the textbook way: an entry moves past those
    strictly better (smaller f, or equal f and larger g); equal ones keep their places."""

    def __init__(self) -> None:
        self.heap: list[tuple] = []

    @staticmethod
    def better(a, b):
        return a[0] < b[0] or (a[0] == b[0] and a[1] > b[1])

    def push(self, entry):
        heap = self.heap
        heap.append(entry)
        k = len(heap) - 1
        while k > 0 and self.better(entry, heap[(k - 1) // 2]):
            heap[k] = heap[(k - 1) // 2]
            k = (k - 1) // 2
        heap[k] = entry

    def pop(self):
        heap = self.heap
        top, last = heap[0], heap.pop()
        if heap:
            k = 0
            while 2 * k + 1 < len(heap):
                c = 2 * k + 1
                if c + 1 < len(heap) and self.better(heap[c + 1], heap[c]):
                    c += 1
                if not self.better(heap[c], last):
                    break
                heap[k] = heap[c]
                k = c
            heap[k] = last
        return top


def reference_tuned(grid, start, goal, diagonal, heap=None):
    """The tuned planner in plain Python: an open list (`TextbookHeap` unless given) with lazy
    deletion. Returns (cells or None, cost, expansions)."""
    h, moves = planner_rules(grid, goal, diagonal)
    heap = TextbookHeap() if heap is None else heap
    g, parent, closed, expansions = {start: 0.0}, {start: start}, set(), 0
    heap.push((h(start), 0.0, start))
    while heap.heap:
        _, gu, u = heap.pop()
        if u in closed or gu > g[u]:
            continue  # a stale entry
        closed.add(u)
        expansions += 1
        if u == goal:
            return traced(parent, start, goal), g[u], expansions
        for v, c in moves(*u):
            ng = gu + c
            if v in g and (v in closed or ng >= g[v]):
                continue
            g[v], parent[v] = ng, u
            heap.push((ng + h(v), ng, v))
    return None, math.inf, expansions


@njit
def kernel_heap_order(ops):
    """Run ``ops`` on the tuned kernel's heap: (f, g) pushes an entry numbered in push order,
    f < 0 pops; returns the numbers popped."""
    hf, hg, hv = np.empty(len(ops)), np.empty(len(ops)), np.empty(len(ops), dtype=np.int64)
    size, pushed, out = 0, 0, []
    for f, g in ops:
        if f < 0:
            if size:
                out.append(hv[0])
                size = astar_kernels._pop(hf, hg, hv, size)
        else:
            size = astar_kernels._push(hf, hg, hv, size, f, g, pushed)
            pushed += 1
    return out


@given(st.lists(st.tuples(st.integers(-1, 3), st.integers(0, 2)), max_size=60))
def test_the_kernel_heap_breaks_ties_like_a_textbook_heap(ops):
    """Many equal (f, g) entries: the kernel's heap pops them in the order a textbook binary
    heap does, which is what fixes the tuned planner's paths."""
    ops = [(float(f), float(g)) for f, g in ops]
    heap, want, pushed = TextbookHeap(), [], 0
    for f, g in ops:
        if f < 0:
            if heap.heap:
                want.append(heap.pop()[2])
        else:
            heap.push((f, g, pushed))
            pushed += 1
    assert list(kernel_heap_order(np.array(ops, dtype=np.float64).reshape(-1, 2))) == want


@given(st.lists(grid_and_query(max_side=12), min_size=1, max_size=3), st.booleans())
def test_tuned_kernel_expands_like_a_python_planner_with_a_textbook_heap(cases, diagonal):
    """Path, cost and expansions of the compiled tuned planner and of `astar_batch` equal those
    of a plain-Python planner on `TextbookHeap`: the same ties broken the same way, so the same
    paths (a faster heap must keep them)."""
    want = [reference_tuned(grid, start, goal, diagonal) for grid, start, goal in cases]
    got = []
    for grid, start, goal in cases:
        res = search(grid, start, goal, diagonal=diagonal)
        got.append((res.path.cells, res.path.cost, res.expansions) if res.path
                   else (None, math.inf, res.expansions))
        batch = astar_batch(grid, [start], [goal], diagonal=diagonal)
        assert batch.expansions.tolist() == [res.expansions]
        assert batch.cells.tolist() == [list(c) for c in got[-1][0] or []]
    assert got == want


@given(st.lists(grid_and_query(max_side=12), min_size=1, max_size=3))
def test_a_batch_breaking_ties_last_expands_like_a_python_planner_on_that_order(cases):
    """4-connected, `astar_batch` with ``ties="last"`` has the path, cost and expansions of
    the plain-Python tuned planner on `LastPushedFirst`: the bucket queue breaks the ties
    between equal (f, g) entries last pushed first, and only those (`astar`'s heap keeps
    its own order: `test_tuned_kernel_expands_like_a_python_planner_with_a_textbook_heap`)."""
    for grid, start, goal in cases:
        cells, cost, expansions = reference_tuned(grid, start, goal, False, LastPushedFirst())
        batch = astar_batch(grid, [start], [goal], ties="last")
        assert batch.found.tolist() == [cells is not None]
        assert batch.cells.tolist() == [list(c) for c in cells or []]
        assert batch.expansions.tolist() == [expansions]


@given(st.lists(grid_and_query(max_side=10), min_size=1, max_size=3), st.booleans(),
       LOOP_KNOBS | st.just(ak.Exact()), LOOP_KNOBS | st.just(ak.Exact()))
def test_textbook_kernel_perforates_like_a_python_planner_with_approxkit_loops(
        cases, diagonal, nb_knob, sc_knob):
    """Path, cost, expansions and both sites' counts of the compiled textbook planner equal
    those of a plain-Python planner whose loops approxkit perforates, query after query of
    one run (so global counts carry over from call to call)."""
    with ak.use({NEIGHBOURS: nb_knob, OPEN_SCAN: sc_knob}) as run:
        got = []
        for grid, start, goal in cases:
            res = search(grid, start, goal, diagonal=diagonal, variant="textbook",
                         neighbours=nb_knob, open_scan=sc_knob)
            got.append((res.path.cells, res.path.cost, res.expansions) if res.path
                       else (None, math.inf, res.expansions))
    with ak.use({f"{REFERENCE}:neighbours": nb_knob, f"{REFERENCE}:scan": sc_knob}) as ref:
        want = [reference_textbook(grid, start, goal, diagonal) for grid, start, goal in cases]
    assert got == want
    for site, label in ((NEIGHBOURS, "neighbours"), (OPEN_SCAN, "scan")):
        mine, theirs = run.stats[site], ref.stats[f"{REFERENCE}:{label}"]
        assert (mine.executed, mine.skipped, mine.entries) == (
            theirs.executed, theirs.skipped, theirs.entries)


@pytest.mark.parametrize("rate", [0.2, 0.5, 0.75, 0.88])
def test_global_modulo_skips_floor_m_rate_across_calls(rate):
    grid = maps.warehouse()
    queries = [((0, 0), (21, 23)), ((4, 5), (19, 21)), ((7, 2), (19, 14)), ((21, 0), (0, 23))]
    config = {NEIGHBOURS: ak.Modulo(rate, "global"), OPEN_SCAN: ak.Modulo(rate, "global")}
    with ak.use(config) as run:
        for start, goal in queries:
            with contextlib.suppress(NoPathError):
                astar(grid, start, goal, variant="textbook")
            for site in (NEIGHBOURS, OPEN_SCAN):
                st_ = run.stats[site]
                seen = st_.executed + st_.skipped
                assert seen > 0
                assert st_.skipped == math.floor(seen * ak.knobs.rate_fraction(rate))


def test_loop_modulo_counts_per_entry():
    """A 4-connected open floor: every expansion but the goal's sees 2, 3 or 4 moves, and under
    modulo:0.75 exactly one of them runs, so executed == entries."""
    grid = GridMap(np.zeros((9, 9), dtype=bool))
    with ak.use({NEIGHBOURS: "modulo:0.75"}) as run:
        with pytest.raises(NoPathError):
            astar(grid, (8, 8), (0, 0))  # only the first move (north) survives: never west
    stats = run.stats[NEIGHBOURS]
    assert stats.executed == stats.entries == 9  # straight up the column, then stuck
    # floor(m * 0.75) per entry: corner (m=2), 7 edge cells (m=3), corner (m=2)
    assert stats.skipped == 1 + 2 * 7 + 1


@given(grid_and_query(max_side=12), st.sampled_from([0.33, 0.5, 0.75, 0.88]),
       st.sampled_from(["loop", "global"]))
def test_perforated_open_scan_still_finds_a_valid_path_whenever_one_exists(case, rate, scope):
    grid, start, goal = case
    expected = reference_distances(grid.blocked, start, False)[goal]
    with ak.use({OPEN_SCAN: ak.Modulo(rate, scope)}) as run:
        if math.isinf(expected):
            with pytest.raises(NoPathError):
                astar(grid, start, goal, variant="textbook")
            return
        path = astar(grid, start, goal, variant="textbook")
    assert moves_ok(grid, path.cells, start, goal, False)
    assert path.cost >= expected
    assert run.stats["robotics.astar.astar:endorse"].fallbacks == 0


def test_perforated_open_scan_makes_some_warehouse_paths_longer():
    data = need_data()
    grid = GridMap.load_movingai(data / "maps/warehouse-10-20-10-2-1.map")
    queries = load_scen(data / "scen/warehouse-10-20-10-2-1-random-1.scen")[:60]
    exact = [astar(grid, s, g, variant="textbook").cost for s, g, _ in queries]
    with ak.use({OPEN_SCAN: "modulo:0.75"}):
        approx = [astar(grid, s, g, variant="textbook").cost for s, g, _ in queries]
    longer = sum(a > e for a, e in zip(approx, exact, strict=True))
    assert all(a >= e for a, e in zip(approx, exact, strict=True))
    assert 0 < longer < len(queries)


@given(grid_and_query(reachable=True), st.sampled_from([1.0, 1.5, 2.0, 3.0]),
       st.sampled_from(VARIANTS), st.booleans())
def test_weighted_astar_cost_is_within_w_times_optimal(case, w, variant, diagonal):
    grid, start, goal = case
    expected = reference_distances(grid.blocked, start, diagonal)[goal]
    with ak.use({WEIGHT: ak.Value(w)}):
        path = astar(grid, start, goal, variant=variant, diagonal=diagonal)
    assert expected - 1e-9 <= path.cost <= w * expected + 1e-9
    assert moves_ok(grid, path.cells, start, goal, diagonal)


def test_random_perforation_is_reproducible_and_skips_about_its_rate():
    grid = maps.random_warehouse(60, 60, seed=4)
    free = grid.free_cells()
    queries = [(free[i], free[-1 - 7 * i]) for i in range(20)]

    def run_once(seed):
        out = []
        with ak.use({OPEN_SCAN: ak.Random(0.6, seed=seed)}) as run:
            for s, g in queries:
                out.append(astar(grid, s, g, variant="textbook").cells)
        return out, run.stats[OPEN_SCAN]

    first, stats = run_once(1)
    again, stats_again = run_once(1)
    other, stats_other = run_once(2)
    assert first == again and stats == stats_again
    assert stats != stats_other
    seen = stats.executed + stats.skipped
    assert abs(stats.skipped / seen - 0.6) < 4 * math.sqrt(0.24 / seen) + 0.01


def test_exact_inside_a_config_ignores_it():
    grid = maps.warehouse()
    plain = astar(grid, (0, 0), (21, 23), variant="textbook")
    with ak.use({OPEN_SCAN: "modulo:0.88"}), ak.exact():
        assert astar(grid, (0, 0), (21, 23), variant="textbook") == plain


def test_a_full_heap_grows_and_the_search_is_repeated():
    from robotics.planning.astar import workspace

    grid = maps.random_warehouse(40, 40, seed=5)
    start, goal = (0, 0), (39, 39)
    expected = astar(grid, start, goal, diagonal=True)
    ws = workspace(grid)
    ws.heap_capacity = 3  # as if the heap had filled up
    again = astar(grid, start, goal, diagonal=True)
    assert again == expected
    assert ws.heap_capacity >= grid.padded_free.size
    ws.heap_capacity = 3
    got, want = field(grid, start, diagonal=True), reference_distances(grid.blocked, start, True)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    assert np.allclose(got[np.isfinite(got)], want[np.isfinite(want)])


def test_threads_plan_on_one_grid_without_disturbing_each_other():
    from concurrent.futures import ThreadPoolExecutor

    grid = maps.random_warehouse(60, 60, seed=6)
    free = grid.free_cells()
    queries = [(free[i], free[-1 - 11 * i]) for i in range(40)]
    sequential = [astar(grid, s, g) for s, g in queries]
    with ThreadPoolExecutor(4) as pool:
        parallel = list(pool.map(lambda q: astar(grid, *q), queries))
    assert parallel == sequential


# -- the Python around the kernels: paths, counts, options, scratch space ------------------------
def test_a_path_from_cells_or_an_array_is_the_same_path():
    from robotics import Path

    cells = [(0, 0), (np.int64(0), 1), (1, 1)]
    listed = Path(cells, cost=np.float32(2), expansions=np.int64(3))
    arrayed = Path(np.array([[0, 0], [0, 1], [1, 1]], dtype=np.int32), 2, 3)
    for path in (listed, arrayed):
        assert path.cells == [(0, 0), (0, 1), (1, 1)]
        assert all(type(v) is int for cell in path.cells for v in cell)
        assert path.array.dtype == np.int64 and path.array.shape == (3, 2)
        assert type(path.cost) is float and path.cost == 2.0
        assert type(path.expansions) is int and path.expansions == 3
        assert path.moves == 2
        assert repr(path) == "Path(cells=[(0, 0), (0, 1), (1, 1)], cost=2.0, expansions=3)"
    assert listed == arrayed
    assert listed != Path(cells, 2.5, 3)  # another cost
    assert listed != Path(cells, 2, 4)  # other expansions
    assert listed != Path([(0, 0), (1, 0), (1, 1)], 2, 3)  # other cells
    assert listed != cells and listed != (cells, 2.0, 3)
    empty = Path([], 0, 0)
    assert empty.array.shape == (0, 2) and empty.cells == [] and empty.moves == -1
    assert empty.array.dtype == np.int64
    with pytest.raises(TypeError):
        hash(listed)


def test_search_reports_the_counts_it_records():
    grid = maps.random_warehouse(30, 30, seed=2)
    start, goal = (0, 0), (29, 29)
    for variant in VARIANTS:
        with ak.use({}) as run:
            res = search(grid, start, goal, variant=variant)
        assert res.path == astar(grid, start, goal, variant=variant)
        assert res.expansions == res.path.expansions
        sites = {NEIGHBOURS, OPEN_SCAN} if variant == "textbook" else {NEIGHBOURS}
        assert set(res.counts) == sites
        for site in sites:
            s = run.stats[site]
            assert res.counts[site] == (s.executed, s.skipped, s.entries), (variant, site)
        assert res.counts[NEIGHBOURS][2] == res.expansions - 1  # the goal's moves are not looked at
    # 4-connected unless asked: the default is the Manhattan optimum
    expected = reference_distances(grid.blocked, start, False)[goal]
    assert search(grid, start, goal).path.cost == expected
    assert search(grid, start, goal, diagonal=True).path.cost < expected


def test_diagonal_must_be_a_bool():
    grid = GridMap(np.zeros((4, 4), dtype=bool))
    assert astar(grid, (0, 0), (3, 3), diagonal=np.True_).cost == pytest.approx(3 * SQRT2)
    assert astar(grid, (0, 0), (3, 3), diagonal=np.False_).cost == 6
    for bad in (1, 0, "yes", None):
        with pytest.raises(OptionError, match=f"diagonal {bad!r} is not allowed; allowed: True or False"):
            astar(grid, (0, 0), (3, 3), diagonal=bad)


def test_is_valid_path_accepts_diagonal_moves_only_when_asked():
    grid = GridMap(np.zeros((3, 3), dtype=bool))
    diagonal = [(0, 0), (1, 1), (2, 2)]
    assert is_valid_path(grid, diagonal, (0, 0), (2, 2), diagonal=True)
    assert is_valid_path(grid, np.array(diagonal), (0, 0), (2, 2), True)
    assert not is_valid_path(grid, diagonal, (0, 0), (2, 2))
    assert not is_valid_path(grid, diagonal, (0, 0), (2, 2), diagonal=False)


def test_searches_stay_right_when_the_generation_counter_wraps():
    """The scratch arrays mark a query's cells with a generation number; when it reaches its
    limit the marks are cleared and counting starts again, so cells an old query marked with
    the number the counter restarts at are not mistaken for this query's."""
    from robotics.planning.astar import _MAX_GEN, workspace

    grid = maps.random_warehouse(30, 30, seed=3)
    free = grid.free_cells()
    queries = [(free[0], free[-1]), (free[-1], free[len(free) // 2]), (free[5], free[-9])]
    want = [(q, reference_distances(grid.blocked, q[0], True)[q[1]]) for q in queries]
    fresh = GridMap(grid.blocked.copy())
    astar(fresh, free[0], free[-1], diagonal=True)  # marks its cells with generation 1
    ws = workspace(fresh)
    for (start, goal), cost in want:
        ws.gen = _MAX_GEN  # the next query wraps the counter
        path = astar(fresh, start, goal, diagonal=True)
        assert path.cost == pytest.approx(cost, abs=1e-9), (start, goal)
        assert moves_ok(fresh, path.cells, start, goal, True)
        assert path == astar(grid, start, goal, diagonal=True)


def test_a_planned_paths_array_holds_its_cells():
    grid = maps.random_warehouse(30, 30, seed=2)
    for variant in VARIANTS:
        path = astar(grid, (0, 0), (29, 29), variant=variant, diagonal=True)
        assert path.array.shape == (len(path.cells), 2)
        assert np.array_equal(path.array, np.array(path.cells))


def test_a_knob_a_loop_cannot_take_is_refused_naming_the_site():
    grid = maps.random_warehouse(30, 30, seed=2)
    for site, kwargs in ((NEIGHBOURS, {"neighbours": ak.Value(2.0)}),
                         (OPEN_SCAN, {"open_scan": ak.Value(2.0), "variant": "textbook"})):
        with pytest.raises(OptionError, match=f"knob value:2 cannot drive the loop site {site}; "
                                              "allowed: exact, modulo, truncate, random"):
            search(grid, (0, 0), (29, 29), **kwargs)
    # the tuned planner has no open-list scan: its knob is never looked at
    ignored = search(grid, (0, 0), (29, 29), open_scan=ak.Value(2.0))
    assert ignored.path == astar(grid, (0, 0), (29, 29))


@pytest.mark.parametrize("variant", VARIANTS)
def test_global_modulo_on_the_neighbour_loop_alone_counts_across_calls(variant):
    """Only the neighbour loop approximated (the scan exact): its global count still continues
    from call to call, so the run skips floor(seen * rate) of all it has seen."""
    grid = maps.random_warehouse(30, 30, seed=2)
    free = grid.free_cells()
    with ak.use({NEIGHBOURS: ak.Modulo(0.75, "global")}) as run:
        for i in range(6):
            with contextlib.suppress(NoPathError):
                search(grid, free[7 * i], free[-1 - 5 * i], variant=variant,
                       neighbours=ak.Modulo(0.75, "global"))
            stats = run.stats[NEIGHBOURS]
            seen = stats.executed + stats.skipped
            assert stats.skipped == (3 * seen) // 4, i


def test_random_perforation_of_the_neighbour_loop_depends_on_seed_and_call():
    grid = maps.random_warehouse(40, 40, seed=4)
    start, goal = grid.free_cells()[0], grid.free_cells()[-1]

    def counts(seed, calls=2):
        knob = ak.Random(0.3, seed=seed)
        with ak.use({NEIGHBOURS: knob}):
            return [search(grid, start, goal, neighbours=knob, diagonal=True).counts[NEIGHBOURS]
                    for _ in range(calls)]

    first = counts(1)
    assert first == counts(1)  # reproducible
    assert first[0] != first[1]  # the second call of a run draws another stream
    assert first != counts(2)  # another seed, another stream

"""Compiled (numba) parts of `robotics.fleets.spacetime`: the reservation hash table and the search.

Reservations are int64 keys in an open-addressing hash table (linear probing, ``EMPTY`` = -1)
with an int32 count per key, so a robot's path can be added and removed again (repair
replans one robot at a time against all the others). A key packs a time, a tag and a cell:
``((t * TAGS + tag) << CODE_BITS) | code(r, c)`` with ``code = (r + OFF) << COL_BITS | (c + OFF)``,
which needs no grid (reserved cells may lie off the map, e.g. a clearance around a border
cell). Tags: `VERTEX` (the cell is within the clearance of a robot at t), `EXACT` (a robot is
on the cell at t; only stored when it differs from `VERTEX`), `ENTERED` (a robot moves into
the cell in the step t -> t+1) and ``MOVE0 + direction`` (a robot leaves the cell at t in
that direction, ``direction = (dr + 1) * 3 + (dc + 1)``).

The search works on the padded free mask of `GridMap.padded_free` (cell (r, c) is index
``(r + 1) * W + c + 1``), like `robotics.planning.astar_kernels`; see `search` for its state and order.
It takes the reservations as one record (`Reservations.compiled`: the table, the cells held for
good and the conflict options) and the mission as another (its phase targets and heuristics).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from robotics.fleets.reverse_kernels import FINAL, link, unlink
from robotics.fleets.reverse_kernels import distance as reverse_distance
from robotics.planning.field_kernels import SQRT2, lazy_distance

EMPTY = -1
TAGS = 16
VERTEX, EXACT, ENTERED, MOVE0 = 0, 1, 2, 3
COL_BITS = 21  # bits of a column's part of a cell code
CODE_BITS = 2 * COL_BITS  # bits of a cell code (row part above the column part)
OFF = 1 << (COL_BITS - 1)  # cells (r, c) with -OFF <= r, c < OFF have a code
MAX_TIME = (1 << (63 - CODE_BITS)) // TAGS  # keys hold times 0 <= t < MAX_TIME
NEVER = np.iinfo(np.int64).max  # a cell that is not held forever
NO_PATH, START_UNUSABLE, GROW = -1, -2, -3

# wait, up, down, left, right, then the diagonals: the documented order of tries
DR = np.array([0, -1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
DC = np.array([0, 0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(inline="always")
def _slot(key: int, mask: int) -> np.int64:
    """The first slot of ``key`` in a table of ``mask + 1`` slots: MurmurHash3's 64-bit
    finaliser, whose low bits depend on every bit of the key (a multiply and one shift, as
    before, left the time in the key's high bits out of them: every time of a cell probed one
    run of slots)."""
    h = np.uint64(key)
    h ^= h >> np.uint64(33)
    h *= np.uint64(0xFF51AFD7ED558CCD)
    h ^= h >> np.uint64(33)
    h *= np.uint64(0xC4CEB9FE1A85EC53)
    h ^= h >> np.uint64(33)
    return np.int64(h & np.uint64(mask))


@njit(inline="always")
def _count_key(keys: np.ndarray, counts: np.ndarray, k: int, delta: int, mask: int) -> int:
    """`table_add` of one key: 1 if it took a new slot."""
    i = _slot(k, mask)
    while True:
        if keys[i] == k:
            counts[i] += delta
            return 0
        if keys[i] == EMPTY:
            keys[i] = k
            counts[i] = delta
            return 1
        i = (i + 1) & mask


@njit(cache=True)
def table_add(keys: np.ndarray, counts: np.ndarray, new: np.ndarray, delta: int) -> int:
    """Add ``delta`` to the count of every key of ``new``; returns how many slots were taken.

    The caller keeps the table at most half full (see `Reservations`)."""
    mask = keys.size - 1
    taken = 0
    for k in new:
        taken += _count_key(keys, counts, k, delta, mask)
    return taken


@njit(cache=True)
def table_count(keys: np.ndarray, counts: np.ndarray, key: int) -> int:
    """The count of ``key`` (0 when absent)."""
    mask = keys.size - 1
    i = _slot(key, mask)
    while True:
        k = keys[i]
        if k == key:
            return int(counts[i])
        if k == EMPTY:
            return 0
        i = (i + 1) & mask


@njit(inline="always")
def _code(r: int, c: int) -> int:
    """The code of cell (r, c): its row above its column, both offset by `OFF`."""
    return ((r + OFF) << COL_BITS) | (c + OFF)


@njit(cache=True)
def key(t: int, tag: int, r: int, c: int) -> int:
    return ((t * TAGS + tag) << CODE_BITS) | _code(r, c)


@njit(cache=True)
def table_paths(keys, counts, cells, offsets, clearance, exact, swap, following, delta):
    """Add ``delta`` to the count of every key that the paths ``cells[offsets[i]:offsets[i +
    1]]`` (times from 0 in each) reserve, straight into the table (no array of keys): `VERTEX`
    of every cell within ``clearance``, with ``exact`` `EXACT` of the cell itself, with ``swap``
    ``MOVE0 + direction`` of every one-cell move and with ``following`` `ENTERED` of the cell
    every move enters. Returns how many slots were taken (the caller keeps the table at most
    half full: at most `key_bound` keys)."""
    mask = keys.size - 1
    taken = 0
    for i in range(offsets.size - 1):
        lo, hi = offsets[i], offsets[i + 1]
        for e in range(lo, hi):
            t = e - lo
            r, c = cells[e, 0], cells[e, 1]
            for dr in range(-clearance, clearance + 1):
                for dc in range(-clearance, clearance + 1):
                    taken += _count_key(keys, counts, key(t, VERTEX, r + dr, c + dc), delta, mask)
            if exact:
                taken += _count_key(keys, counts, key(t, EXACT, r, c), delta, mask)
            if e + 1 < hi and (cells[e + 1, 0] != r or cells[e + 1, 1] != c):
                dr, dc = cells[e + 1, 0] - r, cells[e + 1, 1] - c
                if swap and max(abs(dr), abs(dc)) == 1:  # no one-step move swaps with a jump
                    taken += _count_key(keys, counts, key(t, MOVE0 + (dr + 1) * 3 + dc + 1, r, c),
                                        delta, mask)
                if following:
                    taken += _count_key(keys, counts, key(t, ENTERED, cells[e + 1, 0],
                                                          cells[e + 1, 1]), delta, mask)
    return taken


@njit(cache=True)
def table_path(keys, counts, path, clearance, exact, swap, following, delta):
    """`table_paths` of one path (an (steps, 2) array)."""
    offsets = np.empty(2, dtype=np.int64)
    offsets[0], offsets[1] = 0, path.shape[0]
    return table_paths(keys, counts, path, offsets, clearance, exact, swap, following, delta)


@njit(cache=True)
def key_bound(cells: int, paths: int, clearance: int, exact: bool, swap: bool,
              following: bool) -> int:
    """At most how many keys `table_paths` makes for ``paths`` paths of ``cells`` cells in all:
    one per cell of each clearance square (and `EXACT`), one per move and kind."""
    return (cells * ((2 * clearance + 1) ** 2 + int(exact))
            + (cells - paths) * (int(swap) + int(following)))


@njit(cache=True)
def last_held(keys: np.ndarray, counts: np.ndarray, r: int, c: int, static_from: int) -> int:
    """The last time < ``static_from`` that cell (r, c) is within the clearance of a robot
    (-1 if never)."""
    for t in range(static_from - 1, -1, -1):
        if table_count(keys, counts, key(t, VERTEX, r, c)) > 0:
            return t
    return -1


@njit(cache=True)
def steps(cost: float, diagonal: bool) -> float:
    """A lower bound on the steps of a path of ``cost``: the cost itself on 4-connected grids
    (unit moves); with diagonal moves, which cost sqrt(2), cost / sqrt(2) (admissible and
    consistent)."""
    return cost / SQRT2 if diagonal else cost


@njit(inline="always")
def _final_distance(diagonal, g, final, row, q):
    """The distance part of the heuristic at padded cell ``q`` for target ``row`` where it is
    final already (-1.0 where it is not: `_distance` searches on): ``g`` and ``final`` are
    the fields' distances and what says which are final (`_known`)."""
    done = final[row, q] == 0 if diagonal else final[row, q] == FINAL
    return steps(g[row, q], diagonal) if done else -1.0


@njit(cache=True)
def _distance(free, width, diagonal, fields, row, q):
    """The distance part of the heuristic at padded cell ``q`` for target ``row``, searching
    the fields on as far as it takes: the octile lazy fields or (4-connected) the reverse
    searches of ``fields = (lazy, reverse)``. Not inlined into the search: handing the records
    on costs a reference count per array in them (about 35 atomic operations, which done for
    every successor took most of a search's time), so only a distance not final yet pays it."""
    lazy, reverse = fields
    if diagonal:
        return steps(lazy_distance(free, width, diagonal, lazy, row, q), diagonal)
    return reverse_distance(free, width, reverse, row, q)


@njit(inline="always")
def _aim(phase, done, tr, tmap, rest, gmap):
    """The row of the fields a state in ``phase`` heads for (-1 in a forced wait) and the
    least cost of the phases after that one."""
    if phase >= done:
        return gmap, 0.0
    if tr[phase] < 0:
        return -1, rest[phase]
    return tmap[phase], rest[phase + 1]


@njit(inline="always")
def _known(diagonal, fields):
    """What `_final_distance` reads: the lazy fields' ``g`` and ``avail`` (with ``diagonal``;
    a cell not available is final), else the reverse searches' ``g`` and ``state``."""
    if diagonal:
        return fields[0][0], fields[0][1]
    return fields[1][0], fields[1][1]


@njit(cache=True)
def _settle(phase: int, r: int, c: int, tr: np.ndarray, tc: np.ndarray) -> int:
    while phase < tr.size and tr[phase] == r and tc[phase] == c:
        phase += 1
    return phase


@njit(cache=True)
def _less(f: np.ndarray, t: np.ndarray, a: int, b: int) -> bool:
    """Heap order of nodes a and b: smaller f, then the later time, then the first made."""
    if f[a] != f[b]:
        return f[a] < f[b]
    if t[a] != t[b]:
        return t[a] > t[b]
    return a < b


@njit(inline="always")
def _push(heap: np.ndarray, size: int, node: int, f: np.ndarray, t: np.ndarray) -> None:
    """Add ``node`` to the heap of ``size`` (the caller keeps room for it)."""
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if not _less(f, t, node, heap[parent]):
            break
        heap[i] = heap[parent]
        i = parent
    heap[i] = node


@njit(cache=True)
def _pop(heap: np.ndarray, size: int, f: np.ndarray, t: np.ndarray) -> int:
    """Remove and return the top node; ``size`` is the size before the pop."""
    top = heap[0]
    size -= 1
    last = heap[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and _less(f, t, heap[child + 1], heap[child]):
            child += 1
        if not _less(f, t, heap[child], last):
            break
        heap[i] = heap[child]
        i = child
    if size > 0:
        heap[i] = last
    return top


@njit(inline="always")
def _closed_add(closed: np.ndarray, key: int) -> bool:
    """Insert ``key`` into the hash set ``closed`` (the caller keeps it at most half full);
    False if it was there."""
    mask = closed.size - 1
    i = _slot(key, mask)
    while closed[i] != EMPTY:
        if closed[i] == key:
            return False
        i = (i + 1) & mask
    closed[i] = key
    return True


@njit(cache=True)
def _closed_has(closed: np.ndarray, key: int) -> bool:
    mask = closed.size - 1
    i = _slot(key, mask)
    while closed[i] != EMPTY:
        if closed[i] == key:
            return True
        i = (i + 1) & mask
    return False


@njit(cache=True)
def latest_times(free, width, forever, goal, diagonal, latest):
    """Fill ``latest`` (one entry per padded cell): ``latest[p]``: the latest time a robot may be on padded cell ``p`` and still reach
    ``goal`` (and stay there) against the cells held for good alone (``forever``: the time each
    is held from; `NEVER` if not), -1 where it never can, `NEVER` where no hold is in the way.

    A relaxation of the space-time search (no other reservation, every move of the 8 allowed):
    a state (p, t) with ``t > latest[p]`` can reach the goal in no search, so pruning it
    changes nothing the search returns. ``latest[p] = min(forever[p] - 1, max over moves
    p -> q of latest[q] - 1)``, ``latest[goal] = NEVER``: cells joined to the goal by cells
    never held first (a flood fill), then the others in decreasing order of their value (a
    bucket queue of doubly linked lists: each cell moves to a higher bucket when it improves).
    """
    n = free.size
    latest[:] = -1
    moves = np.array([-width, 1, width, -1, -width + 1, width + 1, width - 1, -width - 1])
    steps = 8 if diagonal else 4
    top = 0  # the largest finite value: a hold's time - 1
    for p in range(n):
        if free[p] and forever[p] != NEVER and forever[p] > top:
            top = forever[p]
    head = np.full(top + 1, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    prv = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    size = i = 0
    if forever[goal] == NEVER:
        queue[0] = goal
        latest[goal] = NEVER
        size = 1
    else:  # held from some time on (with "vanish" the robot need not stay)
        _raise(latest, head, nxt, prv, goal, forever[goal] - 1)
    while i < size:  # the flood fill of never-held cells
        p = queue[i]
        i += 1
        for s in range(steps):
            q = p + moves[s]
            if not free[q] or latest[q] == NEVER:
                continue
            if forever[q] == NEVER:
                latest[q] = NEVER
                queue[size] = q
                size += 1
            else:
                _raise(latest, head, nxt, prv, q, forever[q] - 1)
    for v in range(top, -1, -1):  # the held and the cells behind them, latest first
        while head[v] != -1:
            p = head[v]
            unlink(head, nxt, prv, p, v)
            for s in range(steps):
                q = p + moves[s]
                if free[q] and latest[q] != NEVER:
                    _raise(latest, head, nxt, prv, q, min(forever[q] - 1, v - 1))
    return latest


@njit(inline="always")
def _raise(latest, head, nxt, prv, q, v):
    """Raise ``latest[q]`` to ``v`` (moving it to bucket v) when that is higher."""
    if v <= latest[q]:
        return
    if latest[q] >= 0:
        unlink(head, nxt, prv, q, latest[q])
    latest[q] = v
    link(head, nxt, prv, q, v)


@njit(cache=True)
def room(cap, latest):
    """A search's room for ``cap`` nodes: ``(rows, cols, times, phases, parents, f, heap,
    closed, latest, state)``; ``closed`` is a hash set of at least 2 * ``cap`` slots (at most
    half full), ``latest`` (one entry per padded cell) is filled when the pruning begins and
    ``state`` holds (nodes, heap size, expansions, pruning) between the calls of one search
    (zeros: a new search). The room may be reused from search to search (`search` clears
    ``closed`` when it starts one)."""
    size = 16
    while size < 2 * cap:
        size *= 2
    return (np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.float64),
            np.empty(cap, dtype=np.int64), np.full(size, EMPTY, dtype=np.int64),
            latest, np.zeros(4, dtype=np.int64))


@njit(cache=True)
def grown(old, factor):
    """``old`` with room for ``factor`` times the nodes, everything in it kept (``closed``
    hashed again), so the search goes on where it stopped."""
    nr, nc, nt, nph, npar, nf, heap, closed, latest, state = old
    nodes, size = state[0], state[1]
    new = room(nr.size * factor, latest)
    for a, b in ((nr, new[0]), (nc, new[1]), (nt, new[2]), (nph, new[3]), (npar, new[4])):
        b[:nodes] = a[:nodes]
    new[5][:nodes] = nf[:nodes]
    new[6][:size] = heap[:size]
    for key in closed:
        if key != EMPTY:
            _closed_add(new[7], key)
    return new[:9] + (state,)


@njit(cache=True)
def search(table, mission, free: np.ndarray, width: int, sr: int, sc: int, diagonal: bool,
           max_time: int, prune_after: int, room) -> tuple[int, int, np.ndarray]:
    """Space-time A* from (sr, sc) through the mission's phase targets on the padded ``free``
    mask; ``max_time < 0``: no bound on the arrival.

    ``table`` is the reservations' record ``(keys, counts, forever, stay, swap, following,
    exact_tag, static_from)`` (`Reservations.compiled`), ``mission`` the record ``(tr, tc,
    tmap, rest, fields, gmap)``: the phase targets (tr, tc; -1 is a forced wait), the row of
    ``fields`` for each target, the least cost of the phases after each, the distances to
    every target, searched only as far as the search asks (``fields = (lazy, reverse)``: with
    ``diagonal`` a `robotics.planning.field_kernels.lazy_fields` record, else a
    `robotics.fleets.reverse_kernels.record`; the other one is not used) and the goal's row.

    States are (cell, t, phase); a state with t >= ``static_from`` is the same state as at
    ``static_from`` (nothing changes after the last reservation), so the search is finite.
    h = the distance to the phase's target (`steps` of its field) plus ``rest`` of the
    mission, and with ``stay`` at least ``ef - t``: the robot may finish on its goal only from
    ``ef`` on, one step after the last time another robot is near the goal (consistent, so
    arrival stays optimal, and the search does not fill the space-time cone before ``ef``).
    After ``prune_after`` expansions (a search filling the space-time cone, as one that
    fails does) it prunes the states from which the goal is out of reach against the cells
    held for good (`latest_times`): no state on a path to the goal is lost and the others keep
    their order (node numbers only skip), so the path is the same; a failing search ends early.
    The nodes live in ``room`` (`room`; arrays that grew inside the loop would cost reference
    counting on every iteration): before an expansion that might not fit, the search saves
    where it is in ``room`` and returns `GROW`; called again with `grown` room it goes on from
    there (no work is done twice).
    Returns (number of cells or `NO_PATH` / `START_UNUSABLE` / `GROW`, the expansions of this
    call, the path as an (cells, 2) array of rows and columns: what `SpacetimePath.array` is).
    """
    keys, counts, forever, stay, swap, following, exact_tag, static_from = table
    tr, tc, tmap, rest, fields, gmap = mission
    dist, final = _known(diagonal, fields)
    done = tr.size
    gr, gc = tr[done - 1], tc[done - 1]
    gp = (gr + 1) * width + gc + 1
    empty = np.empty((0, 2), dtype=np.int64)
    nr, nc, nt, nph, npar, nf, heap, closed, latest, state = room
    cap = nr.size
    ef = 0
    if stay:
        if forever[gp] != NEVER:
            return NO_PATH, 0, empty  # the goal is held for good: no place to stay
        ef = last_held(keys, counts, gr, gc, static_from) + 1
    nodes, size, expansions, pruning = state[0], state[1], state[2], state[3] != 0
    before = expansions
    if nodes == 0:  # a new search (in room that a search before may have used), not one
        closed[:] = EMPTY  # that goes on in grown room
        phase0 = _settle(0, sr, sc, tr, tc)
        p0 = (sr + 1) * width + sc + 1
        row, h0 = _aim(phase0, done, tr, tmap, rest, gmap)
        if row >= 0:
            d = _final_distance(diagonal, dist, final, row, p0)
            h0 += d if d >= 0 else _distance(free, width, diagonal, fields, row, p0)
        usable = forever[p0] > 0 and table_count(keys, counts, key(0, VERTEX, sr, sc)) == 0
        if usable and following and not (phase0 == done and not stay):
            usable = table_count(keys, counts, key(0, ENTERED, sr, sc)) == 0
        if not usable or h0 == np.inf:
            return START_UNUSABLE, 0, empty
        nr[0], nc[0], nt[0], nph[0], npar[0], nf[0] = sr, sc, 0, phase0, -1, max(h0, float(ef))
        nodes = 1
        heap[0] = 0
        size = 1
    span = done + 1
    steps = 9 if diagonal else 5
    while size > 0:
        if nodes + steps > cap:  # the next expansion might not fit: save, ask for room
            state[0], state[1], state[2], state[3] = nodes, size, expansions, pruning
            return GROW, expansions - before, empty
        node = _pop(heap, size, nf, nt)
        size -= 1
        r, c, t, phase = nr[node], nc[node], nt[node], nph[node]
        if pruning and t > latest[(r + 1) * width + c + 1]:
            continue  # a dead state made before the pruning began
        tk = min(t, static_from)
        if not _closed_add(closed, ((tk * span + phase) << CODE_BITS) | _code(r, c)):
            continue
        expansions += 1
        if expansions >= prune_after and not pruning:
            latest_times(free, width, forever, gp, diagonal, latest)
            pruning = True
        if phase == done and r == gr and c == gc and (not stay or t >= ef):
            n = 0
            k = node
            while k >= 0:
                n += 1
                k = npar[k]
            path = np.empty((n, 2), dtype=np.int64)
            k = node
            for i in range(n - 1, -1, -1):
                path[i, 0], path[i, 1] = nr[k], nc[k]
                k = npar[k]
            return n, expansions - before, path
        if max_time >= 0 and t >= max_time:
            continue
        p = (r + 1) * width + c + 1
        forced = phase < done and tr[phase] < 0
        t1 = t + 1
        for s in range(1 if forced else steps):
            dr, dc = DR[s], DC[s]
            q = p + dr * width + dc
            if not free[q]:
                continue
            if dr != 0 and dc != 0 and (not free[p + dr * width] or not free[p + dc]):
                continue  # no corner cutting
            if forever[q] <= t1 or (pruning and t1 > latest[q]):
                continue  # held for good, or the goal is out of reach from (q, t1)
            r1, c1 = r + dr, c + dc
            phase1 = _settle(phase + 1, r1, c1, tr, tc) if forced else _settle(phase, r1, c1,
                                                                                tr, tc)
            tk = min(t1, static_from)
            if _closed_has(closed, ((tk * span + phase1) << CODE_BITS) | _code(r1, c1)):
                continue  # the cheap tests first: the reservations' table is large
            if t < static_from:
                if dr != 0 or dc != 0:
                    if swap and table_count(
                            keys, counts, key(t, MOVE0 + (1 - dr) * 3 + (1 - dc), r1, c1)) > 0:
                        continue  # a robot makes the opposite move
                    if following and table_count(keys, counts, key(t, exact_tag, r1, c1)) > 0:
                        continue  # a robot was on the cell we enter
                if t1 < static_from:
                    if table_count(keys, counts, key(t1, VERTEX, r1, c1)) > 0:
                        continue
                    gone = phase1 == done and not stay
                    if following and not gone and table_count(
                            keys, counts, key(t1, ENTERED, r1, c1)) > 0:
                        continue  # a robot enters our cell right after
            row, h = _aim(phase1, done, tr, tmap, rest, gmap)
            if row >= 0:  # (the records in `fields` are handed on only when needed)
                d = _final_distance(diagonal, dist, final, row, q)
                h += d if d >= 0 else _distance(free, width, diagonal, fields, row, q)
            if h == np.inf:
                continue
            nr[nodes], nc[nodes], nt[nodes], nph[nodes], npar[nodes] = r1, c1, t1, phase1, node
            nf[nodes] = max(t1 + h, float(ef))
            _push(heap, size, nodes, nf, nt)
            size += 1
            nodes += 1
    return NO_PATH, expansions - before, empty


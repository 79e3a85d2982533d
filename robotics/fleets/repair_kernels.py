"""Compiled targeted repair (`robotics.fleets.repair`): the whole loop in one call.

For the usual missions (one goal each, a 4-connected grid, no clearance) `targeted` does what
`robotics.fleets.repair._targeted` does with a `robotics.fleets.spacetime.Reservations` and a
space-time search per robot: it reserves the fleet's paths (`spacetime_kernels.table_paths`:
the same keys, the goals held for good from the arrival on in the dense array the search
reads), then replans the robot in the most conflicts (ties: the smaller name) around all the
others with `spacetime_kernels.search` (the same search, against the same reservations: the
same paths), until no conflict is left or no conflicting robot can be replanned. The Python
loop cost ~70 us a replanned robot (reservations changed path by path, the mission and the
distances set up, the search's records handed over) against ~55 us of search.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from robotics.fleets import reverse_kernels as rk
from robotics.fleets.spacetime_kernels import (
    CODE_BITS,
    EMPTY,
    GROW,
    NEVER,
    VERTEX,
    _slot,
    grown,
    key_bound,
    search,
    table_paths,
)

#: what `targeted` returns for ``left`` when the paths' last cells are not on distinct cells of
#: the map (a cell held for good by two robots): the caller repairs with `Reservations`
UNSUPPORTED = -1
#: ... and when the last robot it replanned found a path of ``max_steps`` or more (the table's
#: keys hold fewer: `Reservations.add` would refuse it)
TOO_LONG = -2


@njit(cache=True)
def targeted(cells, offsets, rank, starts, goals, pairs, keys, counts, free, width, forever,
             stay, swap, following, records, room, prune_after, max_steps):
    """Reserve the fleet's paths (robot i's: ``cells[offsets[i]:offsets[i + 1]]``) and repair
    the conflicts ``pairs`` (one (robot, robot) row each) as `robotics.fleets.repair._targeted`
    does; robot i's mission goes from padded cell ``starts[i]`` to ``goals[i]`` (both free),
    ``rank[i]`` is its place in the order of the names.

    ``keys`` / ``counts``: an empty table with room for the fleet's keys at most half full,
    returned empty again (or the larger table it outgrew it for, empty);
    ``forever``: the padded map's all-`NEVER` array the searches read the goals' holds from
    (left all `NEVER` again on return); ``records``: the search's distance records (lazy, unused;
    a one-source `robotics.fleets.reverse_kernels.record`); ``room``: a search's room
    (`spacetime_kernels.room`); ``max_steps``: the steps a path must stay under. Returns
    (conflicts left or `UNSUPPORTED` / `TOO_LONG`, expansions, the
    robots replanned in order, the offsets of their new paths in the next, the new paths, the
    table's keys and counts).
    """
    n = offsets.size - 1
    length, last = _fleet_ends(cells, offsets, free, width, forever, stay)
    if length.size == 0:
        return UNSUPPORTED, 0, offsets[:0], offsets[:1], cells[:0], keys, counts
    taken = table_paths(keys, counts, cells, offsets, 0, False, swap, following, 1)
    longest = length.max()

    m = pairs.shape[0]
    count = np.zeros(n, dtype=np.int64)
    first = np.zeros(n + 1, dtype=np.int64)  # robot i's conflicts: of_robot[first[i]:first[i + 1]]
    for j in range(m):
        for s in range(2):
            count[pairs[j, s]] += 1
            first[pairs[j, s] + 1] += 1
    for i in range(n):
        first[i + 1] += first[i]
    fill = first[:-1].copy()
    of_robot = np.empty(2 * m, dtype=np.int64)
    for j in range(m):
        for s in range(2):
            of_robot[fill[pairs[j, s]]] = j
            fill[pairs[j, s]] += 1
    alive = np.ones(m, dtype=np.bool_)
    left = m

    repaired = np.empty(n, dtype=np.int64)
    bounds = np.zeros(n + 1, dtype=np.int64)
    out = np.empty((max(1024, 4 * longest), 2), dtype=np.int64)
    done = expansions = 0
    while left:
        best = -1  # the robot in the most conflicts, ties: the smaller name
        for i in range(n):
            if count[i] and (best < 0 or count[i] > count[best]
                             or (count[i] == count[best] and rank[i] < rank[best])):
                best = i
        order = np.full(1, best, dtype=np.int64)
        chosen, k, path, sorted_all = -1, 0, cells[:0], False
        while True:
            if k == order.size:
                if sorted_all:
                    break
                # the first cannot be replanned: the others, the most conflicts first
                order = np.nonzero(count)[0]
                order = order[order != best]
                order = order[np.argsort(-count[order] * n + rank[order])]
                k, sorted_all = 0, True
                continue
            i = order[k]
            k += 1
            path, work, keys, counts, taken, longest = _replan(
                i, cells, offsets, starts, goals, keys, counts, taken, length, last, longest,
                free, width, forever, stay, swap, following, records, room, prune_after)
            if path.shape[0]:  # (a search that finds nothing counts no expansions, as in
                expansions += work  # `_targeted`, where it raises)
                chosen = i
                break
        if chosen < 0:
            break  # no conflicting robot can be replanned around the others
        steps = path.shape[0]
        if bounds[done] + steps > out.shape[0]:
            bigger = np.empty((2 * (bounds[done] + steps), 2), dtype=np.int64)
            bigger[:bounds[done]] = out[:bounds[done]]
            out = bigger
        out[bounds[done]:bounds[done] + steps] = path
        repaired[done] = chosen
        bounds[done + 1] = bounds[done] + steps
        done += 1
        if steps >= max_steps:
            left = TOO_LONG
            break
        for j in of_robot[first[chosen]:first[chosen + 1]]:
            if alive[j]:
                alive[j] = False
                left -= 1
                count[pairs[j, 0]] -= 1
                count[pairs[j, 1]] -= 1
    if stay:
        for i in range(n):
            forever[last[i]] = NEVER
    keys[:] = EMPTY  # the table clean again (cheaper than looking each key up again)
    counts[:] = 0
    return left, expansions, repaired[:done], bounds[:done + 1], out[:bounds[done]], keys, counts


@njit(cache=True)
def _fleet_ends(cells, offsets, free, width, forever, stay):
    """Each path's length and the padded cell it ends on; with ``stay`` that cell held in
    ``forever`` from the arrival on. Empty arrays (``forever`` untouched) when a path ends off
    the map or two end on one cell (held twice)."""
    n = offsets.size - 1
    length = np.empty(n, dtype=np.int64)
    last = np.empty(n, dtype=np.int64)
    rows, cols = free.size // width - 2, width - 2
    for i in range(n):
        length[i] = offsets[i + 1] - offsets[i]
        r, c = cells[offsets[i + 1] - 1, 0], cells[offsets[i + 1] - 1, 1]
        last[i] = (r + 1) * width + c + 1
        if stay and (not (0 <= r < rows and 0 <= c < cols) or forever[last[i]] != NEVER):
            for j in range(i):
                forever[last[j]] = NEVER
            return length[:0], last[:0]
        if stay:
            forever[last[i]] = length[i] - 1
    return length, last


@njit(cache=True)
def _replan(i, cells, offsets, starts, goals, keys, counts, taken, length, last, longest, free,
            width, forever, stay, swap, following, records, room, prune_after):
    """Release robot i's path (its first: it is still in conflicts), search its mission around
    the others and reserve what it finds, or its old path again when there is none. Returns
    (the new path, empty if none; expansions; the table, its slots taken; the longest path)."""
    lo, hi = offsets[i], offsets[i + 1]
    old = cells[lo:hi]
    taken += table_paths(keys, counts, old, _span(hi - lo), 0, False, swap, following, -1)
    if stay:
        forever[last[i]] = NEVER
    length[i] = 0
    static_from = length.max() if hi - lo == longest else longest
    path, work = cells[:0], 0
    if (static_from + 1) * 2 < 1 << (63 - CODE_BITS):  # (`spacetime_astar`'s bound)
        rec = records[1]
        rk.reset(rec, width)
        rk.start(rec, width, goals[i:i + 1], starts[i:i + 1])
        goal = np.full(1, goals[i] // width - 1, dtype=np.int64)
        goal_col = np.full(1, goals[i] % width - 1, dtype=np.int64)
        mission = (goal, goal_col, np.zeros(1, dtype=np.int64), np.zeros(2), records, 0)
        table = (keys, counts, forever, stay, swap, following, VERTEX, static_from)
        here = room
        here[-1][:] = 0  # a new search
        while True:
            found, w, path = search(table, mission, free, width, starts[i] // width - 1,
                                    starts[i] % width - 1, False, -1, prune_after, here)
            work += w
            if found != GROW:
                break
            here = grown(here, 4)  # on where it stopped, with more room
    new = path if path.shape[0] else old
    steps = new.shape[0]
    keys, counts, taken = _room_for(keys, counts, taken, key_bound(steps, 1, 0, False, swap,
                                                                   following))
    taken += table_paths(keys, counts, new, _span(steps), 0, False, swap, following, 1)
    last[i] = (new[steps - 1, 0] + 1) * width + new[steps - 1, 1] + 1
    if stay:
        forever[last[i]] = steps - 1
    length[i] = steps
    return path, work, keys, counts, taken, max(static_from, steps)


@njit(cache=True)
def _room_for(keys, counts, taken, new):
    """The table (and its slots taken) with room for ``new`` more keys at most half full: as it
    is, or a table 4x its live keys' with them in it (`Reservations._make_room`'s rule)."""
    if 2 * (taken + new) <= keys.size:
        return keys, counts, taken
    live = 0
    for i in range(keys.size):
        if keys[i] != EMPTY and counts[i] > 0:
            live += 1
    size = 1024
    while size <= 4 * (live + new):
        size *= 2
    new_keys = np.full(size, EMPTY, dtype=np.int64)
    new_counts = np.zeros(size, dtype=np.int32)
    mask = size - 1
    for i in range(keys.size):
        if keys[i] != EMPTY and counts[i] > 0:
            j = _slot(keys[i], mask)
            while new_keys[j] != EMPTY:
                j = (j + 1) & mask
            new_keys[j] = keys[i]
            new_counts[j] = counts[i]
    return new_keys, new_counts, live


@njit(inline="always")
def _span(steps):
    """The offsets of one path of ``steps`` cells."""
    offsets = np.empty(2, dtype=np.int64)
    offsets[0], offsets[1] = 0, steps
    return offsets

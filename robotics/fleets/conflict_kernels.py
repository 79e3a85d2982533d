"""Compiled (numba) search of `robotics.fleets.conflicts`: every conflict of a fleet's timed paths.

The paths come flat: ``rows[e], cols[e]`` is entry ``e``, robot ``i``'s entries are
``off[i]:off[i + 1]`` (time ``t = e - off[i]``), robots in the order of their names. The
search goes time step by time step: the cells of the robots on their paths at ``t`` go into a
small hash table (a chain per cell, as large as the fleet: it stays in cache), and each such
robot looks up its clearance square and its move's cells there once; with robots staying at
their goals, a second table maps each goal cell to the robots that stay on it from the end of
their paths on (the stay is never written out step by step). Linear in the number of path
cells (times the clearance square), whatever the map.

Each conflict is one row of ``out``: ``(kind, t, a, b, r1, c1, r2, c2)`` with ``a < b`` the
robots and ``(r1, c1), (r2, c2)`` its two cells; kind codes sort like the kinds' names.
"""

from __future__ import annotations

import numpy as np
from numba import njit

EDGE, FOLLOWING, SWAP, VERTEX = 0, 1, 2, 3  # in the order of the names: results sort by kind
NONE = -1


@njit(inline="always")
def _slot(t, r, c, bits):
    """Fibonacci hashing of (t, r, c): the high bits of the product (the low bits of a product
    depend on the low bits of the key only)."""
    key = (np.uint64(t) << np.uint64(42)) ^ (np.uint64(r) << np.uint64(21)) ^ np.uint64(c)
    return np.int64((key * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(64 - bits))


@njit(cache=True)
def _bits(n):
    """log2 of the table size: at least twice the entries."""
    bits = 4
    while (1 << bits) < 2 * n:
        bits += 1
    return bits


@njit(inline="always")
def _fill(head, nxt, rows, cols, n, bits):
    """Make ``head``/``nxt`` the table of the first ``n`` cells ``(rows[i], cols[i])``: ``head``
    the first entry of each cell's chain in its slot, ``nxt`` the next entry of each chain
    (``head`` has ``2**bits`` slots)."""
    head[:] = NONE
    mask = head.size - 1
    for e in range(n):
        i = _slot(0, rows[e], cols[e], bits)
        nxt[e] = NONE
        while True:
            f = head[i]
            if f == NONE:
                head[i] = e
                break
            if rows[f] == rows[e] and cols[f] == cols[e]:
                nxt[e] = f
                head[i] = e
                break
            i = (i + 1) & mask


@njit(inline="always")
def _find(head, rows, cols, r, c, bits):
    """The first entry at cell ``(r, c)`` (then follow ``nxt``), or `NONE`."""
    mask = head.size - 1
    i = _slot(0, r, c, bits)
    while True:
        f = head[i]
        if f == NONE or (rows[f] == r and cols[f] == c):
            return f
        i = (i + 1) & mask


@njit(inline="always")
def _emit(out, n, kind, t, a, b, r1, c1, r2, c2):
    """Write conflict ``n`` into ``out`` while it has room; returns n + 1 (the caller counts
    on, and runs again with a larger ``out`` when it was too small: an array grown in the
    loop would cost reference counting on every iteration)."""
    if n < out.shape[0]:
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = kind, t, a, b
        out[n, 4], out[n, 5], out[n, 6], out[n, 7] = r1, c1, r2, c2
    return n + 1


@njit(cache=True)
def conflicts(rows, cols, off, stay, clearance, vertex, swap, edge, following, out):
    """Every conflict of the requested kinds (see `robotics.fleets.conflicts`), unsorted, as
    rows ``(kind, t, a, b, r1, c1, r2, c2)`` of ``out`` (an (capacity, 8) int64 array);
    returns their number, which may exceed the capacity: then only the first fit."""
    robots = off.size - 1
    end = off[1:] - off[:-1]
    horizon = end.max() if robots else 0
    bits = _bits(robots)
    size = 1 << bits
    # the goals: robot g stays on (goal_r[g], goal_c[g]) from t = end[g] on
    goal_r, goal_c = rows[off[1:] - 1].copy(), cols[off[1:] - 1].copy()
    ghead, gnxt = np.empty(size, dtype=np.int64), np.empty(robots, dtype=np.int64)
    _fill(ghead, gnxt, goal_r, goal_c, robots, bits)
    # the robots on their paths at t: the first `active` of `order` (longest paths first)
    order = np.argsort(-end, kind="stable")
    head, nxt = np.empty(size, dtype=np.int64), np.empty(robots, dtype=np.int64)
    lr, lc = np.empty(robots, dtype=np.int64), np.empty(robots, dtype=np.int64)
    active = robots
    n = 0
    k = clearance
    for t in range(horizon):
        while active > 0 and end[order[active - 1]] <= t:
            active -= 1
        for i in range(active):
            e = off[order[i]] + t
            lr[i], lc[i] = rows[e], cols[e]
        _fill(head, nxt, lr, lc, active, bits)
        for i in range(active):
            a, r, c = order[i], lr[i], lc[i]
            if vertex:
                for dr in range(-k, k + 1):
                    for dc in range(-k, k + 1):
                        j = _find(head, lr, lc, r + dr, c + dc, bits)
                        while j != NONE:  # robots on their paths at t: each pair from its first
                            if order[j] > a:
                                n = _emit(out, n, VERTEX, t, a, order[j], r, c, r + dr, c + dc)
                            j = nxt[j]
                        if stay:  # robots that stay on their goal since before t
                            g = _find(ghead, goal_r, goal_c, r + dr, c + dc, bits)
                            while g != NONE:
                                if end[g] <= t:
                                    if a < g:
                                        n = _emit(out, n, VERTEX, t, a, g, r, c, r + dr, c + dc)
                                    else:
                                        n = _emit(out, n, VERTEX, t, g, a, r + dr, c + dc, r, c)
                                g = gnxt[g]
            e = off[a] + t
            if t + 1 >= end[a] or (rows[e + 1] == r and cols[e + 1] == c):
                continue  # a does not move at t -> t+1
            r1, c1 = rows[e + 1], cols[e + 1]
            if swap or following:  # who is on a's next cell at t
                j = _find(head, lr, lc, r1, c1, bits)
                while j != NONE:
                    b = order[j]
                    if b != a:
                        f = off[b] + t
                        if swap and a < b and t + 1 < end[b] and rows[f + 1] == r and \
                                cols[f + 1] == c:
                            n = _emit(out, n, SWAP, t, a, b, r, c, r1, c1)
                        if following and (stay or t + 1 < end[b]):
                            n = _emit(out, n, FOLLOWING, t, min(a, b), max(a, b), r, c, r1, c1)
                    j = nxt[j]
                if following and stay:
                    g = _find(ghead, goal_r, goal_c, r1, c1, bits)
                    while g != NONE:
                        if end[g] <= t:
                            n = _emit(out, n, FOLLOWING, t, min(a, g), max(a, g), r, c, r1, c1)
                        g = gnxt[g]
            if edge:  # who else makes the same move
                j = _find(head, lr, lc, r, c, bits)
                while j != NONE:
                    b = order[j]
                    f = off[b] + t
                    if b > a and t + 1 < end[b] and rows[f + 1] == r1 and cols[f + 1] == c1:
                        n = _emit(out, n, EDGE, t, a, b, r, c, r1, c1)
                    j = nxt[j]
    if vertex and stay:  # two robots that both stay: at every time from the later arrival on
        for a in range(robots):
            for dr in range(-k, k + 1):
                for dc in range(-k, k + 1):
                    g = _find(ghead, goal_r, goal_c, goal_r[a] + dr, goal_c[a] + dc, bits)
                    while g != NONE:
                        if g > a:
                            for t in range(max(end[a], end[g]), horizon):
                                n = _emit(out, n, VERTEX, t, a, g, goal_r[a], goal_c[a],
                                          goal_r[g], goal_c[g])
                        g = gnxt[g]
    return n


@njit(cache=True)
def touches(rows, cols, off, chosen, stay, clearance, vertex, swap, edge, following):
    """Whether any robot of ``chosen`` (robot indices) is in a conflict of the requested kinds
    with any robot (see `conflicts`, whose conflicts these are). Conflicts between two robots
    not chosen are not looked for, so no table of the whole fleet is made: one of the chosen
    robots' path cells (keyed by cell), one of their goals and one of all goals (for the
    chosen robots' own look-ups), and each path cell near a chosen robot's cells (a bit
    filter says which) looks its cell and its move up there once per kind. With a few robots
    chosen, 4-7x less work than `conflicts` on the repaired warehouse fleets."""
    robots = off.size - 1
    end = off[1:] - off[:-1]
    k = clearance
    is_chosen = np.zeros(robots, dtype=np.bool_)
    cells = 0
    for x in chosen:
        is_chosen[x] = True
        cells += end[x]
    # the chosen robots' path cells: entry i is robot owner[i] at (at_r[i], at_c[i]) at at_t[i],
    # chained by cell
    owner, where = np.empty(cells, dtype=np.int64), np.empty(cells, dtype=np.int64)
    at_t, at_r, at_c = (np.empty(cells, dtype=np.int64), np.empty(cells, dtype=np.int64),
                        np.empty(cells, dtype=np.int64))
    i = 0
    for x in chosen:
        for e in range(off[x], off[x + 1]):
            owner[i], where[i] = x, e
            at_t[i], at_r[i], at_c[i] = e - off[x], rows[e], cols[e]
            i += 1
    bits = _bits(cells)
    head, nxt = np.empty(1 << bits, dtype=np.int64), np.empty(cells, dtype=np.int64)
    _fill(head, nxt, at_r, at_c, cells, bits)
    # the goals (robot g stays on its last cell from t = end[g] on): all, and the chosen
    goal_r, goal_c = rows[off[1:] - 1].copy(), cols[off[1:] - 1].copy()
    gbits = _bits(robots)
    ghead, gnxt = np.empty(1 << gbits, dtype=np.int64), np.empty(robots, dtype=np.int64)
    ch_r, ch_c = goal_r[chosen], goal_c[chosen]
    cbits = _bits(chosen.size)
    chead, cnxt = np.empty(1 << cbits, dtype=np.int64), np.empty(chosen.size, dtype=np.int64)
    if stay:
        _fill(ghead, gnxt, goal_r, goal_c, robots, gbits)
        _fill(chead, cnxt, ch_r, ch_c, chosen.size, cbits)
    # the cells within the clearance of a chosen robot's path cell (its goal is one): a bit
    # each in a small filter (a false hit only costs the look-ups), so most cells look nothing
    # up; a chosen robot's own cells are all in it
    near = np.zeros(1 << (NEAR_BITS - 6), dtype=np.uint64)
    for i in range(cells):
        _mark_square(near, at_r[i], at_c[i], k)
    for a in range(robots):
        lo, hi = off[a], off[a + 1]
        here = _marked(near, rows[lo], cols[lo])
        for e in range(lo, hi):
            t, r, c = e - lo, rows[e], cols[e]
            moves = e + 1 < hi and (rows[e + 1] != r or cols[e + 1] != c)
            r1, c1 = (rows[e + 1], cols[e + 1]) if moves else (r, c)
            there = here if not moves else _marked(near, r1, c1)
            if not (here or there):
                continue
            if vertex and here:
                for dr in range(-k, k + 1):
                    for dc in range(-k, k + 1):
                        j = _find(head, at_r, at_c, r + dr, c + dc, bits)
                        while j != NONE:  # a chosen robot near (r, c) at t
                            if at_t[j] == t and owner[j] != a:
                                return True
                            j = nxt[j]
                        if stay:  # a chosen robot that stays near (r, c) since before t
                            g = _find(chead, ch_r, ch_c, r + dr, c + dc, cbits)
                            while g != NONE:
                                if chosen[g] != a and end[chosen[g]] <= t:
                                    return True
                                g = cnxt[g]
                            if is_chosen[a]:  # any robot that stays there: a is chosen
                                g = _find(ghead, goal_r, goal_c, r + dr, c + dc, gbits)
                                while g != NONE:
                                    if g != a and end[g] <= t:
                                        return True
                                    g = gnxt[g]
            if moves and there and (swap or following):  # a chosen robot on a's next cell at t
                j = _find(head, at_r, at_c, r1, c1, bits)
                while j != NONE:
                    x, f = owner[j], where[j]
                    if at_t[j] == t and x != a:
                        if swap and t + 1 < end[x] and rows[f + 1] == r and cols[f + 1] == c:
                            return True
                        if following and (stay or t + 1 < end[x]):
                            return True  # a follows x
                    j = nxt[j]
                if following and stay:  # a moves onto a goal a robot stays on
                    g = _find(chead, ch_r, ch_c, r1, c1, cbits)
                    while g != NONE:
                        if chosen[g] != a and end[chosen[g]] <= t:
                            return True
                        g = cnxt[g]
                    if is_chosen[a]:
                        g = _find(ghead, goal_r, goal_c, r1, c1, gbits)
                        while g != NONE:
                            if g != a and end[g] <= t:
                                return True
                            g = gnxt[g]
            if moves and here and edge:  # a chosen robot making a's move
                j = _find(head, at_r, at_c, r, c, bits)
                while j != NONE:
                    x, f = owner[j], where[j]
                    if at_t[j] == t and x != a and t + 1 < end[x] and rows[f + 1] == r1 and cols[f + 1] == c1:
                        return True
                    j = nxt[j]
            if here and following and (stay or t + 1 < end[a]):  # a chosen robot moving onto (r, c)
                j = _find(head, at_r, at_c, r, c, bits)
                while j != NONE:
                    x, f = owner[j], where[j]
                    if at_t[j] == t + 1 and x != a and (rows[f - 1] != r or cols[f - 1] != c):
                        return True  # x follows a
                    j = nxt[j]
            here = there
    return False


NEAR_BITS = 15  # bits of `touches`' filter of cells near a chosen robot (4 KB)


@njit(inline="always")
def _marked(near, r, c):
    h = _slot(0, r, c, NEAR_BITS)
    return (near[h >> 6] >> np.uint64(h & 63)) & np.uint64(1) != 0


@njit(inline="always")
def _mark_square(near, r, c, k):
    for dr in range(-k, k + 1):
        for dc in range(-k, k + 1):
            h = _slot(0, r + dr, c + dc, NEAR_BITS)
            near[h >> 6] |= np.uint64(1) << np.uint64(h & 63)

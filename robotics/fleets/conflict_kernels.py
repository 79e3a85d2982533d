"""Compiled (numba) search of `robotics.fleets.conflicts`: every conflict of a fleet's timed paths.

The paths come flat: ``rows[e], cols[e]`` is entry ``e``, robot ``i``'s entries are
``off[i]:off[i + 1]`` (time ``t = e - off[i]``), robots in the order of their names. One hash
table maps a time and cell ``(t, r, c)`` to the entries there (a chain through ``nxt``); with
robots staying at their goals, a second one maps a goal cell to the robots staying on it
from the end of their paths on (the stay is never written out step by step). Every kind is
then found by looking up each entry's cell, its clearance square or its move's cells once:
linear in the number of path cells (times the clearance square), whatever the map.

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


@njit(cache=True)
def _cell_table(rows, cols, times):
    """Entries ``e`` keyed by ``(times[e], rows[e], cols[e])``: ``(head, nxt)``, the first entry
    of each key's chain in its slot and the next entry of each entry's chain."""
    n = rows.size
    bits = _bits(n)
    head = np.full(1 << bits, NONE, dtype=np.int64)
    nxt = np.full(n, NONE, dtype=np.int64)
    mask = head.size - 1
    for e in range(n):
        i = _slot(times[e], rows[e], cols[e], bits)
        while True:
            f = head[i]
            if f == NONE:
                head[i] = e
                break
            if times[f] == times[e] and rows[f] == rows[e] and cols[f] == cols[e]:
                nxt[e] = f
                head[i] = e
                break
            i = (i + 1) & mask
    return head, nxt


@njit(inline="always")
def _find(head, rows, cols, times, t, r, c):
    """The first entry at ``(t, r, c)`` (then follow ``nxt``), or `NONE`."""
    mask = head.size - 1
    i = _slot(t, r, c, _log2(head.size))
    while True:
        f = head[i]
        if f == NONE or (times[f] == t and rows[f] == r and cols[f] == c):
            return f
        i = (i + 1) & mask


@njit(inline="always")
def _log2(size):
    bits = 0
    while (1 << bits) < size:
        bits += 1
    return bits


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
    m = rows.size
    robot = np.empty(m, dtype=np.int64)
    times = np.empty(m, dtype=np.int64)
    horizon = 0
    for i in range(robots):
        horizon = max(horizon, off[i + 1] - off[i])
        for e in range(off[i], off[i + 1]):
            robot[e], times[e] = i, e - off[i]
    head, nxt = _cell_table(rows, cols, times)
    # the goals, as entries of a table keyed by (0, cell): robot i stays on goal i from t = end[i]
    end = off[1:] - off[:-1]
    goal_r, goal_c = rows[off[1:] - 1].copy(), cols[off[1:] - 1].copy()
    zeros = np.zeros(robots, dtype=np.int64)
    ghead, gnxt = _cell_table(goal_r, goal_c, zeros)
    n = 0
    k = clearance
    for e in range(m):
        a, t, r, c = robot[e], times[e], rows[e], cols[e]
        if vertex:
            for dr in range(-k, k + 1):
                for dc in range(-k, k + 1):
                    f = _find(head, rows, cols, times, t, r + dr, c + dc)
                    while f != NONE:  # robots on their paths at t: each pair from its first robot
                        if robot[f] > a:
                            n = _emit(out, n, VERTEX, t, a, robot[f], r, c, r + dr, c + dc)
                        f = nxt[f]
                    if stay:  # robots that stay on their goal since before t
                        g = _find(ghead, goal_r, goal_c, zeros, 0, r + dr, c + dc)
                        while g != NONE:
                            if end[g] <= t:
                                if a < g:
                                    n = _emit(out, n, VERTEX, t, a, g, r, c, r + dr, c + dc)
                                else:
                                    n = _emit(out, n, VERTEX, t, g, a, r + dr, c + dc, r, c)
                            g = gnxt[g]
        if t + 1 >= end[a] or (rows[e + 1] == r and cols[e + 1] == c):
            continue  # a does not move at t -> t+1
        r1, c1 = rows[e + 1], cols[e + 1]
        if swap or following:  # who is on a's next cell at t
            f = _find(head, rows, cols, times, t, r1, c1)
            while f != NONE:
                b = robot[f]
                if b != a:
                    if swap and a < b and t + 1 < end[b] and rows[f + 1] == r and cols[f + 1] == c:
                        n = _emit(out, n, SWAP, t, a, b, r, c, r1, c1)
                    if following and (stay or t + 1 < end[b]):
                        n = _emit(out, n, FOLLOWING, t, min(a, b), max(a, b), r, c, r1, c1)
                f = nxt[f]
            if following and stay:
                g = _find(ghead, goal_r, goal_c, zeros, 0, r1, c1)
                while g != NONE:
                    if end[g] <= t:
                        n = _emit(out, n, FOLLOWING, t, min(a, g), max(a, g), r, c, r1, c1)
                    g = gnxt[g]
        if edge:  # who else makes the same move
            f = _find(head, rows, cols, times, t, r, c)
            while f != NONE:
                b = robot[f]
                if b > a and t + 1 < end[b] and rows[f + 1] == r1 and cols[f + 1] == c1:
                    n = _emit(out, n, EDGE, t, a, b, r, c, r1, c1)
                f = nxt[f]
    if vertex and stay:  # two robots that both stay: at every time from the later arrival on
        for a in range(robots):
            for dr in range(-k, k + 1):
                for dc in range(-k, k + 1):
                    g = _find(ghead, goal_r, goal_c, zeros, 0, goal_r[a] + dr, goal_c[a] + dc)
                    while g != NONE:
                        if g > a:
                            for t in range(max(end[a], end[g]), horizon):
                                n = _emit(out, n, VERTEX, t, a, g, goal_r[a], goal_c[a],
                                               goal_r[g], goal_c[g])
                        g = gnxt[g]
    return n

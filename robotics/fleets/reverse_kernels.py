"""Compiled (numba) reverse resumable A* (Silver 2005): exact 4-connected distances to a few
sources, each searched only as far as the cells asked for need.

Source k's search is an A* from ``sources[k]`` towards ``towards[k]`` (the cell the space-time
search starts from) with the Manhattan heuristic, so it expands the corridor between the two,
not the disk around the source a breadth-first search fills. A cell is final once the search
has taken it out of the open list (the heuristic is consistent); a distance asked for a cell
not final yet continues the search until it is. Moves cost 1, so every distance is an integer,
the same float64 as `robotics.planning.field_kernels.field`'s, bit for bit.

A record (`record`) holds, one row per source, on the padded grid of `GridMap.padded_free`:
``g`` (distances, inf where not reached), ``state`` (0 unseen, 1 open, 2 final), the open list
as a bucket queue by f = g + h (f is an integer, and with a consistent heuristic the smallest
f never decreases: one doubly linked list per f, ``head``, ``nxt``, ``prv``, so taking a cell
out, moving it to a lower f and finding the next are O(1)), the cells touched (to undo them,
`reset`) and per source ``(open cells, touched, the smallest f, towards row, towards
column)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

UNSEEN, OPEN, FINAL = 0, 1, 2


@njit(cache=True)
def record(n, w, m):
    """A clean record for ``m`` sources on a padded grid of ``n`` cells, ``w`` wide."""
    fmax = n + w + n // max(w, 1) + 2  # g < n, h <= the height + the width
    return (np.full((m, n), np.inf), np.zeros((m, n), dtype=np.uint8),
            np.full((m, fmax), -1, dtype=np.int32), np.full((m, n), -1, dtype=np.int32),
            np.full((m, n), -1, dtype=np.int32), np.empty((m, n), dtype=np.int32),
            np.zeros((m, 5), dtype=np.int64))


@njit(inline="always")
def _f(gv, v, w, tr, tc):
    """f = g + the Manhattan distance to (tr, tc) of padded index ``v`` whose g is ``gv``."""
    return int(gv) + abs(v // w - tr) + abs(v % w - tc)


@njit(inline="always")
def link(head, nxt, prv, v, f):
    """Put ``v`` at the front of bucket ``f`` of a bucket queue of doubly linked lists."""
    nxt[v] = head[f]
    prv[v] = -1
    if head[f] != -1:
        prv[head[f]] = v
    head[f] = v


@njit(inline="always")
def unlink(head, nxt, prv, v, f):
    """Take ``v`` out of bucket ``f`` (its ``nxt``/``prv`` are left stale: `link` sets them)."""
    if prv[v] == -1:
        head[f] = nxt[v]
    else:
        nxt[prv[v]] = nxt[v]
    if nxt[v] != -1:
        prv[nxt[v]] = prv[v]


@njit(cache=True)
def start(rec, w, sources, towards):
    """Start source k's search from padded index ``sources[k]`` towards ``towards[k]``."""
    g, state, head, nxt, prv, touched, info = rec
    for k in range(sources.size):
        s = sources[k]
        tr, tc = towards[k] // w, towards[k] % w
        g[k, s] = 0.0
        state[k, s] = OPEN
        f = _f(g[k, s], s, w, tr, tc)
        link(head[k], nxt[k], prv[k], s, f)
        touched[k, 0] = s
        info[k, 0], info[k, 1], info[k, 2], info[k, 3], info[k, 4] = 1, 1, f, tr, tc


@njit(cache=True)
def distance(free, w, rec, k, v):
    """The exact distance from source ``k`` to padded index ``v`` (inf where unreachable),
    searching on until ``v`` is final.

    The record's rows are indexed in place and the bucket queue's `link` / `unlink` written
    out: row views, or arrays handed to a helper, cost reference counts (atomic operations)
    on every use, which took more than two thirds of the search."""
    g, state, head, nxt, prv, touched, info = rec
    if state[k, v] == FINAL:  # (most calls: the space-time search asks again and again)
        return g[k, v]
    size, used, f, tr, tc = info[k, 0], info[k, 1], info[k, 2], info[k, 3], info[k, 4]
    while state[k, v] != FINAL and size > 0:
        while head[k, f] == -1:
            f += 1
        u = head[k, f]  # unlink u, the first of bucket f
        head[k, f] = nxt[k, u]
        if nxt[k, u] != -1:
            prv[k, nxt[k, u]] = -1
        size -= 1
        state[k, u] = FINAL
        du = g[k, u] + 1.0
        for i in range(4):
            q = u - w if i == 0 else u + 1 if i == 1 else u + w if i == 2 else u - 1
            if not free[q] or state[k, q] == FINAL or du >= g[k, q]:
                continue
            if state[k, q] == OPEN:  # a shorter way to an open cell: unlink it from its f
                if prv[k, q] == -1:
                    head[k, _f(g[k, q], q, w, tr, tc)] = nxt[k, q]
                else:
                    nxt[k, prv[k, q]] = nxt[k, q]
                if nxt[k, q] != -1:
                    prv[k, nxt[k, q]] = prv[k, q]
            else:
                state[k, q] = OPEN
                touched[k, used] = q
                used += 1
                size += 1
            g[k, q] = du
            fq = _f(du, q, w, tr, tc)  # link q at the front of bucket fq
            nxt[k, q] = head[k, fq]
            prv[k, q] = -1
            if head[k, fq] != -1:
                prv[k, head[k, fq]] = q
            head[k, fq] = q
    info[k, 0], info[k, 1], info[k, 2] = size, used, f
    return g[k, v]


@njit(cache=True)
def reset(rec, w):
    """Make a record clean again: undo every cell the searches touched (and empty the buckets
    of the cells still open)."""
    g, state, head, nxt, prv, touched, info = rec
    for k in range(info.shape[0]):
        tr, tc = info[k, 3], info[k, 4]
        for i in range(info[k, 1]):
            v = touched[k, i]
            if state[k, v] == OPEN:
                head[k, _f(g[k, v], v, w, tr, tc)] = -1
            g[k, v] = np.inf
            state[k, v] = UNSEEN
        info[k, 0] = info[k, 1] = 0

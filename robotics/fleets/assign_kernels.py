"""Compiled (numba) shortest augmenting paths for a sparse assignment, with its LP duals kept.

The Hungarian method in its successive-shortest-path form (Jonker and Volgenant's, on sparse
pairs): duals ``u`` (rows) and ``v`` (columns) keep every reduced cost
``cost(i, j) - u[i] - v[j]`` >= 0 and every matched pair's at 0; a free row is matched by a
Dijkstra search over reduced costs to the nearest free column, then the duals move so that
the path is tight and the invariant holds. Columns never matched keep ``v = 0`` and matched
ones ``v <= 0``, so for rectangular problems (fewer rows than columns) the duals prove the
matching optimal too: every other matching costs at least ``sum(u) + sum(v)``.

Because the duals survive, a changed problem (a pair's cost raised, pairs added) needs only
the rows whose pair stopped being tight to be matched again (`refit`), not a new solve.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def refit(indptr, cols, cost, u, v, row_of_col, col_of_row, tol):
    """Make the duals feasible again after costs changed or pairs were added: each row's
    ``u`` is its least ``cost - v`` over its pairs; a matched row whose pair is no longer
    among its least (by more than ``tol``) is set free, with its column. Returns the
    number of columns set free whose ``v`` is not 0 (then the rectangular proof needs a
    fresh start)."""
    stale = 0
    for i in range(indptr.size - 1):
        best = np.inf
        mine = np.inf
        for e in range(indptr[i], indptr[i + 1]):
            reduced = cost[e] - v[cols[e]]
            best = min(best, reduced)
            if cols[e] == col_of_row[i]:
                mine = reduced
        if col_of_row[i] >= 0 and mine > best + tol:
            j = col_of_row[i]
            stale += v[j] != 0.0
            row_of_col[j] = -1
            col_of_row[i] = -1
        u[i] = best if col_of_row[i] < 0 else mine
    return stale


@njit(cache=True)
def workspace(n, m):
    """Scratch arrays for `augment`, clean (``dist`` inf, ``pred`` -1, ``done`` False, ``at``
    -1): ``(dist, pred, done, order, touched, rows, row_dist, heap, at)``; `augment` leaves
    them clean again. ``heap`` / ``at`` are its queue: a binary heap of columns and each
    column's place in it."""
    return (np.full(m, np.inf), np.full(m, -1, dtype=np.int64), np.zeros(m, dtype=np.bool_),
            np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64),
            np.empty(n + 1, dtype=np.int64), np.empty(n + 1), np.empty(m, dtype=np.int64),
            np.full(m, -1, dtype=np.int64))


@njit(cache=True)
def augment(indptr, cols, cost, u, v, row_of_col, col_of_row, start, reached, work):
    """Match free row ``start`` along a shortest augmenting path of reduced costs, and move
    the duals (see the module docstring). Returns True; False when no free column can be
    reached, and then ``reached`` (a bool per row) marks the rows the search reached: a set
    of rows with fewer columns than rows among its pairs (Hall's condition fails). ``work``
    is a clean `workspace`, left clean (only the columns the search touched are reset)."""
    dist, pred, done, order, touched, rows, row_dist, heap, at = work
    size = 0
    finished = 0
    n_touched = 0
    n_rows = 0
    i, di = np.int64(start), 0.0
    sink = -1
    while True:
        rows[n_rows], row_dist[n_rows] = i, di
        n_rows += 1
        for e in range(indptr[i], indptr[i + 1]):
            j = cols[e]
            if done[j]:
                continue
            d = di + max(cost[e] - u[i] - v[j], 0.0)
            if d < dist[j]:
                if dist[j] == np.inf:
                    touched[n_touched] = j
                    n_touched += 1
                    at[j] = size
                    heap[size] = j
                    size += 1
                dist[j] = d
                pred[j] = i
                _sift_up(heap, at, dist, at[j])
        if size == 0:
            for k in range(n_rows):
                reached[rows[k]] = True
            _clean(dist, pred, done, at, touched, n_touched)
            return False
        j = heap[0]
        size -= 1
        at[j] = -1
        if size:
            heap[0] = heap[size]
            at[heap[0]] = 0
            _sift_down(heap, at, dist, size)
        done[j] = True
        order[finished] = j
        finished += 1
        if row_of_col[j] < 0:
            sink = j
            break
        i, di = row_of_col[j], dist[j]
    top = dist[sink]
    for k in range(finished):
        j = order[k]
        v[j] -= top - dist[j]
    for k in range(n_rows):
        u[rows[k]] += top - row_dist[k]
    j = sink
    while True:
        i = pred[j]
        previous = col_of_row[i]
        col_of_row[i] = j
        row_of_col[j] = i
        if i == start:
            _clean(dist, pred, done, at, touched, n_touched)
            return True
        j = previous


@njit(inline="always")
def _before(a, b, dist):
    """Whether column ``a`` leaves the queue before ``b``: the nearer first, ties by index."""
    return dist[a] < dist[b] or (dist[a] == dist[b] and a < b)


@njit(inline="always")
def _put(heap, at, k, j):
    heap[k] = j
    at[j] = k


@njit(inline="always")
def _sift_up(heap, at, dist, k):
    """Move the column at place ``k`` up to where it belongs (its distance fell)."""
    j = heap[k]
    while k > 0 and _before(j, heap[(k - 1) >> 1], dist):
        _put(heap, at, k, heap[(k - 1) >> 1])
        k = (k - 1) >> 1
    _put(heap, at, k, j)


@njit(inline="always")
def _sift_down(heap, at, dist, size):
    """Move the column at the top down to where it belongs (after the first left)."""
    k, j = 0, heap[0]
    while 2 * k + 1 < size:
        child = 2 * k + 1
        if child + 1 < size and _before(heap[child + 1], heap[child], dist):
            child += 1
        if not _before(heap[child], j, dist):
            break
        _put(heap, at, k, heap[child])
        k = child
    _put(heap, at, k, j)


@njit(inline="always")
def _clean(dist, pred, done, at, touched, n_touched):
    for k in range(n_touched):
        j = touched[k]
        dist[j], pred[j], done[j], at[j] = np.inf, -1, False, -1


@njit(cache=True)
def augment_free(indptr, cols, cost, u, v, row_of_col, col_of_row, reached):
    """`augment` every free row; returns how many could not be matched (``reached`` marks
    the rows of their searches)."""
    work = workspace(col_of_row.size, v.size)
    failed = 0
    for i in range(col_of_row.size):
        if col_of_row[i] < 0 and not augment(indptr, cols, cost, u, v, row_of_col, col_of_row,
                                             i, reached, work):
            failed += 1
    return failed


@njit(cache=True)
def reduce_rows(indptr, cols, cost, u, v, row_of_col, col_of_row, tol):
    """Jonker and Volgenant's augmenting row reduction: match free rows cheaply before
    `augment_free` searches for the rest. A free row takes its least ``cost - v`` column,
    lowering that column's ``v`` until its second least ties (a tie: it takes the second),
    and the row that held the column is free again (next, when ``v`` moved; else later).
    Every matched pair stays tight and every pair's reduced cost >= -``tol``; ``v`` only
    falls, on columns that get matched. Each free row is looked at about twice (a bounded
    auction with no increment); rows with one pair are left to `augment_free`. Returns how
    many rows are still free."""
    n = col_of_row.size
    size = n + 1  # a ring: each row is in it at most once (while free)
    queue = np.empty(size, dtype=np.int64)
    tail = 0
    for i in range(n):
        if col_of_row[i] < 0:
            queue[tail] = i
            tail += 1
    head, budget = 0, 2 * tail
    while head != tail and budget > 0:
        budget -= 1
        i = queue[head]
        head = (head + 1) % size
        u1, u2, j1, j2 = np.inf, np.inf, -1, -1
        for e in range(indptr[i], indptr[i + 1]):
            reduced = cost[e] - v[cols[e]]
            if reduced < u1:
                u2, j2, u1, j1 = u1, j1, reduced, cols[e]
            elif reduced < u2:
                u2, j2 = reduced, cols[e]
        if j2 < 0:
            continue  # one pair: left to `augment_free`
        lower = u1 < u2 - tol
        owner = row_of_col[j1]
        u[i] = u1
        if lower:
            v[j1] -= u2 - u1
            u[i] = u2
        elif owner >= 0:
            j1, owner = j2, row_of_col[j2]
            u[i] = u2
        col_of_row[i], row_of_col[j1] = j1, i
        if owner >= 0:
            col_of_row[owner] = -1
            if lower:  # its column moved away from it: look at it next
                head = (head - 1) % size
                queue[head] = owner
            else:
                queue[tail] = owner
                tail = (tail + 1) % size
    free = 0
    for i in range(n):
        free += col_of_row[i] < 0
    return free


@njit(cache=True)
def auction(indptr, cols, cost, v, row_of_col, col_of_row, eps, start, scale):
    """Bertsekas' forward auction with eps-scaling on sparse pairs (every row must have a
    matching among them), each row's pairs by ``cost``, least first. A free row bids for its
    least ``cost - v`` column, lowering that column's ``v`` by the gap to its second least
    plus the phase's eps, and takes it from its holder; its scan stops at the first pair
    whose cost alone is above the second least so far (``v <= 0``: no later pair can undercut
    it; ~1.3-1.5x fewer pairs looked at on the 500 x 500 warehouse's fleets), and of equally
    cheap columns it bids for the first by index: every bid as a full scan by column would
    make it, whatever the order of the pairs. Phases run at eps ``start``, ``start / scale``,
    ... down to ``eps``; ``v`` carries over, and a phase frees only the rows whose pair is not
    within its eps. At the end every row's pair is within ``eps`` of its least ``cost - v``
    (eps-complementary slackness) and ``v <= 0``, so the total is within ``n * eps`` of the
    optimum on these pairs (exact for integer costs when ``n * eps < 1``) where every free
    column has ``v = 0``: with as many rows as columns, or after a single phase (``start <=
    eps``) from ``v = 0`` and no matching (a column, once bid for, keeps an owner). Returns
    the number of bids."""
    n = col_of_row.size
    size = n + 1
    queue = np.empty(size, dtype=np.int64)
    bids = 0
    e = max(start, eps)
    while True:
        tail = 0
        for i in range(n):  # free the rows whose pair is not within e of their least
            if col_of_row[i] >= 0:
                least, mine = np.inf, np.inf
                for q in range(indptr[i], indptr[i + 1]):
                    reduced = cost[q] - v[cols[q]]
                    least = min(least, reduced)
                    if cols[q] == col_of_row[i]:
                        mine = reduced
                if mine <= least + e:
                    continue
                row_of_col[col_of_row[i]] = -1
                col_of_row[i] = -1
            queue[tail] = i
            tail += 1
        head = 0
        while head != tail:
            i = queue[head]
            head = (head + 1) % size
            u1, u2, j1 = np.inf, np.inf, -1
            for q in range(indptr[i], indptr[i + 1]):
                if cost[q] > u2:
                    break
                reduced = cost[q] - v[cols[q]]
                if reduced < u1 or (reduced == u1 and cols[q] < j1):
                    u2, u1, j1 = u1, reduced, cols[q]
                elif reduced < u2:
                    u2 = reduced
            if u2 == np.inf:
                u2 = u1
            v[j1] -= u2 - u1 + e
            bids += 1
            owner = row_of_col[j1]
            row_of_col[j1], col_of_row[i] = i, j1
            if owner >= 0:
                col_of_row[owner] = -1
                queue[tail] = owner
                tail = (tail + 1) % size
        if e <= eps:
            return bids
        e = max(e / scale, eps)

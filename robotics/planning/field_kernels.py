"""Compiled (numba) distance fields: breadth-first for 4-connected grids, two FIFO queues for octile.

The grid is the flat padded free mask of `GridMap.padded_free` (blocked border, width W), so
every neighbour index is valid. Moves and costs are those of the A* kernels (N, E, S, W at
cost 1; with ``diagonal`` NE, SE, SW, NW at cost sqrt(2) when both orthogonal cells beside the
move are free).

Why these are exact and identical, bit for bit, to a heap Dijkstra in float64 (what
`distance_field` ran before; the tests compare with one):

- 4-connected, unit costs: breadth-first order is distance order, and every distance is a
  small integer, exact in float64.
- octile: there are only two edge costs, so Dijkstra needs no heap (Dinitz's "few distinct
  lengths" queue): entries reached by a cost-1 move go to one FIFO queue, those reached by a
  sqrt(2) move to another. Nodes are expanded in non-decreasing distance, so each queue's keys
  are pushed in non-decreasing order and the global minimum is the smaller of the two heads.
  Every float distance is the smallest ``fl(g[u] + cost)`` over the neighbours u that lie on
  a shortest path to v, which is what the heap computes too (positive costs: all of them are
  expanded before v), as long as float rounding stays below the gap between two different
  exact costs a + b*sqrt(2) (true for paths of up to about 10^5 steps).

Workspace (`_workspace`, one per worker, reused across that worker's searches; after a search
only the cells it touched are reset, from the queues, so nothing of size N is cleared per
search): ``g`` float64 [N] (inf = unreached), ``avail`` uint8 [N] (a copy of the free mask;
0 once a cell is taken), and the queues' nodes (int32) and keys (float64): the BFS uses one
queue of N, the octile search two of 4N + 1 (at most one push per expansion and orthogonal /
diagonal move). The kernels allocate it themselves: arrays allocated inside a kernel are
known not to alias, which makes the inner loops about three times faster than on arrays
passed in.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

SQRT2 = 1.4142135623730951


@njit(inline="always")
def _bfs(free, avail, w, s, g, qn, mark, want):
    """4-connected unit-cost distances from ``s`` into ``g``; returns the queue length (all
    cells touched) and a lower bound on the distance of every cell without one. Stops once
    ``want`` distinct marked cells have their distance."""
    g[s] = 0.0
    avail[s] = 0
    qn[0] = s
    head, tail, _ = _bfs_run(avail, w, g, qn, 0, 1, mark, want, 1 if mark[s] else 0, -1)
    # every cell up to the head's distance is queued (so has its distance) already
    return tail, g[qn[head]] + 1.0 if head < tail else np.inf


@njit(inline="always")
def _bfs_run(avail, w, g, qn, head, tail, mark, want, found, stop):
    """Continue a breadth-first search (queue ``qn[head:tail]``) until ``want`` marked cells
    are found, or cell ``stop`` (>= 0) has its distance, or the queue is empty; returns
    ``(head, tail, found)`` to continue from. A cell's distance is final once it is taken
    (``avail`` 0), which happens when it is queued."""
    while head < tail and found != want and (stop < 0 or avail[stop]):
        u = qn[head]
        head += 1
        du = g[u] + 1.0
        for v in (u - w, u + 1, u + w, u - 1):
            if avail[v]:
                avail[v] = 0
                g[v] = du
                qn[tail] = v
                tail += 1
                if mark[v]:
                    found += 1
    return head, tail, found


@njit(inline="always")
def _octile(free, avail, w, s, g, on, ok, dn, dk, mark, want):
    """Octile distances from ``s`` into ``g``: ``on``/``ok`` is the FIFO queue (nodes, keys)
    of cells reached by orthogonal moves, ``dn``/``dk`` that of diagonal moves. Returns both
    queues' lengths and a lower bound on the distance of every cell not expanded. Stops once
    ``want`` distinct marked cells are expanded."""
    g[s] = 0.0
    on[0] = s
    ok[0] = 0.0
    h1, t1, h2, t2, _ = _octile_run(free, avail, w, g, on, ok, dn, dk, 0, 1, 0, 0, mark, want,
                                    0, -1)
    # the smallest key still queued: what Dijkstra expands next is no closer
    bound = min(ok[h1] if h1 < t1 else np.inf, dk[h2] if h2 < t2 else np.inf)
    return (t1, t2), bound


@njit(inline="always")
def _octile_run(free, avail, w, g, on, ok, dn, dk, h1, t1, h2, t2, mark, want, found, stop):
    """Continue an octile search (queues ``on[h1:t1]``, ``dn[h2:t2]``) until ``want`` marked
    cells are expanded, or cell ``stop`` (>= 0) is, or both queues are empty; returns
    ``(h1, t1, h2, t2, found)`` to continue from. A cell's distance is final once it is
    expanded (``avail`` 0)."""
    while (h1 < t1 or h2 < t2) and found != want and (stop < 0 or avail[stop]):
        if h2 == t2 or (h1 < t1 and ok[h1] <= dk[h2]):
            u = on[h1]
            h1 += 1
        else:
            u = dn[h2]
            h2 += 1
        if not avail[u]:
            continue  # expanded already (a second entry for the same cell)
        avail[u] = 0
        if mark[u]:
            found += 1
        gu = g[u]
        o = gu + 1.0
        for v in (u - w, u + 1, u + w, u - 1):
            if avail[v] and o < g[v]:
                g[v] = o
                on[t1] = v
                ok[t1] = o
                t1 += 1
        d = gu + SQRT2
        up, right, down, left = free[u - w], free[u + 1], free[u + w], free[u - 1]
        for v, allowed in ((u - w + 1, up and right), (u + w + 1, down and right),
                           (u + w - 1, down and left), (u - w - 1, up and left)):
            if allowed and avail[v] and d < g[v]:
                g[v] = d
                dn[t2] = v
                dk[t2] = d
                t2 += 1
    return h1, t1, h2, t2, found


@njit(inline="always")
def _workspace(free, diagonal):
    """A worker's scratch arrays (see the module docstring)."""
    n = free.size
    q = 4 * n + 1 if diagonal else n
    d = q if diagonal else 1
    return (free.copy(), np.full(n, np.inf), np.empty(q, dtype=np.int32), np.empty(q),
            np.empty(d, dtype=np.int32), np.empty(d))


@njit(inline="always")
def _search(free, avail, w, s, diagonal, g, on, ok, dn, dk, mark, want):
    """One field from ``s``; returns the queue lengths `_reset` needs to undo it and a lower
    bound on the distance of every cell whose distance is not final (``avail`` 1)."""
    if diagonal:
        return _octile(free, avail, w, s, g, on, ok, dn, dk, mark, want)
    tail, bound = _bfs(free, avail, w, s, g, on, mark, want)
    return (tail, 0), bound


@njit(inline="always")
def _reset(free, avail, g, on, dn, ends):
    """Undo a search: every cell it touched is in its queue(s)."""
    for k in range(ends[0]):
        v = on[k]
        g[v] = np.inf
        avail[v] = free[v]
    for k in range(ends[1]):
        v = dn[k]
        g[v] = np.inf
        avail[v] = free[v]


@njit(cache=True)
def field(free, w, s, diagonal):
    """The whole field from padded index ``s`` (float64 [N], inf where unreachable or
    blocked). ``free`` doubles as the (never satisfied, want = -1) target mark."""
    avail, g, on, ok, dn, dk = _workspace(free, diagonal)
    _search(free, avail, w, s, diagonal, g, on, ok, dn, dk, free, -1)
    return g


@njit(cache=True)
def field_columns(free, w, sources, first, step, targets, mark, want, diagonal, out, bounds):
    """Columns ``first, first + step, ...`` of `field_matrix`, with one workspace. A function
    of its own (not inlined into the parallel loop): compiled alone, with its own arrays, its
    loops run as fast as the single-field kernel's."""
    avail, g, on, ok, dn, dk = _workspace(free, diagonal)
    for j in range(first, sources.size, step):
        ends, bounds[j] = _search(free, avail, w, sources[j], diagonal, g, on, ok, dn, dk, mark,
                                  want)
        for i in range(targets.size):
            v = targets[i]
            out[i, j] = np.inf if avail[v] else g[v]  # final distances only
        _reset(free, avail, g, on, dn, ends)


@njit(cache=True, parallel=True)
def field_matrix(free, w, sources, targets, mark, want, diagonal, workers, out, bounds):
    """``out[i, j]`` = the distance from padded index ``sources[j]`` to ``targets[i]``.

    One search per source, stopped once ``want`` distinct cells flagged in ``mark`` (the
    targets) are settled: with ``want`` their number every entry is the distance (inf where
    unreachable); with fewer, the targets not settled get inf and ``bounds[j]`` is a lower
    bound on their distance from source j. Worker k of ``workers`` (in parallel, each with
    its own workspace) takes sources k, k + workers, k + 2 * workers, ...
    """
    for k in prange(workers):
        field_columns(free, w, sources, k, workers, targets, mark, want, diagonal, out, bounds)


@njit(inline="always")
def _grow(a, used):
    """``a``, or a copy twice its size when ``used`` fills it (an append buffer)."""
    if used < a.size:
        return a
    b = np.empty(2 * a.size, dtype=a.dtype)
    b[:a.size] = a
    return b


@njit(cache=True)
def sparse_columns(free, w, sources, mark, counts, listed_ptr, listed, first, nxt, diagonal):
    """Searches from padded indices ``sources`` that report only the targets they settle.

    Targets are cells with ``first[cell] >= 0`` (``mark`` 1 there); ``first`` / ``nxt`` chain
    the target ids on one cell (-1 ends a chain). Search k stops once ``counts[k]`` distinct
    target cells are settled or, when ``listed_ptr`` is not empty, once every cell of
    ``listed[listed_ptr[k]:listed_ptr[k + 1]]`` is. Returns ``(source, target, cost, used,
    bounds)``: the first ``used`` entries are every (source index, target id, exact cost) the
    searches settled, and ``bounds[k]`` a lower bound on the cost from source k to every
    target it did not settle (inf when its search covered the whole component). Work is the
    cells the searches touched, never sources x targets.
    """
    avail, g, on, ok, dn, dk = _workspace(free, diagonal)
    own = np.zeros(free.size, dtype=np.uint8)
    out_s = np.empty(1024, dtype=np.int64)
    out_t = np.empty(1024, dtype=np.int64)
    out_c = np.empty(1024)
    used = 0
    bounds = np.empty(sources.size)
    for k in range(sources.size):
        use, want = mark, counts[k] if listed_ptr.size == 0 else 0
        if listed_ptr.size:
            use = own
            for q in range(listed_ptr[k], listed_ptr[k + 1]):
                if not own[listed[q]]:
                    own[listed[q]] = 1
                    want += 1
        ends, bounds[k] = _search(free, avail, w, sources[k], diagonal, g, on, ok, dn, dk, use,
                                  want)
        for queue, keys, end in ((on, ok, ends[0]), (dn, dk, ends[1])):
            for q in range(end):
                v = queue[q]
                # a settled cell once: BFS queues each cell once; the octile search queues a
                # cell again only with a smaller key, so one entry holds its final key
                if first[v] < 0 or avail[v] or (diagonal and keys[q] != g[v]):
                    continue
                t = first[v]
                while t >= 0:
                    out_s, out_t, out_c = (_grow(out_s, used), _grow(out_t, used),
                                           _grow(out_c, used))
                    out_s[used], out_t[used], out_c[used] = k, t, g[v]
                    used += 1
                    t = nxt[t]
        if listed_ptr.size:
            for q in range(listed_ptr[k], listed_ptr[k + 1]):
                own[listed[q]] = 0
        _reset(free, avail, g, on, dn, ends)
    return out_s, out_t, out_c, used, bounds


@njit(inline="always")
def _grid_distance(dr, dc, diagonal):
    """The Manhattan (octile with ``diagonal``) distance of a row and column offset."""
    if diagonal:
        return max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)
    return float(dr + dc)


@njit(cache=True, inline="always")
def _landmark_gap(a, b):
    """The landmark (ALT) bound of two cells, max |a[lm] - b[lm]| over their fields ``a``,
    ``b``, in the fields' own type: numba widens int32 arithmetic to int64, so each step is
    cast back and int32 fields stay on 32-bit SIMD lanes (measured: `bound_matrix` with 64
    landmarks 11.6 -> 5.6 ns a pair against ``max(gap, abs(a[lm] - b[lm]))``); 0 without
    landmarks."""
    kind = a.dtype.type
    gap = kind(0)
    for lm in range(a.size):
        d = kind(a[lm] - b[lm])
        d = kind(-d) if d < 0 else d
        gap = d if d > gap else gap
    return gap


@njit(cache=True)
def pair_bounds(src, tgt, i, j, at_sources, at_targets, diagonal):
    """The lower bound of every listed pair (``i[q]``, ``j[q]``): the largest of the Manhattan
    (octile) distance and the landmark bounds, as `below` bounds a pair (no floors)."""
    out = np.empty(i.size)
    for q in range(i.size):
        a, b = i[q], j[q]
        best = _grid_distance(abs(src[a, 0] - tgt[b, 0]), abs(src[a, 1] - tgt[b, 1]), diagonal)
        for lm in range(at_sources.shape[1]):
            best = max(best, abs(at_sources[a, lm] - at_targets[b, lm]))
        out[q] = best
    return out


@njit(cache=True)
def bound_matrix(src, tgt, at_sources, at_targets, diagonal):
    """`pair_bounds` of every pair, sources x targets (float64). The landmark fields may be
    integers (4-connected costs): then the inner loop runs on SIMD lanes."""
    out = np.empty((src.shape[0], tgt.shape[0]))
    for i in range(src.shape[0]):
        a = at_sources[i]
        for j in range(tgt.shape[0]):
            out[i, j] = max(_grid_distance(abs(src[i, 0] - tgt[j, 0]),
                                           abs(src[i, 1] - tgt[j, 1]), diagonal),
                            _landmark_gap(a, at_targets[j]))
    return out


@njit(cache=True)
def below(src, tgt, floor_src, floor_tgt, at_sources, at_targets, limit_src, limit_tgt, tol,
          diagonal, order, ptr, buckets, size, best, skip_ptr, skip):
    """Every pair (i, j) whose lower bound on the cost from cell ``src[i]`` to cell ``tgt[j]``
    is below ``limit_src[i] + limit_tgt[j] - tol``: the bound is the largest of
    ``floor_src[i]``, ``floor_tgt[j]``, the Manhattan (octile) distance and the landmark (ALT)
    bounds ``|d(L, s) - d(L, t)|`` of every landmark L (``at_sources`` / ``at_targets``: the
    landmarks' exact fields at the cells; all cells in one component).

    The targets are bucketed in squares of ``size`` cells (``buckets`` columns of squares;
    ``order[ptr[b]:ptr[b + 1]]`` lie in square b), so a source looks only at the squares
    whose distance (at least the row and the column offset to the square) is below its
    limit plus the square's largest target limit.
    The landmarks are looked at only where the cheaper bounds fall short.

    With ``best`` > 0 only each source's ``best`` pairs most below (least ``bound -
    limit_src[i] - limit_tgt[j]``; ties in scan order) are kept, in that order, leaving out
    the targets ``skip[skip_ptr[i]:skip_ptr[i + 1]]`` of source i (``skip_ptr`` empty: none);
    a pair that cannot be among them is dropped as soon as its bound so far shows it.
    Returns ``(i, j, bound, used, more)``: ``more[i]`` is True where source i had more pairs
    below than it kept.
    """
    out_i = np.empty(1024, dtype=np.int64)
    out_j = np.empty(1024, dtype=np.int64)
    out_b = np.empty(1024)
    used = 0
    more = np.zeros(src.shape[0], dtype=np.bool_)
    left_out = np.zeros(tgt.shape[0], dtype=np.bool_)
    kept_j = np.empty(max(best, 1), dtype=np.int64)
    kept_b = np.empty(max(best, 1))
    kept_r = np.empty(max(best, 1))
    top = limit_tgt.max() if limit_tgt.size else 0.0
    rows = (ptr.size - 1) // buckets
    square_top = np.full(ptr.size - 1, -np.inf)  # each square's largest target limit
    band_top = np.full(rows, -np.inf)  # ... and each row of squares'
    for cell in range(ptr.size - 1):
        for q in range(ptr[cell], ptr[cell + 1]):
            square_top[cell] = max(square_top[cell], limit_tgt[order[q]])
        band_top[cell // buckets] = max(band_top[cell // buckets], square_top[cell])
    for i in range(src.shape[0]):
        reach = limit_src[i] + top - tol
        if reach <= floor_src[i]:
            continue
        if skip_ptr.size:
            for q in range(skip_ptr[i], skip_ptr[i + 1]):
                left_out[skip[q]] = True
        kept = 0
        sr, sc, row = src[i, 0], src[i, 1], at_sources[i]
        r0, r1 = max(0.0, (sr - reach) // size), min(rows - 1.0, (sr + reach) // size)
        for br in range(int(r0), int(r1) + 1):
            # no target of a square is nearer than the square, nor of a row of squares than
            # the row: the columns of squares left are those whose offset can still be below
            dr = max(0, br * size - sr, sr - (br * size + size - 1))
            across = limit_src[i] + band_top[br] - tol - (0 if diagonal else dr)
            if max(floor_src[i], float(dr)) >= limit_src[i] + band_top[br] - tol:
                continue
            c0 = max(0.0, (sc - across) // size)
            c1 = min(buckets - 1.0, (sc + across) // size)
            for bc in range(int(c0), int(c1) + 1):
                cell = br * buckets + bc
                dc = max(0, bc * size - sc, sc - (bc * size + size - 1))
                if max(floor_src[i], _grid_distance(dr, dc, diagonal)) >= (
                        limit_src[i] + square_top[cell] - tol):
                    continue
                for q in range(ptr[cell], ptr[cell + 1]):
                    j = order[q]
                    if left_out[j]:
                        continue
                    limit = limit_src[i] + limit_tgt[j] - tol
                    bound = max(floor_src[i], floor_tgt[j],
                                _grid_distance(abs(sr - tgt[j, 0]), abs(sc - tgt[j, 1]),
                                               diagonal))
                    # the least reduced bound kept so far decides whether this pair can join
                    worst = kept_r[kept - 1] if best > 0 and kept == best else np.inf
                    lm = 0
                    while bound < limit and lm < row.size and (
                            bound - limit_src[i] - limit_tgt[j] < worst or not more[i]):
                        bound = max(bound, abs(row[lm] - at_targets[j, lm]))
                        lm += 1
                    if bound >= limit:
                        continue
                    if best == 0:
                        out_i, out_j, out_b = (_grow(out_i, used), _grow(out_j, used),
                                               _grow(out_b, used))
                        out_i[used], out_j[used], out_b[used] = i, j, bound
                        used += 1
                        continue
                    reduced = bound - limit_src[i] - limit_tgt[j]
                    if lm < row.size or reduced >= worst:
                        more[i] = True  # below (or maybe below), not among the best
                        continue
                    if kept == best:
                        more[i] = True  # the last kept one drops out
                        kept -= 1
                    at = kept
                    while at > 0 and kept_r[at - 1] > reduced:
                        kept_j[at], kept_b[at], kept_r[at] = kept_j[at - 1], kept_b[at - 1], \
                            kept_r[at - 1]
                        at -= 1
                    kept_j[at], kept_b[at], kept_r[at] = j, bound, reduced
                    kept += 1
        for q in range(kept):
            out_i, out_j, out_b = _grow(out_i, used), _grow(out_j, used), _grow(out_b, used)
            out_i[used], out_j[used], out_b[used] = i, kept_j[q], kept_b[q]
            used += 1
        if skip_ptr.size:
            for q in range(skip_ptr[i], skip_ptr[i + 1]):
                left_out[skip[q]] = False
    return out_i, out_j, out_b, used, more


@njit(cache=True)
def lazy_fields(free, m, diagonal):
    """A clean record for `lazy_distance` with ``m`` rows (one per source): ``(g, avail, on,
    ok, dn, dk, state)``, each with one row per source: the distances, the cells not final
    yet, the queues (as in the module docstring) and ``state[k] = (h1, t1, h2, t2)``, where
    source k's search continues from. `lazy_start` starts the searches, `lazy_reset` makes
    the record clean again (so it can be reused without clearing it all)."""
    n = free.size
    q = 4 * n + 1 if diagonal else n
    d = q if diagonal else 1
    avail = np.empty((m, n), dtype=np.uint8)
    for k in range(m):
        avail[k] = free
    return (np.full((m, n), np.inf), avail, np.empty((m, q), dtype=np.int32), np.empty((m, q)),
            np.empty((m, d), dtype=np.int32), np.empty((m, d)), np.zeros((m, 4), dtype=np.int64))


@njit(cache=True)
def lazy_start(lazy, sources, diagonal):
    """Start source k's search from padded index ``sources[k]`` in a clean record."""
    g, avail, on, ok, _, _, state = lazy
    for k in range(sources.size):
        s = sources[k]
        g[k, s] = 0.0
        on[k, 0] = s
        ok[k, 0] = 0.0
        state[k, 0], state[k, 1], state[k, 2], state[k, 3] = 0, 1, 0, 0
        if not diagonal:
            avail[k, s] = 0  # breadth-first: final once queued


@njit(cache=True)
def lazy_reset(free, lazy):
    """Make a record clean again: every cell a search touched is in its queues."""
    g, avail, on, _, dn, _, state = lazy
    for k in range(state.shape[0]):
        _reset(free, avail[k], g[k], on[k], dn[k], (state[k, 1], state[k, 3]))


@njit(cache=True)
def lazy_distance(free, w, diagonal, lazy, k, v):
    """The exact distance from source ``k`` of a `lazy_fields` record to padded index ``v``,
    searching on from where that source's search paused until ``v`` is final: the same
    search, in the same order, as `field`, so the same value bit for bit."""
    g, avail, on, ok, dn, dk, state = lazy
    if avail[k, v]:
        st = state[k]
        if diagonal:
            h1, t1, h2, t2, _ = _octile_run(free, avail[k], w, g[k], on[k], ok[k], dn[k], dk[k],
                                            st[0], st[1], st[2], st[3], free, -1, 0, v)
            st[0], st[1], st[2], st[3] = h1, t1, h2, t2
        else:
            st[0], st[1], _ = _bfs_run(avail[k], w, g[k], on[k], st[0], st[1], free, -1, 0, v)
    return g[k, v]


@njit(cache=True)
def nearest(src, tgt, at_sources, at_targets, k, extra, diagonal, order, ptr, buckets, size):
    """Each source's ``k`` nearest targets by lower bound (the largest of the Manhattan
    (octile) distance and the landmark bounds, as `pair_bounds`; ties: the first met in
    scan order) and, when not among them, its target ``extra[i]`` (-1: none), as CSR sorted
    by target: ``(indptr, targets, bounds, by_bound)``; ``by_bound[indptr[i] + r]`` is the
    index of source i's pair of r-th least bound. Targets are bucketed in squares of ``size``
    cells as for `below`; a source scans rings of squares outwards and stops at the first
    ring whose distance alone is no less than its k-th bound (bounds are never below the
    distance), and skips a target's landmarks once its bound reaches the k-th."""
    n = src.shape[0]
    rows = (ptr.size - 1) // buckets
    indptr = np.zeros(n + 1, dtype=np.int64)
    out_j = np.empty(n * (k + 1), dtype=np.int64)
    out_b = np.empty(n * (k + 1))
    by_bound = np.empty(n * (k + 1), dtype=np.int64)
    kept_j = np.empty(k + 1, dtype=np.int64)
    kept_b = np.empty(k + 1)
    rank = np.empty(k + 1, dtype=np.int64)
    for i in range(n):
        sr, sc, a = src[i, 0], src[i, 1], at_sources[i]
        r0, c0 = sr // size, sc // size
        kept = 0
        ring = 0
        while ring <= max(rows, buckets):
            lower = float(max(0, (ring - 1) * size + 1))
            if kept == k and lower >= kept_b[k - 1]:
                break
            for br in range(max(0, r0 - ring), min(rows, r0 + ring + 1)):
                # the ring's squares in this row: all on its top and bottom, else two
                step = 1 if abs(br - r0) == ring else 2 * ring
                for bc in range(c0 - ring, c0 + ring + 1, step):
                    if bc < 0 or bc >= buckets:
                        continue
                    dr = max(0, br * size - sr, sr - (br * size + size - 1))
                    dc = max(0, bc * size - sc, sc - (bc * size + size - 1))
                    if kept == k and _grid_distance(dr, dc, diagonal) >= kept_b[k - 1]:
                        continue
                    cell = br * buckets + bc
                    for q in range(ptr[cell], ptr[cell + 1]):
                        j = order[q]
                        worst = kept_b[k - 1] if kept == k else np.inf
                        bound = _grid_distance(abs(sr - tgt[j, 0]), abs(sc - tgt[j, 1]),
                                               diagonal)
                        if bound >= worst:
                            continue
                        # all of them: SIMD lanes, no branch
                        bound = max(bound, _landmark_gap(a, at_targets[j]))
                        if bound >= worst:
                            continue
                        at = min(kept, k - 1)
                        kept = min(kept + 1, k)
                        while at > 0 and kept_b[at - 1] > bound:
                            kept_j[at], kept_b[at] = kept_j[at - 1], kept_b[at - 1]
                            at -= 1
                        kept_j[at], kept_b[at] = j, bound
            ring += 1
        if extra[i] >= 0:
            j = extra[i]
            for q in range(kept):
                if kept_j[q] == j:
                    j = -1
            if j >= 0:
                bound = max(_grid_distance(abs(sr - tgt[j, 0]), abs(sc - tgt[j, 1]), diagonal),
                            _landmark_gap(a, at_targets[j]))
                kept_j[kept], kept_b[kept] = j, bound  # no less than the k-th: still by bound
                kept += 1
        for q in range(kept):
            rank[q] = q
        for q in range(1, kept):  # by target
            at = q
            while at > 0 and kept_j[at - 1] > kept_j[at]:
                kept_j[at], kept_j[at - 1] = kept_j[at - 1], kept_j[at]
                kept_b[at], kept_b[at - 1] = kept_b[at - 1], kept_b[at]
                rank[at], rank[at - 1] = rank[at - 1], rank[at]
                at -= 1
        start = indptr[i]
        for q in range(kept):
            out_j[start + q], out_b[start + q] = kept_j[q], kept_b[q]
            by_bound[start + rank[q]] = start + q
        indptr[i + 1] = start + kept
    return indptr, out_j[:indptr[n]], out_b[:indptr[n]], by_bound[:indptr[n]]

"""Compiled (numba) kernels of the planners, with loop perforation implemented natively.

The grid is the flat padded free mask of `GridMap.padded_free` (a blocked border, width W),
so a neighbour index is always valid. Per-query scratch arrays are reused across queries and passed as two arrays (numba's call
overhead grows with the number of array arguments): ``ints`` rows are seen, state, parent,
heap node (the textbook planner's open list), path rows, path columns; ``floats`` rows are g,
heap f (the textbook planner's per-node f), heap g. ``seen[v] == gen`` marks the entries
that belong to the current query, so nothing of size N is cleared per query.

A loop knob reaches a kernel as one record, ``(mode, p, q, rate, base)`` (a plain tuple: numba
passes it as cheaply as its five fields, a NamedTuple through a slow path, about 1 us a call).
``rate = p/q`` exactly (`approxkit.RateKnob.fraction`); ``base`` is where a ``GLOBAL`` count
starts (the iterations its run has already seen), so the count continues across calls like
approxkit's own global loops. The modes:

- `EXACT`: every iteration runs.
- `MODULO_LOOP` / `MODULO_GLOBAL`: iteration i of its counting scope runs iff
  ``(i+1)*p // q == i*p // q``, so of the first m exactly ``m*p // q`` are skipped and
  iteration 0 runs; ``LOOP`` restarts i at every loop entry, ``GLOBAL`` counts across the
  entries of one call.
- `TRUNCATE_START` / `TRUNCATE_END`: of m iterations the first / last ``m - m*p // q`` run.
- `RANDOM`: each iteration is skipped iff the next draw of numba's MT19937 (``np.random``,
  seeded at the start of every call with the ``seed`` argument) is ``< rate``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

EXACT = 0
MODULO_LOOP = 1
MODULO_GLOBAL = 2
TRUNCATE_START = 3
TRUNCATE_END = 4
RANDOM = 5

KnobRecord = tuple[int, int, int, float, int]  # (mode, p, q, rate, base), see above
EXACT_KNOB: KnobRecord = (EXACT, 0, 1, 0.0, 0)

SQRT2 = 1.4142135623730951
UNSEEN, OPEN, CLOSED = 0, 1, 2


@njit(inline="always")
def _keep(mode: int, p: int, q: int, rate: float, i: int, m: int) -> bool:
    """Does iteration ``i`` (of ``m`` in this loop entry, or global count) run?"""
    if mode == EXACT:
        return True
    if mode in (MODULO_LOOP, MODULO_GLOBAL):
        return ((i + 1) * p) // q == (i * p) // q
    if mode == TRUNCATE_START:
        return i < m - (m * p) // q
    if mode == TRUNCATE_END:
        return i >= (m * p) // q
    return np.random.random() >= rate


@njit(inline="always")
def _runs(knob, base: int, j: int, m: int) -> bool:
    """Does iteration ``j`` of a loop entry of ``m`` run? ``base`` is the knob's global count
    before this entry (used by global-scope modulo only)."""
    mode, p, q, rate, _ = knob
    if mode == EXACT:
        return True
    return _keep(mode, p, q, rate, base + j if mode == MODULO_GLOBAL else j, m)


@njit(cache=True)
def perforation_mask(knob, seed, lengths):
    """The run (True) / skip (False) mask of consecutive loop entries of ``lengths`` iterations.

    Uses the same `_runs` as the planners, so tests can compare it with approxkit's loops.
    """
    if knob[0] == RANDOM:
        np.random.seed(seed)
    out = np.empty(lengths.sum(), dtype=np.bool_)
    k = 0
    base = knob[4]
    for m in lengths:
        for j in range(m):
            out[k] = _runs(knob, base, j, m)
            k += 1
        base += m
    return out


@njit(inline="always")
def _heuristic(v: int, tr: int, tc: int, w: int, diagonal: bool) -> float:
    dr = abs(v // w - tr)
    dc = abs(v % w - tc)
    if diagonal:
        lo = min(dr, dc)
        return float(max(dr, dc)) + (SQRT2 - 1.0) * lo
    return float(dr + dc)


@njit(inline="always")
def _moves(free, u, w, diagonal, nbr, cost):
    """Fill ``nbr``/``cost`` with u's allowed moves (N, E, S, W, then NE, SE, SW, NW); return count.

    A diagonal move needs both orthogonal cells beside it free (no corner cutting).
    """
    n = 0
    up, right, down, left = free[u - w], free[u + 1], free[u + w], free[u - 1]
    if up:
        nbr[n] = u - w
        cost[n] = 1.0
        n += 1
    if right:
        nbr[n] = u + 1
        cost[n] = 1.0
        n += 1
    if down:
        nbr[n] = u + w
        cost[n] = 1.0
        n += 1
    if left:
        nbr[n] = u - 1
        cost[n] = 1.0
        n += 1
    if diagonal:
        if up and right and free[u - w + 1]:
            nbr[n] = u - w + 1
            cost[n] = SQRT2
            n += 1
        if down and right and free[u + w + 1]:
            nbr[n] = u + w + 1
            cost[n] = SQRT2
            n += 1
        if down and left and free[u + w - 1]:
            nbr[n] = u + w - 1
            cost[n] = SQRT2
            n += 1
        if up and left and free[u - w - 1]:
            nbr[n] = u - w - 1
            cost[n] = SQRT2
            n += 1
    return n


@njit(inline="always")
def _push(hf, hg, hv, size, fv, gv, v):
    """Push entry (fv, gv, v) on the heap; return the new size.

    Heap order: smaller f first, ties towards larger g (equal (f, g): heap order).
    """
    k = size
    while k > 0:
        p = (k - 1) >> 1
        pf = hf[p]
        if pf < fv or (pf == fv and hg[p] >= gv):
            break
        hf[k] = pf
        hg[k] = hg[p]
        hv[k] = hv[p]
        k = p
    hf[k] = fv
    hg[k] = gv
    hv[k] = v
    return size + 1


@njit(inline="always")
def _pop(hf, hg, hv, size):
    """Drop the top entry (read it first) from a heap of ``size``; return the new size."""
    size -= 1
    lf = hf[size]
    lg = hg[size]
    lv = hv[size]
    k = 0
    while True:
        c = 2 * k + 1
        if c >= size:
            break
        cf = hf[c]
        cg = hg[c]
        if c + 1 < size:
            df = hf[c + 1]
            dg = hg[c + 1]
            if df < cf or (df == cf and dg > cg):
                c += 1
                cf = df
                cg = dg
        if lf < cf or (lf == cf and lg >= cg):
            break
        hf[k] = cf
        hg[k] = cg
        hv[k] = hv[c]
        k = c
    hf[k] = lf
    hg[k] = lg
    hv[k] = lv
    return size


@njit(inline="always")
def _trace(parent, s, t, w, out_r, out_c):
    """Write the path s..t as rows and columns of the unpadded map; return its length."""
    n = 0
    v = t
    while v != s:
        n += 1
        v = parent[v]
    n += 1
    v = t
    for k in range(n - 1, -1, -1):
        out_r[k] = v // w - 1
        out_c[k] = v % w - 1
        v = parent[v]
    return n


@njit(cache=True)
def astar_heap(free, ints, floats, cap, w, s, t, diagonal, weight, nb, seed, gen):
    """Tuned A*: a binary heap (lazy deletion), ties towards larger g, no re-expansion.

    ``nb`` is the neighbour loop's knob record. With ``t < 0`` and ``weight == 0`` it is
    Dijkstra over the whole component of ``s``, leaving the distances in ``g`` where
    ``seen == gen``. Returns ``(path_length, expansions, nb_executed, nb_skipped)``;
    path_length 0 means no path, -1 that the heap (``cap`` entries, at most
    ``ints.shape[1]``) overflowed: retry with a larger one.
    """
    seen, state, parent, hv, out_r, out_c = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5]
    g, hf, hg = floats[0], floats[1], floats[2]
    if nb[0] == RANDOM:
        np.random.seed(seed)
    tr = t // w
    tc = t % w
    nbr = np.empty(8, dtype=np.int64)
    cost = np.empty(8, dtype=np.float64)
    seen[s] = gen
    g[s] = 0.0
    parent[s] = s
    state[s] = OPEN
    size = _push(hf, hg, hv, 0, weight * _heuristic(s, tr, tc, w, diagonal), 0.0, s)
    expansions = 0
    executed = 0
    skipped = 0
    base = nb[4]
    while size > 0:
        u = hv[0]
        gtop = hg[0]
        size = _pop(hf, hg, hv, size)
        if state[u] == CLOSED or gtop > g[u]:
            continue  # stale: u was expanded already, or reached more cheaply since
        state[u] = CLOSED
        expansions += 1
        if u == t:
            return _trace(parent, s, t, w, out_r, out_c), expansions, executed, skipped
        m = _moves(free, u, w, diagonal, nbr, cost)
        gu = g[u]
        for j in range(m):
            if not _runs(nb, base, j, m):
                skipped += 1
                continue
            executed += 1
            v = nbr[j]
            ng = gu + cost[j]
            if seen[v] != gen:
                seen[v] = gen
                state[v] = OPEN
            elif state[v] == CLOSED or ng >= g[v]:
                continue
            if size == cap:
                return -1, expansions, executed, skipped
            g[v] = ng
            parent[v] = u
            size = _push(hf, hg, hv, size, ng + weight * _heuristic(v, tr, tc, w, diagonal), ng, v)
        base += m
    return 0, expansions, executed, skipped


@njit(cache=True)
def _kept_offsets(mode, p, q):
    """The positions 0..q-1 that a modulo pattern with rate p/q runs (one period)."""
    if mode not in (MODULO_LOOP, MODULO_GLOBAL):
        return np.zeros(1, dtype=np.int64)
    out = np.empty(q, dtype=np.int64)
    n = 0
    for i in range(q):
        if ((i + 1) * p) // q == (i * p) // q:
            out[n] = i
            n += 1
    return out[:n]


@njit(inline="always")
def _perforated_scan(f, openl, size, knob, base, offsets):
    """The open-list scan visiting only the entries the knob keeps, so a skipped entry costs
    nothing. Returns (index of the smallest f among the visited, how many were visited).
    The best f is kept in a local so the loop stays simple enough for LLVM to optimise."""
    mode, p, q, _, _ = knob
    best = -1
    best_f = np.inf
    executed = 0
    if mode in (TRUNCATE_START, TRUNCATE_END):
        cut = (size * p) // q
        lo, hi = (0, size - cut) if mode == TRUNCATE_START else (cut, size)
        for k in range(lo, hi):
            v = f[openl[k]]
            if v < best_f:
                best_f = v
                best = k
        return best, hi - lo
    n_off = offsets.shape[0]
    start = -(base % q) if mode == MODULO_GLOBAL else 0  # entry 0 sits at pattern position base
    for block in range(start, size, q):
        for o in range(n_off):
            k = block + offsets[o]
            if k >= size:
                break
            if k < 0:
                continue
            executed += 1
            v = f[openl[k]]
            if v < best_f:
                best_f = v
                best = k
    return best, executed


@njit(cache=True)
def astar_scan(free, ints, floats, w, s, t, diagonal, weight, nb, sc, seed, gen):
    """Textbook A*: an open list in insertion order, scanned for its minimum f every step.

    ``nb`` and ``sc`` are the knob records of the neighbour loop and of the scan. The scan
    keeps the first entry with the smallest f (FIFO ties); closed nodes are never reopened.
    Returns ``(path_length, expansions, nb_executed, nb_skipped, scan_executed, scan_skipped,
    scans)``; path_length 0 means no path.
    """
    seen, state, parent, openl, out_r, out_c = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5]
    g, f = floats[0], floats[1]
    sc_mode, sc_p, sc_q, sc_rate, sc_base = sc
    if nb[0] == RANDOM or sc_mode == RANDOM:
        np.random.seed(seed)
    tr = t // w
    tc = t % w
    nbr = np.empty(8, dtype=np.int64)
    cost = np.empty(8, dtype=np.float64)
    seen[s] = gen
    g[s] = 0.0
    f[s] = weight * _heuristic(s, tr, tc, w, diagonal)
    parent[s] = s
    state[s] = OPEN
    openl[0] = s
    size = 1
    expansions = 0
    nb_exec = 0
    nb_skip = 0
    sc_exec = 0
    sc_skip = 0
    scans = 0
    nb_base = nb[4]
    offsets = _kept_offsets(sc_mode, sc_p, sc_q)
    while size > 0:
        scans += 1
        if sc_mode in (EXACT, RANDOM):
            best = -1
            best_f = np.inf
            for k in range(size):
                if sc_mode == RANDOM and np.random.random() < sc_rate:
                    sc_skip += 1
                    continue
                sc_exec += 1
                v = f[openl[k]]
                if v < best_f:
                    best_f = v
                    best = k
        else:
            best, executed = _perforated_scan(f, openl, size, sc, sc_base, offsets)
            sc_exec += executed
            sc_skip += size - executed
        sc_base += size
        if best < 0:  # only a random scan can skip every entry: scan again
            continue
        u = openl[best]
        for k in range(best, size - 1):
            openl[k] = openl[k + 1]
        size -= 1
        state[u] = CLOSED
        expansions += 1
        if u == t:
            return _trace(parent, s, t, w, out_r, out_c), expansions, nb_exec, nb_skip, sc_exec, sc_skip, scans
        m = _moves(free, u, w, diagonal, nbr, cost)
        gu = g[u]
        for j in range(m):
            if not _runs(nb, nb_base, j, m):
                nb_skip += 1
                continue
            nb_exec += 1
            v = nbr[j]
            ng = gu + cost[j]
            if seen[v] != gen:
                seen[v] = gen
                g[v] = ng
                f[v] = ng + weight * _heuristic(v, tr, tc, w, diagonal)
                parent[v] = u
                state[v] = OPEN
                openl[size] = v
                size += 1
            elif state[v] == OPEN and ng < g[v]:
                g[v] = ng
                f[v] = ng + weight * _heuristic(v, tr, tc, w, diagonal)
                parent[v] = u
        nb_base += m
    return 0, expansions, nb_exec, nb_skip, sc_exec, sc_skip, scans


@njit(cache=True)
def path_is_valid(blocked, cells, sr, sc, gr, gc, diagonal):
    """True when ``cells`` (n x 2 rows and columns) runs from (sr, sc) to (gr, gc) through free
    cells of ``blocked`` by single allowed moves, without cutting corners on diagonals."""
    n = cells.shape[0]
    rows, cols = blocked.shape
    if n == 0 or cells[0, 0] != sr or cells[0, 1] != sc or cells[n - 1, 0] != gr or cells[n - 1, 1] != gc:
        return False
    for i in range(n):
        r, c = cells[i, 0], cells[i, 1]
        if r < 0 or r >= rows or c < 0 or c >= cols or blocked[r, c]:
            return False
        if i == 0:
            continue
        dr, dc = abs(r - cells[i - 1, 0]), abs(c - cells[i - 1, 1])
        if dr + dc == 1:
            continue
        if not (diagonal and dr == 1 and dc == 1):
            return False
        if blocked[cells[i - 1, 0], c] or blocked[r, cells[i - 1, 1]]:
            return False
    return True

"""Compiled (numba) kernels of the planners, with loop perforation implemented natively.

The grid is the flat padded free mask of `GridMap.padded_free` (a blocked border, width W),
so a neighbour index is always valid. Per-query scratch arrays are reused across queries and
passed as two arrays (numba's call overhead grows with the number of array arguments): ``ints``
rows are seen, state, parent, open node (heap entries, or the textbook planner's open list),
path rows, path columns; ``floats`` rows are g, open f (heap entries, or the textbook planner's
per-node f), open g (heap entries). ``seen[v] == gen`` marks the entries that belong to the
current query, so nothing of size N is cleared per query. The integer searches on 4-connected
grids (`astar_grid`, `astar_bucket`) keep one int32 word per cell instead, set back by each
search for the cells it saw (listed in the parent row: the heap's cells, the bucket queue's
entries' rows).

Both planners are one search (`_planner`), specialised twice at compile time: the tuned one
keeps its open list as a binary heap, the textbook one as an insertion-ordered list scanned
for its minimum. The relaxation of a node's moves is written once, in that search.

A loop knob reaches a kernel as one record, ``(mode, p, q, rate, base)`` (a plain tuple: numba
passes it as cheaply as its five fields, a NamedTuple through a slow path, about 1 us a call).
``rate = p/q`` exactly (`approxkit.RateKnob.fraction`, ``0 <= p < q < 2**31``); ``base`` is
where a ``GLOBAL`` count starts (the iterations its run has already seen), so the count
continues across calls like approxkit's own global loops. The modes:

- `EXACT`: every iteration runs.
- `MODULO_LOOP` / `MODULO_GLOBAL`: iteration i of its counting scope runs iff
  ``(i+1)*p // q == i*p // q``, so of the first m exactly ``m*p // q`` are skipped and
  iteration 0 runs; ``LOOP`` restarts i at every loop entry, ``GLOBAL`` counts across the
  entries of one call (and, through ``base``, across calls).
- `TRUNCATE_START` / `TRUNCATE_END`: of m iterations the first / last ``m - m*p // q`` run.
- `RANDOM`: each iteration is skipped iff the next draw of numba's MT19937 (``np.random``,
  seeded at the start of every call with the ``seed`` argument) is ``< rate``.

A loop finds its next kept iteration without a division: the k-th kept iteration of a modulo
pattern is ``floor(k*q / (q-p))``, stepped from one to the next by adding ``q // (q-p)`` and
carrying the remainder (`_cursor`, `_advance`); the divisions happen once per call (truncation:
once per loop entry). The open-list scan visits only the kept entries (a skipped one costs
nothing); the neighbour loop (at most 8 moves) compares each move with the next kept one.
Products stay below ``q**2`` and ``m*p``, so any ``q < 2**31`` is exact in 64 bits.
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


# -- loop perforation: which iterations of a loop entry run -------------------------------------
@njit(inline="always")
def _cursor(mode, p, q, base):
    """A knob's iteration cursor at the start of a call: ``(step, carry, d, next, e)``.

    For a modulo knob the kept iterations are ``i_k = floor(k*q/d)`` with ``d = q - p``, so
    ``i_{k+1} = i_k + step (+1 when the remainder e + carry reaches d)``, with ``step = q // d``
    and ``carry = q % d``. ``next`` is the first kept iteration at or after the call's first
    (``base``, for a global count), relative to it, and ``e = k*q mod d`` its remainder: the
    kept iterations before ``base`` number ``k = base - floor(base*p/q)``, computed from
    ``base mod q`` so no product exceeds q**2. Other modes step by one from 0.
    """
    if mode != MODULO_LOOP and mode != MODULO_GLOBAL:
        return 1, 0, 1, 0, 0
    d = q - p
    if mode == MODULO_LOOP:
        return q // d, q % d, d, 0, 0
    r = base % q
    kq = (r - (r * p) // q) * q
    return q // d, q % d, d, kq // d - r, kq % d


@njit(inline="always")
def _span(mode, p, q, m, nxt):
    """``(first, stop)``: the positions a loop entry of ``m`` iterations steps through."""
    if mode == TRUNCATE_START:
        return 0, m - (m * p) // q
    if mode == TRUNCATE_END:
        return (m * p) // q, m
    return nxt, m


@njit(inline="always")
def _advance(j, e, step, carry, d):
    """The kept position after ``j`` (and its remainder): additions only."""
    j += step
    e += carry
    if e >= d:
        e -= d
        j += 1
    return j, e


@njit(inline="always")
def _carry_over(mode, j, e, m):
    """``(next, e)`` for the next loop entry, after stepping to ``j`` in an entry of ``m``:
    a global count goes on where it stopped, every other mode starts afresh."""
    if mode == MODULO_GLOBAL:
        return j - m, e
    return 0, 0


@njit(cache=True)
def perforation_mask(knob, seed, lengths):
    """The run (True) / skip (False) mask of consecutive loop entries of ``lengths`` iterations.

    Steps through them like the planners' loops, so tests can compare it with approxkit's loops.
    """
    mode, p, q, rate, base = knob
    if mode == RANDOM:
        np.random.seed(seed)
    step, carry, d, nxt, e = _cursor(mode, p, q, base)
    out = np.zeros(lengths.sum(), dtype=np.bool_)
    first = 0
    for m in lengths:
        j, stop = _span(mode, p, q, m, nxt)
        while j < stop:
            out[first + j] = mode != RANDOM or np.random.random() >= rate
            j, e = _advance(j, e, step, carry, d)
        nxt, e = _carry_over(mode, j, e, m)
        first += m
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


def _planner(name: str, textbook: bool, doc: str):
    """The A* kernel with the textbook open list (``textbook``) or the tuned heap; the flag is
    a compile-time constant, so each kernel carries only its own open-list code."""

    def search(free, ints, floats, cap, w, s, t, diagonal, weight, nb, sc, seed, gen):
        seen, state, parent, open_v, out_r, out_c = (ints[0], ints[1], ints[2], ints[3],
                                                     ints[4], ints[5])
        g, open_f, open_g = floats[0], floats[1], floats[2]
        nb_mode, nb_p, nb_q, nb_rate, nb_base = nb
        sc_mode, sc_p, sc_q, sc_rate, sc_base = sc
        if nb_mode == RANDOM or sc_mode == RANDOM:
            np.random.seed(seed)
        nb_step, nb_carry, nb_d, nb_next, nb_e = _cursor(nb_mode, nb_p, nb_q, nb_base)
        sc_step, sc_carry, sc_d, sc_next, sc_e = _cursor(sc_mode, sc_p, sc_q, sc_base)
        tr = t // w
        tc = t % w
        nbr = np.empty(8, dtype=np.int64)
        cost = np.empty(8, dtype=np.float64)
        seen[s] = gen
        g[s] = 0.0
        parent[s] = s
        state[s] = OPEN
        fs = weight * _heuristic(s, tr, tc, w, diagonal)
        if textbook:
            open_f[s] = fs
            open_v[0] = s
            size = 1
        else:
            size = _push(open_f, open_g, open_v, 0, fs, 0.0, s)
        expansions = 0
        nb_seen = nb_exec = 0
        sc_seen = sc_exec = scans = 0
        while size > 0:
            if textbook:  # scan the kept entries for the first smallest f and take it out
                scans += 1
                sc_seen += size
                best = -1
                best_f = np.inf
                k, stop = _span(sc_mode, sc_p, sc_q, size, sc_next)
                if sc_mode == EXACT:
                    for i in range(size):
                        fk = open_f[open_v[i]]
                        if fk < best_f:
                            best_f = fk
                            best = i
                    sc_exec += size
                elif sc_carry == 0 and sc_mode != RANDOM:  # a constant stride (1/2, 3/4, ...)
                    while k < stop:
                        fk = open_f[open_v[k]]
                        if fk < best_f:
                            best_f = fk
                            best = k
                        sc_exec += 1
                        k += sc_step
                else:
                    while k < stop:
                        if sc_mode != RANDOM or np.random.random() >= sc_rate:
                            fk = open_f[open_v[k]]
                            if fk < best_f:
                                best_f = fk
                                best = k
                            sc_exec += 1
                        k, sc_e = _advance(k, sc_e, sc_step, sc_carry, sc_d)
                sc_next, sc_e = _carry_over(sc_mode, k, sc_e, size)
                if best < 0:  # a random or global scan may skip every entry: scan again
                    continue
                u = open_v[best]
                for i in range(best, size - 1):
                    open_v[i] = open_v[i + 1]
                size -= 1
            else:  # pop the heap's top; a stale entry (expanded already, or reached more
                u = open_v[0]  # cheaply since) is dropped
                gtop = open_g[0]
                size = _pop(open_f, open_g, open_v, size)
                if state[u] == CLOSED or gtop > g[u]:
                    continue
            state[u] = CLOSED
            expansions += 1
            if u == t:
                return (_trace(parent, s, t, w, out_r, out_c), expansions, nb_exec,
                        nb_seen - nb_exec, sc_exec, sc_seen - sc_exec, scans)
            m = _moves(free, u, w, diagonal, nbr, cost)
            nb_seen += m
            kept, stop = _span(nb_mode, nb_p, nb_q, m, nb_next)
            gu = g[u]
            for j in range(m):  # relax the moves the neighbour knob keeps
                if nb_mode != EXACT:
                    if j != kept or j >= stop:
                        continue
                    kept, nb_e = _advance(kept, nb_e, nb_step, nb_carry, nb_d)
                    if nb_mode == RANDOM and np.random.random() < nb_rate:
                        continue
                nb_exec += 1
                v = nbr[j]
                ng = gu + cost[j]
                new = seen[v] != gen
                if new:
                    seen[v] = gen
                    state[v] = OPEN
                elif state[v] == CLOSED or ng >= g[v]:
                    continue
                if not textbook and size == cap:
                    return -1, expansions, nb_exec, nb_seen - nb_exec, 0, 0, 0
                g[v] = ng
                parent[v] = u
                fv = ng + weight * _heuristic(v, tr, tc, w, diagonal)
                if textbook:
                    open_f[v] = fv
                    if new:
                        open_v[size] = v
                        size += 1
                else:
                    size = _push(open_f, open_g, open_v, size, fv, ng, v)
            nb_next, nb_e = _carry_over(nb_mode, kept, nb_e, m)
        return 0, expansions, nb_exec, nb_seen - nb_exec, sc_exec, sc_seen - sc_exec, scans

    search.__name__ = search.__qualname__ = name
    search.__doc__ = doc
    return njit(cache=True)(search)


astar_heap = _planner("astar_heap", textbook=False, doc="""Tuned A*: a binary heap (lazy deletion), ties towards larger g, no re-expansion.

``nb`` is the neighbour loop's knob record (``sc`` is unused: pass `EXACT_KNOB`). With
``t < 0`` and ``weight == 0`` it is Dijkstra over the whole component of ``s``, leaving the
distances in ``g`` where ``seen == gen``. Returns ``(path_length, expansions, nb_executed,
nb_skipped, 0, 0, 0)``; path_length 0 means no path, -1 that the heap (``cap`` entries, at
most ``ints.shape[1]``) overflowed: retry with a larger one.
""")

astar_scan = _planner("astar_scan", textbook=True, doc="""Textbook A*: an open list in insertion order, scanned for its minimum f every step.

``nb`` and ``sc`` are the knob records of the neighbour loop and of the scan (``cap`` is
unused: the list holds each node once). The scan keeps the first entry with the smallest f
(FIFO ties); closed nodes are never reopened. Returns ``(path_length, expansions,
nb_executed, nb_skipped, scan_executed, scan_skipped, scans)``; path_length 0 means no path.
""")


# -- exact tuned A* on 4-connected grids: integer costs, one word per cell --------------------------
#: bits of g in a cell's word and in a heap key (paths shorter than 2**27 steps)
G_BITS = 27
G_MASK = (1 << G_BITS) - 1
DIR_SHIFT = G_BITS  # the move that reached the cell (0-3: N, E, S, W), bits 27-28
SEEN_BIT = 1 << 29  # reached by this search
CLOSED_BIT = 1 << 30


@njit(inline="always")
def _push_key(keys, hv, size, key, v):
    """`_push` on one int64 key per entry (f above the complement of g: the same order)."""
    k = size
    while k > 0:
        p = (k - 1) >> 1
        if keys[p] <= key:
            break
        keys[k] = keys[p]
        hv[k] = hv[p]
        k = p
    keys[k] = key
    hv[k] = v
    return size + 1


@njit(inline="always")
def _pop_key(keys, hv, size):
    """`_pop` on one int64 key per entry."""
    size -= 1
    lk = keys[size]
    lv = hv[size]
    k = 0
    while True:
        c = 2 * k + 1
        if c >= size:
            break
        ck = keys[c]
        if c + 1 < size and keys[c + 1] < ck:
            c += 1
            ck = keys[c]
        if lk <= ck:
            break
        keys[k] = ck
        hv[k] = hv[c]
        k = c
    keys[k] = lk
    hv[k] = lv
    return size


@njit(inline="always")
def _settled(cells, u, g):
    """Close cell u, popped with ``g``, and return its g; -1 (and nothing closed) for a stale
    entry: u expanded already, or reached more cheaply since."""
    word = cells[u]
    gu = word & G_MASK
    if word & CLOSED_BIT or g > gu:
        return -1
    cells[u] = word | CLOSED_BIT
    return gu


@njit(inline="always")
def _reached(cells, v, ng):
    """A move into cell v with g ``ng``: -1 when v is blocked (its word is negative), 0 when
    it is closed or open at most as dear, 1 when the move opens it again (open with a larger
    g), 2 when it opens it first (unseen this search: its word is 0)."""
    word = cells[v]
    if word <= 0:
        return -1 if word else 2
    if word & CLOSED_BIT or ng >= word & G_MASK:
        return 0
    return 1


@njit(inline="always")
def _trace_words(cells, t, w, n, out_r, out_c):
    """Write the path of ``n`` cells ending at t as rows and columns of the unpadded map, from
    the moves the words hold."""
    step = (-w, 1, w, -1)
    v = t
    for i in range(n - 1, -1, -1):
        out_r[i] = v // w - 1
        out_c[i] = v % w - 1
        v -= step[(cells[v] >> DIR_SHIFT) & 3]


@njit(inline="always")
def _sides(u, ur, w, tr, tc):
    """u's (in row ``ur``) Manhattan distance to the goal (tr, tc) and, per move N, E, S, W,
    whether it brings u nearer (then f stays, else it grows by 2)."""
    uc = u - ur * w
    return abs(ur - tr) + abs(uc - tc), (ur > tr, uc < tc, ur < tr, uc > tc)


def _grid_search(name: str, bucket: bool, doc: str):
    """The exact tuned search on 4-connected grids with a binary heap or (``bucket``) a bucket
    queue for its open list; the flag is a compile-time constant, so each kernel carries only
    its own open-list code, and the rest (cells' words, relaxation, trace) is written once."""

    def search(cells, heads, keys, hv, rows, cap, w, s, t, out_r, out_c):
        tr = t // w
        tc = t % w
        step = (-w, 1, w, -1)
        down = (-1, 0, 1, 0)  # the row a move adds
        cells[s] = SEEN_BIT
        f_min = abs(s // w - tr) + abs(s % w - tc)
        level = (f_min >> 1) & 1
        # bucket queue, per level 0 / 1: the largest g that may have entries, and its entries
        top0 = top1 = size0 = size1 = 0
        heap = 0  # the heap's entries
        touched = 1  # the heap: cells seen, in ``rows`` (the bucket's are its entries' cells)
        if bucket:  # entries: cell ``hv[e]`` in row ``rows[e]``, next in its list ``keys[e]``
            hv[0] = s
            rows[0] = s // w
            keys[0] = -1
            heads[level] = 0
            size0, size1 = 1 - level, level
        else:
            heap = _push_key(keys, hv, 0, f_min << G_BITS | G_MASK, s)
            rows[0] = s
        used = 1
        expansions = relaxed = found = 0
        while True:
            if bucket:
                level = (f_min >> 1) & 1
                if (size1 if level else size0) == 0:
                    f_min += 2
                    level ^= 1
                    if (size1 if level else size0) == 0:
                        break
                g = top1 if level else top0
                while heads[2 * g + level] < 0:
                    g -= 1
                if level:
                    top1, size1 = g, size1 - 1
                else:
                    top0, size0 = g, size0 - 1
                e = heads[2 * g + level]
                heads[2 * g + level] = keys[e]
                u = hv[e]
                ur = rows[e]
            else:
                if heap == 0:
                    break
                u = hv[0]
                g = G_MASK - (keys[0] & G_MASK)
                heap = _pop_key(keys, hv, heap)
                ur = u // w
            gu = _settled(cells, u, g)
            if gu < 0:
                continue
            expansions += 1
            if u == t:
                found = gu + 1
                _trace_words(cells, t, w, found, out_r, out_c)
                break
            ng = gu + 1
            hu, nearer = _sides(u, ur, w, tr, tc)
            for d in range(4):
                v = u + step[d]
                reached = _reached(cells, v, ng)
                relaxed += reached >= 0
                if reached <= 0:
                    continue
                if (used if bucket else heap) == cap:
                    found = -1
                    break
                cells[v] = SEEN_BIT | d << DIR_SHIFT | ng
                if bucket:
                    into = level if nearer[d] else level ^ 1  # f stays, or grows by 2
                    at = 2 * ng + into
                    hv[used] = v
                    rows[used] = ur + down[d]
                    keys[used] = heads[at]
                    heads[at] = used
                    used += 1
                    if into:
                        size1 += 1
                        top1 = max(top1, ng)
                    else:
                        size0 += 1
                        top0 = max(top0, ng)
                else:
                    f = ng + hu - 1 if nearer[d] else ng + hu + 1
                    heap = _push_key(keys, hv, heap, f << G_BITS | (G_MASK - ng), v)
                    if reached == 2:
                        rows[touched] = v
                        touched += 1
            if found < 0:
                break
        if bucket:  # every cell seen was pushed: back to unseen from the entries
            heads[:2 * (f_min + 3)] = -1
            for e in range(used):
                cells[hv[e]] = 0
        else:
            for i in range(touched):
                cells[rows[i]] = 0
        return found, expansions, relaxed

    search.__name__ = search.__qualname__ = name
    search.__doc__ = doc
    return njit(cache=True)(search)


astar_grid = _grid_search("astar_grid", bucket=False, doc="""Exact tuned A* on a 4-connected grid (moves cost 1, Manhattan heuristic, weight 1):
the same expansions, ties and paths as `astar_heap` there, at about a third of its time.

Everything a search knows of a cell is one int32 word, ``cells[v] = closed << 30 | seen << 29 |
move << 27 | g`` (the move that reached it, from which the path is traced), so a relaxation
touches one cache line per neighbour instead of one per array, and a line holds 16 cells (the
workspace of a 500 x 500 map outgrows the CPU's cache, and the planning stage of a pipeline
finds it cold); a blocked cell's word is negative, an unseen one's 0 (the workspace sets them),
so the word alone says whether a move is allowed. The cells a search saw (``rows``, in order)
are set back to 0 when it ends. A heap entry is one int64 key, ``f << 27 | (2**27 - 1 - g)``:
smaller f first, then larger g, compared at once, and the heap moves entries exactly as
`_push` / `_pop` do, so equal (f, g) entries keep their order. A neighbour's h is the
expanded cell's plus or minus one (`_sides`). ``heads`` is unused. Returns ``(path_length,
expansions, moves_relaxed)`` (path written to ``out_r``, ``out_c``); path_length 0 means no
path, -1 that the heap (``cap`` entries) overflowed.
""")

astar_bucket = _grid_search("astar_bucket", bucket=True, doc="""`astar_grid`'s search with a bucket queue for its heap: the smallest f first, then the larger
g, then the entry pushed last (the heap's own order among equal (f, g) entries, which no
bucket queue can follow, gives way): as optimal, ties broken another way.

A move changes the Manhattan distance to the goal by one either way and g by one, so f stays
or grows by 2: the open entries have f = F (the smallest) or F + 2, two levels told apart by
``(f >> 1) & 1``. Each level keeps one list per g (``heads[2 * g + level]``, the entry last
pushed first; entry e is cell ``hv[e]``, its list goes on at ``keys[e]``) and its largest g
with entries: a push and a pop cost a few array accesses, where a heap sifts over log2(open)
levels. A level that runs empty hands over to the other (F grows by 2). An entry's row is
``rows[e]`` (a neighbour's is one off: no division per expansion). ``heads`` is -1 between
searches: entries have g <= f <= F + 2, so the lists up to there are cleared when a search
ends, and every cell seen is an entry's, set back to unseen from them. Returns as
`astar_grid` does; -1 when the entries (``cap``) ran out.
""")


#: `astar_batch`'s kernels
HEAP, GRID, BUCKET = 0, 1, 2


@njit(cache=True)
def astar_batch(free, ints, floats, cells, heads, keys, cap, w, sources, targets, diagonal,
                kernel, gen):
    """Exact `astar_heap` for every query ``sources[q] -> targets[q]`` in one call (``kernel``
    `GRID`, on a 4-connected grid: `astar_grid`, the same search; `BUCKET`: `astar_bucket`),
    so a fleet pays one call. The queries run in the order of their sources (stably: searches
    from nearby cells touch the same cache lines of the workspace, ~10 % less time on a
    warehouse fleet), the i-th with generation ``gen + i``; the answers come in query order.

    Returns ``(done, offsets, expansions, executed, entries, cells)``: the queries run (fewer
    than all when one's heap overflowed: grow it and run the batch again; then the rest is
    empty), query q's path ``cells[offsets[q]:offsets[q + 1]]`` (rows, columns; none: no
    path) and its expansions, the neighbour moves relaxed in all, and the neighbour loop's
    entries (the expansions but each found path's last).
    """
    n = sources.size
    order = np.argsort(sources, kind="mergesort")
    lengths = np.zeros(n, dtype=np.int64)
    expansions = np.zeros(n, dtype=np.int64)
    first = np.zeros(n, dtype=np.int64)
    out = np.empty((max(1024, 64 * n), 2), dtype=np.int64)
    used = executed = entries = 0
    for i in range(n):
        q = order[i]
        if kernel == HEAP:
            m, ex, ne, _, _, _, _ = astar_heap(free, ints, floats, cap, w, sources[q],
                                               targets[q], diagonal, 1.0, EXACT_KNOB,
                                               EXACT_KNOB, 0, gen + i)
        elif kernel == GRID:
            m, ex, ne = astar_grid(cells, heads, keys, ints[3], ints[2], cap, w, sources[q],
                                   targets[q], ints[4], ints[5])
        else:
            m, ex, ne = astar_bucket(cells, heads, keys, ints[3], ints[2], cap, w, sources[q],
                                     targets[q], ints[4], ints[5])
        if m < 0:
            return (i, np.zeros(1, dtype=np.int64), expansions[:0], executed, entries,
                    out[:0])
        lengths[q], expansions[q], first[q] = m, ex, used
        executed += ne
        entries += ex - (m > 0)
        if used + m > out.shape[0]:
            grown = np.empty((2 * (used + m), 2), dtype=np.int64)
            grown[:used] = out[:used]
            out = grown
        for j in range(m):
            out[used + j, 0] = ints[4, j]
            out[used + j, 1] = ints[5, j]
        used += m
    offsets = np.zeros(n + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(lengths)
    return n, offsets, expansions, executed, entries, gathered_cells(out, first, lengths, offsets)


@njit(cache=True)
def gathered_cells(cells, first, lengths, offsets):
    """``cells[first[q]:first[q] + lengths[q]]`` for every q, one after another (at
    ``offsets[q]``): paths put in query order in one compiled copy."""
    out = np.empty((offsets[-1], 2), dtype=np.int64)
    for q in range(first.size):
        a, b = first[q], offsets[q]
        for i in range(lengths[q]):
            out[b + i, 0] = cells[a + i, 0]
            out[b + i, 1] = cells[a + i, 1]
    return out


@njit(cache=True)
def padded_indices(free, w, rows, cols, cells):
    """The padded indices (``free``'s layout, width ``w``) of ``cells`` (n x 2 rows and columns
    of a ``rows`` x ``cols`` map); none at all when one is off the map or blocked (its caller
    names it). One compiled pass: a fleet's starts and goals cost no dozen numpy steps."""
    n = cells.shape[0]
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        r, c = cells[i, 0], cells[i, 1]
        if r < 0 or r >= rows or c < 0 or c >= cols or not free[(r + 1) * w + c + 1]:
            return out[:0]
        out[i] = (r + 1) * w + c + 1
    return out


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

r"""Compiled inner loop of the kinodynamic RRT* (paper Algorithm 1, Webb & van den Berg 2013).

Everything here is scalar Python over preallocated numpy arrays, in the subset Numba
compiles (``kinoplan._jit.njit``); with JIT disabled the very same code runs as plain
Python. The Python driver (:mod:`kinoplan.planning.rrt_star`) owns the arrays, draws the
random samples and checks termination between calls of :func:`grow`.

Kernel data travels as records (NamedTuples of arrays, one argument each): the tree
(:class:`Tree`), the per-query scratch (:class:`Scratch`) and the world
(:class:`~kinoplan.world.collision.PackedWorld` of read-only arrays), so adding a field
is a one-place edit. Numba passes a record as a struct of array views and caches the
compiled code on disk like any other argument types.

Every function here is compiled without Numba's reference counting
(``njit(refcounts=False)``, see :mod:`kinoplan._jit`). With it, each call incremented and
decremented the count of every array it was passed, every field of a record: about 280
pairs of atomic operations per iteration, a fifth of a 75-node plan's time. The price is
that nothing here allocates: the loop's work arrays live in :class:`Scratch` and
:class:`Index`, and the edge check gets its work array from the scratch
(:func:`~kinoplan.world.collision.edge_first_contact_into`).

Tree layout (``cap`` slots; the goal lives in the last slot, ``cap - 1``)
-------------------------------------------------------------------------
``xs``     float64 (cap, 4)    node states ``[x, y, vx, vy]``
``xt``     float64 (4, cap)    the same, structure of arrays, for the vectorised bound pass
``nf``     float64 (4, cap)    rows ``T`` arrival time [s, absolute], ``C`` cost-to-come,
                               ``TAU`` duration of the edge from the parent [s],
                               ``EC`` cost of that edge
``ni``     int64 (3, cap)      rows ``PARENT``, ``CHILD`` (first child), ``SIBLING``
                               (next sibling); ``-1`` for none
``ec``     float64 (cap, 2, 4) cubic coefficients of the edge from the parent (local time)
``counters`` int64 (N_COUNTERS,), ``guess`` float64 (2,): see below
``gkeys``, ``gidx``, ``gtaus`` (MAX_NEIGHBORS,): the goal's nearest nodes (connect_goal)

Invariants kept by every operation: ``T[i] = T[parent] + TAU[i]``, ``C[i] = C[parent] +
EC[i]`` (computed, never accumulated), and every edge is collision-free when driven at
the times ``[T[parent], T[i]]`` it is stored with.

Lower bound used to skip exact solves
-------------------------------------
With ``E = ∫|u|²`` the cost is ``c = τ + r E``. Integrating the dynamics,
``e = Δp - τ(v0 + v1)/2 = ∫(τ/2 - s) u ds``, so by Cauchy-Schwarz ``|e|² <= τ³ E / 12``.
The minimum effort for a given ``τ`` is ``|Δv|²/τ + 12|e|²/τ³``. Split ``e`` along and
across ``Δp`` (``D = |Δp|``, ``b = max(0, v̄·Δp/D)``, ``p = |v̄ × Δp|/D``):
``|e|² >= (D - bτ)₊² + p²τ²``. Split the time term as ``wτ + (1 - w)τ``. Then

* ``wτ + 12 r (D - bτ)₊²/τ³ >= h`` where ``h`` solves ``(b/w) h + (a/w^{3/2}) h² = D``,
  ``a = 3/(32 sqrt r)`` (from ``D <= bτ + sqrt(τ³(h - wτ)/(12 r))``, ``τ <= h/w`` and
  ``max τ³(h - wτ) = 27h⁴/(256 w³)``);
* ``(1 - w)τ + r(|Δv|² + 12 p²)/τ >= 2 sqrt((1 - w) r (|Δv|² + 12 p²))``.

.. math:: c^* \ge \max_{w \in W} \left[
          \frac{2D}{b/w + \sqrt{b^2/w^2 + 4aD/w^{3/2}}}
          + 2\sqrt{(1 - w)\, r\, (|\Delta v|^2 + 12 p^2)} \right]

over the splits ``W = {0, 1/4, 1/2, 3/4, 1}`` where ``b = 0`` and ``W = {0, 3/4}``
where ``b > 0`` (each split there costs a square root). It is exact for rest-to-rest
moves. The vectorised pass (:func:`lower_bounds`) costs ~4 ns per node for both
directions (of the two, one has ``b = 0``, whose time terms are multiples of
``sqrt(D)``; the other's are written without a division), against ~110 ns per exact
quartic solve (``solve_pair``); at 1000 nodes it leaves ~37 exact solves per neighbour
query instead of 1000.

From :data:`SINGLE_MIN_NODES` nodes the same pass runs in single precision
(:func:`bounds_span32`, eight lanes instead of four: ~1.4 ns per node in a compiled loop),
less an error margin (:func:`single_margin`) derived from the rounding of float32 and
the magnitudes of the states, positions taken from the root's. On the field the margin
is ~0.015 in cost units, ~100 times the largest error measured, and the pass is used
only while the margin stays below :data:`SINGLE_MAX_MARGIN` of the k-th cost, so the
bound is hardly looser. The neighbours found are the same.

Neighbour queries visit the nodes whose bound is below a cut in (nearly) rising order of
the bound, by a counting sort into buckets, so they stop soon after the ``k`` nearest
are found. The cut comes from the query's own bounds (a low order statistic of a
subsample, :func:`_first_cut`, ~2 % of the nodes pass it), and the two queries of an
iteration share one branch-free scan for their candidates (:func:`_collect_pair`). The
walks solve their candidates two at a time (:func:`_offer`,
:func:`~kinoplan.dynamics.double_integrator.solve_scalars_two`), so that the two solves'
chains of dependent operations overlap: ~88 instead of ~113 ns per solve. Once a walk
holds ``k`` costs, a candidate whose bound is below the ``k``-th is first given a
second, exact test (:func:`~kinoplan.dynamics.double_integrator.cost_exceeds`: Bernstein
bounds of ``τ³(c(τ) - limit)``, ~25-35 ns) that proves most of those outside the ``k``
nearest dearer than it, so it is not solved (:func:`_beyond`): a quarter fewer exact
solves, the same neighbours.

Large trees (:data:`INDEX_MIN_NODES`) answer the same queries through an
:class:`Index`: blocks of nearby states whose boxes get a bound of their own
(:func:`box_bound`, :func:`block_bounds`) from ``c*`` as a minimum over the duration
``τ``, so only the blocks near the query in cost are opened. Both ways are exact.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._cubic import hermite_into
from .._jit import JIT_ENABLED, PHASES, njit, stamp
from ..dynamics.double_integrator import cost_at_pair, cost_exceeds, solve_pair, solve_scalars, solve_scalars_two
from ..dynamics.limits import fit_duration
from ..world.collision import CONTACT_ROWS, edge_first_contact_into

# nf rows
T = 0
C = 1
TAU = 2
EC = 3
# ni rows
PARENT = 0
CHILD = 1
SIBLING = 2

# counters
N_NODES = 0  # nodes in the tree, goal excluded
ITER = 1  # iterations done (samples, goal samples, seeds)
SEED_POS = 2  # next seed to insert
RAND_POS = 3  # next pre-drawn sample to use
CHECKS = 4  # edge collision checks
SOLVES = 5  # exact two-point solves
REWIRES = 6  # accepted rewires (goal re-parenting included)
REWIRE_REJECTED = 7  # rewires refused because the shifted subtree would collide
REJECTED = 8  # samples with no free parent
GOAL_SAMPLES = 9  # goal samples drawn
FIRST_SOLUTION = 10  # iteration at which the goal was first reached (-1: not yet)
LIMIT_FITTED = 11  # candidate edges stretched to fit the hard limits
INDEX_BOXES = 12  # blocks whose full box bound an indexed query computed
INDEX_STATES = 13  # states whose bound an indexed query computed
GOAL_LISTED = 14  # nodes 0 .. GOAL_LISTED - 1 are in the goal's neighbour list (Tree.gkeys)
GOAL_COUNT = 15  # entries of that list
SINGLE_N = 16  # nodes 0 .. SINGLE_N - 1 are copied into Tree.xt32 (single precision)
# Ticks spent per phase (stamped only in a KINOPLAN_PHASES build; see kinoplan._jit.stamp):
P_ITERATIONS = 17  # whole iterations (insert_state, connect_goal)
P_PREPARE = 18  # _prepare_bounds: the bound pass and both queries' first lists
P_CUTS = 19  # within it: the two first cuts (_first_cut)
P_LISTS = 20  # within it: flags, compaction, split and buckets of the first lists
P_PARENTS = 21  # the candidate parents' walk (first _neighbors)
P_CHOOSE = 22  # choose_parent (edge checks of the candidates, cheapest first)
P_CHILDREN = 23  # the candidate children's walk (second _neighbors)
P_REWIRE = 24  # the rest of insert_state: the node's insertion, the rewires, the goal
P_GOAL_SAMPLES = 25  # connect_goal
N_COUNTERS = 26

# fp (float parameters)
FP_R = 0
FP_MAX_SPEED = 1
FP_MAX_ACCEL = 2
FP_K_FACTOR = 3
FP_INDEX_FROM = 4  # trees above this many nodes use the Index (the driver's INDEX_MIN_NODES)
N_FP = 5

# return codes of grow()
CHUNK_DONE = 0
TREE_FULL = 1
NEED_SAMPLES = 2
NEED_SPACE = 3

#: Trees of more than this many nodes answer neighbour queries through the
#: :class:`Index` (:func:`nearest_indexed`); smaller ones by the linear bound pass
#: (:func:`lower_bounds`, :func:`nearest`), which is faster there. ``kinoplan bench
#: planner`` times one iteration's two queries both ways on grown benchmark trees (CPU,
#: one core): 54 against 156 us at 10 000 nodes, 132 against 224 at 30 000; the same
#: timing gave 276 against 342 at 60 000 and 436 against 482 at 100 000 (the index grows
#: ×1.4-1.5 per doubling, the pass ×2). Both are exact, so the switch changes no plan.
#: The driver passes it in ``fp[FP_INDEX_FROM]``.
INDEX_MIN_NODES = 131072

#: States per block of the :class:`Index` [-]: small blocks have tight boxes, large ones
#: make the coarse pass over all blocks (:func:`block_bounds`) short.
INDEX_BLOCK = 16

#: The index is rebuilt when more than this fraction of the nodes [-] (and more than
#: INDEX_PENDING_MIN) are pending, i.e. added since the last build and bounded one by one
#: in every query: a rebuild costs O(n log n), so each node pays O(log n) for it.
INDEX_PENDING = 1.0 / 16.0
INDEX_PENDING_MIN = 64

#: Weight [m per m/s] of a velocity spread against a position spread when a k-d split
#: picks its axis, times ``sqrt(r)``: ``2 sqrt(r) |Δv|`` is the velocity term of the bound.
VEL_SPLIT_WEIGHT = 2.0

#: Edges of the duration intervals of :func:`box_bound` [s]: 0, then TAU_FIRST growing by
#: TAU_RATIO, N_TAU intervals (the last ends at ~61 s; longer edges cost more than that).
#: A ratio near 1 gives a tighter bound and more intervals to evaluate; 1.2 leaves ~4 %
#: of the states of a 10 000-node tree in leaves that a query must open.
TAU_FIRST = 0.05
TAU_RATIO = 1.2
N_TAU = 40
#: Fine intervals per coarse one: far boxes are rejected on the coarse intervals alone.
TAU_GROUP = 4
#: Interval edges [s] of the pass over all blocks (:func:`block_bounds`): few and wide,
#: so that it is cheap; past the last edge the bound is that edge (the k-th neighbour's
#: cost is ~3-6 in a tree of thousands of nodes, so that rarely binds).
TAU_COARSE = (0.0, 0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 6.4, 12.8)

#: Cap on ``k``, the neighbours per query: the sizes of the candidate lists in
#: :class:`Scratch` (at ``neighbor_factor = 4`` it binds only past 9 million nodes).
MAX_NEIGHBORS = 64

#: Edges shorter than this [s] join (numerically) equal states; they are refused so that
#: every edge has positive cost and rewiring can never close a cycle.
MIN_EDGE_DURATION = 1e-9

#: Where a query's own bounds give no first cut (:func:`_first_cut`), the linear
#: neighbour search (:func:`nearest`) takes the nodes whose bound is below GUESS_MARGIN
#: times the previous query's ``k``-th cost [-] first. Either way it sorts them into
#: N_BUCKETS buckets of the bound, so that they are solved nearly in rising order.
GUESS_MARGIN = 1.25
N_BUCKETS = 32
#: Rounds of the linear search, the cut doubling each time, before the rest are tried
#: unordered (after 6 rounds the cut is 40 times the first).
GUESS_ROUNDS = 6
#: The first cut of a query comes from its own bounds: CUT_MARGIN [-] times the
#: CUT_RANK-th smallest bound among every ``max(1, k // CUT_STEP_DIV)``-th node, an
#: estimate of the ``2k``-th smallest bound, which is close to the ``k``-th cost (on
#: the benchmark trees their ratio is 0.82-1.43, median 0.93). At 1.25 the first cut
#: falls short in 2-4 % of queries and lets ~2 % of a 10 000-node tree's nodes through,
#: against 9 % (and 20 % short) for GUESS_MARGIN times the previous query's k-th cost,
#: which stays as the fallback when the estimate is 0.
CUT_MARGIN = 1.25
CUT_RANK = 8  # the width of _keep_smallest's network
CUT_STEP_DIV = 4
#: Samples of the first cut that enter its network without a test (:func:`_first_cut`).
CUT_HEAD = 64

#: Added to denominators of the branch-free bound pass: at ``D = 0`` it turns ``0 / 0``
#: into 0 (a valid, smaller bound) in compiled and plain Python alike.
TINY = 1e-300

#: Relative slack on the lower bound before it prunes an exact solve, so that rounding in
#: the bound never changes which neighbours are found.
LB_SLACK = 1.0 - 1e-9

#: Trees of at least this many nodes bound their neighbours in single precision
#: (:func:`bounds_span32`, ~3 times as fast per node) when its error margin allows; below,
#: the pass is a small part of an iteration and runs in double precision.
SINGLE_MIN_NODES = 256
#: The single-precision pass is used only when its error margin (:func:`single_margin`)
#: is below this fraction [-] of the previous queries' k-th cost: the bounds it leaves are
#: then at most that much looser, so hardly an exact solve more is needed.
SINGLE_MAX_MARGIN = 0.02
#: Below this distance [m] between positions the single-precision pass does not trust
#: the direction of ``Δp`` (its rounding error would swing the along and across
#: components) and bounds by 0: the node is solved exactly (about one in 10 000 nodes
#: is that close to a query).
SINGLE_MIN_DISTANCE = 0.1
#: Unit roundoff of float32.
_U32 = 2.0**-24


class Tree(NamedTuple):
    """The tree's arrays (layout in the module docstring); ``cap`` slots, goal last."""

    xs: np.ndarray
    xt: np.ndarray
    nf: np.ndarray
    ni: np.ndarray
    ec: np.ndarray
    counters: np.ndarray
    guess: np.ndarray  # previous k-th neighbour costs of the two query kinds (see nearest)
    gkeys: np.ndarray  # float64 (MAX_NEIGHBORS,) the goal's nearest nodes: c*(node, goal), ascending
    gidx: np.ndarray  # int64 (MAX_NEIGHBORS,) their slots
    gtaus: np.ndarray  # float64 (MAX_NEIGHBORS,) their edge durations
    xt32: np.ndarray  # float32 (4, cap) node states, positions from the root's (bounds_span32)
    ext: np.ndarray  # float64 (2,) largest |position - root's| and |velocity| component in xt32


class Scratch(NamedTuple):
    """Work arrays of one iteration: the top-``k`` candidate lists and choose-parent's
    order of them, an edge buffer and the edge check's work array, and per-node arrays
    (``cap`` long) for the bound pass, the bucket sort and re-timing."""

    keys: np.ndarray  # float64 (MAX_NEIGHBORS,) edge costs, ascending
    idx: np.ndarray  # int64 (MAX_NEIGHBORS,) node slots
    taus: np.ndarray  # float64 (MAX_NEIGHBORS,) edge durations
    cbuf: np.ndarray  # float64 (2, 4) one edge's cubic
    tnew: np.ndarray  # float64 (cap,) shifted arrival times (subtree_free_when_shifted)
    lb: np.ndarray  # float64 (cap,) bounds on c*(node, x)
    lb2: np.ndarray  # float64 (cap,) bounds on c*(x, node)
    order: np.ndarray  # int64 (cap,) bucket order
    cand: np.ndarray  # int64 (2, cap) candidates below the cut, per query kind g (nearest)
    cbk: np.ndarray  # int64 (2, cap) their buckets
    bucket: np.ndarray  # int64 (2, N_BUCKETS + 2) bucket counts, then starts
    ncand: np.ndarray  # int64 (2,) candidates collected ahead by _collect_pair (-1: none)
    ccut: np.ndarray  # float64 (2,) the cuts they were collected at
    porder: np.ndarray  # int64 (MAX_NEIGHBORS,) candidate parents by total cost (choose_parent)
    ptotal: np.ndarray  # float64 (MAX_NEIGHBORS,) their totals
    pfitted: np.ndarray  # bool (MAX_NEIGHBORS,) whether an edge was fitted to the limits
    hit: np.ndarray  # float64 (CONTACT_ROWS, 10) work array of the edge check
    lb32: np.ndarray  # float32 (cap,) bounds on c*(node, x) from bounds_span32
    lb232: np.ndarray  # float32 (cap,) bounds on c*(x, node) from bounds_span32
    flag: np.ndarray  # uint8 (cap,) which of the two first cuts each node is under (_collect_pair)


@njit(inline="always", refcounts=False)
def _tick():
    """A time stamp where the build stamps its phases (:data:`PHASES`), else 0."""
    if PHASES:
        return stamp()
    return 0


@njit(inline="always", refcounts=False)
def _phase(counters, slot, since):
    """Add the ticks since ``since`` to ``counters[slot]`` and return a fresh stamp
    (nothing, and 0, in the ordinary build)."""
    if PHASES:
        now = stamp()
        counters[slot] += now - since
        return now
    return 0


def new_tree(cap: int) -> Tree:
    """An empty tree of ``cap`` slots (parents, children and siblings -1)."""
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    counters[FIRST_SOLUTION] = -1
    return Tree(
        xs=np.zeros((cap, 4)),
        xt=np.zeros((4, cap)),
        nf=np.zeros((4, cap)),
        ni=np.full((3, cap), -1, dtype=np.int64),
        ec=np.zeros((cap, 2, 4)),
        counters=counters,
        guess=np.zeros(2),
        gkeys=np.empty(MAX_NEIGHBORS),
        gidx=np.empty(MAX_NEIGHBORS, dtype=np.int64),
        gtaus=np.empty(MAX_NEIGHBORS),
        xt32=np.zeros((4, cap), dtype=np.float32),
        ext=np.zeros(2),
    )


def new_scratch(cap: int) -> Scratch:
    return Scratch(
        keys=np.empty(MAX_NEIGHBORS),
        idx=np.empty(MAX_NEIGHBORS, dtype=np.int64),
        taus=np.empty(MAX_NEIGHBORS),
        cbuf=np.empty((2, 4)),
        tnew=np.empty(cap),
        lb=np.empty(cap),
        lb2=np.empty(cap),
        order=np.empty(cap, dtype=np.int64),
        cand=np.empty((2, cap), dtype=np.int64),
        cbk=np.empty((2, cap), dtype=np.int64),
        bucket=np.empty((2, N_BUCKETS + 2), dtype=np.int64),
        ncand=np.full(2, -1, dtype=np.int64),
        ccut=np.zeros(2),
        porder=np.empty(MAX_NEIGHBORS, dtype=np.int64),
        ptotal=np.empty(MAX_NEIGHBORS),
        pfitted=np.zeros(MAX_NEIGHBORS, dtype=np.bool_),
        hit=np.empty((CONTACT_ROWS, 10)),
        lb32=np.empty(cap, dtype=np.float32),
        lb232=np.empty(cap, dtype=np.float32),
        flag=np.empty(cap, dtype=np.uint8),
    )


class Index(NamedTuple):
    """Blocks of nearby node states for exact k-nearest queries in the cost metric that
    open only the blocks near the query (:func:`nearest_indexed`).

    A k-d partition (:func:`index_build`) of slots ``0 .. n_indexed - 1`` into blocks of
    at most :data:`INDEX_BLOCK` states: block ``b`` holds positions ``blo[b] ..
    blo[b + 1] - 1`` of ``perm`` (tree slots), whose states ``pxt`` (4, cap) stores in
    that order, so a block is a contiguous run for the vectorised bound pass.
    ``bbox`` (8, blocks) holds each block's box (``min x, y, vx, vy, max x, y, vx, vy``)
    as a structure of arrays, so the coarse pass over all boxes vectorises too, and
    ``bkey``, ``bkey2`` its coarse bounds for the two query directions (on the interval
    edges ``coarse``). Nodes never move
    and a new one takes the next slot, so the nodes added since the last build (the
    *pending* ones) are slots ``n_indexed ..``, bounded as one more block; the index is
    rebuilt when they exceed :data:`INDEX_PENDING` of the tree. ``meta`` holds
    ``n_indexed`` and the number of blocks; ``heap_key``, ``heap_item`` are the
    best-first queue; ``tau`` (N_TAU + 1,) the interval edges of :func:`box_bound`.
    """

    perm: np.ndarray
    pxt: np.ndarray
    blo: np.ndarray
    bbox: np.ndarray
    bkey: np.ndarray
    bkey2: np.ndarray
    meta: np.ndarray
    heap_key: np.ndarray
    heap_item: np.ndarray
    tau: np.ndarray
    coarse: np.ndarray
    stack: np.ndarray  # int64 (128,) (lo, hi) ranges of index_build
    box: np.ndarray  # float64 (8,) one box of index_build


def new_index(cap: int) -> Index:
    """An empty index for a tree of ``cap`` slots (built by the kernels once needed)."""
    tau = np.empty(N_TAU + 1)
    tau[0] = 0.0
    tau[1:] = TAU_FIRST * TAU_RATIO ** np.arange(N_TAU)
    nb = 2 * (cap // INDEX_BLOCK) + 2  # median splits leave every block over half full
    q = nb + cap + 8  # the queue: blocks (twice, coarse then fine) and states
    return Index(
        perm=np.zeros(cap, dtype=np.int64),
        pxt=np.zeros((4, cap)),
        blo=np.zeros(nb + 1, dtype=np.int64),
        bbox=np.zeros((8, nb)),
        bkey=np.zeros(nb),
        bkey2=np.zeros(nb),
        meta=np.zeros(2, dtype=np.int64),
        heap_key=np.empty(q + nb),
        heap_item=np.empty(q + nb, dtype=np.int64),
        tau=tau,
        coarse=np.array(TAU_COARSE),
        stack=np.empty(128, dtype=np.int64),
        box=np.empty(8),
    )


def grown_tree(tree: Tree, cap: int) -> Tree:
    """A copy of ``tree`` with ``cap`` slots (more than before): nodes keep their slots,
    the goal moves to the new last slot and its parent's child list follows it."""
    old_goal = tree.xs.shape[0] - 1
    new_goal = cap - 1
    n = int(tree.counters[N_NODES])
    out = new_tree(cap)
    out.counters[:] = tree.counters
    out.guess[:] = tree.guess
    out.gkeys[:] = tree.gkeys
    out.gidx[:] = tree.gidx
    out.gtaus[:] = tree.gtaus
    out.xt32[:, :n] = tree.xt32[:, :n]
    out.ext[:] = tree.ext
    out.xs[:n] = tree.xs[:n]
    out.xt[:, :n] = tree.xt[:, :n]
    out.nf[:, :n] = tree.nf[:, :n]
    out.ni[:, :n] = tree.ni[:, :n]
    out.ec[:n] = tree.ec[:n]
    out.xs[new_goal] = tree.xs[old_goal]
    out.nf[:, new_goal] = tree.nf[:, old_goal]
    out.ni[:, new_goal] = tree.ni[:, old_goal]
    out.ec[new_goal] = tree.ec[old_goal]
    parent = int(tree.ni[PARENT, old_goal])
    if parent >= 0:  # the goal is a leaf: only the link to it from its parent's list moves
        if out.ni[CHILD, parent] == old_goal:
            out.ni[CHILD, parent] = new_goal
        else:
            m = int(out.ni[CHILD, parent])
            while out.ni[SIBLING, m] != old_goal:
                m = int(out.ni[SIBLING, m])
            out.ni[SIBLING, m] = new_goal
    return out


@njit(refcounts=False)
def cost_lower_bound(x0, x1, sqrt_r, a_coef):
    """Cheap lower bound on ``c*(x0, x1)`` (see the module docstring): the best of the
    time-weight splits ``w`` in {0, 1/4, 1/2, 3/4, 1}, or {0, 3/4} where the
    along-track speed ``b`` is positive (the rule of the vectorised pass,
    :func:`bounds_span`, which gives the same number)."""
    dpx = x1[0] - x0[0]
    dpy = x1[1] - x0[1]
    dvx = x1[2] - x0[2]
    dvy = x1[3] - x0[3]
    q = dvx * dvx + dvy * dvy
    d2 = dpx * dpx + dpy * dpy
    if d2 == 0.0:
        return 2.0 * sqrt_r * math.sqrt(q)
    d = math.sqrt(d2)
    vbx = 0.5 * (x0[2] + x1[2])
    vby = 0.5 * (x0[3] + x1[3])
    b = (vbx * dpx + vby * dpy) / d
    if b < 0.0:
        b = 0.0
    perp = (vbx * dpy - vby * dpx) / d
    q += 12.0 * perp * perp
    s = 2.0 * sqrt_r * math.sqrt(q)
    best = s
    for m in range(4):
        if b > 0.0 and m != 2:
            continue  # w = 1/4, 1/2 and 1 only where b = 0
        w = 0.25 * (m + 1)
        bw = b / w
        aw = a_coef / (w * math.sqrt(w))
        # 2D / (bw + sqrt(bw² + 4 aw D)), without the division (as in bounds_span)
        lb = (math.sqrt(bw * bw + 4.0 * aw * d) - bw) / (2.0 * aw) + s * math.sqrt(1.0 - w)
        if lb > best:
            best = lb
    return best


@njit(refcounts=False)
def _insert_sorted(keys, idx, taus, count, k, key, i, tau):
    """Insert ``(key, i, tau)`` into the ascending top-``k`` lists; returns the new count."""
    if count == k and not key < keys[k - 1]:
        return count
    j = count if count < k else k - 1
    while j > 0 and keys[j - 1] > key:
        keys[j] = keys[j - 1]
        idx[j] = idx[j - 1]
        taus[j] = taus[j - 1]
        j -= 1
    keys[j] = key
    idx[j] = i
    taus[j] = tau
    return count + 1 if count < k else count


@njit(refcounts=False)
def lower_bounds(xt, n, x, sqrt_r, a_coef, lb_to, lb_from):
    """:func:`cost_lower_bound` from every node to ``x`` (``lb_to``) and from ``x`` to every
    node (``lb_from``), slots ``0..n-1``, in one pass (:func:`bounds_span`)."""
    bounds_span(xt, 0, n, x, sqrt_r, a_coef, lb_to, lb_from)


@njit(refcounts=False)
def bound_constants(sqrt_r, a_coef):
    """The constants of the bound pass's terms, in double precision: ``2 sqrt(r)``;
    ``a_w = 4a / w^(3/2)`` for ``w = 3/4`` (the split of the direction with ``b > 0``);
    ``sqrt(1 - w)`` for ``w = 1/4, 1/2, 3/4``; ``c_w = 2 / sqrt(a_w)`` for ``w = 1/4, 1/2,
    3/4, 1`` (with ``b = 0`` the time terms ``2D / sqrt(a_w D)`` are ``c_w sqrt(D)``: no
    division); ``2 / a_w`` and the weight ``1/w`` of ``b`` for ``w = 3/4``; and 0.5, 12, 1
    and 0 (so that a pass in single precision gets every number in its precision)."""
    a1 = 4.0 * a_coef / (0.25 * 0.5)
    a2 = 4.0 * a_coef / (0.5 * math.sqrt(0.5))
    a3 = 4.0 * a_coef / (0.75 * math.sqrt(0.75))
    a4 = 4.0 * a_coef
    return (
        2.0 * sqrt_r,
        a3,
        math.sqrt(0.75), math.sqrt(0.5), 0.5,
        2.0 / math.sqrt(a1), 2.0 / math.sqrt(a2), 2.0 / math.sqrt(a3), 2.0 / math.sqrt(a4),
        2.0 / a3, 4.0 / 3.0,
        0.5, 12.0, 1.0, 0.0,
    )  # fmt: skip


# Inlined into both passes, so that each compiles to one vectorised loop in its own
# precision (the precision of ``k``, the inputs and the outputs).
@njit(inline="always", refcounts=False)
def _bounds_loop(X, Y, VX, VY, lo, hi, x1, y1, vx1, vy1, k, tiny, dmin2, keep, sub, lb_to, lb_from):
    """The loop of :func:`bounds_span` and :func:`bounds_span32`: for slots ``lo .. hi -
    1``, the bounds to and from the query ``(x1, y1, vx1, vy1)``, times ``keep`` less
    ``sub`` (at least 0); closer than ``sqrt(dmin2)`` 0. ``tiny`` turns ``0 / 0`` at
    ``D = 0`` into 0 (a valid, smaller bound)."""
    tsr, a3, s1, s2, s3, c1, c2, c3, c4, i3, k3, half, twelve, one, zero = k
    for i in range(lo, hi):
        dpx = x1 - X[i]
        dpy = y1 - Y[i]
        dvx = vx1 - VX[i]
        dvy = vy1 - VY[i]
        d2 = dpx * dpx + dpy * dpy
        d = math.sqrt(d2)
        inv = one / (d + tiny)
        vbx = half * (VX[i] + vx1)
        vby = half * (VY[i] + vy1)
        bs = (vbx * dpx + vby * dpy) * inv
        perp = (vbx * dpy - vby * dpx) * inv
        q = dvx * dvx + dvy * dvy
        s = tsr * math.sqrt(q + twelve * perp * perp)
        # One direction has b = |bs|, the other b = 0 (b = max(±bs, 0)). The time terms
        # 2D / (bw + sqrt(bw² + a d)) are written without a division, as
        # (2 / a)(sqrt(bw² + a d) - bw) (the same number; where the difference cancels,
        # its error is ~1e-16 absolute in double precision, far inside LB_SLACK at the
        # costs compared; in single precision single_margin covers it).
        # With b > 0 only the split w = 3/4 is tried: each split costs a square root, the
        # pass's bottleneck (single precision: 2.14 ns per node with four, 1.40 with
        # one), and the four of w = 1/4 .. 1 leave only 5 % fewer nodes below the k-th
        # cost (a 10 000-node tree: 126 against 133 per query pair). With b = 0 all four
        # are nearly free (c_w sqrt(D)).
        b = abs(bs)
        best = s
        bw = k3 * b
        v = i3 * (math.sqrt(bw * bw + a3 * d) - bw) + s * s3
        best = v if v > best else best
        rd = math.sqrt(d)
        best0 = s
        v = c1 * rd + s * s1
        best0 = v if v > best0 else best0
        v = c2 * rd + s * s2
        best0 = v if v > best0 else best0
        v = c3 * rd + s * s3
        best0 = v if v > best0 else best0
        v = c4 * rd
        best0 = v if v > best0 else best0
        # node -> x has b = max(bs, 0), x -> node b = max(-bs, 0).
        far = d2 >= dmin2
        t = (best if bs > zero else best0) * keep - sub
        f = (best0 if bs > zero else best) * keep - sub
        t = t if far else zero
        f = f if far else zero
        lb_to[i] = t if t > zero else zero
        lb_from[i] = f if f > zero else zero


@njit(refcounts=False)
def bounds_span(xt, lo, hi, x, sqrt_r, a_coef, lb_to, lb_from):
    """:func:`lower_bounds` for slots ``lo .. hi - 1``.

    ``xt`` is the structure-of-arrays copy (4, cap) of the node states, so the loop is
    branch-free and vectorises; both directions share all terms but the along-track
    speed ``b`` (``v̄`` is symmetric, ``Δp`` flips sign).
    """
    k = bound_constants(sqrt_r, a_coef)
    _bounds_loop(xt[0], xt[1], xt[2], xt[3], lo, hi, x[0], x[1], x[2], x[3], k, TINY, 0.0, 1.0, 0.0, lb_to, lb_from)


@njit(refcounts=False)
def single_margin(tree, n, x, r):
    """Copy nodes ``SINGLE_N .. n - 1`` into ``xt32`` and return the absolute error margin
    [cost units] that makes :func:`bounds_span32` a lower bound for the query ``x``.

    The margin follows the rounding of the float32 pass, bounded from the largest
    position (from the root's) and velocity component ``M``, ``V`` among the nodes and
    ``x``, with ``u = 2^-24``: each difference is off by at most ``4uM`` (``4uV``), the
    distance ``D`` by ``16uM``; beyond :data:`SINGLE_MIN_DISTANCE` (``D_min``) the
    direction of ``Δp`` turns by at most ``θ = 32uM / D_min``, so the along and across
    speeds move by ``ε_b = 1.5Vθ + 8uV``, the velocity term by
    ``ε_s = 2sqrt(r)(3.5ε_b + 12uV)``, the time terms by ``ε_b / (2a) + 16uM /
    sqrt(4a D_min)``; and the arithmetic of the pass adds at most ``64u`` times its
    largest terms. Each factor is rounded up.
    """
    xs = tree.xs
    xt32 = tree.xt32
    ext = tree.ext
    ox = xs[0, 0]
    oy = xs[0, 1]
    for i in range(tree.counters[SINGLE_N], n):
        px = xs[i, 0] - ox
        py = xs[i, 1] - oy
        xt32[0, i] = px
        xt32[1, i] = py
        xt32[2, i] = xs[i, 2]
        xt32[3, i] = xs[i, 3]
        ext[0] = max(ext[0], abs(px), abs(py))
        ext[1] = max(ext[1], abs(xs[i, 2]), abs(xs[i, 3]))
    tree.counters[SINGLE_N] = n
    m = max(ext[0], abs(x[0] - ox), abs(x[1] - oy))
    v = max(ext[1], abs(x[2]), abs(x[3]))
    sqrt_r = math.sqrt(r)
    a_coef = 3.0 / (32.0 * sqrt_r)
    u = _U32
    eps_d = 16.0 * u * m
    theta = 2.0 * eps_d / SINGLE_MIN_DISTANCE
    eps_b = 1.5 * v * theta + 8.0 * u * v
    eps_s = 2.0 * sqrt_r * (3.5 * eps_b + 12.0 * u * v)
    time_terms = eps_b * 0.5 / a_coef + eps_d / math.sqrt(4.0 * a_coef * SINGLE_MIN_DISTANCE)
    largest = v / a_coef + 2.0 * sqrt_r * v * math.sqrt(32.0) + math.sqrt(3.0 * m / a_coef) + 1.0
    return time_terms + eps_s + 64.0 * u * largest


@njit(refcounts=False, fastmath={"contract"})
def bounds_span32(xt32, lo, hi, x, origin, sqrt_r, a_coef, margin, lb_to, lb_from):
    """:func:`bounds_span` in single precision, minus the error ``margin``
    (:func:`single_margin`): lower bounds on ``c*`` all the same, ~3 times as fast.

    ``xt32`` holds positions from ``origin`` (the root's), so that their magnitudes and
    the rounding stay small. Below :data:`SINGLE_MIN_DISTANCE` the direction of ``Δp`` is
    not trusted and the bound is 0: such a node is always solved exactly.

    Compiled with fused multiply-adds allowed (``fastmath={"contract"}``, no other
    fast-math liberty): a fused ``a b + c`` rounds once where the two operations round
    twice, so the rounding analysis of :func:`single_margin` holds as it is. On AVX-512
    the pass takes ~0.81 instead of ~0.95 ns per node (10 000 nodes, 300 planner samples).
    """
    f4 = np.float32
    k = bound_constants(sqrt_r, a_coef)
    k32 = (
        f4(k[0]), f4(k[1]), f4(k[2]), f4(k[3]), f4(k[4]), f4(k[5]), f4(k[6]), f4(k[7]), f4(k[8]), f4(k[9]),
        f4(k[10]), f4(k[11]), f4(k[12]), f4(k[13]), f4(k[14]),
    )  # fmt: skip
    _bounds_loop(
        xt32[0], xt32[1], xt32[2], xt32[3], lo, hi,
        f4(x[0] - origin[0]), f4(x[1] - origin[1]), f4(x[2]), f4(x[3]),
        k32, f4(1e-30), f4(SINGLE_MIN_DISTANCE * SINGLE_MIN_DISTANCE), f4(1.0 - 64.0 * _U32), f4(margin),
        lb_to, lb_from,
    )  # fmt: skip


@njit(refcounts=False)
def nearest(tree, scratch, first, n, x, backward, r, k, lb, g):
    """The ``k`` nodes ``q`` in slots ``first..n-1`` with the smallest ``c*(q, x)``
    (``backward``: candidate parents of ``x``) or ``c*(x, q)`` (candidate children):
    exact k-nearest in the cost metric, given the lower bounds ``lb`` of those costs.

    One scan collects the nodes whose bound is below a first cut estimated from the
    bounds themselves (:func:`_first_cut`), typically 2 % of them, and counts them into
    :data:`N_BUCKETS` buckets of the bound over ``[0, cut)``; they are then
    counting-sorted and visited bucket by bucket, so nearly in rising order of the
    bound. The exact solve runs only where the bound is below the current ``k``-th best,
    and the walk stops at the first bucket that starts above it. If the ``k``-th best
    then exceeds ``cut`` (the cut was low), the band up to twice the cut is tried, and
    so on. The planner's two queries on one state share the first scan
    (:func:`_collect_pair`). Fills ``scratch.keys`` (edge costs, ascending), ``idx``,
    ``taus`` and returns the count.
    """
    guess = tree.guess
    keys = scratch.keys
    count = 0
    m = n - first
    ahead = scratch.ncand[g]
    scratch.ncand[g] = -1  # collected for this query only
    if ahead >= 0 and first == g:
        cut = scratch.ccut[g]
    else:
        ahead = -1
        cut = _first_cut(lb, first, n, k, guess[g]) if m > k + 1 else 0.0
    if not cut > 0.0 or m <= k + 1:
        # Small tree or no guess yet: every node is a candidate anyway.
        count = _solve_unordered(tree, scratch, first, n, x, backward, r, k, lb, 0.0, count)
    else:
        lo = 0.0
        for rnd in range(GUESS_ROUNDS):
            if rnd == 0 and ahead >= 0:
                c = ahead
            else:
                c = _scan_band(lb, first, n, lo, cut, scratch.cand[g], scratch.cbk[g], scratch.bucket[g])
            count = _solve_band(tree, scratch, g, c, x, backward, r, k, lb, lo, cut, count)
            if count == k and keys[k - 1] <= cut * LB_SLACK:
                break  # every node left has a bound, and so a cost, above the k-th best
            lo = cut
            cut *= 2.0
        else:
            # Still short of the k-th best: the nodes left out.
            count = _solve_unordered(tree, scratch, first, n, x, backward, r, k, lb, lo, count)
    if count == k:
        guess[g] = keys[k - 1]
    return count


@njit(refcounts=False)
def _solve_unordered(tree, scratch, first, n, x, backward, r, k, lb, lo, count):
    """:func:`nearest` without buckets: every node in slots ``first .. n - 1`` whose bound
    is at least ``lo`` (0: all of them) and below the current ``k``-th best, in slot
    order, into the scratch lists; returns the count."""
    xs = tree.xs
    counters = tree.counters
    keys = scratch.keys
    sidx = scratch.idx
    taus = scratch.taus
    held = -1
    for i in range(first, n):
        if not lb[i] < lo and not (count == k and _beyond(xs, lb, i, x, backward, r, keys[k - 1])):
            held, count = _offer(xs, keys, sidx, taus, counters, held, i, x, backward, r, k, count)
    return _release(xs, keys, sidx, taus, counters, held, x, backward, r, k, count)


@njit(inline="always", refcounts=False)
def _bucket_of(v, lo, inv):
    """The bucket of bound ``v`` in a band from ``lo`` with ``inv = N_BUCKETS / width``."""
    return min(int((v - lo) * inv), N_BUCKETS - 1)


@njit(inline="always", refcounts=False)
def _order(a, b):
    """``(min, max)`` of two numbers: one compare-exchange of a sorting network."""
    return min(a, b), max(a, b)


@njit(inline="always", refcounts=False)
def _keep_smallest(s0, s1, s2, s3, s4, s5, s6, s7, v):
    """``v`` into the ascending eight ``s0 <= ... <= s7``, the largest of the nine dropped:
    a min/max network, no branch, the eight in registers."""
    s0, v = _order(s0, v)
    s1, v = _order(s1, v)
    s2, v = _order(s2, v)
    s3, v = _order(s3, v)
    s4, v = _order(s4, v)
    s5, v = _order(s5, v)
    s6, v = _order(s6, v)
    return s0, s1, s2, s3, s4, s5, s6, min(s7, v)


@njit(refcounts=False)
def _first_cut(lb, first, n, k, guess):
    """The first cut of a query over slots ``first .. n - 1`` with bounds ``lb``:
    :data:`CUT_MARGIN` times the :data:`CUT_RANK`-th smallest bound among every
    ``max(1, k // CUT_STEP_DIV)``-th node, or, where that is 0 or there are too few
    nodes, ``GUESS_MARGIN guess`` (the previous query's ``k``-th cost; 0 if none). Any
    positive cut gives the same neighbours; a good one saves scanning and sorting.

    The eight smallest stay in registers (:func:`_keep_smallest`). The first
    :data:`CUT_HEAD` samples all go through the network, where a test would often let
    one in, and so be mispredicted; after them a sample enters only below the eighth,
    a branch that is nearly always not taken (``8 ln(m / CUT_HEAD)`` times in ``m``
    samples). On grown benchmark trees, per cut, after the pass as in the planner:
    1000 nodes 0.77 -> 0.31 µs, 3000 1.11 -> 0.49, 10 000 2.18 -> 1.19, against an
    insertion sort into an array (which the compiler must reload after every store)."""
    step = max(1, k // CUT_STEP_DIV)
    inf = lb.dtype.type(math.inf)
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = inf
    i = first
    head = min(n, first + CUT_HEAD * step)
    while i < head:
        s0, s1, s2, s3, s4, s5, s6, s7 = _keep_smallest(s0, s1, s2, s3, s4, s5, s6, s7, lb[i])
        i += step
    while i < n:
        v = lb[i]
        if v < s7:
            s0, s1, s2, s3, s4, s5, s6, s7 = _keep_smallest(s0, s1, s2, s3, s4, s5, s6, s7, v)
        i += step
    if s7 < inf and s7 > 0.0:
        return CUT_MARGIN * s7
    return GUESS_MARGIN * guess


@njit(refcounts=False)
def _scan_band(lb, first, n, lo, hi, cand, cbk, bucket):
    """The nodes in slots ``first .. n - 1`` with ``lo <= lb < hi`` into ``cand``, their
    buckets into ``cbk`` and the bucket counts into ``bucket[1:]``; returns how many.
    (A later round of :func:`nearest`; the first is :func:`_collect_pair`'s.)"""
    for b in range(N_BUCKETS + 1):
        bucket[b] = 0
    c = 0
    for i in range(first, n):
        cand[c] = i
        c += (lo <= lb[i]) & (lb[i] < hi)
    _count_buckets(lb, cand, cbk, bucket, c, lo, 1.0 / ((hi - lo) / N_BUCKETS))
    return c


@njit(refcounts=False)
def _cut_in(lb, cut):
    """``cut`` in the precision of the bounds ``lb``, rounded up: for every bound ``v``,
    ``v < _cut_in(lb, cut)`` exactly when ``v < cut``, so a comparison in that
    precision (which vectorises with as many lanes as the bounds) selects the same nodes."""
    t = lb.dtype.type
    c = t(cut)
    if float(c) < cut:  # (as plain Python, numpy would compare in float32)
        c = np.nextafter(c, t(math.inf))
    return c


@njit(refcounts=False)
def _flag_pair(lb_to, lb_from, n, cut0, cut1, flag):
    """``flag[i]`` for slots ``0 .. n - 1``: bit 0 where ``lb_to[i] < cut0``, bit 1 where
    ``lb_from[i] < cut1`` (one vectorised loop in the bounds' precision)."""
    c0 = _cut_in(lb_to, cut0)
    c1 = _cut_in(lb_from, cut1)
    one = np.uint8(1)
    for i in range(n):
        flag[i] = np.uint8(lb_to[i] < c0) | (np.uint8(lb_from[i] < c1) << one)


@njit(refcounts=False)
def _collect_pair(tree, scratch, lb_to, lb_from, n, k):
    """:func:`_scan_band` of both queries of an iteration in one scan, ahead of them: the
    parents' band ``[0, cut0)`` of ``lb_to`` over slots ``0 .. n - 1`` (query kind 0)
    and the children's band ``[0, cut1)`` of ``lb_from`` over slots ``1 .. n - 1`` (kind
    1), at their first cuts (:func:`_first_cut`). :func:`nearest` takes the lists when
    it is asked that query next.

    In three loops, none with a branch per node: a vectorised one flags the nodes under
    either cut (:func:`_flag_pair`); a compaction lists the flagged ones (~4 % of a
    10 000-node tree), in slot order; and that short list is split into the two queries'
    lists. (One loop that compared and compacted both lists cost ~1.6 ns per node at
    10 000 nodes over varied queries, first cuts and bucket counts included; these three
    ~1.05. A branch per node would be mispredicted at each node that passes.)"""
    t = _tick()
    cut0 = _first_cut(lb_to, 0, n, k, tree.guess[0])
    cut1 = _first_cut(lb_from, 1, n, k, tree.guess[1])
    t = _phase(tree.counters, P_CUTS, t)
    if not (cut0 > 0.0 and cut1 > 0.0):
        return
    flag = scratch.flag
    _flag_pair(lb_to, lb_from, n, cut0, cut1, flag)
    flag[0] &= np.uint8(1)  # the root: a parent, never a child
    both = scratch.order  # free until _solve_band's counting sort
    c = 0
    for i in range(n):
        both[c] = i
        c += flag[i] != 0
    cand0 = scratch.cand[0]
    cand1 = scratch.cand[1]
    c0 = 0
    c1 = 0
    for j in range(c):
        i = both[j]
        f = flag[i]
        cand0[c0] = i
        c0 += f & 1
        cand1[c1] = i
        c1 += f >> 1
    h0 = scratch.bucket[0]
    h1 = scratch.bucket[1]
    for b in range(N_BUCKETS + 1):
        h0[b] = 0
        h1[b] = 0
    _count_buckets(lb_to, cand0, scratch.cbk[0], h0, c0, 0.0, 1.0 / (cut0 / N_BUCKETS))
    _count_buckets(lb_from, cand1, scratch.cbk[1], h1, c1, 0.0, 1.0 / (cut1 / N_BUCKETS))
    scratch.ncand[0] = c0
    scratch.ncand[1] = c1
    scratch.ccut[0] = cut0
    scratch.ccut[1] = cut1
    _phase(tree.counters, P_LISTS, t)


@njit(inline="always", refcounts=False)
def _count_buckets(lb, cand, cbk, bucket, c, lo, inv):
    """The buckets (band from ``lo``) of the ``c`` candidates ``cand`` into ``cbk``, their
    counts into ``bucket[1:]``.

    In two loops: the buckets first (no store feeds a later load there, so it vectorises),
    then the counts, whose increments of one bucket follow each other through memory.
    Fused, each entry waited on the previous count: the split and the counts took 0.29 ->
    0.19 ns per node of a grown 5000-node tree, 1.06 -> 0.86 at 1000 nodes (300 planner
    samples)."""
    for j in range(c):
        cbk[j] = _bucket_of(lb[cand[j]], lo, inv)
    for j in range(c):
        bucket[cbk[j] + 1] += 1


@njit(refcounts=False)
def _solve_band(tree, scratch, g, c, x, backward, r, k, lb, lo, hi, count):
    """One round of :func:`nearest`: the ``c`` candidates of the band ``[lo, hi)`` that a
    scan left in ``scratch.cand[g]`` (buckets in ``cbk[g]``, counts in ``bucket[g]``),
    counting-sorted by bucket and solved bucket by bucket."""
    xs = tree.xs
    counters = tree.counters
    keys = scratch.keys
    sidx = scratch.idx
    taus = scratch.taus
    order = scratch.order
    cand = scratch.cand[g]
    cbk = scratch.cbk[g]
    bucket = scratch.bucket[g]
    width = (hi - lo) / N_BUCKETS
    for b in range(N_BUCKETS):
        bucket[b + 1] += bucket[b]
    # bucket[b] is now the start of bucket b; scatter, advancing bucket[b] to its end.
    for j in range(c):
        b = cbk[j]
        order[bucket[b]] = cand[j]
        bucket[b] += 1
    start = 0
    held = -1
    for b in range(N_BUCKETS):
        if count == k and (lo + b * width) * LB_SLACK >= keys[k - 1]:
            break
        for j in range(start, bucket[b]):
            i = order[j]
            if count == k and _beyond(xs, lb, i, x, backward, r, keys[k - 1]):
                continue
            held, count = _offer(xs, keys, sidx, taus, counters, held, i, x, backward, r, k, count)
        start = bucket[b]
    return _release(xs, keys, sidx, taus, counters, held, x, backward, r, k, count)


@njit(refcounts=False)
def _select(perm, lo, hi, nth, xt, ax):
    """Reorder ``perm[lo:hi]`` so that ``perm[nth]`` has the ``nth`` smallest
    ``xt[ax, :]``, none before it larger and none after it smaller (Hoare's quickselect)."""
    while hi - lo > 1:
        pivot = xt[ax, perm[(lo + hi) // 2]]
        i = lo
        j = hi - 1
        while i <= j:
            while xt[ax, perm[i]] < pivot:
                i += 1
            while xt[ax, perm[j]] > pivot:
                j -= 1
            if i <= j:
                t = perm[i]
                perm[i] = perm[j]
                perm[j] = t
                i += 1
                j -= 1
        if nth <= j:
            hi = j + 1
        elif nth >= i:
            lo = i
        else:
            return


@njit(refcounts=False)
def index_build(index, xt, n, vel_weight):
    """Rebuild the blocks over slots ``0 .. n - 1``: split ranges at the median of the
    axis of widest spread (velocities weighted by ``vel_weight`` [m per m/s]) until
    each holds at most :data:`INDEX_BLOCK` states; returns the number of blocks.

    Depth first, left half first, so the blocks come out in ``perm`` order.
    """
    perm = index.perm
    for i in range(n):
        perm[i] = i
    stack = index.stack  # (lo, hi) pairs; depth <= log2(n) + 1
    stack[0] = 0
    stack[1] = n
    top = 2
    nb = 0
    box = index.box
    while top > 0:
        top -= 2
        lo = stack[top]
        hi = stack[top + 1]
        for d in range(4):
            box[d] = math.inf
            box[4 + d] = -math.inf
        for m in range(lo, hi):
            for d in range(4):
                v = xt[d, perm[m]]
                if v < box[d]:
                    box[d] = v
                if v > box[4 + d]:
                    box[4 + d] = v
        if hi - lo > INDEX_BLOCK:
            ax = 0
            widest = -1.0
            for d in range(4):
                spread = (box[4 + d] - box[d]) * (1.0 if d < 2 else vel_weight)
                if spread > widest:
                    widest = spread
                    ax = d
            mid = (lo + hi) // 2
            _select(perm, lo, hi, mid, xt, ax)
            stack[top] = mid  # right half below, left half on top: popped first
            stack[top + 1] = hi
            stack[top + 2] = lo
            stack[top + 3] = mid
            top += 4
            continue
        index.blo[nb] = lo
        for d in range(8):
            index.bbox[d, nb] = box[d]
        nb += 1
    index.blo[nb] = n
    for m in range(n):
        for d in range(4):
            index.pxt[d, m] = xt[d, perm[m]]
    index.meta[0] = n
    index.meta[1] = nb
    return nb


@njit(refcounts=False)
def _refresh_index(tree, index, n, r):
    """Rebuild the index when too many nodes are pending (amortised O(log n) each)."""
    if n - index.meta[0] > max(INDEX_PENDING_MIN, INDEX_PENDING * n):
        index_build(index, tree.xt, n, VEL_SPLIT_WEIGHT * math.sqrt(r))


@njit(refcounts=False)
def block_bounds(index, x, r):
    """Coarse :func:`box_bound` of every block in both directions (``bkey``: from the block
    to ``x``, ``bkey2``: from ``x``), over the few wide intervals of ``Index.coarse``.

    Intervals outside, blocks inside, branch-free over the structure-of-arrays boxes, so
    the inner loop vectorises: a few ns per block of up to :data:`INDEX_BLOCK` states.
    """
    nb = index.meta[1]
    x_lo = index.bbox[0]
    y_lo = index.bbox[1]
    vx_lo = index.bbox[2]
    vy_lo = index.bbox[3]
    x_hi = index.bbox[4]
    y_hi = index.bbox[5]
    vx_hi = index.bbox[6]
    vy_hi = index.bbox[7]
    coarse = index.coarse
    out = index.bkey
    out2 = index.bkey2
    x0 = x[0]
    y0 = x[1]
    vx = x[2]
    vy = x[3]
    tail = coarse[coarse.shape[0] - 1]  # beyond the last interval: c >= τ
    for j in range(nb):
        out[j] = tail
        out2[j] = tail
    for c in range(coarse.shape[0] - 1):
        ta = coarse[c]
        tb = coarse[c + 1]
        inv = r / tb
        inv3 = 12.0 * r / (tb * tb * tb)
        for j in range(nb):
            gvx = max(vx_lo[j] - vx, vx - vx_hi[j], 0.0)
            gvy = max(vy_lo[j] - vy, vy - vy_hi[j], 0.0)
            # e = Δp - τ v̄ with Δp = x - q (from the block) or q - x (from x)
            mlx = 0.5 * (vx_lo[j] + vx)
            mhx = 0.5 * (vx_hi[j] + vx)
            mly = 0.5 * (vy_lo[j] + vy)
            mhy = 0.5 * (vy_hi[j] + vy)
            smin_x = min(ta * mlx, tb * mlx)
            smax_x = max(ta * mhx, tb * mhx)
            smin_y = min(ta * mly, tb * mly)
            smax_y = max(ta * mhy, tb * mhy)
            dlx = x0 - x_hi[j]
            dhx = x0 - x_lo[j]
            dly = y0 - y_hi[j]
            dhy = y0 - y_lo[j]
            gx = max(dlx - smax_x, smin_x - dhx, 0.0)
            gy = max(dly - smax_y, smin_y - dhy, 0.0)
            gx2 = max(-dhx - smax_x, smin_x + dlx, 0.0)
            gy2 = max(-dhy - smax_y, smin_y + dly, 0.0)
            base = ta + (gvx * gvx + gvy * gvy) * inv
            out[j] = min(out[j], base + (gx * gx + gy * gy) * inv3)
            out2[j] = min(out2[j], base + (gx2 * gx2 + gy2 * gy2) * inv3)


@njit(inline="always", refcounts=False)
def _gap(lo, hi, value):
    """Distance from ``value`` to the interval ``[lo, hi]``."""
    return lo - value if value < lo else (value - hi if value > hi else 0.0)


@njit(inline="always", refcounts=False)
def _interval_bound(ta, tb, dlx, dhx, dly, dhy, mlx, mhx, mly, mhy, av, ae):
    """``τa + (av + ae |e|²_min) / ...`` over ``τ`` in ``[ta, tb]`` (see :func:`box_bound`)."""
    # e over the box and [ta, tb]: [dl - max(τ mh), dh - min(τ ml)], per axis.
    elo = dlx - max(ta * mhx, tb * mhx)
    ehi = dhx - min(ta * mlx, tb * mlx)
    gx = elo if elo > 0.0 else (-ehi if ehi < 0.0 else 0.0)
    elo = dly - max(ta * mhy, tb * mhy)
    ehi = dhy - min(ta * mly, tb * mly)
    gy = elo if elo > 0.0 else (-ehi if ehi < 0.0 else 0.0)
    return ta + (av + ae * (gx * gx + gy * gy) / (tb * tb)) / tb


@njit(refcounts=False)
def box_bound(box, tau, j, x, backward, r, limit):
    r"""Lower bound on ``c*`` between every state in the box of block ``j`` (column ``j``
    of ``Index.bbox``, given as ``box``; ``tau`` is ``Index.tau``) and ``x``
    (``backward``: from the box to ``x``), tight below ``limit`` (above it, it may be
    looser, but is still a lower bound).

    For a fixed duration ``τ`` the least effort is known in closed form, so

    .. math:: c^* = \min_{\tau > 0} \tau + r \left(\frac{|\Delta v|^2}{\tau}
              + \frac{12 |e(\tau)|^2}{\tau^3}\right), \qquad
              e(\tau) = \Delta p - \tau \bar v

    (the module docstring's ``e``). ``e(τ)`` is linear in ``Δp``, ``v̄`` and ``τ``, so
    over the box and an interval ``[τa, τb]`` interval arithmetic bounds ``|e|`` from
    below; with ``|Δv|`` bounded by the box's velocity gap, each interval gives
    ``τa + r(|Δv|²_min/τb + 12|e|²_min/τb³)``. The bound is the least over the intervals
    of ``Index.tau``, tried from short to long until ``τa`` passes ``limit`` or the best
    so far, in groups of :data:`TAU_GROUP`: a group is split into its intervals only
    where its own bound is below both. It follows the shear of the cost ball (a node far off but driving towards
    ``x`` is near in cost), which a bound in ``|Δp|`` and ``|Δv|`` alone cannot.
    """
    gvx = _gap(box[2, j], box[6, j], x[2])
    gvy = _gap(box[3, j], box[7, j], x[3])
    av = r * (gvx * gvx + gvy * gvy)
    ae = 12.0 * r
    if backward:  # Δp = x - q
        dlx = x[0] - box[4, j]
        dhx = x[0] - box[0, j]
        dly = x[1] - box[5, j]
        dhy = x[1] - box[1, j]
    else:  # Δp = q - x
        dlx = box[0, j] - x[0]
        dhx = box[4, j] - x[0]
        dly = box[1, j] - x[1]
        dhy = box[5, j] - x[1]
    mlx = 0.5 * (box[2, j] + x[2])
    mhx = 0.5 * (box[6, j] + x[2])
    mly = 0.5 * (box[3, j] + x[3])
    mhy = 0.5 * (box[7, j] + x[3])
    best = math.inf
    # Coarse intervals of TAU_GROUP fine ones first; a coarse interval is refined only
    # when its bound is below both the limit and the best so far.
    for cm in range(0, N_TAU, TAU_GROUP):
        ta = tau[cm]
        if not (ta < best and ta < limit):
            return ta if ta < best else best
        v = _interval_bound(ta, tau[cm + TAU_GROUP], dlx, dhx, dly, dhy, mlx, mhx, mly, mhy, av, ae)
        if not (v < best and v < limit):
            best = v if v < best else best  # unrefined, the coarse bound holds
            continue
        for m in range(cm, cm + TAU_GROUP):
            ta = tau[m]
            if not (ta < best and ta < limit):
                return ta if ta < best else best  # every interval left has τ >= ta
            v = _interval_bound(ta, tau[m + 1], dlx, dhx, dly, dhy, mlx, mhx, mly, mhy, av, ae)
            if v < best:
                best = v
    ta = tau[N_TAU]  # beyond the last interval: c >= τ
    return ta if ta < best else best


@njit(refcounts=False)
def _heap_push(keys, items, size, key, item):
    """Push ``item`` with ``key`` onto the binary min-heap of ``size`` entries."""
    j = size
    while j > 0:
        parent = (j - 1) >> 1
        if not keys[parent] > key:
            break
        keys[j] = keys[parent]
        items[j] = items[parent]
        j = parent
    keys[j] = key
    items[j] = item
    return size + 1


@njit(refcounts=False)
def _heap_pop(keys, items, size):
    """Remove the smallest entry of the min-heap of ``size`` entries; returns the new size."""
    size -= 1
    key = keys[size]
    item = items[size]
    j = 0
    while True:
        c = 2 * j + 1
        if c >= size:
            break
        if c + 1 < size and keys[c + 1] < keys[c]:
            c += 1
        if not keys[c] < key:
            break
        keys[j] = keys[c]
        items[j] = items[c]
        j = c
    keys[j] = key
    items[j] = item
    return size


@njit(refcounts=False)
def nearest_indexed(tree, scratch, index, first, n, x, backward, r, k, g, lb):
    """:func:`nearest` through the :class:`Index`: the same ``k`` nodes (exact), for slots
    ``first .. n - 1``, opening only the blocks near ``x``.

    Needs :func:`block_bounds` and the bounds ``lb`` of the pending slots (from
    :func:`bounds_span`) for this ``x``. Best first over one queue: blocks keyed by their
    coarse bound, then (when popped) by their full :func:`box_bound`; the pending states
    as one more block keyed by their least bound; single states keyed by their
    :func:`cost_lower_bound`. A popped block queues its states, a popped state is solved
    exactly, so solves go in rising order of the bound as in :func:`nearest`. The search
    stops when the smallest key is not below the current ``k``-th best: every node left
    has a bound, and so a cost, at least that large. Fills ``scratch.keys``, ``idx``,
    ``taus`` and returns the count.
    """
    keys = scratch.keys
    xs = tree.xs
    sidx = scratch.idx
    taus = scratch.taus
    hk = index.heap_key
    bbox = index.bbox
    itau = index.tau
    hi_ = index.heap_item
    counters = tree.counters
    pxt = index.pxt
    perm = index.perm
    blo = index.blo
    pb = scratch.lb
    pb2 = scratch.lb2
    sqrt_r = math.sqrt(r)
    a_coef = 3.0 / (32.0 * sqrt_r)
    inv_slack = 1.0 / LB_SLACK
    n_indexed = index.meta[0]
    nb = index.meta[1]
    bkey = index.bkey if backward else index.bkey2
    # Items: block j >= 0 with its coarse key, nb + j with its full key, 2 nb for the
    # pending states, -1 - slot for a state. Blocks enter the queue in rounds, those with
    # a coarse key below ``cut`` (from GUESS_MARGIN times the previous k-th cost,
    # doubling), so the queue stays short; the search ends in the round where the k-th
    # best is below the cut.
    start = first if first > n_indexed else n_indexed
    least = math.inf
    for i in range(start, n):
        least = min(least, lb[i])
    cut = tree.guess[g] * GUESS_MARGIN
    if not cut > 0.0:
        cut = math.inf
    lo = -math.inf
    size = 0
    count = 0
    thr = math.inf
    while True:
        if cut >= index.coarse[index.coarse.shape[0] - 1]:
            cut = math.inf
        for j in range(nb):
            v = bkey[j]
            if v < cut and not v < lo:
                size = _heap_push(hk, hi_, size, v, j)
        if least < cut and not least < lo:
            size = _heap_push(hk, hi_, size, least, 2 * nb)
        while size > 0:
            if not (hk[0] < thr and hk[0] < cut):
                break
            item = hi_[0]
            size = _heap_pop(hk, hi_, size)
            if item < 0:
                if count == k and _exceeds_row(xs, -item - 1, x, backward, r, keys[k - 1]):
                    continue  # (its bound, the key, is below the k-th best: hk[0] < thr)
                tau, c = _solve_row(xs, -item - 1, x, backward, r)
                count = _keep(keys, sidx, taus, counters, count, k, c, -item - 1, tau)
                if count == k:
                    thr = keys[k - 1] * inv_slack
            elif item < nb:
                counters[INDEX_BOXES] += 1
                # Limited at the cut too: a block above it waits in the queue for a
                # later round with the (valid) bound found so far.
                b = box_bound(bbox, itau, item, x, backward, r, thr if thr < cut else cut)
                if b < thr:
                    size = _heap_push(hk, hi_, size, b, nb + item)
            elif item < 2 * nb:
                j = item - nb
                lo_m = blo[j]
                hi_m = blo[j + 1]
                counters[INDEX_STATES] += hi_m - lo_m
                # The vectorised pass over the block's run of pxt (positions < n_indexed,
                # so the pending slots' bounds in lb and lb2 stay as they are).
                bounds_span(pxt, lo_m, hi_m, x, sqrt_r, a_coef, pb, pb2)
                for m in range(lo_m, hi_m):
                    i = perm[m]
                    v = pb[m] if backward else pb2[m]
                    if v < thr and i >= first:
                        size = _heap_push(hk, hi_, size, v, -i - 1)
            else:
                for i in range(start, n):
                    if lb[i] < thr:
                        size = _heap_push(hk, hi_, size, lb[i], -i - 1)
        if thr <= cut or cut == math.inf:
            break  # every block not queued has a bound, and so a cost, above the k-th best
        lo = cut
        cut *= 2.0
    if count == k:
        tree.guess[g] = keys[k - 1]
    return count


@njit(refcounts=False)
def _prepare_bounds(tree, scratch, index, n, x, fp, k):
    """The bounds both neighbour queries for ``x`` (``k`` neighbours each) need: in a
    small tree, every node's (the linear pass), and both queries' first candidates
    (:func:`_collect_pair`); in a large one, the blocks' and the pending nodes'. Returns
    whether the linear pass ran in single precision (into ``scratch.lb32``, ``lb232``;
    :func:`bounds_span32`) rather than into ``scratch.lb``, ``lb2``."""
    r = fp[FP_R]
    sqrt_r = math.sqrt(r)
    a_coef = 3.0 / (32.0 * sqrt_r)
    scratch.ncand[0] = -1
    scratch.ncand[1] = -1
    if not n > fp[FP_INDEX_FROM]:
        ahead = n - 1 > k + 1  # both queries will scan
        # As plain Python, float32 arithmetic is no faster, only slower to box.
        if JIT_ENABLED and n >= SINGLE_MIN_NODES:
            margin = single_margin(tree, n, x, r)
            if margin <= SINGLE_MAX_MARGIN * min(tree.guess[0], tree.guess[1]):
                bounds_span32(tree.xt32, 0, n, x, tree.xs[0], sqrt_r, a_coef, margin, scratch.lb32, scratch.lb232)
                if ahead:
                    _collect_pair(tree, scratch, scratch.lb32, scratch.lb232, n, k)
                return True
        lower_bounds(tree.xt, n, x, sqrt_r, a_coef, scratch.lb, scratch.lb2)
        if ahead:
            _collect_pair(tree, scratch, scratch.lb, scratch.lb2, n, k)
        return False
    _refresh_index(tree, index, n, r)
    block_bounds(index, x, r)
    bounds_span(tree.xt, index.meta[0], n, x, sqrt_r, a_coef, scratch.lb, scratch.lb2)
    return False


@njit(refcounts=False)
def _neighbors(tree, scratch, index, first, n, x, backward, fp, k, g, single):
    """The ``k`` nearest (see :func:`nearest`) on the bounds :func:`_prepare_bounds` left
    for this direction: through the index in a large tree, by the linear pass's bounds
    (in single precision where ``single``) in a small one."""
    r = fp[FP_R]
    lb = scratch.lb if backward else scratch.lb2
    if n > fp[FP_INDEX_FROM]:
        return nearest_indexed(tree, scratch, index, first, n, x, backward, r, k, g, lb)
    if single:
        return nearest(tree, scratch, first, n, x, backward, r, k, scratch.lb32 if backward else scratch.lb232, g)
    return nearest(tree, scratch, first, n, x, backward, r, k, lb, g)


# The exact solve and the top-k insertion: leaves on plain arrays and scalars, run ~100
# times per query.
@njit(refcounts=False)
def _solve_row(xs, i, x, backward, r):
    """``(tau*, c*)`` between node ``i`` (row of ``xs``) and ``x``, in the query's direction."""
    if backward:
        return solve_scalars(x[0] - xs[i, 0], x[1] - xs[i, 1], xs[i, 2], xs[i, 3], x[2], x[3], r)
    return solve_scalars(xs[i, 0] - x[0], xs[i, 1] - x[1], x[2], x[3], xs[i, 2], xs[i, 3], r)


@njit(refcounts=False)
def _solve_rows(xs, i, j, x, backward, r):
    """:func:`_solve_row` for nodes ``i`` and ``j`` at once (:func:`solve_scalars_two`):
    ``(tau_i, c_i, tau_j, c_j)``."""
    if backward:
        return solve_scalars_two(
            x[0] - xs[i, 0], x[1] - xs[i, 1], xs[i, 2], xs[i, 3], x[2], x[3],
            x[0] - xs[j, 0], x[1] - xs[j, 1], xs[j, 2], xs[j, 3], x[2], x[3], r,
        )  # fmt: skip
    return solve_scalars_two(
        xs[i, 0] - x[0], xs[i, 1] - x[1], x[2], x[3], xs[i, 2], xs[i, 3],
        xs[j, 0] - x[0], xs[j, 1] - x[1], x[2], x[3], xs[j, 2], xs[j, 3], r,
    )  # fmt: skip


@njit(inline="always", refcounts=False)
def _exceeds_row(xs, i, x, backward, r, limit):
    """:func:`~kinoplan.dynamics.double_integrator.cost_exceeds` between node ``i`` and
    ``x`` in the query's direction: whether its edge is proven dearer than ``limit``."""
    if backward:
        return cost_exceeds(x[0] - xs[i, 0], x[1] - xs[i, 1], xs[i, 2], xs[i, 3], x[2], x[3], r, limit)
    return cost_exceeds(xs[i, 0] - x[0], xs[i, 1] - x[1], x[2], x[3], xs[i, 2], xs[i, 3], r, limit)


@njit(inline="always", refcounts=False)
def _beyond(xs, lb, i, x, backward, r, limit):
    """Whether node ``i`` cannot be among the ``k`` nearest once the ``k``-th best is
    ``limit``: its bound ``lb[i]`` is not below it, or, where it is (the walks' candidates,
    about twice ``k``), :func:`_exceeds_row` proves the exact cost above it. Either way
    the exact solve would have found it no cheaper than ``limit``, and the lists stay
    those of solving it."""
    return lb[i] * LB_SLACK >= limit or _exceeds_row(xs, i, x, backward, r, limit)


# A walk solves its candidates in pairs, which overlap (solve_scalars_two): a candidate
# waits in `held` (-1: none) until a second one comes, and both are kept in the order
# they came. The second was tested against the k-th cost before the first was kept; if
# the first lowered it below the second's bound, the second is solved in vain and
# rejected by _insert_sorted (its cost is at least its bound), so the lists are those of
# solving one at a time.
@njit(inline="always", refcounts=False)
def _offer(xs, keys, idx, taus, counters, held, i, x, backward, r, k, count):
    """Hold candidate ``i``, or solve it with the held one and keep both; returns the new
    ``(held, count)``."""
    if held < 0:
        return i, count
    tau1, c1, tau2, c2 = _solve_rows(xs, held, i, x, backward, r)
    count = _keep(keys, idx, taus, counters, count, k, c1, held, tau1)
    count = _keep(keys, idx, taus, counters, count, k, c2, i, tau2)
    return -1, count


@njit(inline="always", refcounts=False)
def _release(xs, keys, idx, taus, counters, held, x, backward, r, k, count):
    """Solve and keep the candidate still held at the end of a walk; returns the count."""
    if held < 0:
        return count
    tau, c = _solve_row(xs, held, x, backward, r)
    return _keep(keys, idx, taus, counters, count, k, c, held, tau)


@njit(refcounts=False)
def _keep(keys, idx, taus, counters, count, k, c, i, tau):
    """Count one exact solve and insert its edge into the top-``k`` lists (an edge shorter
    than :data:`MIN_EDGE_DURATION` joins equal states and is left out)."""
    counters[SOLVES] += 1
    if tau < MIN_EDGE_DURATION:
        return count
    return _insert_sorted(keys, idx, taus, count, k, c, i, tau)


@njit(refcounts=False)
def fit_edge(x0, x1, tau, cost, fp, cbuf, counters):
    """The edge ``x0 -> x1`` made to fit the hard limits: the smallest duration ``>= tau``
    (``tau*``) at which the cubic keeps them (:func:`kinoplan.dynamics.limits.fit_duration`),
    written to ``cbuf``, and its duration and cost ``c(tau) >= c(tau*) = cost``.

    Without limits this is the optimal edge itself, unchanged.
    """
    max_speed = fp[FP_MAX_SPEED]
    max_accel = fp[FP_MAX_ACCEL]
    if max_speed == math.inf and max_accel == math.inf:
        hermite_into(x0, x1, tau, cbuf)
        return tau, cost
    fitted = fit_duration(x0, x1, tau, max_speed, max_accel, cbuf)
    if fitted == tau:
        return tau, cost
    counters[LIMIT_FITTED] += 1
    return fitted, cost_at_pair(x0, x1, fitted, fp[FP_R])


# Inlined: the world's fields go straight to edge_first_contact_into as positional arrays.
@njit(inline="always", refcounts=False)
def edge_is_free(c, t_start, tau, counters, world, buf):
    """The exact first-contact check of one edge at its real times against ``world`` (a
    :class:`~kinoplan.world.collision.PackedWorld`); the limits hold by construction,
    every edge comes from :func:`fit_edge`."""
    counters[CHECKS] += 1
    hit = edge_first_contact_into(
        c,
        t_start,
        tau,
        world.piece_lo,
        world.piece_hi,
        world.piece_origin,
        world.piece_coeffs,
        world.piece_radius,
        world.piece_growth,
        world.piece_owner,
        world.field,
        buf,
    )
    return hit == math.inf


@njit(refcounts=False)
def choose_parent(tree, scratch, x, count, bound, fp, world):
    """Lazy choose-parent (Algorithm 1, lines 5-8): sort candidates by cost-to-come plus
    edge cost, check the cheapest first and stop at the first free one.

    With hard limits a candidate's edge is fitted when it comes up (:func:`fit_edge`);
    if that raises its cost, it goes back into the queue at its new total, so the choice
    stays exact among the candidates. Only candidates with total below ``bound`` are
    tried. Returns the position in the candidate lists of the chosen parent, or -1;
    ``scratch.taus`` and ``keys`` then hold its (fitted) edge, ``cbuf`` its cubic.
    """
    xs = tree.xs
    nf = tree.nf
    keys = scratch.keys
    idx = scratch.idx
    taus = scratch.taus
    cbuf = scratch.cbuf
    # Re-key by total cost (insertion sort over <= k entries; k is O(log n)).
    order = scratch.porder
    total = scratch.ptotal
    for j in range(count):
        tj = nf[C, idx[j]] + keys[j]
        m = j
        while m > 0 and total[m - 1] > tj:
            total[m] = total[m - 1]
            order[m] = order[m - 1]
            m -= 1
        total[m] = tj
        order[m] = j
    fitted = scratch.pfitted
    for j in range(count):
        fitted[j] = False
    m = 0
    while m < count:
        if not total[m] < bound:
            break
        j = order[m]
        q = idx[j]
        if fitted[j]:
            hermite_into(xs[q], x, taus[j], cbuf)
        else:
            fitted[j] = True
            tau, c = fit_edge(xs[q], x, taus[j], keys[j], fp, cbuf, tree.counters)
            if tau != taus[j]:
                # Dearer now: re-queue at the new total (entries after m stay sorted).
                taus[j] = tau
                keys[j] = c
                t_new = nf[C, q] + c
                p = m
                while p + 1 < count and total[p + 1] <= t_new:
                    total[p] = total[p + 1]
                    order[p] = order[p + 1]
                    p += 1
                total[p] = t_new
                order[p] = j
                continue
        if edge_is_free(cbuf, nf[T, q], taus[j], tree.counters, world, scratch.hit):
            return j
        m += 1
    return -1


@njit(refcounts=False)
def _attach(ni, child, parent):
    ni[PARENT, child] = parent
    ni[SIBLING, child] = ni[CHILD, parent]
    ni[CHILD, parent] = child


@njit(refcounts=False)
def _detach(ni, child):
    parent = ni[PARENT, child]
    if parent < 0:
        return
    if ni[CHILD, parent] == child:
        ni[CHILD, parent] = ni[SIBLING, child]
    else:
        m = ni[CHILD, parent]
        while ni[SIBLING, m] != child:
            m = ni[SIBLING, m]
        ni[SIBLING, m] = ni[SIBLING, child]
    ni[SIBLING, child] = -1
    ni[PARENT, child] = -1


@njit(refcounts=False)
def subtree_next(ni, m, top):
    """Next node after ``m`` in the pre-order walk of the subtree rooted at ``top``, or -1.

    Uses only the first-child / next-sibling / parent arrays (no stack).
    """
    c = ni[CHILD, m]
    if c >= 0:
        return c
    while m != top:
        s = ni[SIBLING, m]
        if s >= 0:
            return s
        m = ni[PARENT, m]
    return -1


@njit(refcounts=False)
def set_parent(tree, node, parent, tau, cost, cbuf):
    """Make ``parent`` the parent of ``node`` through the edge ``cbuf`` and recompute the
    arrival times and costs of ``node``'s whole subtree from their parents (pre-order)."""
    nf = tree.nf
    ni = tree.ni
    _detach(ni, node)
    _attach(ni, node, parent)
    nf[TAU, node] = tau
    nf[EC, node] = cost
    for ax in range(2):
        for p in range(4):
            tree.ec[node, ax, p] = cbuf[ax, p]
    m = node
    while m >= 0:
        par = ni[PARENT, m]
        nf[T, m] = nf[T, par] + nf[TAU, m]
        nf[C, m] = nf[C, par] + nf[EC, m]
        m = subtree_next(ni, m, node)


@njit(refcounts=False)
def subtree_free_when_shifted(tree, node, t_node, tnew, world, buf):
    """Whether every edge below ``node`` is free when ``node`` arrives at ``t_node``.

    The edges keep their shape (states and durations do not change), only their times
    shift; each is re-checked at its new start time, computed parent-first in ``tnew``
    exactly as :func:`set_parent` will recompute it.
    """
    ni = tree.ni
    nf = tree.nf
    tnew[node] = t_node
    m = subtree_next(ni, node, node)
    while m >= 0:
        t0 = tnew[ni[PARENT, m]]
        if not edge_is_free(tree.ec[m], t0, nf[TAU, m], tree.counters, world, buf):
            return False
        tnew[m] = t0 + nf[TAU, m]
        m = subtree_next(ni, m, node)
    return True


@njit(refcounts=False)
def _list_for_goal(tree, i, tau, c):
    """Enter node ``i``, with its edge ``(tau, c) = (τ*, c*)(node, goal)``, into the goal's
    neighbour list: the :data:`MAX_NEIGHBORS` nearest nodes, ascending, so that the ``k``
    nearest are its first ``k`` entries (an edge shorter than :data:`MIN_EDGE_DURATION`
    joins equal states and is left out, as in every neighbour query)."""
    counters = tree.counters
    counters[GOAL_LISTED] = i + 1
    if tau >= MIN_EDGE_DURATION:
        counters[GOAL_COUNT] = _insert_sorted(
            tree.gkeys, tree.gidx, tree.gtaus, counters[GOAL_COUNT], MAX_NEIGHBORS, c, i, tau
        )


@njit(refcounts=False)
def goal_neighbors(tree, scratch, goal_slot, r, k):
    """The ``k`` nodes nearest to the goal by ``c*(node, goal)`` into the scratch lists;
    returns the count.

    The goal and the nodes never move, so each node's edge to the goal is solved once,
    when :func:`insert_state` tries it as a rewiring candidate, and kept in a sorted list
    (nodes added otherwise, the root among them, are solved here): a goal sample needs no
    neighbour search.
    """
    counters = tree.counters
    xs = tree.xs
    goal = xs[goal_slot]
    for i in range(counters[GOAL_LISTED], counters[N_NODES]):
        tau, c = _solve_row(xs, i, goal, True, r)
        counters[SOLVES] += 1
        _list_for_goal(tree, i, tau, c)
    count = min(k, counters[GOAL_COUNT])
    for j in range(count):
        scratch.keys[j] = tree.gkeys[j]
        scratch.idx[j] = tree.gidx[j]
        scratch.taus[j] = tree.gtaus[j]
    return count


@njit(refcounts=False)
def connect_goal(tree, scratch, goal_slot, fp, k, world):
    """A goal sample ("direct sampling"): give the goal the cheapest free parent among its
    ``k`` nearest nodes (:func:`goal_neighbors`) if that beats its current cost. Adds no
    node."""
    goal = tree.xs[goal_slot]
    count = goal_neighbors(tree, scratch, goal_slot, fp[FP_R], k)
    j = choose_parent(tree, scratch, goal, count, tree.nf[C, goal_slot], fp, world)
    if j >= 0:
        if tree.ni[PARENT, goal_slot] >= 0:
            tree.counters[REWIRES] += 1
        set_parent(tree, goal_slot, scratch.idx[j], scratch.taus[j], scratch.keys[j], scratch.cbuf)
        return True
    return False


@njit(refcounts=False)
def insert_state(tree, scratch, index, x, goal_slot, fp, k, world):
    """One iteration of Algorithm 1 for the state ``x``: choose a parent lazily, add the
    node, rewire its neighbours and the goal through it (lines 5-16).

    A rewire moves a node's arrival time and with it its whole subtree; the subtree is
    re-checked at the shifted times first and the rewire is refused if any edge would
    then collide (counted in ``REWIRE_REJECTED``). Returns whether a node was added.
    """
    xs = tree.xs
    nf = tree.nf
    ni = tree.ni
    counters = tree.counters
    keys = scratch.keys
    idx = scratch.idx
    taus = scratch.taus
    cbuf = scratch.cbuf
    r = fp[FP_R]
    n = counters[N_NODES]
    t = _tick()
    single = _prepare_bounds(tree, scratch, index, n, x, fp, k)
    t = _phase(counters, P_PREPARE, t)
    count = _neighbors(tree, scratch, index, 0, n, x, True, fp, k, 0, single)
    t = _phase(counters, P_PARENTS, t)
    j = choose_parent(tree, scratch, x, count, math.inf, fp, world)
    t = _phase(counters, P_CHOOSE, t)
    if j < 0:
        counters[REJECTED] += 1
        scratch.ncand[1] = -1  # the children's lists were for x: no later query may take them
        return False
    new = n
    for d in range(4):
        xs[new, d] = x[d]
        tree.xt[d, new] = x[d]
    ni[PARENT, new] = -1
    ni[CHILD, new] = -1
    ni[SIBLING, new] = -1
    set_parent(tree, new, idx[j], taus[j], keys[j], cbuf)
    counters[N_NODES] = n + 1
    xn = xs[new]

    # Rewire (lines 9-14): neighbours q for which going through `new` is cheaper.
    t = _phase(counters, P_REWIRE, t)  # (the node's insertion)
    count = _neighbors(tree, scratch, index, 1, n, xn, False, fp, k, 1, single)
    t = _phase(counters, P_CHILDREN, t)
    for j in range(count):
        q = idx[j]
        if not nf[C, new] + keys[j] < nf[C, q]:
            continue
        tau, c = fit_edge(xn, xs[q], taus[j], keys[j], fp, cbuf, counters)
        if not nf[C, new] + c < nf[C, q]:
            continue
        if not edge_is_free(cbuf, nf[T, new], tau, counters, world, scratch.hit):
            continue
        if not subtree_free_when_shifted(tree, q, nf[T, new] + tau, scratch.tnew, world, scratch.hit):
            counters[REWIRE_REJECTED] += 1
            continue
        set_parent(tree, q, new, tau, c, cbuf)
        counters[REWIRES] += 1

    # The goal is always among the rewiring candidates (Algorithm 1, line 9: T ∪ {q_goal}).
    tau, c = solve_pair(xn, xs[goal_slot], r)
    counters[SOLVES] += 1
    if counters[GOAL_LISTED] == new:
        _list_for_goal(tree, new, tau, c)
    if tau >= MIN_EDGE_DURATION and nf[C, new] + c < nf[C, goal_slot]:
        tau, c = fit_edge(xn, xs[goal_slot], tau, c, fp, cbuf, counters)
        if nf[C, new] + c < nf[C, goal_slot] and edge_is_free(cbuf, nf[T, new], tau, counters, world, scratch.hit):
            if ni[PARENT, goal_slot] >= 0:
                counters[REWIRES] += 1
            set_parent(tree, goal_slot, new, tau, c, cbuf)
    _phase(counters, P_REWIRE, t)
    return True


@njit(refcounts=False)
def _k_of(fp, n):
    """The neighbours per query in a tree of ``n`` nodes: ``ceil(k_factor ln(n + 1))``,
    capped at :data:`MAX_NEIGHBORS`."""
    k = math.ceil(fp[FP_K_FACTOR] * math.log(n + 1.0))
    return max(1, min(k, MAX_NEIGHBORS))


@njit(refcounts=False)
def grow(tree, scratch, index, world, fp, tree_size, samples, is_goal, seeds, max_iters):
    """Run up to ``max_iters`` iterations of Algorithm 1's loop (lines 3-16).

    Seeds (waypoints of a previous plan) are inserted first, then the pre-drawn
    ``samples`` (M, 4), each a goal sample where ``is_goal`` is set. Returns
    ``TREE_FULL`` once the tree holds ``tree_size`` nodes, ``NEED_SAMPLES`` when the
    samples are used up, ``NEED_SPACE`` when the arrays are full (the driver grows them),
    ``CHUNK_DONE`` after ``max_iters`` iterations.
    """
    counters = tree.counters
    goal_slot = tree.xs.shape[0] - 1
    done = 0
    while done < max_iters:
        n = counters[N_NODES]
        if n >= tree_size:
            return TREE_FULL
        if n >= goal_slot:
            return NEED_SPACE
        k = _k_of(fp, n)
        # One call site per step keeps the compiled code (and the compile time) small.
        goal_sample = False
        if counters[SEED_POS] < seeds.shape[0]:
            x = seeds[counters[SEED_POS]]
            counters[SEED_POS] += 1
        else:
            pos = counters[RAND_POS]
            if pos >= samples.shape[0]:
                return NEED_SAMPLES
            counters[RAND_POS] = pos + 1
            x = samples[pos]
            goal_sample = is_goal[pos]
        t = _tick()
        if goal_sample:
            counters[GOAL_SAMPLES] += 1
            connect_goal(tree, scratch, goal_slot, fp, k, world)
            _phase(counters, P_GOAL_SAMPLES, t)
        else:
            insert_state(tree, scratch, index, x, goal_slot, fp, k, world)
        _phase(counters, P_ITERATIONS, t)
        counters[ITER] += 1
        if counters[FIRST_SOLUTION] < 0 and tree.ni[PARENT, goal_slot] >= 0:
            counters[FIRST_SOLUTION] = counters[ITER]
        done += 1
    if counters[N_NODES] >= tree_size:
        return TREE_FULL
    return CHUNK_DONE


@njit(inline="always", refcounts=False)
def check_edge(c, t_start, tau, counters, world, buf):
    """:func:`edge_is_free` as an entry point for the driver (direct edge, start check)."""
    return edge_is_free(c, t_start, tau, counters, world, buf)


# The driver's own loops (rrt_star._Run), compiled: each is a few numpy lines over a few
# hundred numbers, where numpy's per-call cost (~1-3 µs a line) dominated a small plan.
@njit(refcounts=False)
def fill_samples(u, cos_a, sin_a, x_lo, x_hi, y_lo, y_hi, speed, goal_bias, samples, is_goal):
    """A block of samples from uniform numbers ``u`` (m, 5): ``is_goal`` where ``u[:, 0]
    < goal_bias``; positions ``lo + (hi - lo) u[:, 1:3]``; velocities ``speed sqrt(u[:, 3])``
    times the direction ``(cos_a, sin_a)`` (computed by numpy from ``2π u[:, 4]``, so
    that the same seed gives the same samples however the rest is computed)."""
    wx = x_hi - x_lo
    wy = y_hi - y_lo
    for i in range(u.shape[0]):
        is_goal[i] = u[i, 0] < goal_bias
        samples[i, 0] = x_lo + wx * u[i, 1]
        samples[i, 1] = y_lo + wy * u[i, 2]
        s = speed * math.sqrt(u[i, 3])
        samples[i, 2] = s * cos_a[i]
        samples[i, 3] = s * sin_a[i]


@njit(inline="always", refcounts=False)
def _moves(coeffs, j):
    """Whether obstacle piece ``j`` has a motion term (a coefficient beyond the constant)."""
    for a in range(coeffs.shape[1]):
        for m in range(1, coeffs.shape[2]):
            if coeffs[j, a, m] != 0.0:
                return True
    return False


@njit(refcounts=False)
def inside_static(world, x, y, t):
    """Whether the point ``(x, y)`` lies inside (or on) an obstacle piece that stands
    still from ``t`` on for ever (no motion terms, not shrinking, ``lo <= t``, ``hi``
    infinite), at its size at ``t``."""
    lo = world.piece_lo
    hi = world.piece_hi
    origin = world.piece_origin
    coeffs = world.piece_coeffs
    radius = world.piece_radius
    growth = world.piece_growth
    for j in range(lo.shape[0]):
        if not (growth[j] >= 0.0 and lo[j] <= t and hi[j] == math.inf):
            continue
        if _moves(coeffs, j):
            continue
        gap = math.hypot(coeffs[j, 0, 0] - x, coeffs[j, 1, 0] - y) - (radius[j] + growth[j] * (t - origin[j]))
        if gap <= 0.0:
            return True
    return False

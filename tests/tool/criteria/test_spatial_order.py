"""The neighbour engine's spatial order (`tofmap.zorder`), repeated points and memory checks:
answers identical to the same trees asked in input order, repeated points collapsed exactly,
and memory errors as MemoryError (never a crash)."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from tofmap import metrics, neighbours, zorder

from tests.helpers import DEADLINE

try:
    from pykdtree.kdtree import KDTree
except ImportError:  # pragma: no cover
    KDTree = None


def today(P, Q, workers=-1):
    """The engine before the spatial order: one tree of Q as given, P asked in input order."""
    if workers == -1 and KDTree is not None:
        d, i = KDTree(np.ascontiguousarray(Q), leafsize=neighbours.LEAF).query(np.ascontiguousarray(P))
        return d, i.astype(np.int64)
    return cKDTree(Q, balanced_tree=False, compact_nodes=False).query(P, workers=workers)


def shuffled_clouds(n, d, seed):
    rng = np.random.default_rng(seed)
    return rng.random((n, d)), rng.normal(0.5, 0.3, (n, d))


# -- the order ---------------------------------------------------------------------------
@pytest.mark.parametrize("d", [2, 3])
def test_order_is_a_permutation_that_follows_space(d):
    P = np.random.default_rng(d).random((50_000, d))
    perm = zorder.order(P).perm
    assert np.array_equal(np.sort(perm), np.arange(len(P)))
    step = lambda X: np.linalg.norm(np.diff(X, axis=0), axis=1).mean()
    # consecutive points along the curve are neighbours: about one spacing apart (in random
    # order, 24 (3-D) to 117 (2-D) spacings)
    assert step(P[perm]) < 2 * len(P) ** (-1 / d) < step(P) / 10


def test_order_on_a_grid_is_the_z_curve():
    # 4 x 4 grid, x the low bit: the Z-curve visits (0,0) (1,0) (0,1) (1,1) (2,0) ...
    g = np.array([(x, y) for y in range(4) for x in range(4)], dtype=float)
    perm = zorder.order(g[::-1].copy()).perm
    visited = g[::-1][perm]
    assert visited[:8].tolist() == [[0, 0], [1, 0], [0, 1], [1, 1], [2, 0], [3, 0], [2, 1], [3, 1]]


def test_sorted_maps_keep_their_order_and_nonfinite_maps_too():
    P = np.unique(np.random.default_rng(3).integers(0, 500, (20_000, 2)), axis=0).astype(float)
    assert zorder.order(P).perm is None  # grid.pixelize's order: already a sweep
    assert zorder.order(P[::-1].copy()).perm is not None
    bad = P.copy()
    bad[5, 0] = np.nan
    assert zorder.order(bad) == zorder.Order(None, None)


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 10_000), st.integers(1, 60), st.sampled_from([2, 3]), st.booleans())
def test_repeats_are_found_exactly(seed, copies, d, lexsorted):
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 4, (30, d)).astype(float) * 0.5  # few values: many equal keys
    X = np.r_[base, np.repeat(base[:1], copies, axis=0), rng.random((200, d))]
    X = X[np.lexsort(X.T[::-1])] if lexsorted else X[rng.permutation(len(X))]
    o = zorder.order(X)
    _, first, counts = np.unique(X, axis=0, return_index=True, return_counts=True)
    if counts.max() > zorder.REPEATS:
        assert np.array_equal(o.distinct, np.sort(first))  # the first copy of each point
    else:
        assert o.distinct is None


# -- the answers: exactly today's -----------------------------------------------------------
@pytest.mark.parametrize("workers", [-1, 1])
@pytest.mark.parametrize("d", [2, 3])
def test_answers_are_those_of_the_same_tree_asked_in_input_order(workers, d):
    P, Q = shuffled_clouds(60_000, d, seed=d)  # more than one block of queries
    neighbours.BLOCK, block = 1 << 14, neighbours.BLOCK
    try:
        (dp, ip), (dq, iq) = neighbours.nearest_both(P, Q, workers)
    finally:
        neighbours.BLOCK = block
    for (dist, idx), (d0, i0) in (((dp, ip), today(P, Q, workers)), ((dq, iq), today(Q, P, workers))):
        np.testing.assert_array_equal(dist, d0)  # bit for bit
        np.testing.assert_array_equal(idx, i0)   # the same tree: the same tie-breaks too
    assert ip.dtype == np.int32 and iq.dtype == np.int32


def test_trees_in_z_order_change_only_which_of_tied_points_is_named():
    # integer pixel maps in random order: many nearest neighbours tie
    rng = np.random.default_rng(9)
    P, Q = (rng.integers(0, 400, (30_000, 2)).astype(float) for _ in range(2))
    (dp, ip), (dq, iq) = neighbours.nearest_both(P, Q)
    for X, Y, dist, idx, (d0, i0) in ((P, Q, dp, ip, today(P, Q)), (Q, P, dq, iq, today(Q, P))):
        np.testing.assert_array_equal(dist, d0)
        other = idx != i0
        assert other.any()  # ties are broken another way ...
        np.testing.assert_array_equal(np.sqrt(((X - Y[idx]) ** 2).sum(1)), dist)  # ... at equal distance
    # the tree of one map (ICP, `nearest`) is built as given: the very same indices
    np.testing.assert_array_equal(neighbours.nearest(P, Q)[1], today(P, Q)[1])


def test_a_given_order_changes_nothing():
    P, Q = shuffled_clouds(20_000, 2, seed=7)
    t = neighbours.tree(Q)
    a = neighbours.query(t, P)
    b = neighbours.query(t, P, order=neighbours.order(P))
    c = neighbours.query(t, P + 0.01, order=neighbours.order(P))  # moved points, old order
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(c[0], today(P + 0.01, Q)[0])
    with pytest.raises(ValueError, match="order is of"):
        neighbours.query(t, P[:-1], order=neighbours.order(P))


def test_k_nearest_follow_the_order_too():
    P, Q = shuffled_clouds(10_000, 3, seed=8)
    d, i = neighbours.query(neighbours.tree(Q, workers=1), P, workers=1, k=3)
    d0, i0 = cKDTree(Q, balanced_tree=False, compact_nodes=False).query(P, k=3)
    np.testing.assert_array_equal(d, d0)
    np.testing.assert_array_equal(i, i0)


# -- repeated points ------------------------------------------------------------------------
def test_many_copies_of_one_point_make_a_tree_of_distinct_points():
    X = np.r_[np.zeros((100_000, 3)), np.eye(3)]
    t = neighbours.tree(X)
    assert t.held.tolist() == [0, 100_000, 100_001, 100_002]
    assert t.kdtree.n == 4  # the copies are not in the tree
    e = metrics.compare(X, X[::-1].copy())
    assert e.hausdorff == 0 and e.e_mean == 0 and len(e.d_p) == len(X)


@pytest.mark.parametrize("d", [2, 3])
def test_criteria_with_repeated_points_are_exact(d):
    rng = np.random.default_rng(20 + d)
    P = np.r_[rng.random((3000, d)), np.repeat(rng.random((3, d)), 400, axis=0)]
    Q = np.r_[np.repeat(P[:2], 50, axis=0), rng.random((2000, d))]
    P, Q = P[rng.permutation(len(P))], Q[rng.permutation(len(Q))]
    e = metrics.compare(P, Q)
    dp, dq = cdist(P, Q).min(axis=1), cdist(Q, P).min(axis=1)
    np.testing.assert_array_equal(e.d_p, today(P, Q)[0])
    np.testing.assert_array_equal(e.d_q, today(Q, P)[0])
    np.testing.assert_allclose(e.d_p, dp, rtol=1e-15)
    np.testing.assert_allclose(e.d_q, dq, rtol=1e-15)
    want = metrics.MapErrors.from_distances(today(P, Q)[0], today(Q, P)[0])
    assert e.as_dict() == want.as_dict()
    assert e.f_score(0.01) == want.f_score(0.01)
    # the indices name points of the caller's arrays at those very distances
    np.testing.assert_array_equal(np.sqrt(((P - Q[e.nn_p]) ** 2).sum(1)), e.d_p)
    np.testing.assert_array_equal(np.sqrt(((Q - P[e.nn_q]) ** 2).sum(1)), e.d_q)


def test_k_nearest_count_the_copies():
    X = np.r_[np.zeros((40, 2)), [[1.0, 0.0]]]
    d, i = neighbours.query(neighbours.tree(X), [[0.0, 0.0], [2.0, 0.0]], k=3)
    assert d.tolist() == [[0.0, 0.0, 0.0], [1.0, 2.0, 2.0]]
    assert i[1, 0] == 40 and (i[0] < 40).all()


# -- memory: a MemoryError, never a crash ---------------------------------------------------
_CHILD = textwrap.dedent("""
    import resource, sys
    import numpy as np
    from tofmap import metrics
    rng = np.random.default_rng(0)
    P, Q = rng.random((2_000_000, {d})), rng.random((2_000_000, {d}))
    size = int(open("/proc/self/statm").read().split()[0]) * resource.getpagesize()
    resource.setrlimit(resource.RLIMIT_AS, (size + {room}, size + {room}))
    try:
        e = metrics.compare(P, Q)
    except MemoryError as exc:
        print("MemoryError:", exc)
    else:
        print("ok", e.n_p)
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="address-space limits: Linux")
@pytest.mark.parametrize("d", [2, 3])
def test_too_little_memory_is_a_memory_error_never_a_crash(d):
    # the room beside the data, from too little for anything to enough for everything
    outcomes = set()
    for room_mb in (8, 40, 100, 160, 400):
        p = subprocess.run([sys.executable, "-c", _CHILD.format(d=d, room=room_mb << 20)],
                           capture_output=True, text=True, timeout=DEADLINE,
                           env={**os.environ, "OMP_NUM_THREADS": "2"})
        assert p.returncode == 0, (room_mb, p.returncode, p.stderr[-2000:])  # no signal
        outcomes.add(p.stdout.split()[0])
    assert outcomes == {"MemoryError:", "ok"}

"""The mapping methods at scale: the arc map and directional processing in blocks give the
same answers as all at once, and their limits are options named in their messages."""
import importlib
import sys

import numpy as np
import pytest

from tofmap import Readings
from tofmap.mapping import atm, directional
from tofmap.mapping.arcmap import arc_map

from tests.helpers import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
from workloads import corridor_readings  # noqa: E402

arcmap = importlib.import_module("tofmap.mapping.arcmap")
dm = importlib.import_module("tofmap.mapping.directional")


@pytest.fixture
def small_blocks(monkeypatch):
    """Blocks of 30,000 samples, so that a few thousand readings take many blocks."""
    monkeypatch.setattr(arcmap, "WHOLE_SAMPLES", 30_000)
    monkeypatch.setattr(arcmap, "BLOCK_SAMPLES", 30_000)
    monkeypatch.setattr(dm, "BLOCK_SAMPLES", 30_000)


def random_readings(n, spread, seed):
    rng = np.random.default_rng(seed)
    return Readings(np.column_stack([rng.uniform(0, spread, n), rng.uniform(0, 2, n)]),
                    rng.uniform(-np.pi, np.pi, n), rng.uniform(0.2, 3.0, n))


CASES = {"corridor": lambda: corridor_readings(8000),
         "compact": lambda: random_readings(3000, 2.0, 1),
         "long": lambda: random_readings(3000, 3000.0, 2)}  # sparse: the sorted count path


@pytest.mark.parametrize("case", sorted(CASES))
def test_arc_map_in_blocks_is_the_arc_map_at_once(case, monkeypatch):
    r = CASES[case]()
    whole, support = arc_map(r, with_support=True)
    monkeypatch.setattr(arcmap, "WHOLE_SAMPLES", 30_000)
    monkeypatch.setattr(arcmap, "BLOCK_SAMPLES", 30_000)
    parts, part_support = arc_map(r, with_support=True)
    assert len(whole.pixels) > 10_000
    np.testing.assert_array_equal(parts.pixels, whole.pixels)
    np.testing.assert_array_equal(parts.votes, whole.votes)
    np.testing.assert_array_equal(part_support, support)
    probe = np.r_[whole.centres()[::7], [[-50.0, -50.0], [1e4, 3.0]]]
    np.testing.assert_array_equal(parts.votes_at(probe), whole.votes_at(probe))


@pytest.mark.parametrize("kw", [{}, {"variant": "nms"}, {"tau": 3}, {"share": 0.8}])
def test_directional_in_blocks_is_directional_at_once(kw, monkeypatch):
    r = corridor_readings(8000)
    whole = directional(r, **kw)
    monkeypatch.setattr(arcmap, "WHOLE_SAMPLES", 30_000)
    monkeypatch.setattr(arcmap, "BLOCK_SAMPLES", 30_000)
    monkeypatch.setattr(dm, "BLOCK_SAMPLES", 30_000)
    np.testing.assert_array_equal(directional(r, **kw), whole)


def test_votes_by_lookup_and_by_search_agree():
    uam = arc_map(random_readings(2000, 2.0, 3))
    assert uam._dense is not None  # a compact map keeps its dense votes
    pts = np.random.default_rng(4).uniform(-4, 6, (5000, 2))
    by_lookup = uam.votes_at(pts)
    object.__setattr__(uam, "_dense", None)
    np.testing.assert_array_equal(by_lookup, uam.votes_at(pts))
    assert by_lookup.dtype == np.int64 and by_lookup.max() > 1


def test_the_sample_limit_is_an_option_named_in_the_message():
    r = corridor_readings(2000)
    with pytest.raises(ValueError, match=r"max_samples = 1e\+04.*--param max_samples=N"):
        directional(r, max_samples=1e4)
    with pytest.raises(ValueError, match="max_samples"):
        arc_map(r, max_samples=1e4)
    assert len(directional(r, max_samples=1e6)) == len(directional(r))


def test_a_window_longer_than_a_block_is_refused_as_an_absurd_delta():
    r = Readings([[0.0, 0.0]], [0.0], [1.0])
    with pytest.raises(ValueError, match="delta = 20000.0 m"):
        directional(r, delta=2e4, max_samples=1e12)


def test_blocks_do_not_depend_on_the_order_of_the_readings(small_blocks):
    r = corridor_readings(6000)
    perm = np.random.default_rng(5).permutation(len(r))
    rows = lambda P: P[np.lexsort(np.round(P, 9).T[::-1])]
    np.testing.assert_array_equal(rows(directional(r[perm])), rows(directional(r)))
    # ATM computes each crossing from the pair's first arc: equal to round-off
    np.testing.assert_allclose(rows(atm(r[perm])), rows(atm(r)), atol=1e-9)


@pytest.mark.parametrize("packed", [True, False])
def test_both_sorts_of_the_crossings_are_lexsort(packed):
    crossings = importlib.import_module("tofmap.mapping.crossings")
    rng = np.random.default_rng(6)
    arc, alpha = rng.integers(0, 300, 20_000), rng.uniform(-0.2, 0.2, 20_000)
    alpha[::3] = alpha[0]  # exact ties
    alpha[1::5] = np.nextafter(alpha[1::5], 1.0)  # closer than any quantum
    if packed:
        order = crossings.sort_by_arc(300, arc, alpha)
    else:
        order = crossings._sort_by_arc_indexed(300, arc, alpha, alpha.min(), alpha.max())
    ref = np.lexsort((alpha, arc))
    np.testing.assert_array_equal(arc[order], arc[ref])
    np.testing.assert_array_equal(alpha[order], alpha[ref])

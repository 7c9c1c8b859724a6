"""The held-out check (`tofmap.paper.heldout`): a block of seeds drawn when the test runs, never
used by the project, run through the documented model, and each conclusion's share on it set
against the share the project states (data/results_seeds.csv).

Slow (every experiment on 100 fresh seeds: about 10 minutes on two cores), so it runs only with
TOFMAP_HELDOUT=1: ``make heldout``. TOFMAP_HELDOUT_SEEDS sets the block's size.

Each conclusion's fresh share must fall inside the prediction interval of a block of that size.
With six conclusions, six 90 % intervals would miss somewhere in about a third of honest runs;
the test therefore asks each interval at level 1 - 0.10 / 6 (Bonferroni), so that a model that is
right fails the test in at most one run in ten. The table printed gives the 90 % intervals too.
"""
import os

import pytest

from tofmap.paper import heldout
from tofmap.paper.ensemble import load_ensemble
from tofmap.paper.intervals import LEVEL

pytestmark = pytest.mark.skipif(os.environ.get("TOFMAP_HELDOUT") != "1",
                                reason="slow: run by `make heldout` (TOFMAP_HELDOUT=1)")


def test_a_fresh_block_of_seeds_repeats_every_stated_share():
    n = int(os.environ.get("TOFMAP_HELDOUT_SEEDS", "100"))
    first, fresh, table = heldout.check(n)
    family = 1 - (1 - LEVEL) / len(table)
    wide = heldout.compare(load_ensemble(), fresh, family)
    print(f"\nfresh seeds {first}-{first + n - 1} of each experiment")
    print(table.to_string())
    print(f"at level {family:.3f} per conclusion (family-wise {LEVEL:.2f}):")
    print(wide.to_string())
    assert wide["inside"].all(), wide

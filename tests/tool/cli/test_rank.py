"""`tofmap rank`: several maps against one reference, each E_mean and E_median with its
bootstrap interval, metric and pixelised side by side, and whether the order is settled."""
import json

import numpy as np
import pandas as pd
import pytest

from tofmap import cli
from tofmap.cli.rank import ranking
from tofmap.criteria import compare


@pytest.fixture()
def maps(tmp_path):
    """A wall surveyed densely, and three maps of it: 1 cm, 1.2 cm and 5 cm off."""
    rng = np.random.default_rng(7)
    wall = np.column_stack([np.linspace(0, 3, 3001), np.zeros(3001)])
    pd.DataFrame(wall, columns=["x", "y"]).to_csv(tmp_path / "ref.csv", index=False)
    for name, off in (("near.csv", 0.01), ("close.csv", 0.012), ("far.csv", 0.05)):
        m = np.column_stack([rng.uniform(0, 3, 80), off + 0.003 * rng.standard_normal(80)])
        pd.DataFrame(m, columns=["x", "y"]).to_csv(tmp_path / name, index=False)
    return tmp_path


def test_rank_gives_every_value_with_intervals_and_orders_them(maps, capsys):
    args = [str(maps / "ref.csv")] + [str(maps / n) for n in ("far.csv", "near.csv", "close.csv")]
    assert cli.main(["rank", *args, "--bootstrap", "50", "--format", "json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["bootstrap"] == 50 and res["seed"] == 0 and res["tau"] == 0.05 and res["tau_px"] == 5
    by_name = {r["map"]: r for r in res["maps"]}
    far = by_name["far.csv"]
    exact = compare(pd.read_csv(maps / "far.csv").to_numpy(), pd.read_csv(maps / "ref.csv").to_numpy())
    assert far["metric"]["e_mean"] == pytest.approx(exact.e_mean, rel=1e-12)
    assert far["metric"]["mean_pq"] == pytest.approx(exact.mean_pq, rel=1e-12)
    for unit in ("metric", "pixels"):
        lo, hi = far[unit]["e_mean_interval"]
        assert lo < far[unit]["e_mean"] < hi
    order = res["rankings"]["metric:e_mean"]
    assert [r["map"] for r in order][-1] == "far.csv"
    assert order[-2]["overlaps_next"] is False          # far is apart from the others
    assert order[-1]["overlaps_next"] is None
    # the same seed, the same output
    assert cli.main(["rank", *args, "--bootstrap", "50", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out) == res


def test_rank_table_says_units_tau_b_and_overlaps(maps, capsys):
    args = [str(maps / "ref.csv"), str(maps / "near.csv"), str(maps / "close.csv")]
    assert cli.main(["rank", *args, "--bootstrap", "40", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "95% bootstrap, B = 40 resamples of both maps' points, seed 3" in out
    assert "F-score at tau = 0.05 file units = 5 px" in out
    assert "file units" in out and "px of 0.01" in out
    assert "ranked by E_mean (px):" in out and " ~ " in out  # 1 cm and 1.2 cm: not separated


def test_rank_refuses_what_it_cannot_do(maps, capsys):
    assert cli.main(["rank", str(maps / "ref.csv")]) == 2
    assert "give map files" in capsys.readouterr().err
    assert cli.main(["rank", str(maps / "ref.csv"), str(maps / "near.csv"), "--crop"]) == 2
    assert "--crop: needs the sonar readings" in capsys.readouterr().err
    assert cli.main(["rank", str(maps / "ref.csv"), str(maps / "near.csv"), "--level", "1"]) == 2


def test_ranking_marks_overlapping_neighbours():
    recs = [{"map": m, "u": {"k": v, "k_interval": [v - 0.5, v + 0.5]}} for m, v in (("a", 1.0), ("b", 1.8), ("c", 5.0))]
    assert [(r["map"], r["overlaps_next"]) for r in ranking(recs, "u", "k")] == [("a", True), ("b", False), ("c", None)]

"""Progress bars on every command that may run long: reading a bag, mapping, ranking with
bootstrap resamples, comparing, the seed ensemble. Drawn on a terminal only (stderr), gone
with --quiet, never on stdout, so --format json stays parseable."""
import io as stdio
import json
import sys

import pytest

from tests.helpers import run_on_terminal

pytest.importorskip("rosbags")
pytest.importorskip("tqdm")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A simulated Pioneer bag, its sonar log and its laser map."""
    from tofmap.paper.sim.synthbag import write_pioneer_bag

    folder = tmp_path_factory.mktemp("progress")
    write_pioneer_bag(folder / "pioneer.bag", seed=2, duration=6.0)
    return folder


def test_reading_a_bag_shows_its_messages_on_a_terminal(run):
    code, out, err = run_on_terminal("bag2log", "pioneer.bag", "--robot", "pioneer3dx", "--out",
                                     "run.yaml", cwd=run)
    assert code == 0 and "reading pioneer.bag" in err and "msg" in err
    assert "reading pioneer.bag" not in out and "transducers" in out
    code, out, err = run_on_terminal("bag2laser", "pioneer.bag", "--out", "laser.csv",
                                     "--laser-delay", "0", cwd=run)  # no delay search: quicker
    assert code == 0 and "reading pioneer.bag" in err
    code, out, err = run_on_terminal("bag2laser", "pioneer.bag", "--out", "laser2.csv",
                                     "--laser-delay", "0", "--quiet", cwd=run)
    assert code == 0 and "reading pioneer.bag" not in err and "laser2.csv" in out


@pytest.mark.parametrize("method, bar", [("directional", "DM windows"), ("atm", "ATM crossings")])
def test_mapping_shows_its_blocks_and_quiet_hides_them(run, method, bar):
    if not (run / "run.yaml").exists():
        test_reading_a_bag_shows_its_messages_on_a_terminal(run)
    code, out, err = run_on_terminal("map", "run.yaml", "--method", method, "--out", f"{method}.csv",
                                     cwd=run)
    assert code == 0 and bar in err and bar not in out
    code, out, err = run_on_terminal("map", "run.yaml", "--method", method, "--out",
                                     f"{method}_q.csv", "--quiet", cwd=run)
    assert code == 0 and bar not in err


def test_rank_and_compare_bars_never_reach_json(run):
    if not (run / "directional.csv").exists():
        test_mapping_shows_its_blocks_and_quiet_hides_them(run, "directional", "DM windows")
    code, out, err = run_on_terminal("rank", "laser.csv", "directional.csv", "--bootstrap", "20",
                                     "--format", "json", cwd=run)
    assert code == 0 and "bootstrap" in err and "resample" in err
    assert json.loads(out)  # stdout is the JSON alone
    code, out, err = run_on_terminal("compare", "directional.csv", "laser.csv", "--format", "json",
                                     cwd=run)
    assert code == 0 and "compare" in err and "step" in err and json.loads(out)["n_p"] > 0
    code, out, err = run_on_terminal("compare", "directional.csv", "laser.csv", "--format", "json",
                                     "--quiet", cwd=run)
    assert code == 0 and "step" not in err


class _Terminal(stdio.StringIO):
    def isatty(self):
        return True


def test_the_seed_ensemble_counts_its_runs_on_a_terminal_only(monkeypatch):
    from tofmap.paper import runs
    from tofmap.progress import silenced

    job = (runs.Model(), 1, 20081, {})
    screen = _Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    rows = runs.run_jobs([job], workers=1)
    assert len(rows) == 3 and "simulated runs" in screen.getvalue()
    quiet = _Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    with silenced():  # what --quiet does
        assert runs.run_jobs([job], workers=1).equals(rows)
    assert quiet.getvalue() == ""


def test_reproduce_s_ensemble_counts_its_runs_on_a_terminal(monkeypatch):
    from tofmap.paper import ensemble

    screen = _Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    rows, _ = ensemble.run_all(experiments=(1,), n_seeds=1, workers=1, ablation_seeds=0)
    assert len(rows) == 3 and "simulated runs" in screen.getvalue()

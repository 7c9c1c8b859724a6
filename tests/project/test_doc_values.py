"""The values docs/notation.md and docs/model.md quote are the code's: each quote below is found
exactly once in its document and equals the constant, formatted as the document writes it. A
document rewritten so that a quote is gone fails here too, until this list follows it."""
import importlib
import re

import numpy as np
import pytest

from tests.helpers import ROOT


def _hw():
    from tofmap import hardware
    return hardware


def _sonar():
    from tofmap.paper.sim.sonar_params import SonarParams
    return SonarParams()


def _late_bound():
    from tofmap.paper.sim import crosstalk
    return crosstalk.late_bound(_sonar())


def _dm():
    return importlib.import_module("tofmap.mapping.directional")  # the package exports the function


def _module(name):
    return importlib.import_module(name)


def _materials():
    from tofmap.paper.sim.materials import MATERIALS
    return MATERIALS


def _robot():
    from tofmap.paper.sim import robot
    return robot


#: (document, pattern with one group, the code's value, how the document writes it)
QUOTES = [
    # notation.md
    ("notation.md", r"resonance frequency of the Polaroid 6500, ([\d.]+) kHz", lambda: _hw().F0 / 1e3, "{:.1f}"),
    ("notation.md", r"aperture radius of the transducer, ([\d.]+) cm", lambda: _hw().A * 100, "{:.1f}"),
    ("notation.md", r"asin\(0\.61 c / \(a f0\)\) = ([\d.]+) deg", lambda: np.degrees(_hw().THETA0), "{:.1f}"),
    ("notation.md", r"air temperature \(([\d.]+) deg C assumed\)", lambda: _hw().T_ROOM, "{:.0f}"),
    ("notation.md", r"default (\d+) cm \[recon\] \| m \| \(not given\) \| `mapping\.directional\.DELTA`",
     lambda: _dm().DELTA * 100, "{:.0f}"),
    ("notation.md", r"tau = max\((\d+), [\d.]+ x the votes", lambda: _dm().TAU_MIN, "{}"),
    ("notation.md", r"tau = max\(\d+, ([\d.]+) x the votes", lambda: _dm().SHARE, "{}"),
    ("notation.md", r"a fixed tau = (\d+) \(the earlier rule\)", lambda: _dm().TAU, "{}"),
    ("notation.md", r"Default (relative): tau", lambda: _dm().RELATIVE, "{}"),
    ("notation.md", r"gamma_min \| ATM's transversality threshold: intersections crossing at less are "
                    r"dropped; default (\d+), (?:\d+) deg as a variant",
     lambda: np.degrees(_module("tofmap.mapping.atm").GAMMA_MIN), "{:.0f}"),
    ("notation.md", r"default \d+, (\d+) deg as a variant",
     lambda: np.degrees(_module("tofmap.mapping.atm").GAMMA_MIN_15), "{:.0f}"),
    ("notation.md", r"a 1 cm square \(Section 4\)|m \(paper: ([\d.]+)\) \| Section 4",
     lambda: _module("tofmap.facts").PIXEL_SIZE, "{}"),
    # model.md: the transducer and the ring
    ("model.md", r"\| resonance frequency f0 \| ([\d.]+) kHz", lambda: _hw().F0 / 1e3, "{:.1f}"),
    ("model.md", r"\| aperture radius a \| ([\d.]+) cm", lambda: _hw().A * 100, "{:.1f}"),
    ("model.md", r"\| ([\d.]+) deg at 20 C \|", lambda: np.degrees(_hw().THETA0), "{:.2f}"),
    ("model.md", r"\| ([\d.]+) m/s \| \[lit\] ideal-gas law", lambda: _hw().C, "{:.1f}"),
    ("model.md", r"\| transmitted burst \| (\d+) cycles", lambda: _hw().PULSE_CYCLES, "{}"),
    ("model.md", r"\| ring \| (\d+) transducers", lambda: _hw().NOMAD200_RING_SIZE, "{}"),
    ("model.md", r"\| ring \| \d+ transducers, ([\d.]+) deg apart", lambda: _hw().NOMAD200_RING[1], "{}"),
    ("model.md", r"\| ring radius \| ([\d.]+) m \|", lambda: _hw().NOMAD200_RING_RADIUS, "{}"),
    ("model.md", r"\| minimum range r_min \| ([\d.]+) m", lambda: _sonar().r_min, "{}"),
    ("model.md", r"\| listening window r_max \| ([\d.]+) m", lambda: _sonar().r_max, "{}"),
    # model.md: echoes and the detector
    ("model.md", r"`n_rays` = (\d+) across the main lobe", lambda: _sonar().n_rays, "{}"),
    ("model.md", r"`n_side_rays` = (\d+) across each", lambda: _sonar().n_side_rays, "{}"),
    ("model.md", r"up to `max_order` = (\d+) mirror reflections", lambda: _sonar().max_order, "{}"),
    ("model.md", r"\| focusing limit \| ([\d.]+) \|", lambda: _sonar().focus_limit, "{:g}"),
    ("model.md", r"\| air absorption alpha \| ([\d.]+) dB/m", lambda: _sonar().absorption_db_per_m, "{}"),
    ("model.md", r"\| detection threshold \| 10\^\(-1\.6 x 2 x 10\.7 / 20\) = ([\d.]+)",
     lambda: _sonar().threshold, "{:.4f}"),
    ("model.md", r"rated range of ([\d.]+) m \(35 ft", lambda: _hw().RATED_RANGE, "{}"),
    ("model.md", r"\| edge diffraction \| ([\d.]+) at 1 m", lambda: _sonar().edge_gain, "{}"),
    ("model.md", r"one burst length, 16 / f0 = (\d+) us", lambda: _sonar().rise_time * 1e6, "{:.0f}"),
    ("model.md", r"\| timing noise \| 1 / \(4 f0\) = ([\d.]+) us", lambda: _sonar().timing_noise * 1e6, "{:.1f}"),
    ("model.md", r"\| crosstalk \| sequential: the ring fires one transducer every (\d+) ms",
     lambda: _sonar().firing_interval * 1e3, "{:.0f}"),
    ("model.md", r"every \d+ ms in the order ([\d, ]+); an echo", lambda: ", ".join(map(str, _sonar().firing_order)),
     "{}"),
    ("model.md", r"`crosstalk\.late_bound`\) is ([\d.]+) dB below the threshold at 60 ms and 1\.6 dB/m",
     lambda: -20 * np.log10(_late_bound() / _sonar().threshold), "{:.1f}"),
    ("model.md", r"\| noise triggers \| Poisson in time, ([\d.]+) per second", lambda: _sonar().trigger_rate, "{}"),
    ("model.md", r"range-scale error of a run \| sd ([\d.]+) %",
     lambda: _module("tofmap.paper.experiments").RANGE_SCALE_SD * 100, "{}"),
    # model.md: the materials
    ("model.md", r"\| painted wall \(plaster\) \| [\d.]+ \| \d+ deg \| ([\d.]+) mm",
     lambda: _materials()["painted_wall"].roughness * 1e3, "{:.2f}"),
    ("model.md", r"\| smooth wood \(varnished\) \| [\d.]+ \| \d+ deg \| ([\d.]+) mm",
     lambda: _materials()["smooth_wood"].roughness * 1e3, "{:.2f}"),
    ("model.md", r"\| thin cardboard \| [\d.]+ \| \d+ deg \| ([\d.]+) mm",
     lambda: _materials()["cardboard"].roughness * 1e3, "{:.2f}"),
    ("model.md", r"\| painted wall \(plaster\) \| ([\d.]+) \|", lambda: _materials()["painted_wall"].reflectance,
     "{}"),
    # model.md: the methods
    ("model.md", r"\| DM margin delta \| (\d+) cm", lambda: _dm().DELTA * 100, "{:.0f}"),
    ("model.md", r"the best-supported pixel anywhere on the reading's own arc, and at least (\d+)",
     lambda: _dm().TAU_MIN, "{}"),
    ("model.md", r"fixed tau = (\d+) selectable", lambda: _dm().TAU, "{}"),
    ("model.md", r"\| laser field of view \| (\d+) deg",
     lambda: _module("tofmap.paper.sim.laser").LaserParams().fov_deg, "{:.0f}"),
    ("model.md", r"rule-based wall following, fixed distance, front three feed the controller \| \[paper\]; "
                 r"rules \[recon\] `robot\.WallFollowParams` \(([\d.]+) m",
     lambda: _robot().WallFollowParams().distance, "{}"),
]


def _doc(name: str) -> str:
    return (ROOT / "docs" / name).read_text(encoding="utf-8")


@pytest.mark.parametrize("doc, pattern, value, fmt", QUOTES, ids=[f"{q[0]}:{q[1][:40]}" for q in QUOTES])
def test_the_document_quotes_the_codes_value(doc, pattern, value, fmt):
    found = [m for m in re.findall(pattern, _doc(doc)) if m]
    assert len(found) == 1, f"{doc}: the quote {pattern!r} is found {len(found)} times"
    assert found[0] == fmt.format(value()), f"{doc} says {found[0]}, the code {fmt.format(value())}"


def test_a_changed_value_would_fail():
    """The check compares text with the code's value: a document quoting 12.5 deg for theta0
    is caught."""
    doc, pattern, value, fmt = QUOTES[2]
    wrong = _doc(doc).replace("= 12.2 deg", "= 12.5 deg")
    assert re.findall(pattern, wrong) != [fmt.format(value())]

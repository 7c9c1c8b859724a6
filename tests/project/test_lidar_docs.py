"""The complete example of docs/lidar.md (the README's LiDAR section in detail) runs as written,
in a temporary folder, and its in-memory and tiled criteria agree."""
import os
import re

import numpy as np

from tests.helpers import ROOT

DOC = ROOT / "docs" / "lidar.md"


def test_lidar_example_runs(tmp_path, capsys):
    code = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope = {}
        exec(compile(code, str(DOC), "exec"), scope)
    finally:
        os.chdir(here)
    e, t = scope["e"], scope["t"]
    assert (tmp_path / "slam.pcd").is_file() and (tmp_path / "survey.laz").is_file()
    assert e.hausdorff == t.hausdorff and e.e_median == t.e_median and t.tiles > 1
    assert np.isclose(e.e_mean, t.e_mean, rtol=1e-12, atol=0)
    assert capsys.readouterr().out.strip().endswith("True")

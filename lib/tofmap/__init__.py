"""tofmap: objective error criteria for point maps, after B. Barshan, "Objective Error
Criterion for Evaluation of Mapping Accuracy Based on Sensor Time-of-Flight Measurements",
Sensors 2008, 8, 8248-8261.

Data flow, one module per step (see README):

    scene + robot motion --sonar--> Readings --methods--> map points (m)
        --grid.pixelize--> pixels --metrics.compare--> MapErrors
    scene + robot motion --laser--> reference points (m) --grid.pixelize--> pixels

Submodules are imported on first use (`tofmap.metrics`, `tofmap.sonar`, ...), so
`import tofmap` stays fast.
"""
from importlib import import_module

from .readings import Readings

__version__ = "0.1.0"

_SUBMODULES = {"metrics", "grid", "plots", "paths", "validation", "readings", "beam", "scene",
               "sonar", "laser", "robot", "experiments", "arcs", "methods", "align", "io",
               "sonarlog", "fitting", "studies", "cli", "views", "evaluation", "results"}


def __getattr__(name):
    if name in _SUBMODULES:
        return import_module(f".{name}", __name__)
    raise AttributeError(f"module 'tofmap' has no attribute {name!r}")


__all__ = ["Readings", "__version__"]

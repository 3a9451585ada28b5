"""sphpy: a fast, validated SPH liquid simulator with a C++17/Eigen core."""

import os
from importlib.metadata import PackageNotFoundError, version

# OpenMP threads that spin while waiting hold their core, which starves any
# other busy process on the machine and, with it, the solver's own threads
# (docs/performance.md has the side-by-side figures). Set before the core
# (and libgomp) loads; an explicit OMP_WAIT_POLICY in the environment wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from sphpy import _core
from sphpy._core import CubicSpline2 as CubicSpline
from sphpy._core import CubicSpline3
from sphpy.errors import SimulationUnstable, StabilityWarning
from sphpy.io import run as run_scene
from sphpy.scenes import Scene, SceneError, course_scene
from sphpy.scenes import load as load_scene
from sphpy.simulation import Parameters, Simulation

try:
    __version__ = version("sphpy")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without metadata
    __version__ = _core.__version__

__all__ = [
    "CubicSpline",
    "CubicSpline3",
    "Parameters",
    "Simulation",
    "SimulationUnstable",
    "StabilityWarning",
    "course_scene",
    "Scene",
    "SceneError",
    "load_scene",
    "run_scene",
    "__version__",
]

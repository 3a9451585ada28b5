"""sphpy: a fast, validated SPH liquid simulator with a C++17/Eigen core."""

import os
from importlib.metadata import PackageNotFoundError, version

# OpenMP threads that spin while waiting hold their core: with two threads
# on two cores and another process busy, 100k particles stepped at 0.94 M
# fluid-particle-steps/s spinning against 3.7 M waiting passively (measured
# side by side on this project's 2-core machine). Set before the core (and libgomp) loads; an explicit
# OMP_WAIT_POLICY in the environment wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from sphpy import _core
from sphpy._core import CubicSpline2 as CubicSpline
from sphpy._core import CubicSpline3
from sphpy.errors import SimulationUnstable, StabilityWarning
from sphpy.runner import run as run_scene
from sphpy.scene import Scene, SceneError
from sphpy.scene import load as load_scene
from sphpy.scenes import course_scene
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

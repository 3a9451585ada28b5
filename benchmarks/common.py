"""What the benchmarks share: the dam-break column they time, the machine line, peak memory, child runs.

The scene is the course's (h = dx = 0.5 m, eta = 0.01 so c0 = 980 m/s,
gamma = 7, nu = 0.08, dt = 5e-4 s, push-back walls) scaled up: a square
water column in the corner of a tank three columns wide and two high.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import platform
import resource
import subprocess
import time

DX = 0.5  # particle spacing and smoothing length h [m]
DT = 5e-4  # the course's fixed step [s]
STIFFNESS = 1000.0 * (9.8 / 0.01) ** 2 / 7.0  # Tait's k = rho0 c0^2 / gamma [Pa], c0 = |g| / eta


def rss_bytes() -> int:
    """Peak resident memory of this process [bytes] (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def core_fingerprint() -> str:
    """The sphpy core a run measures: a hash of its file's bytes and its modification time."""
    path = importlib.util.find_spec("sphpy._core").origin
    with open(path, "rb") as fh:
        digest = hashlib.sha256(fh.read()).hexdigest()[:12]
    return f"sphpy._core {digest} ({time.strftime('%Y-%m-%d %H:%M', time.gmtime(os.path.getmtime(path)))} UTC)"


def machine() -> str:
    """The processor, its cores and the Python version, for a benchmark's header line."""
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def tank(side: float, dimension: int = 2) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The domain around a column `side` metres wide: three columns wide and two high (and one deep in 3D)."""
    if dimension == 2:
        return (0.0, 0.0), (3 * side + 1, 2 * side + 1)
    return (0.0, 0.0, 0.0), (3 * side + 1, 2 * side + 1, side + 0.5)


def column(side: float, dimension: int = 2):
    """A square (cube) column `side` metres wide at spacing DX, its first particle half a spacing in
    from 0.25 m, and its tank: (fluid, domain)."""
    from sphpy.geometry import sampling

    lo = (0.25,) * dimension
    return sampling.box(lo, tuple(x + side for x in lo), DX), tank(side, dimension)


def square_side(n: int) -> float:
    """Side of a square column of about n particles: the nearest whole number of spacings to sqrt(n)."""
    return round(math.sqrt(n)) * DX


def child(cmd: list, env: dict, *, tries: int = 2, timeout: float | None = None) -> str:
    """Run one measurement in a fresh process and return its stdout; tried again after a pause
    (a core being rebuilt beside the run can fail an import)."""
    for attempt in range(1, tries + 1):
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
        if proc.returncode == 0:
            return proc.stdout
        if attempt < tries:
            time.sleep(10)
    raise RuntimeError(f"{' '.join(map(str, cmd[1:]))} failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}")


#: The dam-break runs sample the compression every SAMPLE steps (untimed) and stop after MAX_WALL seconds.
SAMPLE = 20
MAX_WALL = float(os.environ.get("SPHPY_PEERS_MAX_WALL", "300"))


def run_row(n_fluid: int, simulated: float, wall: float, steps: int, worst: float, worst99: float, complete: bool):
    """A dam-break run's result: simulated seconds per wall second, steps per second, the largest compressions."""
    return {
        "n_fluid": n_fluid,
        "simulated": simulated,
        "wall": wall,
        "steps": steps,
        "sim_per_wall": simulated / wall,
        "rate": n_fluid * steps / wall,
        "dt": simulated / steps,
        "compression": worst,
        "compression_p99": worst99,
        "complete": complete,
    }

"""Numerical stability, measured from Python: the dam break's stability map,
the extreme cases' table and the pressure clamp's effect.

- stability_map(): the dam break run at each fixed dt (x) and stiffness eta
  (y): each cell stable, or unstable with the health check that fired, and
  beside it an adaptive run per eta, with its cost. The acoustic limit
  dt = cfl h / c0 = cfl h eta / |g| is the line such a map should follow.
- extreme_cases(): the stiff and extreme cases of the stability issue (the
  C++ table of cpp/tests/test_extreme.cpp, from Python), each with fixed and
  adaptive steps; each ends "stable", "unstable (<check> at step n)", or,
  for the empty fluid set, "error: <the ValueError>".
- clamp_study(): the hydrostatic tank and the dam break with and without
  the p >= 0 clamp: their errors, and particle clumping (sphpy.metrics.clumping).

Every run is a top-level function of a small spec, so the lists go through
any concurrent.futures.Executor like the study's runs.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, replace

import numpy as np

from sphpy.errors import SimulationUnstable, StabilityWarning
from sphpy.geometry import sampling
from sphpy.scenes import COURSE_DOMAIN
from sphpy.simulation import Parameters, Simulation
from sphpy.validation import dam_break, hydrostatic

G = 9.8
#: The map's dam break: a column 0.5 x 1 m in a 2.5 x 1.5 m tank, h = 0.05 m
#: (200 particles), run for MAP_END s (the collapse and the first surge).
MAP_A = 0.5
MAP_H = 0.05
MAP_END = 0.2
MAP_ETAS = (0.1, 0.03, 0.01, 0.003, 0.001, 0.0003, 0.0001)
MAP_DTS = (1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
QUICK_ETAS = (0.1, 0.01, 0.001, 0.0001)
QUICK_DTS = (1e-5, 1e-4, 1e-3, 1e-2)


def _dam_break(eta: float, dt, *, h: float = MAP_H, clamp: bool = True, nu: float = 0.01, end: float = MAP_END):
    fluid = sampling.box((0.0, 0.0), (MAP_A, 2 * MAP_A), h)
    params = Parameters(h=h, g=(0.0, -G), nu=nu, eta=eta, dt=dt, clamp_pressure=clamp)
    return Simulation(fluid, domain=((0.0, 0.0), (5 * MAP_A, 3 * MAP_A)), params=params, walls=True, threads=1)


@dataclass(frozen=True)
class MapCell:
    eta: float
    dt: float | str  # a number, or "adaptive"
    end: float = MAP_END


def run_cell(cell: MapCell) -> dict:
    """One dam break of the map: outcome, steps, stepping seconds."""
    with warnings.catch_warnings():  # the map runs past the acoustic limit on purpose
        warnings.simplefilter("ignore", StabilityWarning)
        sim = _dam_break(cell.eta, cell.dt, end=cell.end)
    t0 = time.perf_counter()
    outcome, check = "stable", ""
    try:
        sim.run(until=cell.end)
    except SimulationUnstable as err:
        outcome, check = "unstable", err.check
    wall = time.perf_counter() - t0
    return {
        "eta": cell.eta,
        "dt": cell.dt,
        "c0": G / cell.eta,
        "outcome": outcome,
        "check": check,
        "steps": sim.steps,
        "time": sim.time,
        "wall_s": wall,
        "acoustic_dt": sim.params.cfl * MAP_H * cell.eta / G,
    }


def stability_map(*, quick: bool, executor=None) -> list[dict]:
    """Every (eta, fixed dt) cell and one adaptive run per eta, through `executor` (or in this process)."""
    etas, dts = (QUICK_ETAS, QUICK_DTS) if quick else (MAP_ETAS, MAP_DTS)
    cells = [MapCell(e, dt) for e in etas for dt in dts] + [MapCell(e, "adaptive") for e in etas]
    return _map(run_cell, cells, executor)


def _map(fn, items, executor):
    if executor is None:
        return [fn(i) for i in items]
    return [f.result() for f in [executor.submit(fn, i) for i in items]]


# --- extreme cases ------------------------------------------------------------------


def _course_block(h=0.5, lo=(0.0, 0.0), hi=(8.0, 8.0)):
    return sampling.box(lo, hi, h)


@dataclass(frozen=True)
class Extreme:
    """One extreme case: a name, parameter changes from the course's, a fluid, a domain, steps."""

    name: str
    params: tuple = ()  # (field, value) pairs over the course's Parameters
    fluid: str = "block"  # a key of _FLUIDS
    domain: tuple = COURSE_DOMAIN
    steps: int = 300


def _fluid(kind: str, h: float) -> np.ndarray:
    if kind == "block":
        return _course_block(h)
    if kind == "packed":  # particles at half the spacing: 4x the mass in the block
        return _course_block(h / 2, (1.0, 1.0), (5.0, 5.0))
    if kind == "coincident":  # pairs of particles on top of one another
        block = _course_block(h, (1.0, 1.0), (5.0, 5.0))
        return np.concatenate([block, block])
    if kind == "cell-edges":  # exactly on neighbour-cell edges (cells 2h wide) and on the walls' lines
        xs = np.arange(0.5 * h, 8.0, 2 * h)
        grid = np.array([(x, y) for x in np.arange(2 * h, 8.0, 2 * h) for y in np.arange(2 * h, 8.0, 2 * h)])
        wall_line = np.column_stack([xs, np.full_like(xs, 0.5 * h)])  # on the push-back wall y = h/2
        return np.concatenate([grid, wall_line]).astype(np.float32)
    if kind == "impact":  # a thin pool and a drop 25 m above it
        pool = sampling.box((0.25, 0.25), (47.75, 1.25), h)
        drop = sampling.box((22.0, 28.0), (26.0, 31.5), h)
        return np.concatenate([pool, drop])
    if kind == "deep":  # a column 4x the course's 16 m
        return sampling.box((0.0, 0.0), (4.0, 64.0), h)
    if kind == "tiny-h":
        return sampling.box((0.0, 0.0), (0.6, 0.6), h)
    if kind == "huge-h":
        return np.array([(12.0, 12.0), (20.0, 12.0)], np.float32)
    if kind == "single":
        return np.array([(24.0, 16.0)], np.float32)
    if kind == "empty":
        return np.empty((0, 2), np.float32)
    raise ValueError(f"fluid kind {kind!r}")


#: The stability issue's extreme cases (small versions, as cpp/tests/test_extreme.cpp).
EXTREMES = (
    Extreme("eta = 0.1", (("eta", 0.1),)),
    Extreme("eta = 0.01 (course)"),
    Extreme("eta = 0.001", (("eta", 0.001),)),
    Extreme("eta = 0.0001", (("eta", 0.0001),)),
    Extreme("gamma = 1", (("gamma", 1.0),)),
    Extreme("dt = 1e-5", (("dt", 1e-5),)),
    Extreme("dt = 1e-4", (("dt", 1e-4),)),
    Extreme("dt = 1e-3", (("dt", 1e-3),)),
    Extreme("dt = 1e-2", (("dt", 1e-2),)),
    Extreme("fast impact (25 m drop)", (), "impact", steps=3000),
    Extreme("deep water (64 m column)", (), "deep", ((0.0, 0.0), (48.0, 80.0))),
    Extreme("nu = 0", (("nu", 0.0),)),
    Extreme("nu = 500", (("nu", 500.0),)),
    Extreme("packed at h/2", (), "packed"),
    Extreme("coincident pairs", (), "coincident"),
    Extreme("on cell edges and wall", (), "cell-edges"),
    Extreme("tiny h = 0.02", (("h", 0.02), ("dt", 5e-6)), "tiny-h", ((0.0, 0.0), (4.0, 4.0)), 100),
    Extreme("huge h = 6", (("h", 6.0),), "huge-h"),
    Extreme("single particle", (), "single", steps=2000),
    Extreme("empty fluid set", (), "empty"),
)


def run_extreme(spec: tuple[Extreme, bool]) -> dict:
    """One extreme case with fixed (adaptive=False) or adaptive steps: its outcome."""
    case, adaptive = spec
    params = replace(Parameters(), **dict(case.params))
    if adaptive:
        params = replace(params, dt="adaptive")
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            sim = Simulation(_fluid(case.fluid, params.h), domain=case.domain, params=params, walls=True, threads=1)
        sim.step(case.steps)
        outcome = "stable"
        finite = bool(np.all(np.isfinite(sim.positions)) and np.all(np.isfinite(sim.velocities)))
        steps, t = sim.steps, sim.time
    except SimulationUnstable as err:
        outcome = f"unstable ({err.check} at step {err.step})"
        finite = bool(np.all(np.isfinite(sim.positions)) and np.all(np.isfinite(sim.velocities)))
        steps, t = sim.steps, sim.time
    except ValueError as err:
        outcome, finite, steps, t = f"error: {str(err).split(';')[0][:60]}", True, 0, 0.0
    return {
        "case": case.name,
        "adaptive": adaptive,
        "outcome": outcome,
        "finite": finite,
        "steps": steps,
        "time": t,
        "wall_s": time.perf_counter() - t0,
    }


def extreme_cases(*, executor=None) -> list[dict]:
    """Every extreme case with fixed and adaptive steps."""
    return _map(run_extreme, [(c, a) for c in EXTREMES for a in (False, True)], executor)


# --- the pressure clamp ------------------------------------------------------------


def run_clamp(spec: tuple[str, bool]) -> dict:
    """One run of clamp_study(): ("hydrostatic" or "dam-break", clamp) at the quick study's finest h, fixed dt."""
    case_name, clamp = spec
    case = {"hydrostatic": hydrostatic, "dam-break": dam_break}[case_name]
    h = case.resolutions(True)[-1]
    result = case.run(h, "fixed", clamp_pressure=clamp)
    target = getattr(case, "TARGET_ERROR", None)
    return {
        "case": case_name,
        "clamp": clamp,
        "h": h,
        "error": result.error,
        "target_error": result.errors.get(target, result.error) if target else result.error,
        "clumping": result.errors.get("clumping", math.nan),
        "status": result.status,
    }


def clamp_study(*, executor=None) -> list[dict]:
    """The hydrostatic tank and the dam break, with and without the p >= 0 clamp."""
    return _map(run_clamp, [(c, k) for c in ("hydrostatic", "dam-break") for k in (True, False)], executor)

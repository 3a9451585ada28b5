"""Errors against reference solutions: the hydrostatic tank and the dam break.

Both errors are signed and relative, (SPH - reference) / reference, so a
positive value means the simulation is above (ahead of) the reference. They
are plain functions of the fluid's state, tested on synthetic data with a
known answer (tests/test_reference.py); evaluator() binds one to a scene.

Hydrostatic tank. At rest, the pressure at height y above the floor of a
column of depth H is p = rho0 |g| (H - y). H is the depth the fluid has at
rest density: its area at rest, n h^2 (each particle stands for h^2), over
the tank's width (in 3D: n h^3 over the floor's area); the weight of the column, and so the bottom pressure, does
not change as the fluid compresses. The SPH value is the mean pressure of the
bottom fluid layer (particles less than h above the floor); it is compared
with rho0 |g| (H - y_b) at that layer's mean height y_b, because the layer's
centres sit half a spacing above the floor (comparing with rho0 |g| H would
build in an error of h / 2H).

Dam break (Martin & Moyce 1952). A column of width a and height 2a against
the left wall, released at t = 0. The nondimensional front Z = x_front / a
against T = t sqrt(2 |g| / a), x measured from the wall behind the column.
The SPH front is the rightmost fluid particle plus half a spacing (its share
of the fluid reaches that far, so Z = 1 at t = 0). The reference is the
measured (T, Z) data, linearly interpolated. The error is reported for
1 <= T <= 3.3 only, and is NaN elsewhere: before T = 1 the experiment's gate
holds the measured front back (validation.md), and after T = 3.3 the data
leave the 4a tank the geometry asks for.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: Martin & Moyce (1952), "An experimental study of the collapse of liquid
#: columns on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244:
#: surge-front position Z = x/a against T = t sqrt(2g/a), n^2 = 2, a = 2.25 in.
MARTIN_MOYCE_1952 = np.array(
    [
        (0.832, 1.217),
        (1.219, 1.474),
        (1.997, 2.292),
        (2.547, 2.995),
        (3.345, 4.134),
        (4.034, 4.944),
        (4.418, 5.881),
        (5.091, 6.980),
        (5.685, 7.945),
        (6.306, 8.966),
        (6.822, 9.986),
        (7.439, 10.963),
        (8.031, 11.977),
        (8.633, 13.005),
        (9.237, 13.970),
    ]
)

#: The T window where the dam-break error is reported (see the module docstring).
DAM_BREAK_WINDOW = (1.0, 3.3)

KINDS = ("hydrostatic", "dam-break")


def hydrostatic_depth(n_fluid: int, h: float, width: float, dimension: int = 2) -> float:
    """Depth [m] of n_fluid particles of area h^2 (volume h^3 in 3D) at rest density.

    width: the tank's inner width [m] in 2D, its floor area [m^2] in 3D.
    """
    return n_fluid * h**dimension / width


def hydrostatic_error(
    positions, pressures, *, rho0: float, g: float, floor: float, width: float, h: float, dimension: int = 2
) -> float:
    """Signed relative error of the bottom layer's mean pressure against rho0 |g| (H - y_b).

    positions: (N, D) fluid positions [m], y up; pressures: (N,) fluid pressures [Pa];
    g: |g| [m/s^2]; floor: height of the tank's floor [m]; width: the tank's
    inner width [m] (2D) or floor area [m^2] (3D); h: particle spacing [m];
    dimension: 2 or 3. NaN when no particle is within h of the floor.
    """
    x = np.asarray(positions, dtype=np.float64)
    p = np.asarray(pressures, dtype=np.float64)
    bottom = x[:, 1] < floor + h
    if not np.any(bottom):
        return math.nan
    depth = hydrostatic_depth(len(x), h, width, dimension)
    y_b = float(x[bottom, 1].mean()) - floor
    expected = rho0 * g * (depth - y_b)
    return float(p[bottom].mean()) / expected - 1.0


def martin_moyce_front(T):
    """Martin & Moyce's front Z at nondimensional times T (linear interpolation).

    NaN outside the measured range [0.832, 9.237].
    """
    T = np.asarray(T, dtype=np.float64)
    data = MARTIN_MOYCE_1952
    z = np.interp(T, data[:, 0], data[:, 1])
    return np.where((T >= data[0, 0]) & (T <= data[-1, 0]), z, np.nan)


def dam_break_time(t: float, *, a: float, g: float) -> float:
    """Nondimensional time T = t sqrt(2 |g| / a)."""
    return t * math.sqrt(2.0 * g / a)


def dam_break_front(positions, *, wall: float, h: float) -> float:
    """Front position x_front [m]: rightmost fluid particle + h/2, from the wall at x = wall."""
    x = np.asarray(positions, dtype=np.float64)
    return float(x[:, 0].max()) + 0.5 * h - wall


def dam_break_error(t: float, positions, *, a: float, g: float, wall: float, h: float) -> float:
    """Signed relative error of Z = x_front / a against Martin & Moyce at time t [s].

    NaN outside DAM_BREAK_WINDOW (1 <= T <= 3.3).
    """
    T = dam_break_time(t, a=a, g=g)
    lo, hi = DAM_BREAK_WINDOW
    if not lo <= T <= hi:
        return math.nan
    z_ref = float(martin_moyce_front(T))
    z = dam_break_front(positions, wall=wall, h=h) / a
    return z / z_ref - 1.0


def evaluator(
    kind: str, *, fluid_lo, fluid_hi, h: float, rho0: float, g: float, a: float | None = None
) -> Callable[[object], float]:
    """A function sim -> error for a scene's reference.

    kind: "hydrostatic" or "dam-break"; fluid_lo, fluid_hi: corners of the
    region the fluid may occupy (the inside of the tank) [m], 2 or 3
    coordinates (y up; the dam break runs along x); h, rho0, g
    (|g|): the scene's physics; a: the dam-break column width [m].
    """
    lo = np.asarray(fluid_lo, dtype=np.float64)
    hi = np.asarray(fluid_hi, dtype=np.float64)
    if kind == "hydrostatic":
        extent = hi - lo
        floor_size = float(extent[0] * (extent[2] if lo.size == 3 else 1.0))  # width, or the floor's area

        def hydrostatic(sim) -> float:
            n = sim.n_fluid
            return hydrostatic_error(
                sim.positions[:n],
                sim.pressures[:n],
                rho0=rho0,
                g=g,
                floor=float(lo[1]),
                width=floor_size,
                h=h,
                dimension=lo.size,
            )

        return hydrostatic
    if kind == "dam-break":
        if a is None:
            raise ValueError("dam-break reference: the column width a is needed")

        def dam_break(sim) -> float:
            return dam_break_error(sim.time, sim.positions[: sim.n_fluid], a=a, g=g, wall=float(lo[0]), h=h)

        return dam_break
    raise ValueError(f"kind = {kind!r}: unknown reference (known: {', '.join(KINDS)})")

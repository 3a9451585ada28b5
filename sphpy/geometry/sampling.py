"""Particle sampling of simple shapes, at the particle spacing h.

A shape of extent L along an axis holds round(L / h) particles along it, the
first at half a spacing from the edge, so that blocks placed side by side
tile without gaps or overlaps (the course samples each unit cell with
2 x 2 particles at 0.25 and 0.75 this way).
"""

from __future__ import annotations

import numpy as np

#: More particles than this in one shape is almost always a typo in the
#: spacing, and would exhaust memory before any solver could say so.
MAX_PARTICLES = 100_000_000


def box(lo, hi, spacing: float) -> np.ndarray:
    """Positions filling the axis-aligned box [lo, hi] on a square lattice.

    Returns a C-contiguous (N, D) float32 array, N = prod(round((hi - lo) / spacing)).
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if lo.shape != hi.shape or lo.ndim != 1:
        raise ValueError(f"box: lo and hi must be points of one dimension, got {lo.tolist()} and {hi.tolist()}")
    if not (spacing > 0 and np.isfinite(spacing)):
        raise ValueError(f"spacing = {spacing}: must be positive and finite")
    if np.any(hi < lo):
        raise ValueError(f"box: hi {hi.tolist()} lies below lo {lo.tolist()}")
    counts = np.rint((hi - lo) / spacing)
    if float(np.prod(counts)) > MAX_PARTICLES:
        raise ValueError(
            f"spacing = {spacing}: the box {lo.tolist()}-{hi.tolist()} would hold "
            f"{float(np.prod(counts)):.3g} particles (limit {MAX_PARTICLES:.0e}); increase h"
        )
    counts = counts.astype(np.int64)
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * spacing for a in range(lo.size)]
    grid = np.meshgrid(*axes, indexing="xy")
    return np.ascontiguousarray(np.stack([g.ravel() for g in grid], axis=1), dtype=np.float32)


def circle(center, radius: float, spacing: float) -> np.ndarray:
    """Positions filling the disc |x - center| < radius on a square lattice.

    The lattice is offset half a spacing from the centre, so the sample is
    mirror-symmetric about both axes through the centre, and holds about
    pi r^2 / h^2 particles: each particle stands for h^2 of fluid, as in box().
    Returns a C-contiguous (N, 2) float32 array.
    """
    return _ball("circle", 2, center, radius, spacing)


def sphere(center, radius: float, spacing: float) -> np.ndarray:
    """Positions filling the ball |x - center| < radius on a cubic lattice.

    The 3D circle(): the lattice is offset half a spacing from the centre
    along each axis, so the sample is mirror-symmetric about the three planes
    through the centre, and holds about 4/3 pi r^3 / h^3 particles (each
    stands for h^3 of fluid). Returns a C-contiguous (N, 3) float32 array.
    """
    return _ball("sphere", 3, center, radius, spacing)


def _ball(name: str, dim: int, center, radius: float, spacing: float) -> np.ndarray:
    c = np.asarray(center, dtype=np.float64)
    if c.shape != (dim,):
        raise ValueError(f"{name}: center must be a {dim}D point, got {c.tolist()}")
    if not (spacing > 0 and np.isfinite(spacing)):
        raise ValueError(f"spacing = {spacing}: must be positive and finite")
    if not (radius > 0 and np.isfinite(radius)):
        raise ValueError(f"radius = {radius}: must be positive and finite")
    n = int(np.ceil(radius / spacing))
    volume = np.pi * radius**2 if dim == 2 else 4.0 / 3.0 * np.pi * radius**3
    if float(volume / spacing**dim) > MAX_PARTICLES:
        raise ValueError(
            f"spacing = {spacing}: a {name} of radius {radius} would hold more than "
            f"{MAX_PARTICLES:.0e} particles; increase h"
        )
    offsets = (np.arange(-n, n) + 0.5) * spacing
    d = np.stack([g.ravel() for g in np.meshgrid(*([offsets] * dim), indexing="xy")], axis=1)
    inside = np.sum(d * d, axis=1) < radius * radius
    return np.ascontiguousarray(c + d[inside], dtype=np.float32)


#: Wall sides a tank can have, in the order tank() samples them: bottom and
#: top are y (the floor and the lid), left and right x, and in 3D back and
#: front z (back at the lower z; a side view looks from +z, so front is nearest).
SIDES = ("bottom", "top", "left", "right")
SIDES_3D = SIDES + ("back", "front")
#: The sides a tank has unless told: an open top.
DEFAULT_SIDES = {2: ("bottom", "left", "right"), 3: ("bottom", "left", "right", "back", "front")}

#: Layers of boundary particles a wall needs at spacing h. A fluid particle
#: resting half a spacing from the wall reaches 1.5 h into it (support 2h),
#: which two layers cover; the third keeps the support covered for a particle
#: that has been pushed up to one more spacing into the wall.
DEFAULT_WALL_LAYERS = 3

#: (axis, which end) of each side: 0 the lower end, 1 the upper.
_SIDE_AXIS = {"left": (0, 0), "right": (0, 1), "bottom": (1, 0), "top": (1, 1), "back": (2, 0), "front": (2, 1)}


def tank(
    lo, hi, spacing: float, layers: int = DEFAULT_WALL_LAYERS, sides=("bottom", "left", "right")
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Boundary-particle walls of a rectangular (2D) or cuboid (3D) tank filling the box [lo, hi].

    Each side in `sides` ("bottom", "top", "left", "right", and in 3D "back",
    "front") becomes a wall `layers` particles thick at the given spacing,
    lying inside [lo, hi] against that face; edges and corners where walls
    meet are filled once. The fluid region is [lo, hi] less the walls.

    Returns (walls, (inner_lo, inner_hi)): a C-contiguous (M, D) float32
    array of wall positions, and the corners of the fluid region.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if lo.shape != hi.shape or lo.shape not in ((2,), (3,)):
        raise ValueError(f"tank: lo and hi must be 2D or 3D points, got {lo.tolist()} and {hi.tolist()}")
    dim = lo.size
    known = SIDES if dim == 2 else SIDES_3D
    if not (spacing > 0 and np.isfinite(spacing)):
        raise ValueError(f"spacing = {spacing}: must be positive and finite")
    if isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or layers < 1:
        raise ValueError(f"layers = {layers!r}: must be a whole number >= 1")
    unknown = [s for s in sides if s not in known]
    if unknown:
        raise ValueError(f"sides = {list(sides)}: unknown side {unknown[0]!r} in {dim}D (known: {', '.join(known)})")
    t = layers * spacing
    inner_lo, inner_hi = lo.copy(), hi.copy()
    for side in sides:
        axis, end = _SIDE_AXIS[side]
        if end == 0:
            inner_lo[axis] += t
        else:
            inner_hi[axis] -= t
    if np.any(inner_hi <= inner_lo):
        raise ValueError(f"tank: walls {layers} x {spacing} thick leave no room inside {lo.tolist()}-{hi.tolist()}")
    # Walls are sampled y first (bottom, top: the full x and z extent, edges
    # included), then x (left, right: between the floor and the lid), then z
    # (back, front: between all four), so no edge or corner is sampled twice.
    parts = []
    order = ("bottom", "top", "left", "right", "back", "front")
    for side in (s for s in order if s in sides):
        axis, end = _SIDE_AXIS[side]
        w_lo, w_hi = lo.copy(), hi.copy()  # y walls span everything
        if axis == 0:  # x walls lie between the y walls
            w_lo[1], w_hi[1] = inner_lo[1], inner_hi[1]
        elif axis == 2:  # z walls lie between the x and y walls
            w_lo[:2], w_hi[:2] = inner_lo[:2], inner_hi[:2]
        if end == 0:
            w_hi[axis] = lo[axis] + t
        else:
            w_lo[axis] = hi[axis] - t
        parts.append(box(w_lo, w_hi, spacing))
    walls = np.concatenate(parts) if parts else np.empty((0, dim), np.float32)
    return np.ascontiguousarray(walls, dtype=np.float32), (inner_lo, inner_hi)

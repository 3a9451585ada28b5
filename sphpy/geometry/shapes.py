"""Solids made of boundary particles: shapes, walls, bodies and their motions.

    tank = solids.Box((0, 0), (2, 1))                      # the region the fluid may fill
    walls = solids.wall(tank, h, sides=("bottom", "left", "right"))   # outside it, 3 layers
    box = solids.Body(solids.Box((0.9, 0.8), (1.1, 1.0)), density=500)  # floats
    paddle = solids.Body(solids.Box((0.05, 0.1), (0.1, 0.9)),
                         motion=solids.Oscillation(0.05, 1.0, start=(0.075, 0.5)))
    fluid = solids.remove_overlap(sampling.box(...), [box.shape, paddle.shape], h)
    sim = sphpy.Simulation(fluid, walls, bodies=[box, paddle], ...)

3D solids are Cuboid and Sphere (static or kinematic; dynamic bodies are
2D only), sampled as a lattice shell three layers deep inside the surface
(cuboid_particles) and as shells of golden-spiral points (sphere_particles).

Shapes (Box, Circle, Polygon; 2D) know their exact geometry: area, centroid,
polar second moment, signed distance and outline. A dynamic body's mass
(density x area) and moment of inertia (density x polar moment about the
centroid) come from these formulas, so they are exact for the shape, not for
its particles.

Boundary particles are laid in layers parallel to the shape's boundary, at
spacing h along it and between layers, layer k at (k + 1/2) h from the
boundary, on the side asked for: "outside" for a tank's walls (the fluid
fills the shape), "inside" for a solid (its particles line its inside). A
fluid lattice whose first row is h/2 from the boundary then continues into
the wall's layers without a seam. Edges meet at their mitre: each edge
samples its band up to the bisector at each corner, so the corners of a box
are whole lattice blocks, sampled once.

Why layers, and why three. The kernel's support is 2h, so a fluid particle
h/2 from a wall reaches 1.5h into it: two layers cover it. The third is for
the boundary volumes: the core computes each particle's volume from its own
body's number density and gives the layer facing the fluid that of the
layer behind it (sph/solver.hpp, computeBoundaryVolumes); with three layers
the middle one is complete, which makes the fluid next to the wall exactly
as dense as the interior (two layers leave it 3 % over-dense at rest, which
kicks the first fluid row at start-up). Deeper particles never meet the
fluid, so solids are sampled three layers deep, not filled, unless asked.

Layers against a lattice clipped to the shape, for solids that are not
axis-aligned boxes (measured in tests/test_solids_shapes.py): layers follow a
circle or a slanted edge smoothly, where a clipped lattice leaves a staircase,
so what a solid adds to the density of fluid resting next to it is the same
all along it (round a disc of radius 12.5 h, rho / rho0 of a fluid particle
h/2 from its edge spreads over 0.005 with layers, 0.26 with the lattice; see
test_layers_give_a_smoother_wall_than_a_clipped_lattice).

Motions for kinematic bodies are callables of time t [s] returning a Pose:
the position X of the body frame's origin, its angle, and their rates. The
body frame is the motion's pose at t = 0, so the shape as given is the body
at t = 0. Translation, Rotation, KeyFrames and Oscillation are ready-made;
any function of t returning a Pose will do.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

#: Layers of boundary particles (see the module docstring: two cover the
#: support, the third makes the fluid-facing layer's volume exact).
DEFAULT_LAYERS = 3

#: More particles than this in one solid is almost always a typo in the spacing.
MAX_PARTICLES = 50_000_000

SIDES = ("inside", "outside")


# --- shapes ------------------------------------------------------------------------


def _point(name: str, value, dim: int = 2) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected {dim} numbers") from None
    if p.size != dim or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} = {value!r}: expected {dim} finite numbers")
    return p


def _positive(name: str, value) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not (value > 0 and math.isfinite(value))
    ):
        raise ValueError(f"{name} = {value!r}: must be a positive, finite number")
    return float(value)


def _segments_cross(p1, p2, q1, q2) -> bool:
    """Whether segments p1-p2 and q1-q2 cross at a point inside both."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return d1 * d2 < 0 and d3 * d4 < 0


@dataclass(frozen=True)
class Polygon:
    """A simple polygon (no self-crossing), vertices in either order [m].

    corners: the vertices counter-clockwise, as an (n, 2) float64 array.
    """

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self):
        try:
            v = np.asarray(self.vertices, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"vertices = {self.vertices!r}: expected a list of [x, y] points") from None
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"vertices = {self.vertices!r}: expected three or more finite [x, y] points")
        n = len(v)
        for i in range(n):
            for j in range(i + 2, n):
                if i == 0 and j == n - 1:
                    continue  # adjacent through the closing edge
                if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                    raise ValueError(
                        f"vertices = {self.vertices!r}: edges {i} and {j} cross (the polygon must be simple)"
                    )
        if abs(_signed_area(v)) < 1e-12 * max(1.0, float(np.ptp(v, axis=0).max())) ** 2:
            raise ValueError(f"vertices = {self.vertices!r}: the polygon has no area")
        object.__setattr__(self, "vertices", tuple(tuple(map(float, p)) for p in v))

    @property
    def corners(self) -> np.ndarray:
        v = np.asarray(self.vertices, dtype=np.float64)
        return v if _signed_area(v) > 0 else v[::-1].copy()

    # geometry: one formula each, for every polygon (a Box is one too)
    @property
    def area(self) -> float:
        return _signed_area(self.corners)

    @property
    def centroid(self) -> np.ndarray:
        return _polygon_moments(self.corners)[1]

    @property
    def polar_moment(self) -> float:
        """Second moment of area about the centroid, J = integral of |x - c|^2 dA [m^4]."""
        return _polygon_moments(self.corners)[2]

    def signed_distance(self, points) -> np.ndarray:
        """Distance [m] of each point to the boundary, negative inside."""
        return _polygon_signed_distance(self.corners, points)

    def outline(self) -> np.ndarray:
        """The boundary as an (n, 2) vertex array, counter-clockwise (for drawing)."""
        return self.corners

    def particles(
        self,
        spacing: float,
        layers: int | None = DEFAULT_LAYERS,
        side: str = "inside",
        edges: Sequence[int] | None = None,
        fill: str = "layers",
    ) -> np.ndarray:
        """Boundary particles along the edges, `layers` deep on `side` (see boundary_particles)."""
        return boundary_particles(self, spacing, layers, side, edges=edges, fill=fill)


@dataclass(frozen=True)
class Box(Polygon):
    """An axis-aligned rectangle [min, max] [m]; its edges are 0 bottom, 1 right, 2 top, 3 left."""

    vertices: tuple = field(init=False, repr=False, compare=False)
    min: tuple[float, float] = (0.0, 0.0)
    max: tuple[float, float] = (1.0, 1.0)

    #: Edge index of each side (the corners run counter-clockwise from min).
    EDGES = {"bottom": 0, "right": 1, "top": 2, "left": 3}

    def __init__(self, min, max):
        lo, hi = _point("min", min), _point("max", max)
        if not np.all(hi > lo):
            raise ValueError(f"Box: max = {list(max)} must exceed min = {list(min)} along both axes")
        object.__setattr__(self, "min", tuple(lo.tolist()))
        object.__setattr__(self, "max", tuple(hi.tolist()))
        object.__setattr__(self, "vertices", ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])))

    def edges_of(self, sides: Sequence[str]) -> tuple[int, ...]:
        """Edge indices of named sides ("bottom", "right", "top", "left")."""
        unknown = [s for s in sides if s not in self.EDGES]
        if unknown:
            raise ValueError(f"sides = {list(sides)}: unknown side {unknown[0]!r} (known: {', '.join(self.EDGES)})")
        return tuple(sorted(self.EDGES[s] for s in sides))


@dataclass(frozen=True)
class Circle:
    """A disc |x - center| < radius [m]."""

    center: tuple[float, float]
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", tuple(_point("center", self.center).tolist()))
        object.__setattr__(self, "radius", _positive("radius", self.radius))

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def centroid(self) -> np.ndarray:
        return np.array(self.center)

    @property
    def polar_moment(self) -> float:
        """J = pi r^4 / 2 about the centre [m^4]."""
        return math.pi * self.radius**4 / 2

    def signed_distance(self, points) -> np.ndarray:
        x = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.hypot(x[:, 0] - self.center[0], x[:, 1] - self.center[1]) - self.radius

    def outline(self, segments: int = 64) -> np.ndarray:
        a = 2 * np.pi * np.arange(segments) / segments
        return np.column_stack([self.center[0] + self.radius * np.cos(a), self.center[1] + self.radius * np.sin(a)])

    def particles(
        self, spacing: float, layers: int | None = DEFAULT_LAYERS, side: str = "inside", fill: str = "layers"
    ) -> np.ndarray:
        return boundary_particles(self, spacing, layers, side, fill=fill)


@dataclass(frozen=True)
class Cuboid:
    """An axis-aligned cuboid [min, max] [m] (3D): a scene's 3D `box`."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    dim = 3

    def __post_init__(self):
        lo, hi = _point("min", self.min, 3), _point("max", self.max, 3)
        if not np.all(hi > lo):
            raise ValueError(f"Cuboid: max = {list(self.max)} must exceed min = {list(self.min)} along every axis")
        object.__setattr__(self, "min", tuple(lo.tolist()))
        object.__setattr__(self, "max", tuple(hi.tolist()))

    @property
    def volume(self) -> float:
        return float(np.prod(np.subtract(self.max, self.min)))

    @property
    def centroid(self) -> np.ndarray:
        return 0.5 * (np.array(self.min) + np.array(self.max))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.min), np.array(self.max)

    def signed_distance(self, points) -> np.ndarray:
        """Distance [m] of each point to the surface, negative inside."""
        x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        q = np.abs(x - self.centroid) - 0.5 * np.subtract(self.max, self.min)
        return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)

    def particles(self, spacing: float, layers: int | None = DEFAULT_LAYERS, side: str = "inside") -> np.ndarray:
        return cuboid_particles(self, spacing, layers, side)


@dataclass(frozen=True)
class Sphere:
    """A ball |x - center| < radius [m] (3D): a scene's 3D `sphere` (or `circle`)."""

    center: tuple[float, float, float]
    radius: float

    dim = 3

    def __post_init__(self):
        object.__setattr__(self, "center", tuple(_point("center", self.center, 3).tolist()))
        object.__setattr__(self, "radius", _positive("radius", self.radius))

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def centroid(self) -> np.ndarray:
        return np.array(self.center)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        c = np.array(self.center)
        return c - self.radius, c + self.radius

    def signed_distance(self, points) -> np.ndarray:
        x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.linalg.norm(x - np.array(self.center), axis=1) - self.radius

    def particles(self, spacing: float, layers: int | None = DEFAULT_LAYERS, side: str = "inside") -> np.ndarray:
        return sphere_particles(self, spacing, layers, side)


Shape = Polygon | Box | Circle
Shape3 = Cuboid | Sphere


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _polygon_moments(v: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar second moment about the centroid of a CCW polygon.

    The shoelace sums over edges (x_i, y_i) -> (x_j, y_j), with c_i = x_i y_j - x_j y_i:
      A = sum c_i / 2,  C = sum (p_i + p_j) c_i / (6A),
      J_0 = sum c_i (x_i^2 + x_i x_j + x_j^2 + y_i^2 + y_i y_j + y_j^2) / 12,
    taken about the first vertex for accuracy, then J_C = J_0 - A |C - p_0|^2
    (parallel axis theorem).
    """
    o = v[0]
    p = v - o
    q = np.roll(p, -1, axis=0)
    c = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    area = 0.5 * float(c.sum())
    centroid = (p + q).T @ c / (6 * area)
    j0 = float(
        np.sum(c * (p[:, 0] ** 2 + p[:, 0] * q[:, 0] + q[:, 0] ** 2 + p[:, 1] ** 2 + p[:, 1] * q[:, 1] + q[:, 1] ** 2))
        / 12
    )
    return area, centroid + o, j0 - area * float(centroid @ centroid)


def _polygon_signed_distance(v: np.ndarray, points) -> np.ndarray:
    x = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a, b = v, np.roll(v, -1, axis=0)
    ab = b - a
    # distance to each edge segment: (n points, m edges)
    t = np.clip(np.einsum("nmk,mk->nm", x[:, None, :] - a[None], ab) / np.einsum("mk,mk->m", ab, ab), 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    dist = np.sqrt(np.min(np.sum((x[:, None, :] - nearest) ** 2, axis=2), axis=1))
    # inside by the even-odd rule (a horizontal ray to +x)
    ya, yb = a[:, 1][None], b[:, 1][None]
    crosses = (ya > x[:, 1:2]) != (yb > x[:, 1:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0][None] + (x[:, 1:2] - ya) * (ab[:, 0] / ab[:, 1])[None]
    inside = np.sum(crosses & (x[:, 0:1] < xc), axis=1) % 2 == 1
    return np.where(inside, -dist, dist)


# --- boundary particles ------------------------------------------------------------


def boundary_particles(
    shape: Shape,
    spacing: float,
    layers: int | None = DEFAULT_LAYERS,
    side: str = "inside",
    *,
    edges: Sequence[int] | None = None,
    fill: str = "layers",
) -> np.ndarray:
    """Boundary particles of a shape at spacing h: a (n, 2) float32 array.

    layers: how many layers deep (None: fill the inside completely).
    side: "inside" (a solid lined or filled from its boundary inward) or
        "outside" (a wall around the region the fluid fills).
    edges: polygons only: which edges to sample (default all), e.g. a tank
        without a lid; Box.edges_of(("bottom", "left", "right")) names them.
    fill: "layers" (rows parallel to the boundary, the default) or
        "lattice" (a square lattice clipped to the band, for comparison).
    """
    h = _positive("spacing", spacing)
    if side not in SIDES:
        raise ValueError(f"side = {side!r}: expected 'inside' or 'outside'")
    if layers is not None and (isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or layers < 1):
        raise ValueError(f"layers = {layers!r}: expected a whole number >= 1, or None to fill the inside")
    if layers is None and side == "outside":
        raise ValueError("layers = None: only the inside of a shape can be filled")
    if fill not in ("layers", "lattice"):
        raise ValueError(f"fill = {fill!r}: expected 'layers' or 'lattice'")
    size = float(np.ptp(shape.outline(), axis=0).max()) + 2 * (layers or 0) * h
    if (size / h) ** 2 > MAX_PARTICLES:
        raise ValueError(
            f"spacing = {spacing}: a solid {size:.3g} m across would hold more than "
            f"{MAX_PARTICLES:.0e} particles; increase h"
        )
    if fill == "lattice":
        if edges is not None or side != "inside":
            raise ValueError("fill = 'lattice': only for the inside of a whole shape")
        pts = _lattice_band(shape, h, layers)
    elif isinstance(shape, Circle):
        if edges is not None:
            raise ValueError("edges: a circle has no edges")
        pts = _circle_layers(shape, h, layers, side)
    else:
        pts = _polygon_layers(shape.corners, h, layers, side, edges)
    return np.ascontiguousarray(pts, dtype=np.float32).reshape(-1, 2)


def _depths(h: float, layers: int | None, limit: float):
    """Offsets (k + 1/2) h of the layers, up to `limit`."""
    k = 0
    while (layers is None or k < layers) and (k + 0.5) * h < limit:
        yield (k + 0.5) * h
        k += 1


def _circle_layers(c: Circle, h: float, layers: int | None, side: str) -> np.ndarray:
    # Rings at r = R -/+ (k + 1/2) h, each with a whole number of particles
    # as close to h apart as the ring allows.
    sign = -1.0 if side == "inside" else 1.0
    limit = c.radius if side == "inside" else math.inf
    rings = []
    for d in _depths(h, layers, limit):
        r = c.radius + sign * d
        n = max(1, round(2 * math.pi * r / h))
        a = 2 * np.pi * (np.arange(n) + 0.5) / n
        rings.append(np.column_stack([c.center[0] + r * np.cos(a), c.center[1] + r * np.sin(a)]))
    return np.concatenate(rings) if rings else np.empty((0, 2))


def _polygon_layers(v: np.ndarray, h: float, layers: int | None, side: str, edges) -> np.ndarray:
    # Each edge samples rows parallel to it at offsets d = (k + 1/2) h, with
    # points (m + 1/2) delta along it from its first vertex (delta = L /
    # round(L / h): the edge holds a whole number of spacings), on the part
    # of the row between the mitre lines of its two corners: from the start
    # mitre (included) to the end mitre (excluded), so that every point of
    # the band belongs to exactly one edge.
    n = len(v)
    sample = range(n) if edges is None else sorted(set(edges))
    for e in sample:
        if isinstance(e, bool) or not isinstance(e, (int, np.integer)) or not 0 <= e < n:
            raise ValueError(f"edges = {list(edges)}: edge {e!r} is not one of 0..{n - 1}")
    sign = 1.0 if side == "outside" else -1.0
    t = np.roll(v, -1, axis=0) - v
    length = np.hypot(t[:, 0], t[:, 1])
    t = t / length[:, None]
    normal = np.column_stack([t[:, 1], -t[:, 0]])  # outward for a counter-clockwise polygon
    # The mitre at vertex i (between edges i - 1 and i), per unit offset:
    # (n_i-1 + n_i) / (1 + n_i-1 . n_i), of length 1 / cos(half the turn).
    # Capped at 4: a corner sharper than 29 degrees is not filled to its tip.
    prev = np.roll(normal, 1, axis=0)
    mitre = (normal + prev) / np.maximum(1 + np.einsum("ij,ij->i", normal, prev), 1e-12)[:, None]
    mitre *= np.minimum(1.0, 4.0 / np.maximum(np.hypot(mitre[:, 0], mitre[:, 1]), 1e-12))[:, None]
    eps = 1e-6 * h  # ties at a mitre are exact lattice coincidences; rounding (a float32 h) is far smaller
    limit = math.inf if side == "outside" else 0.5 * float(np.ptp(v, axis=0).min())  # no point is deeper
    pts, depth = [], []
    chosen = set(sample)
    for d in _depths(h, layers, limit):
        for e in sample:
            # next to an edge without a wall (a tank's open top) the row ends at the vertex
            u0 = d * sign * float(mitre[e] @ t[e]) if (e - 1) % n in chosen else 0.0
            u1 = length[e] + (d * sign * float(mitre[(e + 1) % n] @ t[e]) if (e + 1) % n in chosen else 0.0)
            delta = length[e] / max(1, round(length[e] / h))
            m = np.arange(math.floor(u0 / delta - 0.5) - 1, math.ceil(u1 / delta - 0.5) + 2)
            u = (m + 0.5) * delta
            u = u[(u >= u0 - eps) & (u < u1 - eps)]
            if len(u):
                pts.append(v[e] + u[:, None] * t[e] + (sign * d) * normal[e])
                depth.append(np.full(len(u), d))
    if not pts:
        return np.empty((0, 2))
    pts, depth = np.concatenate(pts), np.concatenate(depth)
    # Rows of one edge can run into the band of an edge that is not its
    # neighbour (a thin or non-convex shape): keep only the points that are
    # at least their own depth from the whole boundary, on the asked side;
    # and where rows of edges that are not neighbours meet (deep inside a
    # non-convex shape), keep the first of two points closer than h/2.
    sd = _polygon_signed_distance(v, pts) * sign
    keep = sd >= depth - 1e-6 * h
    return _thin_out(pts[keep], 0.5 * h)


def _thin_out(pts: np.ndarray, radius: float) -> np.ndarray:
    """The points in order, less each one closer than `radius` to a point kept before it."""
    cells: dict[tuple[int, int], list[int]] = {}
    keep = []
    r2 = radius * radius
    for i, (x, y) in enumerate(pts):
        cx, cy = int(math.floor(x / radius)), int(math.floor(y / radius))
        near = False
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for j in cells.get((cx + ox, cy + oy), ()):
                    if (pts[j, 0] - x) ** 2 + (pts[j, 1] - y) ** 2 < r2:
                        near = True
                        break
                if near:
                    break
            if near:
                break
        if not near:
            keep.append(i)
            cells.setdefault((cx, cy), []).append(i)
    return pts[keep]


def _lattice_band(shape: Shape, h: float, layers: int | None) -> np.ndarray:
    # A square lattice at spacing h whose rows and columns sit h/2 inside
    # the shape's bounding box (an axis-aligned box gets the same points as
    # its layers), kept where it lies less than layers x h deep inside the shape.
    outline = shape.outline()
    origin = outline.min(axis=0) + 0.5 * h
    counts = np.ceil((outline.max(axis=0) - origin) / h).astype(int) + 1
    X, Y = np.meshgrid(origin[0] + h * np.arange(counts[0]), origin[1] + h * np.arange(counts[1]), indexing="xy")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    depth = -shape.signed_distance(pts)
    deepest = math.inf if layers is None else layers * h
    return pts[(depth > 0) & (depth < deepest)]


def _check_3d(spacing, layers, side, size: np.ndarray) -> float:
    h = _positive("spacing", spacing)
    if side != "inside":
        raise ValueError(f"side = {side!r}: a 3D solid is sampled inside (3D tank walls are sampling.tank's)")
    if layers is not None and (isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or layers < 1):
        raise ValueError(f"layers = {layers!r}: expected a whole number >= 1, or None to fill the inside")
    if float(np.prod(size / h + 1)) > MAX_PARTICLES:
        raise ValueError(
            f"spacing = {spacing}: a solid {float(size.max()):.3g} m across would hold more than "
            f"{MAX_PARTICLES:.0e} particles; increase h"
        )
    return h


def _axis_coordinates(lo: float, hi: float, h: float, deep: float) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates along one axis of a cuboid and their depth (distance to the nearer face).

    The layers sit (k + 1/2) h inside each face, as in 2D; the middle
    (deeper than `deep` from both faces) is spaced as close to h as its
    length allows. An axis shorter than the two bands is spaced evenly.
    """
    length = hi - lo
    middle = length - 2 * deep
    if middle >= 0.5 * h:
        band = (np.arange(round(deep / h)) + 0.5) * h
        n = max(1, round(middle / h))
        mid = lo + deep + (np.arange(n) + 0.5) * middle / n
        x = np.concatenate([lo + band, mid, hi - band[::-1]])
    else:
        n = max(1, round(length / h))
        x = lo + (np.arange(n) + 0.5) * length / n
    return x, np.minimum(x - lo, hi - x)


def cuboid_particles(
    cuboid: Cuboid, spacing: float, layers: int | None = DEFAULT_LAYERS, side: str = "inside"
) -> np.ndarray:
    """Boundary particles lining a Cuboid's inside, `layers` deep at spacing h: (n, 3) float32.

    A lattice shell: on each axis, layers (k + 1/2) h inside both faces
    (see _axis_coordinates); a lattice point is kept where it is less than
    layers x h from the nearest face (None: all, a filled cuboid). A
    cuboid whose sides are whole multiples of h gets the square lattice
    that a fluid block touching it continues without a seam.
    """
    lo, hi = cuboid.bounds()
    h = _check_3d(spacing, layers, side, hi - lo)
    deep = math.inf if layers is None else layers * h
    axes = [
        _axis_coordinates(float(lo[a]), float(hi[a]), h, deep if layers is not None else 0.5 * (hi[a] - lo[a]))
        for a in range(3)
    ]
    grids = np.meshgrid(*(x for x, _ in axes), indexing="ij")
    depth = np.minimum.reduce(np.meshgrid(*(d for _, d in axes), indexing="ij"))
    pts = np.column_stack([g.ravel() for g in grids])
    keep = depth.ravel() < deep - 1e-6 * h
    return np.ascontiguousarray(pts[keep], dtype=np.float32)


def _fibonacci_sphere(n: int) -> np.ndarray:
    """n nearly evenly spread unit vectors (the golden-angle spiral)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (3.0 - math.sqrt(5.0)) * np.arange(n)
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def sphere_particles(
    sphere: Sphere, spacing: float, layers: int | None = DEFAULT_LAYERS, side: str = "inside"
) -> np.ndarray:
    """Boundary particles lining a Sphere's inside, `layers` deep at spacing h: (n, 3) float32.

    Shells at r = R - (k + 1/2) h (the 3D analogue of a circle's rings),
    each with round(4 pi r^2 / h^2) points on a golden-angle spiral, about
    h apart; None fills the ball to its centre.
    """
    h = _check_3d(spacing, layers, side, np.full(3, 2 * sphere.radius))
    shells = [sphere.radius - d for d in _depths(h, layers, sphere.radius)]
    if not shells:
        return np.empty((0, 3), dtype=np.float32)
    pts = np.concatenate([r * _fibonacci_sphere(max(1, round(4 * math.pi * r * r / (h * h)))) for r in shells])
    return np.ascontiguousarray(pts + np.array(sphere.center), dtype=np.float32)


def wall(
    shape: Shape,
    spacing: float,
    layers: int = DEFAULT_LAYERS,
    *,
    sides: Sequence[str] | None = None,
    edges: Sequence[int] | None = None,
) -> np.ndarray:
    """Walls around the region `shape` that the fluid fills: boundary particles outside it.

    sides: a Box's sides to wall ("bottom", "right", "top", "left"; default
    all); edges: or a polygon's edge indices (edge i runs from corner i to
    corner i + 1, counter-clockwise). Returns an (n, 2) float32 array.
    """
    if sides is not None:
        if not isinstance(shape, Box):
            raise ValueError("sides: only a Box has named sides; give a polygon's edges instead")
        edges = shape.edges_of(sides)
    return boundary_particles(shape, spacing, layers, "outside", edges=edges)


def remove_overlap(fluid, shapes: Sequence[Shape], spacing: float) -> np.ndarray:
    """The fluid positions that keep half a spacing clear of every shape.

    A fluid particle stands for h^D of fluid around it, so its centre must be
    at least h/2 from a solid's boundary (a lattice aligned with the solid
    then touches it without overlap). Returns an (n, D) float32 array.
    """
    h = _positive("spacing", spacing)
    x = np.asarray(fluid, dtype=np.float32)
    keep = np.ones(len(x), dtype=bool)
    for s in shapes:
        d = getattr(s, "dim", 2)
        if x.ndim != 2 or x.shape[1] < d:
            raise ValueError(f"fluid: expected (n, {d}) positions for {s!r}, got shape {x.shape}")
        keep &= s.signed_distance(x[:, :d]) > 0.5 * h - 1e-6 * h
    return np.ascontiguousarray(x[keep])


# --- poses and motions -----------------------------------------------------------------


class Pose(NamedTuple):
    """Where a 2D body frame is and how it moves: X [m], angle [rad], V [m/s], omega [rad/s]."""

    position: tuple[float, float]
    angle: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0


class Pose3(NamedTuple):
    """A 3D body frame: X [m], rotation (3 x 3, body to world), V [m/s], omega [rad/s]."""

    position: tuple[float, float, float]
    rotation: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


def flat_pose(pose, dim: int, name: str = "pose") -> list[float]:
    """A Pose (2D) or Pose3 (3D) as the core's flat list of numbers, checked."""
    try:
        if dim == 2:
            p = Pose(*pose) if not isinstance(pose, Pose) else pose
            values = [
                *_point(f"{name}.position", p.position),
                float(p.angle),
                *_point(f"{name}.velocity", p.velocity),
                float(p.angular_velocity),
            ]
        else:
            p = Pose3(*pose) if not isinstance(pose, Pose3) else pose
            rot = np.asarray(p.rotation, dtype=np.float64)
            if rot.shape != (3, 3):
                raise ValueError(f"{name}.rotation: expected a 3 x 3 matrix, got shape {rot.shape}")
            values = [
                *_point(f"{name}.position", p.position, 3),
                *rot.ravel().tolist(),
                *_point(f"{name}.velocity", p.velocity, 3),
                *_point(f"{name}.angular_velocity", p.angular_velocity, 3),
            ]
    except TypeError:
        want = (
            "Pose(position, angle, velocity, angular_velocity)"
            if dim == 2
            else "Pose3(position, rotation, velocity, angular_velocity)"
        )
        raise ValueError(f"{name} = {pose!r}: expected a {want}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} = {pose!r}: not finite")
    return values


@dataclass(frozen=True)
class Translation:
    """Constant velocity [m/s]: X(t) = start + velocity t, no rotation (2D or 3D)."""

    velocity: tuple
    start: tuple | None = None

    def __call__(self, t: float):
        v = np.asarray(self.velocity, dtype=np.float64)
        x0 = np.zeros_like(v) if self.start is None else np.asarray(self.start, dtype=np.float64)
        x = tuple((x0 + v * t).tolist())
        return Pose(x, 0.0, tuple(v.tolist()), 0.0) if len(v) == 2 else Pose3(x, velocity=tuple(v.tolist()))


@dataclass(frozen=True)
class Rotation:
    """Turning at `rate` [rad/s] about `center` [m]: X = center, angle = angle0 + rate t."""

    rate: float
    center: tuple[float, float]
    angle0: float = 0.0

    def __call__(self, t: float) -> Pose:
        return Pose(tuple(self.center), self.angle0 + self.rate * t, (0.0, 0.0), self.rate)


@dataclass(frozen=True, eq=False)
class KeyFrames:
    """A path through key frames: positions [m] (and angles [rad]) at increasing times [s].

    Between two key frames the pose moves linearly, with the velocity of that
    segment; before the first and after the last it holds still.
    """

    times: Sequence[float]
    positions: Sequence[Sequence[float]]
    angles: Sequence[float] | None = None

    def __post_init__(self):
        t = np.asarray(self.times, dtype=np.float64)
        x = np.asarray(self.positions, dtype=np.float64)
        a = np.zeros(len(t)) if self.angles is None else np.asarray(self.angles, dtype=np.float64)
        if t.ndim != 1 or len(t) < 1 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ValueError(f"times = {list(self.times)!r}: expected one or more increasing, finite times")
        if x.shape != (len(t), 2) or not np.all(np.isfinite(x)):
            raise ValueError(f"positions: expected one finite [x, y] per time ({len(t)}), got shape {x.shape}")
        if a.shape != t.shape or not np.all(np.isfinite(a)):
            raise ValueError(f"angles: expected one finite angle per time ({len(t)})")
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_a", a)

    def __call__(self, t: float) -> Pose:
        ts, xs, an = self._t, self._x, self._a
        if t <= ts[0] or len(ts) == 1:
            return Pose(tuple(xs[0]), float(an[0]))
        if t >= ts[-1]:
            return Pose(tuple(xs[-1]), float(an[-1]))
        i = int(np.searchsorted(ts, t, side="right")) - 1  # the segment [t_i, t_i+1) holding t
        span = ts[i + 1] - ts[i]
        s = (t - ts[i]) / span
        v = (xs[i + 1] - xs[i]) / span
        w = (an[i + 1] - an[i]) / span
        return Pose(tuple(xs[i] + s * (xs[i + 1] - xs[i])), float(an[i] + s * (an[i + 1] - an[i])), tuple(v), float(w))


@dataclass(frozen=True)
class Oscillation:
    """A wave maker's stroke: X(t) = start + amplitude (1 - cos(2 pi t / period)) direction.

    It starts at rest at `start` and swings to start + 2 amplitude direction
    and back every `period` [s] (a sinusoid that begins without a jolt).
    """

    amplitude: float
    period: float
    direction: tuple = (1.0, 0.0)
    start: tuple = (0.0, 0.0)

    def __call__(self, t: float):
        """A Pose, or a Pose3 when direction and start have three components (no rotation either way)."""
        w = 2 * math.pi / self.period
        d = np.asarray(self.direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        x = np.asarray(self.start, dtype=np.float64) + self.amplitude * (1 - math.cos(w * t)) * d
        v = self.amplitude * w * math.sin(w * t) * d
        if len(d) == 3:
            return Pose3(tuple(x.tolist()), velocity=tuple(v.tolist()))
        return Pose(tuple(x), 0.0, tuple(v), 0.0)


# --- bodies ------------------------------------------------------------------------------

KINDS = ("static", "kinematic", "dynamic")


@dataclass(frozen=True, eq=False)
class Body:
    """A solid in a simulation: a shape (or given particles) and how it moves.

    shape: Box, Circle or Polygon (2D), Cuboid or Sphere (3D), sampled at the
        simulation's spacing h, `layers` deep inside (None: filled).
    particles: instead of a shape, (n, D) boundary-particle positions (3D
        solids, or any sampling); static or kinematic only.
    density: makes the body dynamic (2D): mass = density x area and moment of
        inertia = density x polar moment about the centroid [kg/m^2 in 2D,
        like rho0]; velocity [m/s] and angular_velocity [rad/s] at t = 0.
    motion: makes the body kinematic: a callable t -> Pose (Translation,
        Rotation, KeyFrames, Oscillation or your own).
    Neither: static.
    """

    shape: Shape | None = None
    density: float | None = None
    motion: Callable[[float], Pose] | None = None
    velocity: tuple = (0.0, 0.0)
    angular_velocity: float = 0.0
    particles: np.ndarray | None = None
    layers: int | None = DEFAULT_LAYERS
    name: str = ""

    def __post_init__(self):
        if (self.shape is None) == (self.particles is None):
            raise ValueError("Body: give a shape or particles (one of them)")
        if self.shape is not None and not isinstance(self.shape, (Polygon, Circle, Cuboid, Sphere)):
            raise ValueError(f"shape = {self.shape!r}: expected a Box, Circle or Polygon (2D), a Cuboid or Sphere (3D)")
        if self.density is not None and isinstance(self.shape, (Cuboid, Sphere)):
            raise ValueError(
                f"density = {self.density!r}: dynamic bodies are 2D only; a 3D solid "
                "(Cuboid, Sphere) is static or kinematic"
            )
        if self.density is not None and self.motion is not None:
            raise ValueError("Body: a density makes it dynamic, a motion kinematic: give one of them")
        if self.density is not None:
            _positive("density", self.density)
            if self.shape is None:
                raise ValueError("density: a dynamic body needs a shape (its mass and inertia come from it)")
        if self.motion is not None and not callable(self.motion):
            raise ValueError(f"motion = {self.motion!r}: expected a callable of time returning a Pose")
        if self.density is None and (
            np.any(np.asarray(self.velocity, dtype=np.float64) != 0) or self.angular_velocity != 0
        ):
            raise ValueError(
                "velocity, angular_velocity: only a dynamic body (one with a density) starts with "
                "its own velocity; a kinematic body's comes from its motion"
            )

    @property
    def kind(self) -> str:
        return "dynamic" if self.density is not None else ("kinematic" if self.motion is not None else "static")

    @property
    def mass(self) -> float:
        """density x area [kg] (dynamic bodies; 0 otherwise)."""
        return self.density * self.shape.area if self.density is not None else 0.0

    @property
    def inertia(self) -> float:
        """density x polar moment about the centroid [kg m^2] (dynamic bodies; 0 otherwise)."""
        return self.density * self.shape.polar_moment if self.density is not None else 0.0

    def sample(self, spacing: float) -> np.ndarray:
        """Its boundary particles at spacing h: (n, D) float32."""
        if self.particles is not None:
            return np.ascontiguousarray(self.particles, dtype=np.float32)
        return self.shape.particles(spacing, self.layers, "inside")

    def initial_pose(self, dim: int):
        """The body frame at t = 0: the motion's pose, else the shape's centroid (or the origin) at angle 0."""
        if self.motion is not None:
            return self.motion(0.0)
        if dim == 3:
            c = self.shape.centroid if getattr(self.shape, "dim", 2) == 3 else np.zeros(3)
            return Pose3(tuple(c.tolist()))
        c = self.shape.centroid if self.shape is not None else np.zeros(2)
        return Pose(tuple(c.tolist()), 0.0, tuple(self.velocity), float(self.angular_velocity))


@dataclass(frozen=True)
class BodyState:
    """A body's state at the simulation's time (a copy).

    position [m], angle [rad] (2D; rotation in 3D), velocity [m/s],
    angular_velocity [rad/s], force [N] and torque [N m] of the fluid on it
    at the last step, rows: its particles' rows in the state arrays.
    """

    name: str
    kind: str
    position: np.ndarray
    angle: float
    rotation: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray | float
    force: np.ndarray
    torque: np.ndarray | float
    rows: slice

"""Solids and walls in scene files: the [[solid]] and [[wall]] tables (docs/scenes.md).

    [[solid]]                           # an obstacle: static unless it has a motion or a density
    box = { min = [1.5, 0.0], max = [1.7, 0.3] }
    [[solid]]                           # a wave maker: kinematic
    box = { min = [0.05, 0.0], max = [0.1, 0.6] }
    motion = "oscillation"
    amplitude = 0.05
    period = 1.0
    [[solid]]                           # a floating box: dynamic
    box = { min = [1.0, 0.5], max = [1.2, 0.6] }
    density = 500.0
    [[wall]]                            # boundary particles outside a polygon the fluid fills
    polygon = { vertices = [[0, 0], [3, 0], [3, 1], [0, 1]] }
    edges = [0, 1, 3]

A solid has one shape (box, circle or polygon), sampled by sphpy.geometry at
the scene's h, `layers` deep inside. What moves it:
  none                 static (an obstacle);
  motion = "translation"  velocity = [vx, vy] [m/s];
  motion = "rotation"     rate [rad/s] about center (default: the shape's centroid);
  motion = "oscillation"  amplitude [m], period [s], direction (default [1, 0]):
                          X = X0 + amplitude (1 - cos(2 pi t / period)) direction;
  motion = "keyframes"    times [s], positions [[x, y], ...] [m] and optionally
                          angles [rad]: a reference point's path; the body moves by
                          positions(t) - positions(0) and turns by angles(t) -
                          angles(0) about it;
  density [kg/m^2]     dynamic (two-way coupling), with optional velocity and
                       angular_velocity at t = 0.
The shape as written is the body at t = 0, whatever its motion.

In 3D (dimension = 3) a solid is a box (a 3D geometry.Box) or a sphere
(`sphere` or `circle` = {center, radius}: a geometry.Sphere), static or with
motion = "translation" (velocity = [vx, vy, vz]) or "oscillation"
(direction = [dx, dy, dz], default [1, 0, 0]); a density, the turning
motions and polygons are 2D only, each refused with one line naming its key.

A wall is the tank's outline: boundary particles `layers` deep outside a
box or polygon, on all its edges or those listed (edges = [0, 2]: edge i
runs from vertex i to vertex i + 1, counter-clockwise; a box's edges are
0 bottom, 1 right, 2 top, 3 left), sampled by sphpy.geometry.wall. Fluid
outside a wall's shape, or less than h/2 from a solid, is removed from the
fluid blocks (sphpy.geometry.remove_overlap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sphpy import geometry
from sphpy.scenes.schema import show

#: Shapes of solids and walls, with their keys.
SOLID_SHAPES = {"box": ("min", "max"), "circle": ("center", "radius"), "polygon": ("vertices",)}
#: Shapes of 3D solids (dimension = 3): a cuboid and a sphere (`circle` means the same, as for fluid blocks).
SOLID_SHAPES_3D = {"box": ("min", "max"), "sphere": ("center", "radius"), "circle": ("center", "radius")}
#: Motions a 3D solid may have (the others turn about an angle, which is 2D).
MOTIONS_3D = ("translation", "oscillation")
#: Keys of each motion, besides `motion` itself.
MOTIONS = {
    "translation": ("velocity",),
    "rotation": ("rate", "center"),
    "oscillation": ("amplitude", "period", "direction"),
    "keyframes": ("times", "positions", "angles"),
}
REQUIRED = {
    "translation": ("velocity",),
    "rotation": ("rate",),
    "oscillation": ("amplitude", "period"),
    "keyframes": ("times", "positions"),
}
COMMON_KEYS = ("name", "layers", "motion", "density")
DYNAMIC_KEYS = ("velocity", "angular_velocity")
WALL_KEYS = ("box", "polygon", "edges", "sides", "layers")


@dataclass(frozen=True)
class Solid:
    """A [[solid]] table, validated: its shape, how it moves, and the table itself (for to_dict)."""

    shape: geometry.Shape | geometry.Sphere
    layers: int = geometry.DEFAULT_LAYERS
    name: str = ""
    density: float | None = None
    motion: str | None = None
    options: dict = field(default_factory=dict)  # the motion's or dynamic body's own keys, as given

    @property
    def kind(self) -> str:
        return "dynamic" if self.density is not None else ("kinematic" if self.motion else "static")

    def body(self) -> geometry.Body:
        """The sphpy.geometry.Body this table describes."""
        o, c = self.options, tuple(float(v) for v in self.shape.centroid)
        motion = None
        if self.motion == "translation":
            motion = geometry.Translation(tuple(o["velocity"]), start=c)
        elif self.motion == "rotation":
            motion = geometry.Rotation(float(o["rate"]), tuple(o.get("center", c)))
        elif self.motion == "oscillation":
            motion = geometry.Oscillation(
                float(o["amplitude"]),
                float(o["period"]),
                tuple(o.get("direction", (1.0,) + (0.0,) * (len(c) - 1))),
                start=c,
            )
        elif self.motion == "keyframes":
            motion = geometry.KeyFrames(
                tuple(o["times"]), tuple(map(tuple, o["positions"])), None if "angles" not in o else tuple(o["angles"])
            )
        if self.density is not None:
            return geometry.Body(
                self.shape,
                density=self.density,
                velocity=tuple(o.get("velocity", (0.0, 0.0))),
                angular_velocity=float(o.get("angular_velocity", 0.0)),
                layers=self.layers,
                name=self.name,
            )
        return geometry.Body(self.shape, motion=motion, layers=self.layers, name=self.name)

    def to_dict(self) -> dict:
        out: dict = {}
        if self.name:
            out["name"] = self.name
        out.update(self.shape.to_dict())
        if self.layers != geometry.DEFAULT_LAYERS:
            out["layers"] = self.layers
        if self.density is not None:
            out["density"] = self.density
        if self.motion is not None:
            out["motion"] = self.motion
        out.update(self.options)
        return out


@dataclass(frozen=True)
class Wall:
    """A [[wall]] table, validated: boundary particles outside `shape` on `edges` (None: all)."""

    shape: geometry.Polygon | geometry.Box
    edges: tuple[int, ...] | None = None
    layers: int = geometry.DEFAULT_LAYERS

    def particles(self, h: float) -> np.ndarray:
        return geometry.wall(self.shape, h, self.layers, edges=self.edges)

    def to_dict(self) -> dict:
        out = self.shape.to_dict()
        if self.edges is not None:
            out["edges"] = list(self.edges)
        if self.layers != geometry.DEFAULT_LAYERS:
            out["layers"] = self.layers
        return out


# --- reading --------------------------------------------------------------------------


def _points_list(c, key: str, value, n: int | None = None) -> list[list[float]]:
    if not isinstance(value, list) or (n is not None and len(value) != n):
        c.fail(key, value, "expected a list of [x, y] points" + (f", one per time ({n})" if n is not None else ""))
    return [list(c.point(f"{key}[{i}]", v)) for i, v in enumerate(value)]


def _numbers(c, key: str, value, n: int | None = None) -> list[float]:
    if not isinstance(value, list) or not value or (n is not None and len(value) != n):
        c.fail(key, value, "expected a list of numbers" + (f", one per time ({n})" if n is not None else ""))
    return [c.number(f"{key}[{i}]", v) for i, v in enumerate(value)]


def _motion(c, key: str, entry: dict, motion: str) -> dict:
    """The motion's own keys, checked, as plain TOML values."""
    o = {}
    for k in REQUIRED[motion]:
        if k not in entry:
            c.fail(
                f"{key}.{k}",
                None,
                f'missing (motion = "{motion}" needs {", ".join(REQUIRED[motion])})',
                has_value=False,
            )
    if motion == "translation":
        o["velocity"] = list(c.point(f"{key}.velocity", entry["velocity"]))
    elif motion == "rotation":
        o["rate"] = c.number(f"{key}.rate", entry["rate"])
        if "center" in entry:
            o["center"] = list(c.point(f"{key}.center", entry["center"]))
    elif motion == "oscillation":
        o["amplitude"] = c.number(f"{key}.amplitude", entry["amplitude"], positive=True)
        o["period"] = c.number(f"{key}.period", entry["period"], positive=True)
        if "direction" in entry:
            d = c.point(f"{key}.direction", entry["direction"])
            if math.hypot(*d) == 0:
                c.fail(f"{key}.direction", entry["direction"], "must not be zero")
            o["direction"] = list(d)
    else:
        times = _numbers(c, f"{key}.times", entry["times"])
        if any(b <= a for a, b in zip(times, times[1:])):
            c.fail(f"{key}.times", entry["times"], "must increase")
        o["times"] = times
        o["positions"] = _points_list(c, f"{key}.positions", entry["positions"], len(times))
        if "angles" in entry:
            o["angles"] = _numbers(c, f"{key}.angles", entry["angles"], len(times))
    return o


def read_solids(c, entries, lo, hi, dimension: int) -> tuple[Solid, ...]:
    """The [[solid]] tables (c: the scene's checker; lo, hi: the scene's domain)."""
    if entries is None:
        return ()
    if not isinstance(entries, list):
        c.fail("solid", entries, "expected one or more [[solid]] tables")
    return tuple(_solid(c, f"solid[{i}]", entry, lo, hi, dimension) for i, entry in enumerate(entries))


def _solid(c, key: str, entry, lo, hi, dimension: int) -> Solid:
    if not isinstance(entry, dict):
        shapes = "box, circle or polygon" if dimension == 2 else "box or sphere"
        c.fail(key, entry, f"expected a table with a shape ({shapes})")
    motion = entry.get("motion")
    shapes = SOLID_SHAPES if dimension == 2 else SOLID_SHAPES_3D
    _check_solid_keys(c, key, entry, motion, dimension, shapes)
    shape = c.shape(key, entry, shapes)
    if not c.inside(shape, lo, hi):
        c.fail(key, shape.to_dict(), f"lies outside the domain {list(lo)}-{list(hi)}")
    name = c.string(f"{key}.name", entry["name"]) if "name" in entry else ""
    layers = c.whole(f"{key}.layers", entry.get("layers", geometry.DEFAULT_LAYERS), minimum=1)
    density, options = None, {}
    if "density" in entry:
        density = c.number(f"{key}.density", entry["density"], positive=True)
        if "velocity" in entry:
            options["velocity"] = list(c.point(f"{key}.velocity", entry["velocity"]))
        if "angular_velocity" in entry:
            options["angular_velocity"] = c.number(f"{key}.angular_velocity", entry["angular_velocity"])
    elif motion is not None:
        options = _motion(c, key, entry, motion)
    return Solid(shape=shape, layers=layers, name=name, density=density, motion=motion, options=options)


def _check_solid_keys(c, key: str, entry: dict, motion, dimension: int, shapes) -> None:
    """The keys a [[solid]] table may have, given its motion, density and dimension."""
    if motion is not None:
        c.string(f"{key}.motion", motion, tuple(MOTIONS))
    if dimension == 3:
        if "polygon" in entry:
            c.fail(f"{key}.polygon", entry["polygon"], "polygon solids are 2D only (3D: box or sphere)")
        if motion is not None and motion not in MOTIONS_3D:
            c.fail(
                f"{key}.motion",
                motion,
                f"2D only (a 3D solid is static or has motion = {' or '.join(map(show, MOTIONS_3D))})",
            )
        if "density" in entry:
            c.fail(
                f"{key}.density",
                entry["density"],
                "dynamic solids are 2D only (a 3D solid is static "
                'or kinematic: motion = "translation" or "oscillation")',
            )
    if motion is not None and "density" in entry:
        c.fail(
            f"{key}.density",
            entry["density"],
            "a density makes a solid dynamic and a motion kinematic: give one of them",
        )
    allowed = (
        tuple(shapes) + COMMON_KEYS + (MOTIONS[motion] if motion else ()) + (DYNAMIC_KEYS if "density" in entry else ())
    )
    for k, v in entry.items():
        if k not in allowed:
            why = "unknown key"
            if k in DYNAMIC_KEYS + sum(MOTIONS.values(), ()):
                why = (
                    'belongs to a motion or a dynamic solid (motion = "..." or density = ...)'
                    if motion is None
                    else f'not a key of motion = "{motion}"'
                )
            c.fail(f"{key}.{k}", v, f"{why} (known here: {', '.join(allowed)})")


def read_walls(c, entries, dimension: int) -> tuple[Wall, ...]:
    """The [[wall]] tables."""
    if entries is None:
        return ()
    if dimension != 2:
        c.fail("wall", entries, "polygon walls are 2D (a 3D tank's walls are [boundary] sides)")
    if not isinstance(entries, list):
        c.fail("wall", entries, "expected one or more [[wall]] tables")
    out = []
    shapes = {k: v for k, v in SOLID_SHAPES.items() if k != "circle"}
    for i, entry in enumerate(entries):
        key = f"wall[{i}]"
        if not isinstance(entry, dict):
            c.fail(key, entry, "expected a table with a box or a polygon")
        c.known(entry, WALL_KEYS, prefix=f"{key}.")
        shape = c.shape(key, entry, shapes)
        layers = c.whole(f"{key}.layers", entry.get("layers", geometry.DEFAULT_LAYERS), minimum=1)
        edges = None
        if "edges" in entry and "sides" in entry:
            c.fail(f"{key}.sides", entry["sides"], "give edges or sides, not both")
        n = len(shape.vertices)
        if "sides" in entry:
            if not isinstance(shape, geometry.Box):
                c.fail(f"{key}.sides", entry["sides"], "only a box has named sides; give a polygon's edges")
            sides = entry["sides"]
            if not isinstance(sides, list) or not sides:
                c.fail(f"{key}.sides", sides, f"expected a list of sides ({', '.join(geometry.Box.EDGES)})")
            for s in sides:
                c.string(f"{key}.sides", s, tuple(geometry.Box.EDGES))
            edges = shape.edges_of(sides)
        if "edges" in entry:
            raw = entry["edges"]
            if not isinstance(raw, list) or not raw:
                c.fail(f"{key}.edges", raw, f"expected a list of edge indices 0..{n - 1}")
            for e in raw:
                if isinstance(e, bool) or not isinstance(e, int) or not 0 <= e < n:
                    c.fail(f"{key}.edges", raw, f"{show(e)} is not an edge index 0..{n - 1}")
            if len(set(raw)) != len(raw):
                c.fail(f"{key}.edges", raw, "an edge is listed twice")
            edges = tuple(sorted(raw))
        out.append(Wall(shape=shape, edges=edges, layers=layers))
    return tuple(out)

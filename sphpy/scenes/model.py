"""Scenes as data: a TOML file or a built-in name, validated into a Scene.

    scene = sphpy.scene.load("dam-break", overrides=["nu=0", "h=0.05"])
    sim = scene.build()                 # a sphpy.Simulation, not yet stepped

A scene file (docs/scenes.md lists every key with its default):

    name = "dam-break"                  # default: the file's stem
    description = "one line for `sphpy scenes`"
    dimension = 2                       # or 3: every point then has [x, y, z]
    [domain]                            # where the fluid may be (inside the tank) [m]
    min = [0.0, 0.0]
    max = [5.0, 3.0]
    [physics]                           # any sphpy.Parameters field, by name
    h = 0.025
    eta = 0.1                           # or k, not both
    dt = 1e-4
    [boundary]
    walls = true                        # the course's push-back walls
    particles = false                   # boundary-particle walls outside the domain
    layers = 3
    sides = ["bottom", "left", "right"]
    [[fluid]]                           # one table per block: a box or a circle (a sphere in 3D)
    box = { min = [0.0, 0.0], max = [1.0, 2.0] }
    [[fluid]]
    circle = { center = [2.5, 2.0], radius = 0.3 }
    [output]
    fps = 30                            # frames per simulated second, or steps_per_frame
    until = 2.0
    color = "course"
    [reference]
    kind = "dam-break"                  # or "hydrostatic"
    a = 1.0

In 3D (dimension = 3, y up) boxes are cuboids, `circle` is a sphere (also
spelt `sphere = {center, radius}`), the walls gain the back and front sides
(z), and g has three components; everything else reads the same.

Boundary particles are placed outside [domain], layers x h thick on each of
`sides`, and the simulation's domain grows by that much; so fluid blocks,
references and `--set h=...` all keep meaning the same, whatever the walls.

Every bad input raises SceneError (a ValueError) before any particle is
made, with a one-line message naming the file, the key and the value:
"tank.toml: physics.h = -1: must be positive and finite".
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import NoReturn

import numpy as np
import tomli_w

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, from PyPI
    import tomli as tomllib

from sphpy import _core, reference, sampling, scene_solids, solids
from sphpy.simulation import Parameters, Simulation

#: How frames can be coloured: the course's rule, or a colormap of one field.
COLOR_MODES = ("course", "density", "pressure", "speed")

SECTIONS = (
    "name",
    "description",
    "dimension",
    "domain",
    "physics",
    "boundary",
    "fluid",
    "solid",
    "wall",
    "output",
    "reference",
)
DOMAIN_KEYS = ("min", "max")
BOUNDARY_KEYS = ("walls", "particles", "layers", "sides")
OUTPUT_KEYS = ("fps", "steps_per_frame", "until", "color")
REFERENCE_KEYS = ("kind", "a")
SHAPES = {"box": ("min", "max"), "circle": ("center", "radius"), "sphere": ("center", "radius")}
DIMENSIONS = (2, 3)
AXES = "xyz"

#: Pairs of keys that say the same thing two ways: a scene gives one of each.
EXCLUSIVE = {
    ("physics", "eta"): ("physics", "k"),
    ("physics", "k"): ("physics", "eta"),
    ("output", "fps"): ("output", "steps_per_frame"),
    ("output", "steps_per_frame"): ("output", "fps"),
}


def gravity(params: Parameters, dimension: int = 2) -> np.ndarray:
    """The gravity vector a simulation of these parameters uses [m/s^2] (the core's default when g is None)."""
    if params.g is not None:
        return np.asarray(params.g, dtype=np.float64)
    core = _core.Parameters2 if dimension == 2 else _core.Parameters3
    return np.asarray(core().g, dtype=np.float64)


def physics_keys() -> tuple[str, ...]:
    """The [physics] keys: the fields of sphpy.Parameters, whatever they are today."""
    return tuple(f.name for f in fields(Parameters))


class SceneError(ValueError):
    """A bad scene: one line, "<source>: <key> = <value>: <why>".

    source is the file (or built-in name, or "--set" for a command-line
    override); key is the dotted key ("physics.h", "fluid[1].box.min").
    """

    def __init__(self, source: str, key: str | None = None, value=None, why: str = "", *, has_value: bool = True):
        self.source, self.key, self.value, self.why = source, key, value, why
        parts = [str(source)]
        if key is not None:
            parts.append(f"{key} = {show(value)}" if has_value else key)
        parts.append(why)
        super().__init__(": ".join(p for p in parts if p).replace("\n", " "))


def show(value, limit: int = 80) -> str:
    """A value as TOML would write it, on one line and at most `limit` characters."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {show(v, limit)}" for k, v in value.items()) + "}"
    else:
        text = str(value)
    text = text.replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


# --- shapes -------------------------------------------------------------------------


@dataclass(frozen=True)
class Box:
    """An axis-aligned block of fluid [min, max] [m]: a rectangle in 2D, a cuboid in 3D."""

    min: tuple[float, ...]
    max: tuple[float, ...]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.min), np.array(self.max)

    def sample(self, h: float) -> np.ndarray:
        return sampling.box(self.min, self.max, h)

    def to_dict(self) -> dict:
        return {"box": {"min": list(self.min), "max": list(self.max)}}


@dataclass(frozen=True)
class Circle:
    """A disc of fluid |x - center| < radius [m]."""

    center: tuple[float, ...]
    radius: float

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        c = np.array(self.center)
        return c - self.radius, c + self.radius

    def sample(self, h: float) -> np.ndarray:
        return sampling.circle(self.center, self.radius, h)

    def to_dict(self) -> dict:
        return {"circle": {"center": list(self.center), "radius": self.radius}}


@dataclass(frozen=True)
class Sphere(Circle):
    """A ball of fluid |x - center| < radius [m]: the 3D circle."""

    def sample(self, h: float) -> np.ndarray:
        return sampling.sphere(self.center, self.radius, h)

    def to_dict(self) -> dict:
        return {"sphere": {"center": list(self.center), "radius": self.radius}}


def _overlap(a: Box | Circle, b: Box | Circle) -> bool:
    """Whether two blocks share area (touching edges is fine: lattices then tile)."""
    eps = 1e-9
    if isinstance(a, Circle) and isinstance(b, Box):
        a, b = b, a
    if isinstance(a, Box) and isinstance(b, Box):
        return all(min(a.max[i], b.max[i]) - max(a.min[i], b.min[i]) > eps for i in range(len(a.min)))
    if isinstance(a, Box):  # b is a circle: distance from its centre to the box
        c = np.array(b.center)
        nearest = np.clip(c, a.min, a.max)
        return float(np.linalg.norm(c - nearest)) < b.radius - eps
    return float(np.linalg.norm(np.subtract(a.center, b.center))) < a.radius + b.radius - eps


# --- the scene ------------------------------------------------------------------------


@dataclass(frozen=True)
class Boundary:
    """How the domain holds the fluid.

    walls: the course's push-back walls half a spacing inside the simulation
    domain's edges (resolveCollision). particles: boundary-particle walls
    `layers` spacings thick outside the scene's domain, on `sides`.
    """

    walls: bool = True
    particles: bool = False
    layers: int = sampling.DEFAULT_WALL_LAYERS
    sides: tuple[str, ...] = ("bottom", "left", "right")


@dataclass(frozen=True)
class Output:
    """Frames: one every 1/fps simulated seconds, or every steps_per_frame steps, until `until` [s]."""

    fps: float = 30.0
    steps_per_frame: int | None = None
    until: float = 1.0
    color: str = "course"


@dataclass(frozen=True)
class Reference:
    """A reference solution the run log compares with (sphpy.reference)."""

    kind: str
    a: float | None = None  # dam-break column width [m]


@dataclass(frozen=True)
class Scene:
    """A validated scene. Build the simulation with build(); keep it as text with to_toml()."""

    name: str
    description: str
    domain: tuple[tuple[float, ...], tuple[float, ...]]
    params: Parameters
    fluid: tuple[Box | Circle, ...]
    boundary: Boundary = Boundary()
    output: Output = Output()
    reference: Reference | None = None
    dimension: int = 2
    #: [[solid]] and [[wall]] tables (sphpy.scene_solids): obstacles, moving and floating bodies, polygon walls.
    solids: tuple[scene_solids.Solid, ...] = ()
    walls: tuple[scene_solids.Wall, ...] = ()
    source: str = field(default="<scene>", compare=False)
    #: {dotted key: "--set"} for the keys a command-line override gave.
    origins: Mapping[str, str] = field(default_factory=dict, compare=False)

    # --- geometry -----------------------------------------------------------------
    def wall_thickness(self) -> float:
        """Thickness of the boundary-particle walls [m] (0 without them)."""
        return self.boundary.layers * self.params.h if self.boundary.particles else 0.0

    def simulation_domain(self, grow_for_walls: bool = True) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The solver's domain: the scene's domain grown by the boundary-particle walls
        (and, with grow_for_walls, to hold the [[wall]] particles)."""
        lo, hi = (np.array(c, dtype=np.float64) for c in self.domain)
        t = self.wall_thickness()
        sides = self.boundary.sides if self.boundary.particles else ()
        lower, upper = ("left", "bottom", "back"), ("right", "top", "front")
        lo -= [t if lower[a] in sides else 0.0 for a in range(self.dimension)]
        hi += [t if upper[a] in sides else 0.0 for a in range(self.dimension)]
        walls = self.polygon_wall_positions() if grow_for_walls else None
        if walls is not None:  # and around the [[wall]] particles, with the half spacing each stands for
            lo = np.minimum(lo, walls.min(axis=0) - 0.5 * self.params.h)
            hi = np.maximum(hi, walls.max(axis=0) + 0.5 * self.params.h)
        return tuple(lo.tolist()), tuple(hi.tolist())

    def fluid_positions(self) -> np.ndarray:
        """(N, D) float32 positions of all fluid blocks at spacing h, in block order."""
        blocks = []
        for i, block in enumerate(self.fluid):
            try:
                pts = block.sample(self.params.h)
            except ValueError as err:
                raise SceneError(self.source, f"fluid[{i}]", block.to_dict(), str(err)) from None
            if len(pts) == 0:
                raise SceneError(
                    self.source, f"fluid[{i}]", block.to_dict(), f"holds no particle at h = {self.params.h}"
                )
            blocks.append(pts)
        fluid = np.ascontiguousarray(np.concatenate(blocks))
        if self.solids or self.walls:  # nothing inside a solid or behind a wall
            h = self.params.h
            fluid = solids.remove_overlap(fluid, [s.shape for s in self.solids], h)
            for wall in self.walls:
                fluid = fluid[wall.shape.signed_distance(fluid) < -0.5 * h + 1e-6 * h]
            if len(fluid) == 0:
                raise SceneError(
                    self.source,
                    "fluid",
                    None,
                    "no fluid particle is left outside the solids and inside the walls",
                    has_value=False,
                )
        return np.ascontiguousarray(fluid, dtype=np.float32)

    def polygon_wall_positions(self) -> np.ndarray | None:
        """(M, 2) float32 particles of the [[wall]] tables (sphpy.solids.wall), or None without them."""
        if not self.walls:
            return None
        parts = []
        for i, wall in enumerate(self.walls):
            try:
                parts.append(wall.particles(self.params.h))
            except ValueError as err:
                raise SceneError(self.source, f"wall[{i}]", wall.to_dict(), str(err)) from None
        return np.ascontiguousarray(np.concatenate(parts), dtype=np.float32)

    def bodies(self) -> list[solids.Body]:
        """The [[solid]] tables as sphpy.solids.Body, in order."""
        return [s.body() for s in self.solids]

    def boundary_positions(self) -> np.ndarray | None:
        """(M, D) float32 boundary-particle positions of the walls ([boundary] and [[wall]]), or None."""
        polygons = self.polygon_wall_positions()
        if not self.boundary.particles:
            return polygons
        lo, hi = self.simulation_domain(grow_for_walls=False)
        try:
            walls, _ = sampling.tank(lo, hi, self.params.h, self.boundary.layers, self.boundary.sides)
        except ValueError as err:
            raise SceneError(self.source, "boundary", _boundary_dict(self.boundary), str(err)) from None
        return walls if polygons is None else np.ascontiguousarray(np.concatenate([walls, polygons]))

    def build(self, threads: int = 0) -> Simulation:
        """The scene's Simulation at t = 0. Raises SceneError for what only the core can check."""
        fluid = self.fluid_positions()
        walls = self.boundary_positions()
        try:
            return Simulation(
                fluid,
                walls,
                domain=self.simulation_domain(),
                params=self.params,
                walls=self.boundary.walls,
                threads=threads,
                bodies=self.bodies(),
            )
        except ValueError as err:  # the core's message names the parameter: "nu = -1: ..."
            message = str(err)
            name = message.split(" = ", 1)[0]
            if name in physics_keys():
                key = f"physics.{name}"
                raise SceneError(self.origins.get(key, self.source), why=f"physics.{message}") from None
            if message.startswith("bodies["):  # the core's and Simulation's name for [[solid]] k
                message = "solid[" + message[len("bodies[") :]
            raise SceneError(self.source, why=message) from None

    def reference_evaluator(self):
        """sim -> signed relative error against the scene's reference, or None without one."""
        if self.reference is None:
            return None
        lo, hi = self.domain
        return reference.evaluator(
            self.reference.kind,
            fluid_lo=lo,
            fluid_hi=hi,
            h=self.params.h,
            rho0=self.params.rho0,
            g=float(np.linalg.norm(gravity(self.params, self.dimension))),
            a=self.reference.a,
        )

    # --- frames -------------------------------------------------------------------
    def steps_per_frame(self) -> int | None:
        """Solver steps between frames at a fixed dt (None when dt is not a number)."""
        dt = self.params.dt
        if isinstance(dt, bool) or not isinstance(dt, (int, float)):
            return None
        if self.output.steps_per_frame is not None:
            return self.output.steps_per_frame
        return max(1, round(1.0 / (self.output.fps * dt)))

    def frame_interval(self) -> float:
        """Simulated seconds between frames: a whole number of steps at a fixed dt, else 1/fps."""
        spf = self.steps_per_frame()
        return spf * float(self.params.dt) if spf is not None else 1.0 / self.output.fps

    def frame_count(self, until: float | None = None) -> int:
        """Frames of a run to `until` [s] (default: the scene's), the one at t = 0 included."""
        until = self.output.until if until is None else until
        return int(math.floor(until / self.frame_interval() + 1e-9)) + 1

    def frame_times(self, *, until: float | None = None, frames: int | None = None) -> np.ndarray:
        """Simulated times of the frames: 0, interval, 2 interval, ... (`frames` of them, or to `until`)."""
        n = self.frame_count(until) if frames is None else frames
        return self.frame_interval() * np.arange(n, dtype=np.float64)

    # --- as data -------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The scene as the plain data of its TOML file (every value resolved)."""
        physics = {}
        for f in fields(Parameters):
            value = getattr(self.params, f.name)
            if value is None:  # TOML has no null: an unset optional is left out
                continue
            physics[f.name] = list(value) if isinstance(value, tuple) else value
        if "k" in physics:
            physics.pop("eta", None)  # k given: eta is not used
        out = {"until": self.output.until, "color": self.output.color}
        if self.output.steps_per_frame is not None:
            out["steps_per_frame"] = self.output.steps_per_frame
        else:
            out["fps"] = self.output.fps
        data = {
            "name": self.name,
            "description": self.description,
            **({"dimension": self.dimension} if self.dimension != 2 else {}),  # 2D files stay as they were
            "domain": {"min": list(self.domain[0]), "max": list(self.domain[1])},
            "physics": physics,
            "boundary": _boundary_dict(self.boundary),
            "fluid": [b.to_dict() for b in self.fluid],
            **({"solid": [s.to_dict() for s in self.solids]} if self.solids else {}),
            **({"wall": [w.to_dict() for w in self.walls]} if self.walls else {}),
            "output": out,
        }
        if self.reference is not None:
            data["reference"] = {
                k: v for k, v in (("kind", self.reference.kind), ("a", self.reference.a)) if v is not None
            }
        return data

    def to_toml(self) -> str:
        """The scene as a TOML file that loads back to an equal Scene."""
        return tomli_w.dumps(self.to_dict())

    def override(self, overrides: Iterable[str] | Mapping[str, object]) -> Scene:
        """A copy with `--set` style overrides ("nu=0" or {"nu": 0}) applied and validated."""
        data, origins = apply_overrides(self.to_dict(), overrides)
        return from_dict(data, source=self.source, origins={**self.origins, **origins})


def _boundary_dict(b: Boundary) -> dict:
    return {"walls": b.walls, "particles": b.particles, "layers": b.layers, "sides": list(b.sides)}


# --- reading ----------------------------------------------------------------------------


def builtin_names() -> list[str]:
    """Names of the built-in scenes (the .toml files in sphpy/scenes)."""
    return sorted(p.name[:-5] for p in resources.files("sphpy.scenes").iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scene."""
    return (resources.files("sphpy.scenes") / f"{name}.toml").read_text(encoding="utf-8")


def read(spec: str | Path) -> tuple[str, str, str]:
    """(source, default name, text) of a scene given as a file path or a built-in name."""
    spec_text = str(spec)
    path = Path(spec_text)
    if isinstance(spec, Path) or spec_text.endswith(".toml") or "/" in spec_text or path.is_file():
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise SceneError(spec_text, why=f"cannot read the scene file ({err.strerror or err})") from None
        try:
            return spec_text, path.stem, raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise SceneError(spec_text, why=f"not UTF-8 text (byte {err.start})") from None
    if spec_text in builtin_names():
        return spec_text, spec_text, builtin_text(spec_text)
    raise SceneError(spec_text, why=f"no such scene file or built-in scene (built-in: {', '.join(builtin_names())})")


def load(spec: str | Path, overrides: Iterable[str] | Mapping[str, object] = ()) -> Scene:
    """A validated Scene from a file path or a built-in name, with `--set` overrides applied."""
    source, stem, text = read(spec)
    return loads(text, source=source, default_name=stem, overrides=overrides)


def loads(
    text: str,
    *,
    source: str = "<scene>",
    default_name: str = "scene",
    overrides: Iterable[str] | Mapping[str, object] = (),
) -> Scene:
    """A validated Scene from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(source, why=f"malformed TOML: {err}") from None
    data.setdefault("name", default_name)
    data, origins = apply_overrides(data, overrides)
    return from_dict(data, source=source, origins=origins)


# --- overrides ----------------------------------------------------------------------------


def override_keys() -> dict[str, tuple[str, str]]:
    """Short `--set` keys and the (section, key) each stands for."""
    keys = {name: ("physics", name) for name in physics_keys()}
    keys.update({k: ("output", k) for k in OUTPUT_KEYS})
    keys.update({k: ("boundary", k) for k in BOUNDARY_KEYS})
    return keys


def parse_value(text: str):
    """A `--set` value read as a TOML value ("1e-4", "true", "[0, -9.8]"), else the plain string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: Iterable[str] | Mapping[str, object]) -> tuple[dict, dict]:
    """Scene data with overrides applied, and {dotted key: "--set"} for error messages.

    An override is "KEY=VALUE" (the value read by parse_value) or a mapping
    entry; KEY is a short key (a Parameters field, "until", "walls", ...) or
    "section.key". Setting one key of a pair (eta/k, fps/steps_per_frame)
    drops the other, so `--set eta=0.1` works on a scene that gave k.
    """
    items = overrides.items() if isinstance(overrides, Mapping) else (_split(o) for o in overrides)
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    origins: dict[str, str] = {}
    short = override_keys()
    sections = {
        "physics": physics_keys(),
        "output": OUTPUT_KEYS,
        "boundary": BOUNDARY_KEYS,
        "reference": REFERENCE_KEYS,
        "domain": DOMAIN_KEYS,
    }
    for key, value in items:
        if key in short:
            section, name = short[key]
        elif key.count(".") == 1 and key.split(".")[0] in sections and key.split(".")[1] in sections[key.split(".")[0]]:
            section, name = key.split(".")
        else:
            known = ", ".join(
                list(short) + [f"reference.{k}" for k in REFERENCE_KEYS] + [f"domain.{k}" for k in DOMAIN_KEYS]
            )
            raise SceneError("--set", key, value, f"not a scene key (known: {known})")
        table = data.get(section)
        if not isinstance(table, dict):
            table = {}
        table[name] = value
        other = EXCLUSIVE.get((section, name))
        if other is not None and other[0] == section:
            table.pop(other[1], None)
        data[section] = table
        origins[f"{section}.{name}"] = "--set"
    return data, origins


def _split(text) -> tuple[str, object]:
    if not isinstance(text, str) or "=" not in text:
        raise SceneError("--set", why=f"{show(text)}: expected KEY=VALUE")
    key, value = text.split("=", 1)
    if not key.strip():
        raise SceneError("--set", why=f"{show(text)}: expected KEY=VALUE")
    return key.strip(), parse_value(value.strip())


# --- validation ------------------------------------------------------------------------------


class _Checker:
    """Reads plain scene data, failing with a SceneError that names source, key and value."""

    def __init__(self, source: str, origins: Mapping[str, str], dimension: int = 2):
        self.source, self.origins, self.dimension = source, origins, dimension

    def fail(self, key: str, value, why: str, *, has_value: bool = True) -> NoReturn:
        origin = next((o for k, o in self.origins.items() if key == k or key.startswith(k + ".")), self.source)
        raise SceneError(origin, key, value, why, has_value=has_value)

    def table(self, data: dict, key: str, known, *, required: bool = False) -> dict:
        if key not in data:
            if required:
                self.fail(key, None, "missing (a scene needs it)", has_value=False)
            return {}
        value = data[key]
        if not isinstance(value, dict):
            self.fail(key, value, "expected a table")
        self.known(value, known, prefix=f"{key}.")
        return value

    def shape(self, key: str, spec, keys) -> dict:
        """A shape's table (box = {min, max}, ...): a table with exactly `keys`, for fluid blocks and solids."""
        if not isinstance(spec, dict):
            self.fail(key, spec, f"expected a table {{{', '.join(keys)}}}")
        self.known(spec, keys, prefix=f"{key}.")
        for k in keys:
            if k not in spec:
                self.fail(f"{key}.{k}", None, "missing", has_value=False)
        return spec

    def known(self, table: dict, known, prefix: str = "") -> None:
        for k, v in table.items():
            if k not in known:
                self.fail(f"{prefix}{k}", v, f"unknown key (known: {', '.join(known)})")

    def number(self, key: str, value, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, value, "expected a number")
        if not math.isfinite(value):
            self.fail(key, value, "must be finite")
        if positive and not value > 0:
            self.fail(key, value, "must be positive")
        return float(value)

    def whole(self, key: str, value, *, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, value, "expected a whole number")
        if value < minimum:
            self.fail(key, value, f"must be >= {minimum}")
        return int(value)

    def boolean(self, key: str, value) -> bool:
        if not isinstance(value, bool):
            self.fail(key, value, "expected true or false")
        return value

    def string(self, key: str, value, choices=None) -> str:
        if not isinstance(value, str):
            self.fail(key, value, "expected a string")
        if choices is not None and value not in choices:
            self.fail(key, value, f"unknown (known: {', '.join(choices)})")
        return value

    def point(self, key: str, value) -> tuple[float, ...]:
        """A point of the scene's dimension: [x, y] in 2D, [x, y, z] in 3D."""
        d = self.dimension
        if not isinstance(value, (list, tuple)) or len(value) != d:
            axes = ", ".join(AXES[:d])
            extra = (
                f" (this scene has dimension = {d})"
                if isinstance(value, (list, tuple)) and len(value) in DIMENSIONS
                else ""
            )
            self.fail(key, value, f"expected {'two' if d == 2 else 'three'} numbers [{axes}]{extra}")
        return tuple(self.number(key, v) for v in value)


def _physics(c: _Checker, table: dict) -> Parameters:
    """Parameters from [physics]: each key a Parameters field, checked by its annotation."""
    if "eta" in table and "k" in table:
        c.fail("physics.k", table["k"], "give eta or k, not both")
    values = {}
    for f in fields(Parameters):
        if f.name in table:
            values[f.name] = _physics_value(c, f, table[f.name])
    if "h" in values and not values["h"] > 0:
        c.fail("physics.h", table["h"], "must be positive (it is the particle spacing)")
    return Parameters(**values)


def _physics_value(c: _Checker, f, value):
    """The one place a [physics] value is type-checked, by the field's annotation.

    A field whose annotation is not listed here passes through unchanged and
    is checked by Simulation (which raises ValueError naming it); a new kind
    of field gets its rule here.
    """
    kind = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    kind = kind.replace(" | None", "")  # TOML has no null: an optional field's value is never None here
    key = f"physics.{f.name}"
    if kind == "float":
        return c.number(key, value)
    if kind == "float | str":  # a number, or a word Simulation knows (dt = "adaptive", wall_friction = "no-slip")
        return value if isinstance(value, str) else c.number(key, value)
    if kind == "int":
        return c.whole(key, value, minimum=-(2**31))
    if kind == "bool":
        return c.boolean(key, value)
    if kind == "tuple":
        return c.point(key, value)
    return value


def from_dict(data: Mapping, *, source: str = "<scene>", origins: Mapping[str, str] | None = None) -> Scene:
    """A validated Scene from plain data (as tomllib returns it)."""
    c = _Checker(source, origins or {})
    c.known(data, SECTIONS)
    name = c.string("name", data.get("name", "scene"))
    description = c.string("description", data.get("description", ""))
    dimension = data.get("dimension", 2)
    if isinstance(dimension, bool) or dimension not in DIMENSIONS:
        c.fail("dimension", dimension, "expected 2 or 3")
    c.dimension = dimension = int(dimension)

    dom = c.table(data, "domain", DOMAIN_KEYS, required=True)
    for k in DOMAIN_KEYS:
        if k not in dom:
            c.fail(f"domain.{k}", None, "missing", has_value=False)
    lo, hi = c.point("domain.min", dom["min"]), c.point("domain.max", dom["max"])
    if not all(b > a for a, b in zip(lo, hi)):
        c.fail("domain.max", dom["max"], f"must exceed domain.min = {show(dom['min'])} along every axis")

    params = _physics(c, c.table(data, "physics", physics_keys()))

    bt = c.table(data, "boundary", BOUNDARY_KEYS)
    d = Boundary()
    known_sides = sampling.SIDES if dimension == 2 else sampling.SIDES_3D
    sides = bt.get("sides", list(sampling.DEFAULT_SIDES[dimension]))
    if not isinstance(sides, list):
        c.fail("boundary.sides", sides, f"expected a list of sides ({', '.join(known_sides)})")
    for s in sides:
        if dimension == 2 and s in sampling.SIDES_3D and s not in known_sides:
            c.fail("boundary.sides", s, "back and front are the z sides of a 3D scene (this one has dimension = 2)")
        c.string("boundary.sides", s, known_sides)
    if len(set(sides)) != len(sides):
        c.fail("boundary.sides", sides, "a side is listed twice")
    boundary = Boundary(
        walls=c.boolean("boundary.walls", bt.get("walls", d.walls)),
        particles=c.boolean("boundary.particles", bt.get("particles", d.particles)),
        layers=c.whole("boundary.layers", bt.get("layers", d.layers), minimum=1),
        sides=tuple(sides),
    )

    blocks = _fluid(c, data.get("fluid"), lo, hi)
    solid_tables = scene_solids.read_solids(c, data.get("solid"), lo, hi, dimension)
    wall_tables = scene_solids.read_walls(c, data.get("wall"), dimension)

    ot = c.table(data, "output", OUTPUT_KEYS)
    if "fps" in ot and "steps_per_frame" in ot:
        c.fail("output.steps_per_frame", ot["steps_per_frame"], "give fps or steps_per_frame, not both")
    o = Output()
    output = Output(
        fps=c.number("output.fps", ot.get("fps", o.fps), positive=True),
        steps_per_frame=(
            None if "steps_per_frame" not in ot else c.whole("output.steps_per_frame", ot["steps_per_frame"], minimum=1)
        ),
        until=c.number("output.until", ot.get("until", o.until), positive=True),
        color=c.string("output.color", ot.get("color", o.color), COLOR_MODES),
    )

    ref = None
    if "reference" in data:
        rt = c.table(data, "reference", REFERENCE_KEYS)
        if "kind" not in rt:
            c.fail("reference.kind", None, f"missing ({', '.join(reference.KINDS)})", has_value=False)
        kind = c.string("reference.kind", rt["kind"], reference.KINDS)
        a = None
        if kind == "dam-break":
            if "a" not in rt:
                c.fail("reference.a", None, "missing (the column width [m])", has_value=False)
            a = c.number("reference.a", rt["a"], positive=True)
            if hi[0] - lo[0] < 4 * a - 1e-9:
                c.fail(
                    "reference.a",
                    rt["a"],
                    f"the tank ({hi[0] - lo[0]:g} m) must be at least 4a long (Martin & Moyce's geometry)",
                )
        elif "a" in rt:
            c.fail("reference.a", rt["a"], f"only the dam-break reference takes a, not {kind}")
        ref = Reference(kind=kind, a=a)

    return Scene(
        name=name,
        description=description,
        domain=(lo, hi),
        params=params,
        fluid=blocks,
        boundary=boundary,
        output=output,
        reference=ref,
        dimension=dimension,
        solids=solid_tables,
        walls=wall_tables,
        source=source,
        origins=dict(c.origins),
    )


def _fluid(c: _Checker, entries, lo, hi) -> tuple[Box | Circle, ...]:
    if entries is None:
        c.fail("fluid", None, "missing: a scene needs at least one [[fluid]] block", has_value=False)
    if not isinstance(entries, list) or not entries:
        c.fail("fluid", entries, "expected one or more [[fluid]] tables")
    blocks: list[Box | Circle] = []
    for i, entry in enumerate(entries):
        key = f"fluid[{i}]"
        if not isinstance(entry, dict):
            c.fail(key, entry, "expected a table with a box or a circle")
        if c.dimension == 2 and "sphere" in entry:
            c.fail(
                f"{key}.sphere", entry["sphere"], "unknown key in 2D (known: box, circle; a sphere needs dimension = 3)"
            )
        c.known(entry, tuple(SHAPES), prefix=f"{key}.")
        if len(entry) != 1:
            c.fail(key, entry, "give exactly one shape: box = {min, max} or circle = {center, radius}")
        ((shape, spec),) = entry.items()
        skey = f"{key}.{shape}"
        c.shape(skey, spec, SHAPES[shape])
        if shape == "box":
            bmin, bmax = c.point(f"{skey}.min", spec["min"]), c.point(f"{skey}.max", spec["max"])
            if not all(b > a for a, b in zip(bmin, bmax)):
                c.fail(f"{skey}.max", spec["max"], f"must exceed min = {show(spec['min'])} along every axis")
            block: Box | Circle = Box(bmin, bmax)
        else:  # a circle, or in 3D a sphere (either spelling)
            ball = Circle if c.dimension == 2 else Sphere
            block = ball(
                c.point(f"{skey}.center", spec["center"]), c.number(f"{skey}.radius", spec["radius"], positive=True)
            )
        b_lo, b_hi = block.bounds()
        tol = 1e-9 * max(1.0, *map(abs, lo), *map(abs, hi))
        if np.any(b_lo < np.array(lo) - tol) or np.any(b_hi > np.array(hi) + tol):
            c.fail(skey, spec, f"lies outside the domain {show(list(lo))}-{show(list(hi))}")
        for j, other in enumerate(blocks):
            if _overlap(block, other):
                c.fail(skey, spec, f"overlaps fluid[{j}] (particles would sit on top of each other)")
        blocks.append(block)
    return tuple(blocks)

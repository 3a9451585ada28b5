"""The Scene: a validated scene, and what it builds (particles, bodies, the Simulation, frame times)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields

import numpy as np
import tomli_w

from sphpy import _core, geometry, reference
from sphpy.scenes import schema, solids
from sphpy.scenes.checker import check
from sphpy.scenes.overrides import apply_overrides
from sphpy.scenes.schema import Boundary, Output, Reference, SceneError, boundary_dict, physics_keys
from sphpy.simulation import Parameters, Simulation


def gravity(params: Parameters, dimension: int = 2) -> np.ndarray:
    """The gravity vector a simulation of these parameters uses [m/s^2] (the core's default when g is None)."""
    if params.g is not None:
        return np.asarray(params.g, dtype=np.float64)
    core = _core.Parameters2 if dimension == 2 else _core.Parameters3
    return np.asarray(core().g, dtype=np.float64)


@dataclass(frozen=True)
class Scene:
    """A validated scene. Build the simulation with build(); keep it as text with to_toml()."""

    name: str
    description: str
    domain: tuple[tuple[float, ...], tuple[float, ...]]
    params: Parameters
    fluid: tuple  # sphpy.geometry shapes: Box, Circle (2D), Sphere (3D)
    boundary: Boundary = Boundary()
    output: Output = Output()
    reference: Reference | None = None
    dimension: int = 2
    #: [[solid]] and [[wall]] tables (sphpy.scenes.solids): obstacles, moving and floating bodies, polygon walls.
    solids: tuple[solids.Solid, ...] = ()
    walls: tuple[solids.Wall, ...] = ()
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
            fluid = geometry.remove_overlap(fluid, [s.shape for s in self.solids], h)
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
        """(M, 2) float32 particles of the [[wall]] tables (sphpy.geometry.wall), or None without them."""
        if not self.walls:
            return None
        parts = []
        for i, wall in enumerate(self.walls):
            try:
                parts.append(wall.particles(self.params.h))
            except ValueError as err:
                raise SceneError(self.source, f"wall[{i}]", wall.to_dict(), str(err)) from None
        return np.ascontiguousarray(np.concatenate(parts), dtype=np.float32)

    def bodies(self) -> list[geometry.Body]:
        """The [[solid]] tables as sphpy.geometry.Body, in order."""
        return [s.body() for s in self.solids]

    def boundary_positions(self) -> np.ndarray | None:
        """(M, D) float32 boundary-particle positions of the walls ([boundary] and [[wall]]), or None."""
        polygons = self.polygon_wall_positions()
        if not self.boundary.particles:
            return polygons
        lo, hi = self.simulation_domain(grow_for_walls=False)
        try:
            walls, _ = geometry.tank(lo, hi, self.params.h, self.boundary.layers, self.boundary.sides)
        except ValueError as err:
            raise SceneError(self.source, "boundary", boundary_dict(self.boundary), str(err)) from None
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
        for f in fields(schema.Parameters):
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
            "boundary": boundary_dict(self.boundary),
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
        return Scene(**check(data, source=self.source, origins={**self.origins, **origins}))

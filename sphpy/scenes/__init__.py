"""Scenes as data: a TOML file or a built-in name, validated into a Scene.

    scene = sphpy.scenes.load("dam-break", overrides=["nu=0", "h=0.05"])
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

The .toml files in this package are the built-in scenes: `sphpy scenes`
lists them and `sphpy run NAME` runs one. Modules: schema (sections, keys,
SceneError), checker (plain data to validated parts, one reader of shapes),
solids ([[solid]] and [[wall]] tables), overrides (--set), model (Scene),
reader (files and built-in names), course (the course scene in Python),
memory (the memory a scene needs, checked before it is built).

Bounds (docs/scenes.md, "Bounds"): a scene file is a regular file of at most
4 MB; a name is a file name, never a path; numbers lie in float32's range;
at most 2^31 - 1 steps between frames and 1,000,000 frames in a run.
"""

from sphpy.scenes.course import COURSE_BLOCK, COURSE_DOMAIN, COURSE_STEPS_PER_FRAME, course_scene
from sphpy.scenes.model import Scene, gravity
from sphpy.scenes.overrides import apply_overrides, override_keys, parse_value
from sphpy.scenes.reader import builtin_names, builtin_text, from_dict, load, loads, read
from sphpy.scenes.schema import (
    BOUNDARY_KEYS,
    COLOR_MODES,
    DOMAIN_KEYS,
    OUTPUT_KEYS,
    REFERENCE_KEYS,
    SECTIONS,
    Boundary,
    Output,
    Reference,
    SceneError,
    physics_keys,
    show,
)
from sphpy.scenes.solids import Solid, Wall

__all__ = [
    "BOUNDARY_KEYS",
    "COLOR_MODES",
    "COURSE_BLOCK",
    "COURSE_DOMAIN",
    "COURSE_STEPS_PER_FRAME",
    "DOMAIN_KEYS",
    "OUTPUT_KEYS",
    "REFERENCE_KEYS",
    "SECTIONS",
    "Boundary",
    "Output",
    "Reference",
    "Scene",
    "SceneError",
    "Solid",
    "Wall",
    "apply_overrides",
    "builtin_names",
    "builtin_text",
    "course_scene",
    "from_dict",
    "gravity",
    "load",
    "loads",
    "override_keys",
    "parse_value",
    "physics_keys",
    "read",
    "show",
]

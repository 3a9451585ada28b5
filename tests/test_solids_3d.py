"""3D solids in scene files: a cuboid and a sphere, static and kinematic (dimension = 3).

Shapes become their 3D selves (box -> solids.Box, sphere or circle ->
solids.Sphere), sampled three layers deep inside at spacing h; fluid less
than h/2 from a solid is removed as in 2D. Dynamic 3D solids, polygons and
the turning motions are refused with one line naming the key.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphpy import geometry as solids
from sphpy import scenes as S
from sphpy.io import vtk
from sphpy.viz import render

H = 0.05

#: A 1 x 0.6 x 0.5 m tank, fluid 0.4 m deep, a static cuboid and sphere in it and a cuboid
#: sliding along x above it (about 1,400 fluid particles).
SCENE_3D = """
dimension = 3
[domain]
min = [0.0, 0.0, 0.0]
max = [1.0, 0.6, 0.5]
[physics]
h = 0.05
eta = 0.1
dt = 2e-4
[boundary]
particles = true
[[fluid]]
box = { min = [0.0, 0.0, 0.0], max = [1.0, 0.4, 0.5] }
[[solid]]
name = "block"
box = { min = [0.1, 0.0, 0.1], max = [0.4, 0.3, 0.35] }
[[solid]]
name = "ball"
sphere = { center = [0.7, 0.2, 0.25], radius = 0.15 }
[[solid]]
name = "slider"
box = { min = [0.1, 0.45, 0.1], max = [0.3, 0.55, 0.3] }
motion = "translation"
velocity = [0.5, 0.0, 0.1]
"""


def _inside(shape, x, h=H) -> int:
    """How many of the points lie less than h/2 from the shape or inside it."""
    return int(np.count_nonzero(shape.signed_distance(x) < 0.5 * h - 1e-5))


def test_a_3d_scene_with_a_cuboid_and_a_sphere_loads_and_removes_the_fluid_inside():
    scene = S.loads(SCENE_3D, source="tank3d.toml")
    block, ball, slider = scene.solids
    assert isinstance(block.shape, solids.Box) and isinstance(ball.shape, solids.Sphere)
    assert [s.kind for s in scene.solids] == ["static", "static", "kinematic"]
    assert S.loads(scene.to_toml()) == scene
    assert S.loads(SCENE_3D.replace("sphere = {", "circle = {")).solids[1] == ball  # circle means sphere in 3D
    fluid = scene.fluid_positions()
    full = 20 * 8 * 10
    assert [_inside(s.shape, fluid) for s in scene.solids] == [0, 0, 0]
    assert full - len(fluid) == 6 * 6 * 5 + _inside(ball.shape, scene.fluid[0].sample(H))
    sim = scene.build()
    # each solid's particles are the helper's layers, at the solver's (float32) spacing
    h = float(sim.core.parameters.h)
    np.testing.assert_array_equal(sim.positions[sim.body_rows(0)], block.shape.particles(h))
    np.testing.assert_array_equal(sim.positions[sim.body_rows(1)], ball.shape.particles(h))
    sim.step(10)
    x = sim.positions[: sim.n_fluid]
    assert [_inside(s.shape, x, 0.0) for s in scene.solids[:2]] == [0, 0]


def test_solid_particles_are_three_layers_inside_the_surface():
    cuboid = solids.Box((0.0, 0.0, 0.0), (0.4, 0.4, 0.35))
    pts = cuboid.particles(H)
    depth = -cuboid.signed_distance(pts)
    assert depth.min() == pytest.approx(0.5 * H, abs=1e-6) and depth.max() < 3 * H
    assert len(pts) == 8 * 8 * 7 - 2 * 2 * 1  # the lattice less the core deeper than three layers
    assert len(cuboid.particles(H, layers=None)) == 8 * 8 * 7
    ball = solids.Sphere((0.0, 0.0, 0.0), 0.3)
    pts = ball.particles(H).astype(np.float64)
    r = np.linalg.norm(pts, axis=1)
    np.testing.assert_allclose(np.unique(np.round(r, 5)), [0.175, 0.225, 0.275], atol=1e-5)
    near = np.sort(np.linalg.norm(pts[:, None] - pts[None], axis=2), axis=1)[:, 1]
    assert 0.8 * H < near.min() and near.mean() == pytest.approx(H, rel=0.1)
    with pytest.raises(ValueError, match="dynamic bodies are 2D only"):
        solids.Body(ball, density=500.0)


def test_a_translating_cuboid_moves_with_its_velocity_and_frames_and_vtk_carry_it(tmp_path):
    scene = S.loads(SCENE_3D)
    sim = scene.build()
    rows = sim.body_rows(2)
    x0 = np.array(sim.positions[rows], dtype=np.float64)
    sim.step(10)
    t = sim.time
    np.testing.assert_allclose(sim.positions[rows], x0 + t * np.array([0.5, 0.0, 0.1]), atol=1e-5)
    state = sim.body_state(2)
    np.testing.assert_allclose(state.velocity, [0.5, 0.0, 0.1], atol=1e-6)
    # a side-view frame draws the solids' particles (the fluid's cover the back of the tank)
    r = render.for_simulation(sim, width=200)
    frame = r.render()
    row, col = r.pixel_of(0.7, 0.2)
    assert tuple(frame[row, col]) != (255, 255, 255)
    drawn = r._body_points.get_offsets()
    assert len(drawn) > 0
    row, col = r.pixel_of(*sim.positions[rows].mean(axis=0)[:2])  # the slider, above the fluid
    assert np.allclose(frame[row, col] / 255.0, np.array(render.SOLID_COLORS["kinematic"]), atol=0.25)
    # the VTK file holds every particle, the bodies' with kind 1
    mesh = vtk.particle_mesh(
        sim.positions, densities=sim.densities, pressures=sim.pressures, velocities=sim.velocities, kinds=sim.kinds
    )
    assert len(mesh.points) == sim.n_fluid + sim.n_boundary
    np.testing.assert_allclose(mesh.points[rows], sim.positions[rows], atol=1e-6)


def test_an_oscillating_cuboid_follows_its_stroke_in_3d():
    text = SCENE_3D.replace(
        'motion = "translation"\nvelocity = [0.5, 0.0, 0.1]',
        'motion = "oscillation"\namplitude = 0.02\nperiod = 0.01\ndirection = [0.0, 0.0, 2.0]',
    )
    scene = S.loads(text)
    assert scene.solids[2].options == {"amplitude": 0.02, "period": 0.01, "direction": [0.0, 0.0, 2.0]}
    assert S.loads(scene.to_toml()) == scene
    sim = scene.build()
    rows = sim.body_rows(2)
    x0 = np.array(sim.positions[rows], dtype=np.float64)
    sim.step(12)
    t = sim.time
    stroke = 0.02 * (1 - np.cos(2 * np.pi * t / 0.01))
    np.testing.assert_allclose(sim.positions[rows], x0 + [0.0, 0.0, stroke], atol=1e-5)
    np.testing.assert_allclose(sim.body_state(2).position, [0.2, 0.5, 0.2 + stroke], atol=1e-5)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('name = "ball"', 'name = "ball"\ndensity = 500.0', "solid[1].density = 500.0: dynamic solids are 2D only"),
        (
            'motion = "translation"\nvelocity = [0.5, 0.0, 0.1]',
            'motion = "rotation"\nrate = 1.0',
            'solid[2].motion = "rotation": 2D only',
        ),
        (
            "velocity = [0.5, 0.0, 0.1]",
            "velocity = [0.5, 0.0]",
            "solid[2].velocity = [0.5, 0.0]: expected three numbers",
        ),
        ("radius = 0.15", "radius = -0.15", "solid[1].sphere.radius = -0.15: must be positive"),
        ("max = [0.4, 0.3, 0.35]", "max = [0.4, 0.3]", "solid[0].box.max = [0.4, 0.3]: expected three numbers"),
        ("max = [0.4, 0.3, 0.35]", "max = [0.4, 0.3, 0.05]", "solid[0].box.max = [0.4, 0.3, 0.05]: must exceed min"),
        ("center = [0.7, 0.2, 0.25]", "center = [0.7, 0.2, 0.4]", "solid[1] = {"),
        (
            'name = "ball"\nsphere = { center = [0.7, 0.2, 0.25], radius = 0.15 }',
            "polygon = { vertices = [[0, 0], [1, 0], [1, 1]] }",
            "solid[1].polygon = ",
        ),
    ],
)
def test_bad_3d_solids_fail_with_one_line_naming_the_key_and_value(old, new, message):
    assert old in SCENE_3D
    with pytest.raises(ValueError) as err:
        S.loads(SCENE_3D.replace(old, new), source="tank3d.toml")
    text = str(err.value)
    assert "\n" not in text and text.startswith("tank3d.toml: ") and message in text, text

"""Scene keys of docs/scenes.md that no other test reads: each changes the simulation as documented.

A solid's angular_velocity, a keyframe path's angles, a rotation's center,
a [[wall]]'s sides, [boundary] layers; and Simulation.body_states(). The
scenes are small (1 m square, h = 0.05, no gravity, so that only the key
under test moves anything) and run for at most 0.5 s.
"""

import math

import numpy as np
import pytest
import tomli_w

import sphpy

#: A 1 m tank, water 0.2 m deep; no gravity (stiffness k given: c0 = |g| / eta needs gravity).
BASE = {
    "name": "keys",
    "domain": {"min": [0.0, 0.0], "max": [1.0, 1.0]},
    "physics": {"h": 0.05, "k": 5000.0, "g": [0.0, 0.0], "dt": 1e-3},
    "fluid": [{"box": {"min": [0.0, 0.0], "max": [1.0, 0.2]}}],
}

SOLIDS = """
[[solid]]
name = "spinner"
box = { min = [0.4, 0.6], max = [0.6, 0.7] }
density = 500.0
angular_velocity = 2.0
[[solid]]
name = "keyed"
box = { min = [0.1, 0.5], max = [0.2, 0.6] }
motion = "keyframes"
times = [0.0, 1.0]
positions = [[0.15, 0.55], [0.25, 0.55]]
angles = [0.0, 0.5]
[[solid]]
name = "turner"
box = { min = [0.7, 0.5], max = [0.8, 0.6] }
motion = "rotation"
rate = 1.0
center = [0.75, 0.75]
"""


def build(tmp_path, extra: str) -> sphpy.Simulation:
    path = tmp_path / "keys.toml"
    path.write_text(tomli_w.dumps(BASE) + extra)
    return sphpy.load_scene(path).build(threads=1)


def turned(points, center, angle):
    c, s = math.cos(angle), math.sin(angle)
    d = np.asarray(points, dtype=np.float64) - center
    return np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]]) + center


@pytest.fixture
def solids_run(tmp_path):
    """The three solids at t = 0 and at t = 0.5 s: (simulation, states at 0, turner's particles at 0)."""
    sim = build(tmp_path, SOLIDS)
    start = {b.name: b for b in sim.body_states()}
    turner0 = sim.positions[sim.body_rows(2)].astype(np.float64)
    sim.run(0.5)
    return sim, start, turner0


def test_body_states_lists_every_body_in_order_as_body_state_does(solids_run):
    sim, start, _ = solids_run
    states = sim.body_states()
    assert [b.name for b in states] == ["spinner", "keyed", "turner"] == list(start)
    assert [b.kind for b in states] == ["dynamic", "kinematic", "kinematic"]
    for k, b in enumerate(states):
        one = sim.body_state(k)
        assert b.angle == one.angle and np.array_equal(b.position, one.position) and b.rows == sim.body_rows(k)


def test_angular_velocity_starts_a_dynamic_solid_turning(solids_run):
    """No gravity, no contact: the box keeps its 2 rad/s and has turned 1 rad at t = 0.5 s."""
    sim, start, _ = solids_run
    assert start["spinner"].angular_velocity == 2.0 and start["spinner"].angle == 0.0
    spinner = sim.body_state(0)
    assert spinner.angular_velocity == pytest.approx(2.0, rel=1e-6)
    assert spinner.angle == pytest.approx(1.0, rel=1e-5)
    np.testing.assert_allclose(spinner.position, (0.5, 0.65), atol=1e-6)  # it spins in place


def test_keyframe_angles_turn_the_solid_between_key_frames(solids_run):
    """Half way between (0, [0.15, 0.55], 0) and (1, [0.25, 0.55], 0.5): at [0.2, 0.55], turned 0.25 rad,
    turning at 0.5 rad/s."""
    sim, _, _ = solids_run
    keyed = sim.body_state(1)
    assert keyed.angle == pytest.approx(0.25, rel=1e-6) and keyed.angular_velocity == pytest.approx(0.5)
    np.testing.assert_allclose(keyed.position, (0.2, 0.55), atol=1e-6)


def test_a_rotation_turns_about_its_center_not_the_centroid(solids_run):
    """rate 1 rad/s about (0.75, 0.75), 0.2 m above the box's centroid: after 0.5 s every particle is
    its start turned by 0.5 rad about that point (about the centroid it would be 0.1 m off)."""
    sim, _, turner0 = solids_run
    now = sim.positions[sim.body_rows(2)].astype(np.float64)
    np.testing.assert_allclose(now, turned(turner0, (0.75, 0.75), 0.5), atol=1e-5)
    assert np.max(np.abs(now - turned(turner0, (0.75, 0.55), 0.5))) > 0.09


def test_wall_sides_put_particles_on_the_named_sides_only(tmp_path):
    """sides = ["bottom", "left"]: three layers (to 2.5 h = 0.125 m) below y = 0 and left of x = 0,
    none right of x = 1 or above y = 1; with all four sides, both of those too."""
    some = build(tmp_path, '[[wall]]\nbox = { min = [0.0, 0.0], max = [1.0, 1.0] }\nsides = ["bottom", "left"]\n')
    x = some.positions[some.n_fluid :].astype(np.float64)
    assert x[:, 0].max() < 1.0 and x[:, 1].max() < 1.0
    np.testing.assert_allclose(x.min(axis=0), (-0.125, -0.125), atol=1e-6)
    assert np.any((x[:, 1] < 0) & (x[:, 0] > 0.5)) and np.any((x[:, 0] < 0) & (x[:, 1] > 0.5))
    every = build(tmp_path, "[[wall]]\nbox = { min = [0.0, 0.0], max = [1.0, 1.0] }\n")
    y = every.positions[every.n_fluid :].astype(np.float64)
    np.testing.assert_allclose(y.max(axis=0), (1.125, 1.125), atol=1e-6)


@pytest.mark.parametrize("layers", [2, 4])
def test_boundary_layers_set_the_walls_thickness(tmp_path, layers):
    """[boundary] particles = true, layers = n: the bottom, left and right walls are n rows of h = 0.05 m,
    the deepest (n - 1/2) h outside the domain, which grows by n h on those sides (the top stays open)."""
    sim = build(tmp_path, f"[boundary]\nparticles = true\nlayers = {layers}\n")
    x = sim.positions[sim.n_fluid :].astype(np.float64)
    deepest = (layers - 0.5) * 0.05
    np.testing.assert_allclose(x.min(axis=0), (-deepest, -deepest), atol=1e-6)
    assert x[:, 0].max() == pytest.approx(1.0 + deepest, abs=1e-6) and x[:, 1].max() < 1.0
    np.testing.assert_allclose(sim.domain, ((-0.05 * layers, -0.05 * layers), (1 + 0.05 * layers, 1.0)), atol=1e-6)
    rows = round(1.0 / 0.05)  # wall particles per layer along the 1 m floor, and as many up each side
    assert len(x) == layers * rows + 2 * layers * (rows + layers)

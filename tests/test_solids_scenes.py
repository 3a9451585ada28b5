"""Solids in scene files, frames, state files, resume, VTK and the log (the plumbing; physics: test_solids.py)."""

import csv

import numpy as np
import pytest

from sphpy import geometry as solids
from sphpy import io as runner
from sphpy import scenes as S
from sphpy.io import vtk
from sphpy.viz import render

#: A 2D tank with one solid of each kind, small enough to build in a blink.
SCENE = """
[domain]
min = [0.0, 0.0]
max = [2.0, 1.0]
[physics]
h = 0.04
eta = 0.3
dt = 4e-4
[boundary]
particles = true
[[fluid]]
box = { min = [0.0, 0.0], max = [2.0, 0.4] }
[[solid]]
name = "block"
box = { min = [0.8, 0.0], max = [1.0, 0.32] }
[[solid]]
name = "paddle"
box = { min = [0.08, 0.12], max = [0.2, 0.6] }
motion = "oscillation"
amplitude = 0.05
period = 1.0
[[solid]]
name = "ball"
circle = { center = [1.5, 0.5], radius = 0.1 }
density = 500.0
[[solid]]
polygon = { vertices = [[1.2, 0.7], [1.4, 0.7], [1.3, 0.9]] }
motion = "rotation"
rate = 1.0
[[solid]]
box = { min = [1.7, 0.7], max = [1.8, 0.8] }
motion = "keyframes"
times = [0.0, 1.0]
positions = [[1.75, 0.75], [1.75, 0.5]]
[output]
fps = 50
"""

THREADS = ("--threads", "1")


def test_solid_tables_build_bodies_of_each_kind_and_round_trip():
    scene = S.loads(SCENE, source="t.toml")
    assert [s.kind for s in scene.solids] == ["static", "kinematic", "dynamic", "kinematic", "kinematic"]
    assert S.loads(scene.to_toml()) == scene
    sim = scene.build()
    assert sim.n_bodies == 5 and [b.name for b in sim.bodies][:3] == ["block", "paddle", "ball"]
    ball = sim.bodies[2]
    assert ball.mass == pytest.approx(500.0 * np.pi * 0.01)  # density x area, exact for the shape
    # no fluid inside a solid or closer than h/2 to it
    x = sim.positions[: sim.n_fluid]
    for s in scene.solids:
        assert s.shape.signed_distance(x).min() >= 0.5 * scene.params.h - 1e-5
    # the solid's particles are the helper's layers, at the solver's (float32) spacing
    h = float(sim.core.parameters.h)
    np.testing.assert_array_equal(sim.positions[sim.body_rows(0)], solids.Box((0.8, 0.0), (1.0, 0.32)).particles(h))


def test_motions_from_the_scene_move_the_bodies_as_written():
    sim = S.loads(SCENE).build()
    sim.run(0.25)
    t = sim.time
    paddle, turner, keyed = sim.body_state(1), sim.body_state(3), sim.body_state(4)
    assert paddle.position[0] == pytest.approx(0.14 + 0.05 * (1 - np.cos(2 * np.pi * t)), abs=1e-5)
    assert turner.angle == pytest.approx(t, rel=1e-5) and turner.angular_velocity == 1.0
    assert keyed.position[1] == pytest.approx(0.75 - 0.25 * t, abs=1e-5) and keyed.velocity[1] == pytest.approx(-0.25)
    # the outline follows the pose: the rotating triangle's centroid stays, its vertices turn
    outline = sim.body_outline(3)
    assert outline.mean(axis=0) == pytest.approx(
        solids.Polygon(((1.2, 0.7), (1.4, 0.7), (1.3, 0.9))).centroid, abs=1e-5
    )


def test_polygon_walls_are_the_helpers_particles_and_hold_the_fluid_inside():
    text = """
[domain]
min = [0.0, 0.0]
max = [3.0, 1.0]
[physics]
h = 0.05
eta = 0.3
dt = 5e-4
[boundary]
walls = false
[[fluid]]
box = { min = [0.0, 0.0], max = [3.0, 0.4] }
[[wall]]
polygon = { vertices = [[0.0, 0.0], [2.0, 0.0], [3.0, 0.5], [3.0, 1.0], [0.0, 1.0]] }
edges = [0, 1, 2, 4]
"""
    scene = S.loads(text)
    shape = scene.walls[0].shape
    sim = scene.build()
    expected = solids.wall(shape, 0.05, edges=(0, 1, 2, 4))
    np.testing.assert_array_equal(sim.positions[sim.n_fluid :], expected)
    assert "resolveCollision" not in sim.pass_names  # the push-back walls are off
    x = sim.positions[: sim.n_fluid]
    assert np.all(shape.signed_distance(x) <= -0.025 + 1e-6)  # the fluid under the beach is gone
    assert sim.n_fluid < 60 * 8  # the full block would hold 60 x 8
    lo, hi = sim.domain  # grown to hold the walls below, left and right of the domain
    assert lo[0] < expected[:, 0].min() and lo[1] < expected[:, 1].min() and hi[0] > expected[:, 0].max()
    assert S.loads(scene.to_toml()) == scene


@pytest.mark.parametrize(
    ("snippet", "message"),
    [
        ("[[solid]]\nbox = { min = [0.5, 0.1], max = [0.4, 0.2] }", "solid[0].box.max = [0.4, 0.2]: must exceed min"),
        ("[[solid]]\ncircle = { center = [0.5, 0.5], radius = -1 }", "solid[0].circle.radius = -1: must be positive"),
        (
            "[[solid]]\ncircle = { center = [0.5, 0.5], radius = 0.1 }\nbox = { min = [0, 0], max = [1, 1] }",
            "solid[0] = ",
        ),
        ("[[solid]]\npolygon = { vertices = [[0.1, 0.1], [0.5, 0.5], [0.5, 0.1], [0.1, 0.5]] }", "edges 0 and 2 cross"),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nmotion = "wobble"',
            'solid[0].motion = "wobble": unknown (known: translation, rotation, oscillation, keyframes)',
        ),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nmotion = "oscillation"\namplitude = 0.1',
            "solid[0].period: missing",
        ),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nmotion = "rotation"\nrate = 1.0\nperiod = 2.0',
            'solid[0].period = 2.0: not a key of motion = "rotation"',
        ),
        (
            "[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nrate = 1.0",
            "solid[0].rate = 1.0: belongs to a motion or a dynamic solid",
        ),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\ndensity = 500.0\nmotion = "rotation"\nrate = 1.0',
            "solid[0].density = 500.0: a density makes a solid dynamic and a motion kinematic",
        ),
        (
            "[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\ndensity = -5.0",
            "solid[0].density = -5.0: must be positive",
        ),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nmotion = "keyframes"\ntimes = [0.0, 1.0, 0.5]\n'
            "positions = [[0.15, 0.15], [0.2, 0.2], [0.3, 0.3]]",
            "solid[0].times = [0.0, 1.0, 0.5]: must increase",
        ),
        (
            '[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nmotion = "keyframes"\ntimes = [0.0, 1.0]\n'
            "positions = [[0.15, 0.15]]",
            "solid[0].positions = [[0.15, 0.15]]: expected a list of [x, y] points, one per time (2)",
        ),
        ("[[solid]]\nbox = { min = [0.1, 0.1], max = [1.2, 0.2] }", "lies outside the domain"),
        ("[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nlayers = 0", "solid[0].layers = 0: must be >= 1"),
        (
            "[[wall]]\npolygon = { vertices = [[0, 0], [1, 0], [1, 1]] }\nedges = [0, 3]",
            "wall[0].edges = [0, 3]: 3 is not an edge index 0..2",
        ),
        (
            '[[wall]]\npolygon = { vertices = [[0, 0], [1, 0], [1, 1]] }\nsides = ["bottom"]',
            'wall[0].sides = ["bottom"]: only a box has named sides',
        ),
        (
            "[[wall]]\ncircle = { center = [0.5, 0.5], radius = 0.5 }",
            "wall[0].circle = {center = [0.5, 0.5], radius = 0.5}: unknown key (known: box, polygon, edges, sides, layers)",
        ),
        ("[[solid]]\nbox = { min = [0.1, 0.1], max = [0.2, 0.2] }\nspeed = 1.0", "solid[0].speed = 1.0: unknown key"),
    ],
)
def test_bad_solid_and_wall_tables_name_the_key_and_the_value(snippet, message):
    text = "[domain]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[[fluid]]\nbox = { min = [0.0, 0.0], max = [1.0, 0.1] }\n"
    with pytest.raises(S.SceneError) as err:
        S.loads(text + snippet, source="bad.toml")
    assert str(err.value).startswith("bad.toml: ") and message in str(err.value), str(err.value)
    assert "\n" not in str(err.value)


def test_a_bad_solid_on_the_command_line_is_one_line_and_exit_code_2(tmp_path, cli):
    path = tmp_path / "bad.toml"
    path.write_text(SCENE.replace("density = 500.0", "density = 0.0"))
    code, out, err = cli("run", path, "--frames", 2, "--out", tmp_path / "out", "--quiet", *THREADS)
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [f"sphpy: error: {path}: solid[2].density = 0.0: must be positive"]


def test_a_path_leaving_the_domain_is_a_clear_error_naming_the_solid():
    text = SCENE.replace("times = [0.0, 1.0]", "times = [0.0, 0.1]").replace("[1.75, 0.5]]", "[1.75, 5.0]]")
    sim = S.loads(text).build()
    with pytest.raises(ValueError, match=r"bodies\[4\]: the path puts a particle at .* outside the domain"):
        sim.run(0.2)


def test_frames_draw_solids_as_filled_shapes_at_their_pose():
    sim = S.loads(SCENE).build()
    r = render.for_simulation(sim, width=400)
    kinds = [b.kind for b in sim.bodies]

    def colour_at(x, y):
        img = r.render()
        row, col = r.pixel_of(x, y)
        return tuple(int(v) for v in img[row, col])

    def fill(kind):
        return tuple(int(round(255 * c)) for c in render.SOLID_COLORS[kind])

    assert colour_at(0.9, 0.16) == pytest.approx(fill(kinds[0]), abs=2)  # the static block
    assert colour_at(1.5, 0.5) == pytest.approx(fill("dynamic"), abs=2)  # the ball
    assert colour_at(1.75, 0.78) == pytest.approx(fill("kinematic"), abs=2)  # the key-framed box, at t = 0
    sim.run(0.6)  # the key-framed box has moved down by 0.15 m
    r.update_from(sim)
    assert colour_at(1.75, 0.6) == pytest.approx(fill("kinematic"), abs=2)
    assert colour_at(1.75, 0.78) != pytest.approx(fill("kinematic"), abs=2)
    # the walls' particles are still drawn as grey dots, the bodies' are not
    assert len(r._solids) == 5


def read_log(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_state_log_and_vtk_carry_the_solids(tmp_path, cli):
    path = tmp_path / "t.toml"
    path.write_text(SCENE)
    out = tmp_path / "out"
    code, _, err = cli("run", path, "--frames", 4, "--out", out, "--quiet", "--vtk", "--no-frames", *THREADS)
    assert code == 0, err
    state = runner.load_state(out / "state.npz")
    assert set(runner.STATE_KEYS) <= set(state)
    assert list(state["body_kind"]) == ["static", "kinematic", "dynamic", "kinematic", "kinematic"]
    assert state["body_poses"].shape == (5, 6) and state["body_force"].shape == (5, 2)
    assert state["body_position"][0] == pytest.approx([0.9, 0.16])
    assert np.any(state["body_force"][0] != 0)  # the fluid pushes on the block
    rows = read_log(out / "log.csv")
    group = [f"body2.{c}" for c in runner.BODY_COLUMNS]
    assert all(c in rows[0] for c in group) and not any(c.startswith("body0.") for c in rows[0])
    assert float(rows[-1]["body2.y"]) == pytest.approx(state["body_position"][2][1], rel=1e-6)
    assert float(rows[-1]["body2.fy"]) == pytest.approx(state["body_force"][2][1], rel=1e-6)
    assert float(rows[-1]["body2.vy"]) < 0  # the ball falls
    series = vtk.read_series(out / "solids.pvd")
    assert len(series) == 4
    t, mesh = series[-1]
    assert t == pytest.approx(state["time"])
    kind = np.concatenate(mesh.cell_data["kind"])
    force = np.concatenate(mesh.cell_data["force"])
    assert sorted(kind.tolist()) == [0, 1, 1, 1, 2]
    np.testing.assert_allclose(np.sort(force[:, 1]), np.sort(state["body_force"][:, 1]), rtol=1e-6)
    particles = vtk.read_series(out / "particles.pvd")[-1][1]
    body = particles.point_data["body"]
    sim = S.loads(SCENE).build()
    rows = sim.body_rows(2)
    assert np.all(body[rows] == 2) and np.sum(body == 2) == rows.stop - rows.start
    assert np.all(body[: sim.n_fluid + sim.core.wall_count] == -1)


def test_a_resumed_run_with_solids_matches_an_uninterrupted_one_bit_for_bit(tmp_path, cli):
    path = tmp_path / "t.toml"
    path.write_text(SCENE)
    straight, broken = tmp_path / "straight", tmp_path / "broken"
    args = ("--frames", 10, "--no-frames", "--quiet", *THREADS)
    code, _, err = cli("run", path, "--out", straight, *args)
    assert code == 0, err
    code, _, err = cli("run", path, "--out", broken, "--checkpoint-every", 0.06, *args)
    assert code == 0, err
    assert 0 < runner.load_state(broken / "checkpoint.npz")["frame"] < 9
    (broken / "state.npz").unlink()
    code, _, err = cli("run", path, "--resume", broken, *args)
    assert code == 0, err
    a, b = runner.load_state(straight / "state.npz"), runner.load_state(broken / "state.npz")
    for key in ("positions", "velocities", "ids", "steps", "body_poses", "body_force", "body_torque"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert read_log(straight / "log.csv")[-1]["body2.y"] == read_log(broken / "log.csv")[-1]["body2.y"]


def test_the_readme_solids_example_runs():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    code = next(c for c in re.findall(r"```python\n(.*?)```", text, flags=re.S) if ".Body(" in c)
    exec(compile(code.replace("until=1.0", "until=0.02"), "README.md", "exec"), {})


def test_sphpy_scenes_lists_the_solid_scenes(cli):
    code, out, _ = cli("scenes")
    names = [line.split()[0] for line in out.strip().splitlines()]
    assert code == 0 and {"obstacle", "paddle", "stirrer", "floating"} <= set(names)
    for name in ("obstacle", "paddle", "stirrer", "floating"):
        scene = S.load(name)
        assert scene.solids and scene.description
    kinds = {name: [s.kind for s in S.load(name).solids] for name in ("obstacle", "paddle", "stirrer", "floating")}
    assert kinds == {
        "obstacle": ["static"],
        "paddle": ["kinematic"],
        "stirrer": ["kinematic"],
        "floating": ["dynamic"] * 3,
    }


def test_a_path_leaving_the_domain_stops_the_run_with_one_line_naming_the_solid(tmp_path, cli):
    path = tmp_path / "leave.toml"
    path.write_text(SCENE.replace("times = [0.0, 1.0]", "times = [0.0, 0.1]").replace("[1.75, 0.5]]", "[1.75, 5.0]]"))
    code, out, err = cli("run", path, "--frames", 10, "--out", tmp_path / "out", "--quiet", *THREADS)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert lines[0].startswith(f"sphpy: error: {path}: solid[4]: the path puts a particle at ")
    assert "outside the domain" in lines[0]
    state = runner.load_state(tmp_path / "out" / "state_last_good.npz")  # what was done is kept
    assert 0 < state["time"] < 0.0052 and not (tmp_path / "out" / "state.npz").exists()
    assert len(read_log(tmp_path / "out" / "log.csv")) == 1  # frame 0

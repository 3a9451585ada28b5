"""Frames: the course's colours, the layout, artists updated in place."""

import numpy as np
import pytest

from sphpy import scenes as S
from sphpy.viz import render

WHITE = 255


def course_renderer(**options):
    sim = S.load("course").build()
    return sim, render.for_simulation(sim, title="course", **options)


def test_course_colour_rule_blue_follows_density():
    sim, r = course_renderer()
    n = 3
    x = np.array([[10.0, 10.0], [20.0, 10.0], [30.0, 10.0]])
    r.update(time=0.0, positions=x, densities=np.array([0.0, 500.0, 1200.0]))
    rgb = r._fluid.get_facecolor()[:, :3]
    np.testing.assert_allclose(rgb, [[0.6, 0.6, 0.0], [0.6, 0.6, 0.5], [0.6, 0.6, 1.0]], atol=1e-6)
    img = r.render()
    for i in range(n):
        row, col = r.pixel_of(*x[i])
        assert tuple(img[row, col]) == pytest.approx(tuple(np.round(255 * rgb[i])), abs=2)


def test_frame_size_follows_the_domain_and_is_even():
    for name in S.builtin_names():
        sim = S.load(name).build()
        for color in ("course", "speed"):
            r = render.for_simulation(sim, color=color, width=801)
            w, h = r.size
            assert w % 2 == 0 and h % 2 == 0
            img = r.render()
            assert img.shape == (h, w, 3) and img.dtype == np.uint8
            (x0, y0, *_), (x1, y1, *_) = sim.domain  # 3D: the side view (x, y)
            dw, dh = r.domain_px
            assert dh / dw == pytest.approx((y1 - y0) / (x1 - x0), abs=2 / dw)  # square pixels
            # the domain fills the frame below the title strip: its corners are its pixels' corners
            assert r.pixel_of(x0, y1) == pytest.approx((render.TITLE_PX, 0), abs=1.5)
            assert r.pixel_of(x1, y0) == pytest.approx((h - 1, dw - 1), abs=1.5)


def test_artists_are_reused_between_frames():
    sim, r = course_renderer(show_velocities=True)
    artists = list(r.ax.get_children())
    texts = list(r.figure.texts)
    for _ in range(3):
        sim.step(5)
        r.update_from(sim)
        r.render()
    assert list(r.ax.get_children()) == artists and list(r.figure.texts) == texts
    np.testing.assert_array_equal(r._fluid.get_offsets(), sim.positions[: sim.n_fluid])
    assert r._title.get_text() == f"course   t = {sim.time:.3f} s" and sim.time > 0


def test_grid_and_velocities_toggle_and_change_the_frame():
    sim, r = course_renderer()
    sim.step(200)
    r.update_from(sim)
    plain = r.render()
    r.show_grid = True
    gridded = r.render()
    assert (gridded != plain).any()
    # grid lines sit on the cell edges, 2h = 1 m apart, in the empty top-right of the domain
    row, col = r.pixel_of(40.0, 25.5)
    assert (gridded[row, col] < WHITE).any() and (plain[row, col] == WHITE).all()
    r.show_grid = False
    r.show_velocities = True
    r.update_from(sim)
    assert (r.render() != plain).any()
    r.show_velocities = False
    assert (r.render() == plain).all()


@pytest.mark.parametrize("color", ["density", "pressure", "speed"])
def test_colormap_modes_add_a_colour_bar_and_colour_by_their_field(color):
    sim, r = course_renderer(color=color)
    sim.step(100)
    r.update_from(sim)
    img = r.render()
    assert r.size[0] == r.domain_px[0] + render.COLORBAR_PX
    values = r._fluid.get_array()
    n = sim.n_fluid
    expected = {
        "density": sim.densities[:n] / 1000,
        "pressure": sim.pressures[:n],
        "speed": np.linalg.norm(sim.velocities[:n], axis=1),
    }[color]
    np.testing.assert_allclose(values, expected, rtol=1e-6)
    assert (img[:, r.domain_px[0] :] < WHITE).any()  # the colour bar is drawn


def test_boundary_particles_are_grey():
    sim = S.load("hydrostatic").build()
    r = render.for_simulation(sim)
    img = r.render()
    wall = sim.positions[-1]  # a boundary particle (they come after the fluid)
    row, col = r.pixel_of(*wall)
    assert tuple(img[row, col]) == pytest.approx((128, 128, 128), abs=3)


def test_unknown_colour_is_rejected():
    with pytest.raises(ValueError, match="color = 'rainbow'"):
        render.Renderer(((0, 0), (1, 1)), h=0.1, color="rainbow")

"""sphpy.geometry: exact shape geometry, boundary-particle layers, walls, motions, bodies and their errors."""

import math

import numpy as np
import pytest

from sphpy import geometry as solids
from sphpy.geometry import sampling
from sphpy.simulation import Parameters, Simulation


def test_shapes_have_their_exact_area_centroid_and_polar_moment():
    box = solids.Box((1.0, 2.0), (4.0, 4.0))  # 3 x 2
    assert box.area == pytest.approx(6.0)
    np.testing.assert_allclose(box.centroid, [2.5, 3.0])
    assert box.polar_moment == pytest.approx(6.0 * (9 + 4) / 12)  # A (a^2 + b^2) / 12
    disc = solids.Circle((0.5, -1.0), 0.3)
    assert disc.area == pytest.approx(math.pi * 0.09) and disc.polar_moment == pytest.approx(math.pi * 0.3**4 / 2)
    tri = solids.Polygon(((0.0, 0.0), (0.0, 3.0), (3.0, 0.0)))  # clockwise on purpose
    assert tri.area == pytest.approx(4.5)
    np.testing.assert_allclose(tri.centroid, [1.0, 1.0])
    assert tri.polar_moment == pytest.approx(4.5 * (9 + 9) / 18)  # right isosceles: A (a^2 + b^2) / 18
    np.testing.assert_allclose(box.signed_distance([[2.5, 3.0], [5.0, 3.0], [1.0, 3.0]]), [-1.0, 1.0, 0.0])


def test_layers_lie_at_half_spacings_from_the_boundary_one_spacing_apart():
    h = 0.1
    box = solids.Box((0.0, 0.0), (2.0, 1.0))
    inside = box.particles(h)  # three layers in
    depth = -box.signed_distance(inside)
    np.testing.assert_allclose(np.unique(np.round(depth / h, 6)), [0.5, 1.5, 2.5])
    # an axis-aligned box's layers are its lattice: every point on the grid (k + 1/2) h, no duplicates
    grid = inside / h - 0.5
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-4)
    assert len(np.unique(np.round(inside / h, 3), axis=0)) == len(inside)
    walls = solids.wall(box, h, sides=("bottom", "left", "right"))
    out = box.signed_distance(walls)
    assert out.min() == pytest.approx(0.5 * h, abs=1e-6) and np.all(walls[:, 1] < 1.0)  # no lid
    corner = walls[(walls[:, 0] < 0) & (walls[:, 1] < 0)]
    assert len(corner) == 9  # the corner is a whole 3 x 3 block, sampled once
    disc = solids.Circle((0.0, 0.0), 0.5).particles(h)
    r = np.hypot(disc[:, 0], disc[:, 1])
    np.testing.assert_allclose(np.unique(np.round(r, 5)), [0.25, 0.35, 0.45], atol=1e-5)


def test_a_slanted_polygon_wall_is_sampled_without_gaps_or_doubles():
    h = 0.05
    beach = solids.Polygon(((0.0, 0.0), (2.0, 0.0), (3.0, 0.5), (3.0, 1.0), (0.0, 1.0)))
    walls = solids.wall(beach, h, edges=(0, 1, 2, 4))
    d = beach.signed_distance(walls)
    assert d.min() >= 0.5 * h - 1e-5 and d.max() <= 2.5 * h * math.sqrt(2) + 1e-5  # a mitred corner's tip
    # no two particles closer than h/2, and every boundary point within h of a first-layer particle
    gaps = np.linalg.norm(walls[:, None] - walls[None], axis=2) + np.eye(len(walls)) * 9
    assert gaps.min() > 0.5 * h
    edge = np.linspace((2.0, 0.0), (3.0, 0.5), 40)
    assert np.linalg.norm(edge[:, None] - walls[None], axis=2).min(axis=1).max() < h


def test_layers_give_a_smoother_wall_than_a_clipped_lattice():
    """What a disc's particles add to the density of a fluid particle half a spacing from its edge
    (where resting fluid sits): with layers that follow the circle it is nearly the same all round;
    a square lattice clipped to the disc has a staircase edge, and it varies. Probes 2.5 h apart
    round the circle, so that they see only the disc and themselves. Measured at h = 0.02 m, r = 0.25 m:
    rho / rho0 of a probe spreads over 0.005 with layers, 0.26 with the lattice."""
    h, L = 0.02, 1.0
    disc = solids.Circle((0.5, 0.5), 0.25)
    r = disc.radius + 0.5 * h
    angles = np.arange(0.0, 2 * math.pi, 2.5 * h / r)
    probes = np.column_stack([0.5 + r * np.cos(angles), 0.5 + r * np.sin(angles)]).astype(np.float32)

    def spread(particles):
        sim = Simulation(
            probes,
            None,
            bodies=[solids.Body(particles=particles)],
            domain=((0.0, 0.0), (L, L)),
            walls=False,
            params=Parameters(h=h, g=(0.0, 0.0), k=1e4, nu=0.0, dt=1e-4),
        )
        sim.core.buildNeighbor()
        sim.core.computeDensity()
        rho = sim.densities[: sim.n_fluid] / sim.params.rho0
        return float(rho.max() - rho.min())

    layers, lattice = spread(disc.particles(h)), spread(disc.particles(h, fill="lattice"))
    assert layers < 0.1 * lattice


def test_remove_overlap_keeps_half_a_spacing_clear_of_each_shape():
    h = 0.1
    fluid = sampling.box((0.0, 0.0), (2.0, 2.0), h)
    shapes = [solids.Box((0.5, 0.5), (1.0, 1.0)), solids.Circle((1.5, 1.5), 0.3)]
    kept = solids.remove_overlap(fluid, shapes, h)
    assert kept.dtype == np.float32 and len(kept) == 400 - 25 - np.sum(shapes[1].signed_distance(fluid) < 0.05 - 1e-7)
    for s in shapes:
        assert s.signed_distance(kept).min() >= 0.5 * h - 1e-6


def test_motions_give_poses_and_their_rates():
    t = 0.3
    p = solids.Translation((1.0, -2.0), start=(0.5, 0.5))(t)
    assert p.position == pytest.approx((0.8, -0.1)) and p.velocity == (1.0, -2.0)
    p = solids.Rotation(2.0, (1.0, 1.0), angle0=0.1)(t)
    assert p.position == (1.0, 1.0) and p.angle == pytest.approx(0.7) and p.angular_velocity == 2.0
    osc = solids.Oscillation(0.05, 1.0, direction=(0.0, 2.0), start=(1.0, 0.0))
    p = osc(t)
    w = 2 * math.pi
    assert p.position == pytest.approx((1.0, 0.05 * (1 - math.cos(w * t))))
    assert p.velocity == pytest.approx((0.0, 0.05 * w * math.sin(w * t)))
    assert osc(0.0).velocity == pytest.approx((0.0, 0.0))  # starts without a jolt
    keys = solids.KeyFrames((0.0, 1.0, 2.0), ((0.0, 0.0), (1.0, 0.0), (1.0, 2.0)), (0.0, 0.0, 1.0))
    assert keys(0.5).position == pytest.approx((0.5, 0.0)) and keys(0.5).velocity == pytest.approx((1.0, 0.0))
    assert keys(1.5).position == pytest.approx((1.0, 1.0)) and keys(1.5).angular_velocity == pytest.approx(1.0)
    assert keys(5.0).position == pytest.approx((1.0, 2.0)) and keys(5.0).velocity == (0.0, 0.0)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: solids.Box((0, 0), (0, 1)), "max = \\[0, 1\\] must exceed min"),
        (lambda: solids.Circle((0, 0), -1.0), "radius = -1.0: must be a positive"),
        (lambda: solids.Polygon(((0, 0), (1, 1))), "three or more"),
        (lambda: solids.Polygon(((0, 0), (1, 1), (1, 0), (0, 1))), "edges 0 and 2 cross"),
        (
            lambda: solids.Body(solids.Box((0, 0), (1, 1)), density=1.0, motion=solids.Rotation(1.0, (0, 0))),
            "give one of them",
        ),
        (lambda: solids.Body(solids.Box((0, 0), (1, 1)), velocity=(1.0, 0.0)), "only a dynamic body"),
        (lambda: solids.Body(), "give a shape or particles"),
        (lambda: solids.Body(particles=np.zeros((3, 2)), density=5.0), "needs a shape"),
        (lambda: solids.KeyFrames((0.0, 0.0), ((0, 0), (1, 1))), "increasing"),
        (lambda: solids.wall(solids.Circle((0, 0), 1.0), 0.1, sides=("bottom",)), "only a Box has named sides"),
        (lambda: solids.Box((0, 0), (1, 1)).particles(0.0), "spacing = 0.0"),
        (lambda: solids.Box((0, 0), (1, 1)).particles(0.1, layers=0), "layers = 0"),
    ],
)
def test_bad_shapes_and_bodies_are_clear_errors(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_a_body_in_a_simulation_reports_its_state_and_outline():
    h = 0.05
    shape = solids.Box((0.4, 0.4), (0.6, 0.5))
    body = solids.Body(shape, density=500.0, name="float")
    assert body.mass == pytest.approx(500 * 0.02) and body.inertia == pytest.approx(500 * 0.02 * (0.04 + 0.01) / 12)
    sim = Simulation(
        sampling.box((0.0, 0.0), (1.0, 0.3), h),
        solids.wall(solids.Box((0, 0), (1, 1)), h),
        bodies=[body],
        domain=((-0.15, -0.15), (1.15, 1.15)),
        params=Parameters(h=h, eta=0.5, dt=5e-4),
    )
    s = sim.body_state(0)
    assert s.name == "float" and s.kind == "dynamic" and s.position == pytest.approx((0.5, 0.45))
    np.testing.assert_allclose(sim.body_outline(0), shape.outline(), atol=1e-6)
    sim.run(0.05)
    s = sim.body_state(0)
    assert s.velocity[1] == pytest.approx(-9.8 * sim.time, rel=0.01)  # free fall, still above the water
    np.testing.assert_allclose(sim.body_outline(0), shape.outline() + (0.0, s.position[1] - 0.45), atol=1e-5)
    with pytest.raises(ValueError, match="k = 1: expected a body index 0..0"):
        sim.body_state(1)

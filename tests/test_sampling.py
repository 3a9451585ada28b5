"""Shapes sampled at the spacing h: circles and the boundary-particle tank."""

import numpy as np
import pytest

from sphpy import geometry
from sphpy.geometry import sampling


def test_circle_holds_its_area_in_particles_and_is_symmetric():
    h, r, c = 0.05, 0.6, np.array([2.0, 3.0])
    pts = sampling.circle(c, r, h)
    assert pts.dtype == np.float32 and pts.flags.c_contiguous and pts.shape[1] == 2
    assert len(pts) * h * h == pytest.approx(np.pi * r * r, rel=0.02)  # each particle stands for h^2
    assert np.all(np.linalg.norm(pts - c, axis=1) < r)
    # mirror images through the centre are particles too (the lattice is centred)
    for mirror in (np.array([-1, 1]), np.array([1, -1])):
        reflected = (pts - c) * mirror + c
        dist = np.linalg.norm(reflected[:, None, :] - pts[None, :, :], axis=2).min(axis=1)
        assert dist.max() < 1e-5


def test_circle_spacing_is_h():
    pts = sampling.circle((0, 0), 0.5, 0.1)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min(axis=1) == pytest.approx(np.full(len(pts), 0.1), abs=1e-6)


@pytest.mark.parametrize("bad", [dict(radius=0), dict(radius=-1), dict(spacing=0), dict(center=(1, 2, 3))])
def test_circle_rejects_bad_input(bad):
    args = dict(center=(0, 0), radius=1.0, spacing=0.1) | bad
    with pytest.raises(ValueError):
        sampling.circle(**args)


def test_tank_walls_cover_the_kernel_support_and_leave_the_fluid_region_inside():
    h, layers = 0.1, 3
    lo, hi = np.array([0.0, 0.0]), np.array([4.0, 3.0])
    walls, (inner_lo, inner_hi) = geometry.tank(lo, hi, h, layers)
    t = layers * h
    np.testing.assert_allclose(inner_lo, [t, t])
    np.testing.assert_allclose(inner_hi, [4.0 - t, 3.0])  # open top
    assert np.all(walls >= lo) and np.all(walls <= hi)  # inside the domain edges
    inside = np.all((walls > inner_lo) & (walls < inner_hi), axis=1)
    assert not inside.any()  # no wall particle in the fluid region
    # no particle twice (the corners are sampled once)
    assert len(np.unique(np.round(walls / h * 2).astype(int), axis=0)) == len(walls)
    # a lattice at spacing h over the walls' area: bottom (40 x 3) + two sides (3 x 27)
    assert len(walls) == 40 * 3 + 2 * 3 * 27


def test_tank_with_all_sides_is_closed():
    walls, (ilo, ihi) = geometry.tank((0, 0), (2, 2), 0.1, 2, sides=geometry.SIDES)
    np.testing.assert_allclose(ilo, [0.2, 0.2])
    np.testing.assert_allclose(ihi, [1.8, 1.8])
    assert len(walls) == 20 * 20 - 16 * 16


@pytest.mark.parametrize(
    "bad", [dict(layers=0), dict(layers=1.5), dict(sides=("floor",)), dict(spacing=-1), dict(layers=20)]
)
def test_tank_rejects_bad_input(bad):
    args = dict(lo=(0, 0), hi=(2, 2), spacing=0.1) | bad
    with pytest.raises(ValueError):
        geometry.tank(**args)

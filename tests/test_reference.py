"""Reference errors and log metrics, on synthetic states with a known answer."""

import math

import numpy as np
import pytest

from sphpy import metrics, reference
from sphpy.geometry import sampling


def hydrostatic_state(depth=1.0, width=2.0, h=0.05, rho0=1000.0, g=9.8, factor=1.0):
    x = sampling.box((0, 0), (width, depth), h).astype(np.float64)
    p = factor * rho0 * g * (depth - x[:, 1])  # exact at each particle's height
    return x, p


def test_hydrostatic_error_is_zero_for_the_exact_pressure():
    x, p = hydrostatic_state()
    err = reference.hydrostatic_error(x, p, rho0=1000, g=9.8, floor=0.0, width=2.0, h=0.05)
    assert err == pytest.approx(0.0, abs=1e-12)


def test_hydrostatic_error_is_the_relative_pressure_excess():
    x, p = hydrostatic_state(factor=1.1)
    assert reference.hydrostatic_error(x, p, rho0=1000, g=9.8, floor=0.0, width=2.0, h=0.05) == pytest.approx(0.1)
    x, p = hydrostatic_state(factor=0.0)  # no pressure at all: -100 %
    assert reference.hydrostatic_error(x, p, rho0=1000, g=9.8, floor=0.0, width=2.0, h=0.05) == pytest.approx(-1)


def test_hydrostatic_depth_is_the_fluid_area_over_the_width():
    x, _ = hydrostatic_state(depth=0.8, width=2.0, h=0.05)
    assert reference.hydrostatic_depth(len(x), 0.05, 2.0) == pytest.approx(0.8)
    # compressing the column (lower positions) leaves the reference depth unchanged: weight is conserved
    x_compressed = x * (1, 0.99)
    p = 1000 * 9.8 * (0.8 - x[:, 1])  # the same particles carry the same weight
    err = reference.hydrostatic_error(x_compressed, p, rho0=1000, g=9.8, floor=0.0, width=2.0, h=0.05)
    assert abs(err) < 0.01


def test_hydrostatic_error_is_nan_without_a_bottom_layer():
    x, p = hydrostatic_state()
    assert math.isnan(reference.hydrostatic_error(x + (0, 1.0), p, rho0=1000, g=9.8, floor=0.0, width=2.0, h=0.05))


def test_martin_moyce_interpolates_the_data_and_is_nan_outside():
    T, Z = reference.MARTIN_MOYCE_1952.T
    np.testing.assert_allclose(reference.martin_moyce_front(T), Z)
    mid = 0.5 * (T[0] + T[1])
    assert float(reference.martin_moyce_front(mid)) == pytest.approx(0.5 * (Z[0] + Z[1]))
    assert np.isnan(reference.martin_moyce_front([0.5, 10.0])).all()
    assert np.all(np.diff(T) > 0) and np.all(np.diff(Z) > 0)  # np.interp needs increasing T


def front_at(T, a=1.0, h=0.02, g=9.8, wall=0.0, error=0.0):
    """A fluid state whose front is at (1 + error) Z(T) a from the wall, at the time of T."""
    z = (1 + error) * float(reference.martin_moyce_front(T))
    x = sampling.box((wall, 0), (wall + z * a, 0.2), h).astype(np.float64)
    x[:, 0] += wall + z * a - 0.5 * h - x[:, 0].max()  # rightmost particle half a spacing behind the front
    t = T / math.sqrt(2 * g / a)
    return t, x


@pytest.mark.parametrize("T", [1.0, 1.5, 2.547, 3.3])
def test_dam_break_error_is_zero_on_the_data_and_relative_off_it(T):
    # the rightmost particle is h/2 short of the block's edge: the front adds it back
    t, x = front_at(T, a=0.5, h=0.01, wall=0.3)
    assert reference.dam_break_error(t, x, a=0.5, g=9.8, wall=0.3, h=0.01) == pytest.approx(0.0, abs=1e-6)
    t, x = front_at(T, a=0.5, h=0.01, wall=0.3, error=0.1)
    assert reference.dam_break_error(t, x, a=0.5, g=9.8, wall=0.3, h=0.01) == pytest.approx(0.1, rel=1e-6)


def test_dam_break_front_of_the_initial_column_is_one():
    a, h = 1.0, 0.025
    x = sampling.box((0, 0), (a, 2 * a), h)
    assert reference.dam_break_front(x, wall=0.0, h=h) / a == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("T", [0.0, 0.99, 3.31, 6.0])
def test_dam_break_error_is_nan_outside_the_window(T):
    t, x = front_at(max(T, 0.9), a=1.0)
    t = T / math.sqrt(2 * 9.8)
    assert math.isnan(reference.dam_break_error(t, x, a=1.0, g=9.8, wall=0.0, h=0.02))


def test_evaluator_rejects_unknown_kinds_and_a_dam_break_without_a():
    with pytest.raises(ValueError, match="unknown reference"):
        reference.evaluator("poiseuille", fluid_lo=(0, 0), fluid_hi=(1, 1), h=0.1, rho0=1000, g=9.8)
    with pytest.raises(ValueError, match="column width a"):
        reference.evaluator("dam-break", fluid_lo=(0, 0), fluid_hi=(5, 3), h=0.1, rho0=1000, g=9.8)


def test_density_errors_count_compression_only():
    rho = np.array([1000.0, 1010.0, 1030.0, 600.0])  # the 600 is a free-surface particle
    mean, worst = metrics.density_errors(rho, 1000.0)
    assert worst == pytest.approx(0.03)
    assert mean == pytest.approx((0 + 0.01 + 0.03 + 0) / 4)


def test_kinetic_energy_and_max_speed():
    v = np.array([[3.0, 4.0], [0.0, 0.0], [1.0, 0.0]], dtype=np.float32)
    assert metrics.max_speed(v) == pytest.approx(5.0)
    assert metrics.kinetic_energy(v, mass=2.0) == pytest.approx(0.5 * 2.0 * (25 + 0 + 1))

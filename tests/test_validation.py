"""The validation cases' error functions, on synthetic data with a known answer."""

import math

import numpy as np
import pytest

from sphpy import reference
from sphpy.geometry import sampling
from sphpy.validation import common, dam_break, hydrostatic, poiseuille, taylor_green

# --- Poiseuille --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "t, expected",
    [
        (0.0005, (0.2062, 0.3802, 0.4630)),
        (0.001, (0.3014, 0.5975, 0.7692)),
        (0.005, (0.4471, 0.9309, 1.2407)),
        (math.inf, (0.4500, 0.9375, 1.2500)),
    ],
)
def test_poiseuille_series_matches_the_published_check_values(t, expected):
    """Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214-226: the series for plates at y = 0
    and d started from rest: d = 1, nu = 100, F = 1000 (the steady u_max = F d^2 / (8 nu) = 1.25),
    u at y = 0.1, 0.25, 0.5. The values are the project's validation reference's (shared with the
    report, not in this repository), quoted here to 4 digits: atol 6e-5 is half a unit of the 4th
    digit plus the series' truncation. The steady row is F y (d - y) / (2 nu) exactly."""
    u = poiseuille.exact_velocity([0.1, 0.25, 0.5], t)
    np.testing.assert_allclose(u, expected, atol=6e-5)


def test_poiseuille_series_starts_from_rest_and_ends_at_the_parabola():
    y = np.linspace(0, 1, 11)
    assert np.max(np.abs(poiseuille.exact_velocity(y, 0.0))) < 1e-4 * poiseuille.u_max()
    np.testing.assert_allclose(poiseuille.exact_velocity(y, 1.0), poiseuille.exact_velocity(y, math.inf), atol=1e-4)


def test_poiseuille_profile_error_is_the_largest_deviation_over_u_max():
    y = np.linspace(0.05, 0.95, 19)
    u = poiseuille.exact_velocity(y, 0.002)
    assert poiseuille.profile_error(y, u, 0.002) == pytest.approx(0.0, abs=1e-12)
    u2 = u.copy()
    u2[7] += 0.05 * poiseuille.u_max()
    assert poiseuille.profile_error(y, u2, 0.002) == pytest.approx(0.05)


# --- hydrostatic ---------------------------------------------------------------------------


def column(h=0.05, factor=1.0):
    x = sampling.box((0, 0), (hydrostatic.WIDTH, hydrostatic.DEPTH), h).astype(np.float64)
    return x, factor * hydrostatic.RHO0 * hydrostatic.G * (hydrostatic.DEPTH - x[:, 1])


def test_shepard_interpolation_is_exact_for_constants_and_close_for_linear_fields():
    x, _ = column()
    pts = np.array([(0.5, 0.5), (0.3, 0.71), (0.5, 0.02)])
    np.testing.assert_allclose(hydrostatic.interpolate(pts, x, np.full(len(x), 7.0), 0.05), 7.0)
    lin = 3 * x[:, 1] + 1
    # exact where the lattice is symmetric about the point, within 0.02 % of the field elsewhere
    assert hydrostatic.interpolate(pts[:1], x, lin, 0.05)[0] == pytest.approx(2.5, rel=1e-6)
    assert hydrostatic.interpolate(pts[1:2], x, lin, 0.05)[0] == pytest.approx(3 * 0.71 + 1, rel=2e-4)


def test_hydrostatic_profile_error_is_zero_for_the_exact_pressure_and_scales_with_a_bias():
    x, p = column()
    assert hydrostatic.profile_error(x, p, h=0.05) < 5e-3  # the interpolation of a linear field near the surface
    x, p = column(factor=1.1)
    assert hydrostatic.profile_error(x, p, h=0.05) == pytest.approx(0.1, abs=5e-3)


def test_relative_l2_and_observed_order_on_known_answers():
    assert common.relative_l2([1.1, 2.2], [1.0, 2.0]) == pytest.approx(0.1)
    h = np.array([0.1, 0.05, 0.025])
    assert common.observed_order(h, 3 * h**2) == pytest.approx(2.0)
    assert common.observed_order(h, 0.5 * h) == pytest.approx(1.0)
    assert math.isnan(common.observed_order([0.1], [0.2]))


def test_rest_spacing_puts_a_lattice_at_rest_density():
    import sphpy

    h = 0.05
    s = common.rest_spacing(h)
    assert s > h  # the cubic spline's lattice sum is above 1
    side = 20 * s  # a whole number of spacings: the periodic lattice has no seam
    x = sampling.box((0, 0), (side, side), s)
    sim = sphpy.Simulation(
        x,
        domain=((0, 0), (side, side)),
        walls=False,
        periodic=True,
        params=sphpy.Parameters(h=h, g=(0.0, 0.0), k=1.0, dt=1e-6),
    )
    sim.core.buildNeighbor()
    sim.core.computeDensity()
    assert np.allclose(sim.densities / 1000.0, 1.0, atol=2e-5)


def test_wall_offset_makes_the_first_fluid_row_read_rest_density():
    d = common.wall_offset(3)
    assert 0 <= d < 0.5
    if d > 0:  # the solver's wall overweights the first row: the offset brings it to rho0
        assert common.first_row_density(0.0) > 1.0
        assert common.first_row_density(d) == pytest.approx(1.0, abs=1e-5)
    else:  # the wall does not overweight it at the lattice position
        assert common.first_row_density(0.0) <= 1.0


# --- dam break -----------------------------------------------------------------------------


def test_dam_break_rms_is_zero_on_the_data_and_the_relative_offset_otherwise():
    data = reference.MARTIN_MOYCE_1952
    T, Z = data[:, 0], data[:, 1]
    assert dam_break.front_rms_error(T, Z) == pytest.approx(0.0, abs=1e-12)
    assert dam_break.front_rms_error(T, 1.05 * Z) == pytest.approx(0.05)
    # only the points with 1 <= T <= 3.3 count: changing the others changes nothing
    Z2 = Z.copy()
    Z2[(T < 1) | (T > 3.3)] *= 3
    assert dam_break.front_rms_error(T, Z2) == pytest.approx(0.0, abs=1e-12)
    assert [round(t, 3) for t in dam_break.data_points()[:, 0]] == [1.219, 1.997, 2.547]
    assert math.isnan(dam_break.front_rms_error([0.0, 1.5], [1.0, 2.0]))  # does not reach T = 2.547


def test_dam_break_output_times_include_the_data_points():
    T = dam_break.output_times() * math.sqrt(2 * dam_break.G / dam_break.A)
    for t_data in dam_break.data_points()[:, 0]:
        assert np.min(np.abs(T - t_data)) < 1e-12


# --- Taylor-Green ----------------------------------------------------------------------------


def test_taylor_green_decay_matches_the_published_check_values():
    """Taylor & Green (1937): U_max(t) / U = e^{bt}, b = -8 pi^2 / Re; at Re = 100 the project's
    validation reference gives 0.67383, 0.45404, 0.20615 at t = 0.5, 1, 2 (5 digits: atol 6e-6),
    and the formula, evaluated here on its own, gives the same."""
    t = np.array([0.5, 1.0, 2.0])
    np.testing.assert_allclose(taylor_green.exact_max_speed(t), [0.67383, 0.45404, 0.20615], atol=6e-6)
    np.testing.assert_allclose(taylor_green.exact_max_speed(t), np.exp(-8 * math.pi**2 / 100 * t), rtol=1e-12)


def test_taylor_green_error_is_the_worst_relative_deviation():
    t = np.linspace(0, 1, 21)
    u = taylor_green.exact_max_speed(t)
    assert taylor_green.max_speed_error(t, u) == pytest.approx(0.0, abs=1e-14)
    u2 = u.copy()
    u2[10] *= 0.97
    assert taylor_green.max_speed_error(t, u2) == pytest.approx(0.03)


def test_taylor_green_initial_field_is_divergence_free_with_max_speed_u():
    x = sampling.box((0, 0), (1, 1), 0.01).astype(np.float64)
    v = taylor_green.velocity_field(x)
    assert np.max(np.linalg.norm(v, axis=1)) == pytest.approx(1.0, rel=1e-3)
    # du/dx + dv/dy = 2 pi U (sin sin - sin sin) = 0, checked by finite differences
    e = 1e-6
    vx = (taylor_green.velocity_field(x + (e, 0))[:, 0] - taylor_green.velocity_field(x - (e, 0))[:, 0]) / (2 * e)
    vy = (taylor_green.velocity_field(x + (0, e))[:, 1] - taylor_green.velocity_field(x - (0, e))[:, 1]) / (2 * e)
    assert np.max(np.abs(vx + vy)) < 1e-6


def test_read_log_skips_a_row_cut_short_or_too_long(tmp_path):
    """A killed run leaves a partial last line; two writers leave a merged one: neither fails the report."""
    path = tmp_path / "log.csv"
    path.write_text("time,ref_error,passes\n0.0,1.0,a;b\n0.5,0.25,a;b\n0.7\n1.0,0.1,a,b,c\n")
    rows = common.read_log(path)
    assert [r["time"] for r in rows] == [0.0, 0.5]
    assert rows[1]["ref_error"] == 0.25 and rows[1]["passes"] == "a;b"


@pytest.mark.parametrize("rule", ["fixed", "adaptive", "dfsph"])
def test_advance_observing_takes_run_s_steps_one_at_a_time(rule):
    """The same steps as Simulation.run, bit for bit, each observed with its own dt (the dts sum to the time)."""
    a, b = hydrostatic.build(0.1, rule), hydrostatic.build(0.1, rule)
    a.run(0.05)
    b.run(0.05)
    start, steps0, dts = a.time, a.steps, []
    common.advance_observing(a, 0.12, lambda sim, dt: dts.append(dt))
    b.run(0.12)
    assert a.steps == b.steps and len(dts) == a.steps - steps0 > 1
    assert np.array_equal(a.positions, b.positions) and a.time == b.time
    assert sum(dts) == pytest.approx(a.time - start, abs=1e-9) and all(dt > 0 for dt in dts)
    if rule != "fixed":
        assert a.time == pytest.approx(0.12, abs=1e-9)  # adaptive steps land on it


def test_step_toward_names_a_bad_time():
    sim = hydrostatic.build(0.1, "adaptive")
    with pytest.raises(ValueError, match="until = nan: must be finite"):
        sim.step_toward(float("nan"))
    steps = sim.steps
    sim.step_toward(sim.time)  # already there: no step
    assert sim.steps == steps

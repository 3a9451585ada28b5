"""The time-step and health-check parameters do what docs/scenes.md says, and bad values are refused.

cfl, viscous_factor and force_factor scale the adaptive dt's three conditions
(acoustic cfl h / (c0 + |v|max), viscous viscous_factor h^2 / nu, force
force_factor sqrt(h / |a|max)); max_density_error bounds the compression the
health check allows; a numeric wall_friction lies between free-slip (0) and
no-slip (1). Each bad value is one ValueError naming the key, before any step.
"""

import math

import numpy as np
import pytest

import sphpy
from sphpy import geometry as solids
from sphpy.geometry import sampling

BLOCK = sampling.box((0.0, 0.0), (8.0, 8.0), 0.5)  # 16 x 16 particles in the course's domain, h = 0.5


def block(**params):
    return sphpy.Simulation(BLOCK, params=sphpy.Parameters(**params))


def test_cfl_scales_the_acoustic_limit():
    """At rest the acoustic limit is cfl h / c0: c0 = 9.8 / 0.01 = 980 m/s, h = 0.5."""
    for cfl in (0.2, 0.4, 0.9):
        sim = block(dt="adaptive", cfl=cfl)
        assert sim.time_step_limits()["acoustic"] == pytest.approx(cfl * 0.5 / 980.0, rel=1e-6)


def test_viscous_factor_sets_the_viscous_limit_and_can_rule_the_step():
    """viscous_factor h^2 / nu = 0.05 * 0.25 / 500 = 2.5e-5 s, below the acoustic 2.0e-4 s: it sets dt."""
    sim = block(dt="adaptive", viscous_factor=0.05, nu=500.0)
    assert sim.time_step_limits()["viscous"] == pytest.approx(2.5e-5, rel=1e-6)
    sim.step(2)
    assert sim.dt_reason == "viscous" and sim.dt == pytest.approx(2.5e-5, rel=1e-6)


def test_the_force_condition_sets_dt_from_the_largest_acceleration():
    """force_factor sqrt(h / |a|max), |a|max the largest acceleration of the last step (the block's
    first steps push its corner particles off the walls at about 1,000 m/s^2): with force_factor =
    1e-4 it is 2.2e-6 s, far below the acoustic 2.0e-4 s, and the next step takes it."""
    sim = block(dt="adaptive", force_factor=1e-4)
    assert sim.time_step_limits()["force"] == math.inf  # at rest: no acceleration yet
    sim.step(2)
    a_max = float(np.max(np.linalg.norm(sim.accelerations.astype(np.float64), axis=1)))
    limits = sim.time_step_limits()
    assert limits["force"] == pytest.approx(1e-4 * math.sqrt(0.5 / a_max), rel=1e-5)
    assert limits["force"] < 0.1 * limits["acoustic"]
    t0 = sim.time
    sim.step(1)
    assert sim.dt_reason == "force" and sim.time - t0 == pytest.approx(limits["force"], rel=1e-5)


def test_max_density_error_bounds_the_compression_the_health_check_allows():
    """The block at dt = 1e-4 compresses past 0.1 % within its first 0.01 s (its weight arrives at
    once): with max_density_error = 1e-3 the run stops there, naming the check; with the default
    0.3 the same run goes on to 0.05 s."""
    with pytest.raises(sphpy.SimulationUnstable, match=r"check 'compression' failed") as caught:
        block(dt=1e-4, max_density_error=1e-3).run(0.05)
    assert caught.value.check == "compression" and caught.value.time < 0.01
    assert block(dt=1e-4).run(0.05).time == pytest.approx(0.05)


def spun_water(wall_friction) -> float:
    """Angular momentum [kg m^2/s per m] a disc spinning at 4 rad/s gives still water in 0.2 s
    through the viscous term at its particles (as tests/test_solids.py's no-slip/free-slip case)."""
    h, omega, radius, c = 0.025, 4.0, 0.15, (0.5, 0.5)
    disc = solids.Body(solids.Circle(c, radius), motion=solids.Rotation(omega, c))
    fluid = solids.remove_overlap(sampling.box((0.0, 0.0), (1.0, 1.0), h), [disc.shape], h)
    c0 = 20.0
    params = sphpy.Parameters(
        h=h, g=(0.0, 0.0), k=1000.0 * c0**2 / 7, nu=0.01, wall_friction=wall_friction, dt=0.35 * h / (c0 + 0.6)
    )
    sim = sphpy.Simulation(
        fluid, None, bodies=[disc], domain=((0.0, 0.0), (1.0, 1.0)), params=params, walls=False, periodic=True
    )
    sim.run(0.2)
    x = sim.positions[: sim.n_fluid].astype(np.float64) - c
    u = sim.velocities[: sim.n_fluid].astype(np.float64)
    return sim.mass * float(np.sum(x[:, 0] * u[:, 1] - x[:, 1] * u[:, 0]))


def test_a_numeric_wall_friction_drags_between_free_slip_and_no_slip():
    """wall_friction = 0.5 halves the viscosity against the disc's particles: the water it drags
    round lies strictly between free slip's (measured 0.07 % of no-slip's) and no slip's: measured
    0.64 of it. Not below a half: the wall's stress falls by the factor, but the water near the disc
    then lags it more, which raises the shear that drags it (the drag is concave in the factor);
    0.8 leaves the measured figure a margin of 0.16 below no-slip."""
    no_slip, half, free = spun_water("no-slip"), spun_water(0.5), spun_water(0.0)
    assert spun_water(1.0) == no_slip  # "no-slip" is the number 1
    assert abs(free) < 0.01 * no_slip
    assert 0.5 * no_slip < half < 0.8 * no_slip


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("cfl", 0.0, "cfl = 0: must be positive and finite"),
        ("cfl", math.nan, "cfl = nan: must be positive and finite"),
        ("viscous_factor", -0.125, "viscous_factor = -0.125: must be positive and finite"),
        ("force_factor", math.inf, "force_factor = inf: must be positive and finite"),
        ("max_density_error", 0.0, "max_density_error = 0: must be positive and finite"),
        ("wall_friction", -0.5, "wall_friction = -0.5: must be >= 0 and finite$"),
        ("wall_friction", "sticky", "wall_friction = 'sticky': expected a number or 'no-slip' or 'free-slip'"),
        ("gravity_ramp", -1.0, "gravity_ramp = -1: must be >= 0 and finite$"),
        ("gravity_ramp", math.inf, r"gravity_ramp = inf: must be >= 0 and finite"),
        ("sort_every", -1, "sort_every = -1: must be >= 0$"),
        ("sort_every", 2.5, "sort_every = 2.5: expected a whole number of steps"),
    ],
)
def test_a_bad_parameter_is_one_value_error_naming_it(key, value, message):
    with pytest.raises(ValueError, match=message):
        block(**{key: value})


def test_bad_values_in_a_scene_file_are_one_line_naming_the_key(tmp_path, cli):
    """The same checks from a scene file, through `sphpy run`: exit 2, one line, no step taken."""
    for key, value in (("cfl", "-1.0"), ("force_factor", "0.0"), ("sort_every", "-3"), ("gravity_ramp", "-0.5")):
        code, out, err = cli("run", "course", "--set", f"{key}={value}", "--out", tmp_path / key, "--quiet")
        assert code == 2 and out == "", err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sphpy: error: ") and key in lines[0], lines
        assert not (tmp_path / key / "log.csv").exists()

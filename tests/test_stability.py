"""Failing loudly with nothing lost, adaptive time steps, and restarts, from Python."""

import numpy as np
import pytest

import sphpy
from sphpy.geometry import sampling

#: dt = 1e-2 s is 49 times the course's acoustic limit 0.4 h / c0 = 2.04e-4 s: it warns, then fails.
FAR_TOO_LARGE = r"dt = 0\.01 s breaks the acoustic condition .*\(CFL number 19\.60\)"


def test_unstable_run_raises_with_the_facts_and_keeps_the_last_good_state():
    with pytest.warns(sphpy.StabilityWarning, match=FAR_TOO_LARGE):
        sim = sphpy.course_scene(dt=1e-2)
    with pytest.raises(sphpy.SimulationUnstable) as info:
        sim.run(until=1.0)
    err = info.value
    assert isinstance(err, RuntimeError)
    assert err.check in {"non-finite", "outside-domain", "compression", "speed"}
    assert err.step > err.good_step >= 0
    assert 0 <= err.particle < sim.n_fluid
    assert 0 < err.dt_allowed < 1e-2
    message = str(err)
    for fact in (f"check '{err.check}'", f"step {err.step}", f"particle {err.particle}", "largest stable dt"):
        assert fact in message
    # nothing lost: the simulation stands at the last good state, all finite
    assert sim.steps == err.good_step and sim.time == pytest.approx(err.good_time)
    for arr in (sim.positions, sim.velocities, sim.densities, sim.pressures):
        assert np.all(np.isfinite(arr))


def test_after_a_failure_a_smaller_dt_goes_on():
    with pytest.warns(sphpy.StabilityWarning, match=FAR_TOO_LARGE):
        sim = sphpy.course_scene(dt=1e-2)
    with pytest.raises(sphpy.SimulationUnstable) as info:
        sim.step(100)
    sim.dt = info.value.dt_allowed / 2
    sim.step(500)
    assert np.all(np.isfinite(sim.positions))


def test_fixed_dt_beyond_the_acoustic_limit_warns_once_at_start():
    with pytest.warns(sphpy.StabilityWarning, match=r"breaks the acoustic condition .*\(CFL number 0\.98\)"):
        sphpy.course_scene()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sphpy.course_scene(dt=1e-4)  # within the limit: silent
        sphpy.course_scene(dt="adaptive")


def test_adaptive_dt_lands_on_output_times_and_names_its_condition():
    sim = sphpy.course_scene(dt="adaptive")
    assert "chooseTimeStep" in sim.pass_names
    for t in (0.01, 0.025, 0.04):
        sim.run(until=t)
        assert sim.time == pytest.approx(t, abs=1e-9)
    sim.step(1)
    assert sim.dt_reason == "acoustic"
    limits = sim.time_step_limits()
    assert sim.dt <= limits["acoustic"] * 1.001
    assert sim.dt_min_hits == 0


def test_bad_dt_values_name_themselves():
    with pytest.raises(ValueError, match="dt = 'fast'"):
        sphpy.course_scene(dt="fast")
    sim = sphpy.course_scene()
    with pytest.raises(ValueError, match="dt = -1"):
        sim.dt = -1
    with pytest.raises(ValueError, match="dt_min"):
        sphpy.course_scene(dt_min=1.0, dt_max=0.1)
    with pytest.raises(ValueError, match="check_every"):
        sphpy.course_scene(check_every=1.5)


@pytest.mark.parametrize("dt", [5e-4, "adaptive"])
def test_restart_from_a_saved_state_is_bit_identical(dt):
    straight = sphpy.course_scene(dt=dt)
    straight.run(until=0.05)
    saved = straight.get_state()
    straight.run(until=0.1)

    resumed = sphpy.course_scene(dt=dt)
    resumed.set_state(**saved)
    resumed.run(until=0.1)
    assert resumed.steps == straight.steps
    np.testing.assert_array_equal(resumed.ids, straight.ids)
    np.testing.assert_array_equal(resumed.positions, straight.positions)
    np.testing.assert_array_equal(resumed.velocities, straight.velocities)


def test_set_state_checks_shapes():
    sim = sphpy.course_scene()
    state = sim.get_state()
    with pytest.raises(ValueError, match=r"positions: expected shape \(1024, 2\)"):
        sim.set_state(state["positions"][:10], state["velocities"], 0.0, 0)


def test_a_particle_leaving_the_domain_is_caught():
    # No walls and no boundary particles: the block falls out of the bottom of the domain.
    sim = sphpy.Simulation(sampling.box((10, 1), (14, 5), 0.5), walls=False, params=sphpy.Parameters(dt=1e-4))
    with pytest.raises(sphpy.SimulationUnstable, match="outside-domain") as info:
        sim.run(until=2.0)
    assert info.value.check == "outside-domain"
    assert np.all(sim.positions[:, 1] >= 0)  # the last good state is inside

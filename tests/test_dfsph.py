"""DFSPH from Python: choosing it, its parameters, its warning, its log columns, restarts and the study."""

import warnings

import numpy as np
import pytest

import sphpy
from sphpy import io as runner
from sphpy import scenes as S
from sphpy.errors import ConvergenceWarning
from sphpy.geometry import sampling
from sphpy.validation import dam_break, hydrostatic, study


def tank(**params):
    """A 1 m x 0.5 m column (h = 0.05 m) in a tank of three layers of boundary particles."""
    h = 0.05
    fluid = sampling.box((0.0, 0.0), (1.0, 0.5), h)
    w = 3 * h
    lattice = sampling.box((-w, -w), (1 + w, 0.9), h)
    walls = lattice[(lattice[:, 1] < 0) | (lattice[:, 0] < 0) | (lattice[:, 0] > 1)]
    p = sphpy.Parameters(**{"h": h, "nu": 0.01, "solver": "dfsph", "dt": "adaptive", "dt_max": 0.005, **params})
    return sphpy.Simulation(fluid, walls, domain=((-0.2, -0.2), (1.2, 1.0)), params=p, walls=False, threads=1)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("solver", "iisph", r"solver = 'iisph': expected one of 'wcsph', 'dfsph'"),
        ("density_tolerance", 0.0, r"density_tolerance = 0"),
        ("peak_density_tolerance", -1.0, r"peak_density_tolerance = -1"),
        ("divergence_tolerance", float("nan"), r"divergence_tolerance = nan"),
        ("max_iterations", 0, r"max_iterations = 0"),
        ("max_iterations", 2.5, r"max_iterations = 2.5: expected a whole number"),
        ("max_divergence_iterations", -1, r"max_divergence_iterations = -1"),
    ],
)
def test_bad_dfsph_parameters_name_the_parameter_and_value(field, value, message):
    with pytest.raises(ValueError, match=message):
        tank(**{field: value})


def test_the_default_is_wcsph_and_dfsph_runs_its_named_passes():
    wc = sphpy.Simulation(sampling.box((1.0, 1.0), (3.0, 3.0), 0.5))
    assert wc.solver == "wcsph" and "pressureSolve" not in wc.pass_names
    sim = tank()
    assert sim.solver == "dfsph"
    assert [p for p in sim.pass_names if p in ("computeAlpha", "divergenceSolve", "pressureSolve")] == [
        "computeAlpha",
        "divergenceSolve",
        "pressureSolve",
    ]
    assert "computePressure" not in sim.pass_names  # no equation of state


def test_a_tank_at_rest_stays_at_rest_with_the_density_error_under_the_tolerance():
    sim = tank(gravity_ramp=0.5)
    sim.run(2.0)
    n = sim.n_fluid
    stats = sim.solver_stats
    assert stats["unconverged_steps"] == 0 and stats["density_error"] <= 1e-3
    err_mean, _ = sphpy.metrics.density_errors(sim.densities[:n], 1000.0)
    assert err_mean < 2e-3  # the summation density after the step, within twice the solve's tolerance
    assert np.linalg.norm(sim.velocities[:n], axis=1).max() < 0.1  # measured 0.05 m/s (sqrt(g H) = 2.2 m/s)
    assert sim.steps <= 402  # dt_max = 5 ms: 400 steps for 2 s (WCSPH at c0 = 10 sqrt(g H): 5000)


def test_an_iteration_limit_warns_and_the_run_goes_on():
    sim = tank(max_iterations=1)
    with pytest.warns(ConvergenceWarning, match=r"stopped at the iteration limit \(max_iterations = 1"):
        sim.step(5)
    assert sim.steps == 5 and sim.solver_stats["unconverged_steps"] >= 1
    assert not sim.solver_stats["converged"]


def test_the_solve_stops_at_the_tolerance():
    loose, tight = tank(), tank(density_tolerance=1e-4, peak_density_tolerance=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        loose.step(10)
        tight.step(10)
    assert loose.solver_stats["density_error"] <= 1e-3 and tight.solver_stats["density_error"] <= 1e-4
    # over the same ten steps (one step alone may not tell: the warm start leaves the first ones 1-2 sweeps)
    assert tight.solver_stats["pressure_iterations_total"] > loose.solver_stats["pressure_iterations_total"] > 0


def test_momentum_is_conserved_without_walls():
    h = 0.5
    rng = np.random.default_rng(3)
    fluid = sampling.box((0.0, 0.0), (8.0, 6.0), h) + rng.uniform(-0.1, 0.1, (16 * 12, 2)).astype(np.float32)
    p = sphpy.Parameters(h=h, g=(0.0, 0.0), k=1e6, nu=0.0, solver="dfsph", dt=0.01)
    sim = sphpy.Simulation(fluid, domain=((0.0, 0.0), (8.0, 6.0)), params=p, walls=False, periodic=True, threads=1)
    sim.velocities[:] = rng.uniform(-1, 1, sim.velocities.shape)
    m0 = sim.velocities.astype(np.float64).sum(axis=0)
    scale = np.abs(sim.velocities).sum()
    sim.step(20)
    assert sim.solver_stats["pressure_iterations_total"] > 0
    assert np.abs(sim.velocities.astype(np.float64).sum(axis=0) - m0).max() < 1e-5 * scale


def test_a_restart_from_a_saved_state_is_bit_identical():
    a = tank()
    a.step(30)
    state = a.get_state()
    a.step(20)
    b = tank()
    b.set_state(**state)
    b.step(20)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)


def test_one_and_two_threads_are_bit_identical():
    runs = []
    for threads in (1, 2):
        sim = dam_break.build(dam_break.resolutions(True)[0], "dfsph", threads)
        sim.run(0.3)
        runs.append(sim.by_id(sim.positions))
    assert np.array_equal(runs[0], runs[1])


def test_a_scene_chooses_dfsph_with_set_and_logs_its_iterations(tmp_path):
    scene = S.load("dam-break", ["solver=dfsph", "dt=adaptive", "h=0.05", "until=0.1"])
    assert scene.params.solver == "dfsph"
    assert 'solver = "dfsph"' in scene.to_toml()
    result = runner.run(scene, tmp_path, write_frames=False, threads=1)
    rows = sphpy.validation.read_log(tmp_path / "log.csv")
    assert [r["solver"] for r in rows] == ["dfsph"] * len(rows)
    assert all(r["iterations"] > 0 for r in rows[1:]) and rows[-1]["unconverged_steps"] == 0
    assert "pressureSolve" in result.passes or "pressureSolve" in rows[-1]["passes"]
    with pytest.raises(S.SceneError, match="solver"):
        S.load("dam-break", ["solver=sph"]).build()


def test_the_study_has_a_dfsph_curve_for_the_tank_and_the_dam_break():
    specs = study.plan(["hydrostatic", "dam-break", "poiseuille"], quick=True)
    rules = {(s.case, s.dt_rule) for s in specs}
    assert ("hydrostatic", "dfsph") in rules and ("dam-break", "dfsph") in rules
    assert ("poiseuille", "dfsph") not in rules
    with pytest.raises(ValueError, match="dt_rule = 'dfsph'"):
        sphpy.validation.CASES["poiseuille"].build(0.1, "dfsph")


def test_the_coarse_hydrostatic_and_dam_break_runs_hold_the_density():
    for case in (hydrostatic, dam_break):
        result = case.run(case.resolutions(True)[0], "dfsph")
        assert result.status == "ok", result.status
        assert max(r["density_err_mean"] for r in result.log) < 2e-3
        assert all(r["solver"] == "dfsph" for r in result.log)
    # the front: Martin & Moyce within the case's 10 % target (measured 5 % at 20 particles across)
    assert dam_break.run(dam_break.resolutions(True)[1], "dfsph").error < dam_break.TARGET


def test_a_resumed_dfsph_run_matches_an_uninterrupted_one_bit_for_bit(tmp_path, cli):
    # the warm start (the last kappa per row) travels in checkpoint.npz; without it
    # the resumed run's first pressure solve would start from zero and differ
    straight, broken = tmp_path / "straight", tmp_path / "broken"
    args = ("--set", "solver=dfsph", "--set", "dt=adaptive", "--threads", "1")
    code, _, err = cli("run", "course", "--frames", 12, "--no-frames", "--quiet", "--out", straight, *args)
    assert code == 0, err
    code, _, err = cli(
        "run", "course", "--frames", 12, "--no-frames", "--quiet", "--out", broken, "--checkpoint-every", 0.15, *args
    )
    assert code == 0, err
    checkpoint = runner.load_state(broken / "checkpoint.npz")
    assert 0 < checkpoint["frame"] < 11 and checkpoint["warm_start"].max() > 0
    (broken / "state.npz").unlink()
    code, _, err = cli("run", "course", "--frames", 12, "--no-frames", "--quiet", "--resume", broken, "--threads", "1")
    assert code == 0, err
    a, b = runner.load_state(straight / "state.npz"), runner.load_state(broken / "state.npz")
    for key in ("positions", "velocities", "ids", "time", "steps"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)

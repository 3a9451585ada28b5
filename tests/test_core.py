"""The pybind11 module: imports, zero-copy views, errors, and the course scene."""

import os
from pathlib import Path

import numpy as np
import pytest
import tomllib

import sphpy
from sphpy import _core
from sphpy.geometry import sampling

ROOT = Path(__file__).resolve().parents[1]


def test_version_matches_pyproject():
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert sphpy.__version__ == version
    assert _core.__version__ == version


def test_kernel_is_the_course_cubic_spline():
    k = sphpy.CubicSpline(0.5)
    assert k.support_radius == pytest.approx(1.0)
    assert k.normalisation == pytest.approx(10 / (7 * np.pi * 0.25), rel=1e-6)
    r = np.linspace(0, 1.2, 13, dtype=np.float32)
    w = k.f(r)
    assert w.shape == r.shape and np.all(w[r >= 1.0] == 0) and np.all(w >= 0)
    assert np.all(np.isfinite(k.grad_w([0.0, 0.0]))) and np.all(k.grad_w([0.0, 0.0]) == 0)
    # 2D normalisation by a midpoint sum over [-2h, 2h]^2 (error ~1e-5 at 400^2 cells)
    s = 1.0 * 2 / 400
    x = -1.0 + (np.arange(400) + 0.5) * s
    X, Y = np.meshgrid(x, x)
    assert float(np.sum(k.f(np.hypot(X, Y).astype(np.float32))) * s * s) == pytest.approx(1.0, abs=1e-3)
    assert sphpy.CubicSpline3(0.5).normalisation == pytest.approx(1 / (np.pi * 0.125), rel=1e-6)


def test_state_arrays_are_views_of_solver_memory():
    sim = sphpy.course_scene()
    pos = sim.positions
    assert pos.dtype == np.float32 and pos.shape == (1024, 2) and pos.flags.c_contiguous
    assert np.shares_memory(pos, sim.positions)  # the same memory each time: no copy
    pos[0] = (40.0, 20.0)  # an empty spot: the particle falls freely from there
    assert tuple(sim.positions[0]) == (40.0, 20.0)  # numpy writes reach the solver
    sim.step(1)
    row = int(np.flatnonzero(sim.ids == 0)[0])  # rows are reordered by cell: follow the particle's id
    assert pos[row, 1] < 20.0 and pos[row, 0] == 40.0  # and the solver's steps reach numpy
    rho = sim.densities
    before = rho.copy()
    sim.step(1)
    assert not np.array_equal(rho, before)  # the view taken before the step shows the step's densities
    assert np.array_equal(rho, sim.densities) and np.shares_memory(rho, sim.densities)
    for name in ("densities", "pressures", "accelerations", "kinds"):
        arr = getattr(sim, name)
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError):
            arr[0] = 0
    assert sim.velocities.flags.writeable


def test_views_keep_the_solver_alive():
    sim = sphpy.course_scene()
    sim.step(3)
    pos, rho = sim.positions, sim.densities
    expected = pos.copy()
    del sim
    import gc

    gc.collect()
    np.testing.assert_array_equal(pos, expected)  # still valid memory, owned through the view's base
    assert rho.shape == (1024,)


def test_raw_binding_rejects_wrong_dtype_and_shape():
    params = _core.Parameters2()
    good = sampling.box((1, 1), (3, 3), 0.5)
    empty = np.empty((0, 2), np.float32)
    with pytest.raises(TypeError):  # float64 is not silently copied (noconvert)
        _core.SphSolver2(params, good.astype(np.float64), empty)
    with pytest.raises(ValueError, match=r"fluid: expected an \(N, 2\) float32 array, got shape \(16, 1\)"):
        _core.SphSolver2(params, np.ascontiguousarray(good[:, :1]), empty)
    with pytest.raises(ValueError, match="boundary"):
        _core.SphSolver2(params, good, np.zeros((3, 3), np.float32))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"h": 0}, "h = 0"),
        ({"h": -0.5}, "h"),
        ({"dt": 0}, "dt = 0"),
        ({"dt": float("nan")}, "dt = nan"),
        ({"rho0": -1}, "rho0 = -1"),
        ({"gamma": 0}, "gamma = 0"),
        ({"nu": -0.1}, "nu = -0.1"),
        ({"eta": 0}, "eta = 0"),
        ({"k": -5}, "k = -5"),
        ({"g": (0, 0)}, "give the stiffness k"),
        ({"g": (0, 1, 2)}, "g = "),
        ({"h": "big"}, "h = 'big'"),
        ({"clamp_pressure": "yes"}, "clamp_pressure"),
        ({"h": 1e-4}, "increase h"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(override, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        sphpy.course_scene(**override)


def test_bad_particles_raise_value_error():
    with pytest.raises(ValueError, match="fluid: the fluid set is empty"):
        sphpy.Simulation(np.empty((0, 2)))
    with pytest.raises(ValueError, match=r"fluid\[1\] = \(60, 1\): outside the domain"):
        sphpy.Simulation([[1, 1], [60, 1]])
    with pytest.raises(ValueError, match=r"fluid\[0\]"):
        sphpy.Simulation([[np.nan, 1]])
    with pytest.raises(ValueError, match=r"expected an \(N, D\) array|expected an \(N, 2\)"):
        sphpy.Simulation([1, 2, 3])
    with pytest.raises(ValueError, match="boundary"):
        sphpy.Simulation([[1, 1]], boundary=[[1, 1, 1]])
    with pytest.raises(ValueError, match="domain"):
        sphpy.Simulation([[1, 1]], domain=((0, 0), (1, 1, 1)))
    with pytest.raises(ValueError, match="not a parameter"):
        sphpy.course_scene(viscosity=1)
    sim = sphpy.course_scene()
    for bad in (-1, 1.5, "3", True):
        with pytest.raises(ValueError, match="n = "):
            sim.step(bad)
    with pytest.raises(ValueError, match="threads"):
        sim.threads = -1
    with pytest.raises(ValueError, match="until"):
        sim.run(until=float("inf"))


def test_course_scene_runs_2000_steps_cleanly():
    sim = sphpy.course_scene()
    assert sim.n_fluid == 1024 and sim.mass == pytest.approx(250.0)  # m0 = rho0 h^2
    mass0 = sim.mass * sim.n_fluid
    y0 = float(sim.positions[:, 1].mean())
    sim.step(2000)
    assert sim.steps == 2000 and sim.time == pytest.approx(1.0, rel=1e-6)
    pos, vel, rho = sim.positions, sim.velocities, sim.densities
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and np.all(np.isfinite(rho))
    lo, hi = 0.25, np.array([47.75, 31.75])  # walls half a spacing inside the domain
    assert np.all(pos >= lo) and np.all(pos <= hi)
    assert sim.mass * sim.n_fluid == mass0  # particle count and mass unchanged
    assert float(pos[:, 1].mean()) < y0  # the block fell and spread
    # compression of the course's parameters after 1 s: below 1 % (particles
    # below rest density sit at the free surface, where the EOS is clamped)
    assert float(np.max(rho / 1000 - 1)) < 0.01


def test_run_until_lands_on_the_time():
    sim = sphpy.course_scene()
    sim.run(until=0.0105)
    assert sim.steps == 21  # ceil(0.0105 / 0.0005)
    sim.run(until=0.005)  # in the past: nothing to do
    assert sim.steps == 21


def test_passes_follow_the_scene():
    assert sphpy.course_scene().pass_names == [
        "buildNeighbor",
        "computeDensity",
        "computePressure",
        "checkHealth",
        "applyBodyForce",
        "applyPressureAndViscousForce",
        "integrate",
        "resolveCollision",
    ]
    assert "checkHealth" not in sphpy.course_scene(check_every=0).pass_names
    assert "chooseTimeStep" in sphpy.course_scene(dt="adaptive").pass_names
    lean = sphpy.course_scene(nu=0)
    assert "applyPressureForce" in lean.pass_names and "applyPressureAndViscousForce" not in lean.pass_names
    walls = sampling.box((0, 0), (48, 1.5), 0.5)
    fluid = sampling.box((2, 1.5), (10, 9.5), 0.5)
    sim = sphpy.Simulation(fluid, boundary=walls, walls=False)
    assert "resolveCollision" not in sim.pass_names
    assert "computeDensity+boundary" in sim.pass_names
    sim.step(10)
    assert set(sim.pass_seconds) == set(sim.pass_names)
    assert np.all(sim.kinds[: sim.n_fluid] == 0) and np.all(sim.kinds[sim.n_fluid :] == 1)
    np.testing.assert_array_equal(sim.positions[sim.n_fluid :], walls)  # walls never move


def test_one_and_two_threads_agree_bit_for_bit():
    a = sphpy.course_scene(threads=1).step(300)
    b = sphpy.course_scene(threads=2).step(300)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.velocities, b.velocities)


def test_lattice_density_matches_the_lattice_sum():
    h = 0.5
    sim = sphpy.Simulation(sampling.box((0, 0), (12, 12), h), domain=((0, 0), (12, 12)), walls=False)
    sim.core.buildNeighbor()
    sim.core.computeDensity()
    x = sim.positions
    interior = np.all((x > 1.5) & (x < 10.5), axis=1)
    # sum_k m0 W(|x_k|) on the lattice at spacing h: 10/(7 pi) * 2.20101... = 1.000862
    expected = 1000 * 10 / (7 * np.pi) * (1 + 4 * 0.25 + 4 * 0.25 * (2 - np.sqrt(2)) ** 3)
    np.testing.assert_allclose(sim.densities[interior], expected, rtol=2e-6)


def test_periodic_box_has_uniform_density_and_conserves_momentum():
    h = 0.5
    fluid = sampling.box((0, 0), (8, 6), h)
    rng = np.random.default_rng(3)
    params = sphpy.Parameters(g=(0.0, 0.0), k=1e6, nu=0.0)
    sim = sphpy.Simulation(fluid, domain=((0, 0), (8, 6)), params=params, walls=False, periodic=True)
    assert sim.periodic == (True, True)
    sim.core.buildNeighbor()
    sim.core.computeDensity()
    expected = 1000 * 10 / (7 * np.pi) * (1 + 4 * 0.25 + 4 * 0.25 * (2 - np.sqrt(2)) ** 3)
    np.testing.assert_allclose(sim.densities, expected, rtol=2e-6)  # no surface anywhere
    sim.velocities[:] = rng.uniform(-1, 1, size=sim.velocities.shape)
    p0 = sim.velocities.astype(np.float64).sum(axis=0)
    sim.step(200)
    # float rounding of ~10 pair terms per particle per step: |dP| / sum|v| ~ 1e-6
    drift = np.abs(sim.velocities.astype(np.float64).sum(axis=0) - p0).max()
    assert drift < 1e-4 * np.abs(sim.velocities).sum()
    assert np.all((sim.positions >= 0) & (sim.positions <= (8, 6)))  # particles wrapped, none lost


def test_periodic_argument_is_checked():
    fluid = sampling.box((1, 1), (3, 3), 0.5)
    with pytest.raises(ValueError, match="periodic"):
        sphpy.Simulation(fluid, periodic=(True,))
    with pytest.raises(ValueError, match="periodic"):
        sphpy.Simulation(fluid, periodic="yes")
    with pytest.raises(ValueError, match="periodic: axis 0"):
        sphpy.Simulation(fluid, domain=((0, 0), (2.5, 8)), periodic=(True, False))


@pytest.mark.parametrize(("friction", "slows"), [("no-slip", True), ("free-slip", False)])
def test_wall_friction_decides_whether_walls_drag_a_sliding_layer(friction, slows):
    # A layer of water sliding at 1 m/s between two boundary-particle walls,
    # periodic along x and without gravity: uniform flow has no internal
    # shear, so only the walls can slow it, and only if they are no-slip.
    h = 0.5
    walls = np.vstack([sampling.box((0, 0), (12, 1.5), h), sampling.box((0, 7.5), (12, 9), h)])
    fluid = sampling.box((0, 1.5), (12, 7.5), h)
    params = sphpy.Parameters(g=(0.0, 0.0), k=2e5, nu=0.5, dt=2e-4, wall_friction=friction)
    sim = sphpy.Simulation(
        fluid, boundary=walls, domain=((0, 0), (12, 9)), params=params, walls=False, periodic=(True, False)
    )
    sim.velocities[: sim.n_fluid, 0] = 1.0
    sim.run(until=0.2)
    u = sim.velocities[: sim.n_fluid, 0]
    near_wall = sim.positions[: sim.n_fluid, 1] < 2.5
    if slows:
        assert u[near_wall].mean() < 0.9  # dragged by the wall
        assert "applyPressureAndViscousForce+boundary" in sim.pass_names
    else:
        # nothing slows it: wall pressure acts along x_ib and cancels over the
        # periodic wall lattice, so the x momentum stays (the start-up jolt
        # of the wall's first row only stirs it by a few percent locally)
        assert u.mean() == pytest.approx(1.0, abs=0.01)
        assert u[near_wall].mean() > 0.97
        assert "applyPressureAndViscousForce+boundary" in sim.pass_names  # the wall term is skipped per particle


def test_rows_are_reordered_by_cell_and_ids_name_the_particles():
    block = sampling.box((0.25, 0.25), (16.25, 16.25), 0.5)
    shuffled = block[np.random.default_rng(1).permutation(len(block))]
    sim = sphpy.Simulation(shuffled, params=sphpy.Parameters(sort_every=1))
    sim.step(1)  # the first step sorts the rows
    ids = sim.ids[: sim.n_fluid]
    assert sorted(ids.tolist()) == list(range(sim.n_fluid))
    assert not np.array_equal(ids, np.arange(sim.n_fluid))
    # by_id undoes the permutation: row r holds particle ids[r]
    np.testing.assert_allclose(sim.by_id(sim.positions[: sim.n_fluid]), shuffled, atol=1e-3)
    sim.core.buildNeighbor()  # sorts again, for the positions as they are now
    cells = sim.positions[: sim.n_fluid] // 1.0
    linear = cells[:, 0] + cells[:, 1] * 48
    assert np.all(np.diff(linear) >= 0)
    fixed = sphpy.Simulation(shuffled, params=sphpy.Parameters(sort_every=0)).step(1)
    np.testing.assert_array_equal(fixed.ids[: fixed.n_fluid], np.arange(fixed.n_fluid))


def test_three_dimensions_use_the_same_api():
    fluid = sampling.box((0.25, 0.25, 0.25), (4.25, 4.25, 3.75), 0.5)
    sim = sphpy.Simulation(fluid, domain=((0, 0, 0), (12, 8, 4)), params=sphpy.Parameters(dt=1e-4))
    assert sim.dimension == 3 and sim.positions.shape == (len(fluid), 3)
    assert sim.mass == pytest.approx(125.0)  # m0 = rho0 h^3
    assert sim.core.resZ() == 4 and sim.core.idx1d(1, 2, 3) == 1 + 12 * (2 + 3 * 8)
    sim.run(until=0.05)
    assert np.all(np.isfinite(sim.positions)) and sim.positions[:, 1].mean() < fluid[:, 1].mean()
    with pytest.raises(ValueError, match="g = "):
        sphpy.Simulation(fluid, domain=((0, 0, 0), (12, 8, 4)), params=sphpy.Parameters(g=(0, -9.8)))


@pytest.mark.skipif(os.environ.get("CI") != "true", reason="CI (CI=true) requires OpenMP; a local build may lack it")
def test_the_ci_build_has_openmp():
    """The "1 and 2 threads bit-identical" tests pass trivially on one thread; CMake only warns when
    OpenMP is missing, so CI asserts it is in the module it tests."""
    assert _core.has_openmp

"""A simulation used from several Python threads, thread counts past the machine, and
set_state refusing bad input before it changes anything."""

import threading

import numpy as np
import pytest

import sphpy
from sphpy import _core
from sphpy.geometry import sampling

DOMAIN = ((0.0, 0.0), (8.0, 8.0))


def small(**params):
    fluid = sampling.box((0.5, 0.5), (4.5, 4.5), 0.25)
    return sphpy.Simulation(fluid, domain=DOMAIN, params=sphpy.Parameters(h=0.25, eta=0.1, **params), threads=1)


def in_threads(*targets):
    errors = []

    def guarded(fn):
        try:
            fn()
        except BaseException as err:  # noqa: BLE001 - reported by the test
            errors.append(err)

    threads = [threading.Thread(target=guarded, args=(fn,)) for fn in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not any(t.is_alive() for t in threads), "a thread hangs"
    assert not errors, errors


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_four_threads_stepping_one_simulation_give_the_serial_result(solver):
    params = {"solver": solver, "dt": "adaptive"} if solver == "dfsph" else {"dt": 2e-4}
    shared, serial = small(**params), small(**params)
    calls, steps = 6, 5

    def stepper():
        for _ in range(calls):
            shared.step(steps)

    in_threads(*[stepper] * 4)
    serial.step(4 * calls * steps)
    assert shared.steps == serial.steps == 4 * calls * steps
    np.testing.assert_array_equal(shared.positions, serial.positions)
    np.testing.assert_array_equal(shared.velocities, serial.velocities)
    np.testing.assert_array_equal(shared.ids, serial.ids)


def test_reading_the_state_while_another_thread_steps_does_not_crash():
    sim = small(dt=2e-4)
    done = threading.Event()
    seen = []

    def stepper():
        try:
            for _ in range(20):
                sim.step(5)
        finally:
            done.set()

    def reader():
        while not done.is_set():
            seen.append((sim.positions.copy().sum(), sim.densities.max(), sim.time, sim.steps, sim.get_state()))
            sim.time_step_limits()

    in_threads(stepper, reader, reader)
    assert sim.steps == 100 and seen


def test_run_and_set_state_from_threads_are_serialised():
    sim = small(dt=2e-4)
    start = sim.get_state()

    def runner():
        for k in range(1, 6):
            sim.run(until=k * 0.002)

    def resetter():
        for _ in range(5):
            sim.set_state(**start)

    in_threads(runner, resetter)
    assert np.isfinite(sim.positions).all() and sim.steps >= 0


def test_thread_counts_past_the_bound_are_refused_naming_the_value():
    bound = _core.max_threads()
    assert 1 <= bound <= 1024
    sim = small()
    for n in (bound + 1, 1000, 50_000, 100_000, 2**31, 10**20):
        with pytest.raises(ValueError, match=rf"^threads = {n}: must be from 0 to {bound} \(at most 4 x the"):
            sim.threads = n
        with pytest.raises(ValueError, match=rf"^threads = {n}: "):
            sphpy.Simulation(sampling.box((1, 1), (2, 2), 0.5), domain=DOMAIN, threads=n)
    assert sim.threads == 1  # unchanged
    sim.threads = bound
    assert sim.threads == bound
    with pytest.raises(ValueError, match=r"^threads = 2\.0: expected a whole number"):
        _core.check_threads(2.0)
    with pytest.raises(ValueError, match="threads"):
        sim.core.threads = True


@pytest.mark.parametrize("command", ["run", "view"])
def test_cli_threads_past_the_bound_exit_2_with_one_line(tmp_path, cli, command):
    extra = ["--out", tmp_path / "o"] if command == "run" else []
    code, stdout, stderr = cli(command, "course", "--threads", 100000, *extra)
    assert code == 2 and stdout == ""
    bound = _core.max_threads()
    assert len(stderr.strip().splitlines()) == 1, stderr
    assert stderr.startswith(f"sphpy: error: command line: --threads = 100000: must be from 0 to {bound} (at most")
    assert not (tmp_path / "o").exists()


def bad_states(sim, state):
    n, d = state["positions"].shape
    nan_rows = state["velocities"].copy()
    nan_rows[3] = np.nan
    return [
        ({"velocities": state["velocities"][:5]}, rf"velocities: expected shape \({n}, {d}\), got \(5, {d}\)"),
        ({"velocities": nan_rows}, r"velocities\[3\]: not finite"),
        ({"positions": state["positions"][:, :1]}, r"positions: expected shape"),
        ({"ids": state["ids"][::-1][:-1]}, r"ids: expected a permutation of 0\.\."),
        ({"ids": np.zeros_like(state["ids"])}, r"ids: expected a permutation"),
        ({"body_poses": np.zeros((1, 6))}, r"body_poses: expected 0 poses \(one per body\), got 1"),
        ({"warm_start": np.ones(n)}, r"warm_start: only the dfsph solver"),
        ({"time": float("nan")}, r"a clock must be finite"),
        ({"steps": -1}, r"a clock must be finite and non-negative"),
        ({"steps": 2.5}, r"steps = 2\.5: expected a whole number"),
    ]


def test_set_state_checks_every_argument_before_it_changes_anything():
    sim = small(dt=2e-4)
    sim.step(30)
    other = small(dt=2e-4)
    other.step(7)
    new = other.get_state()  # a good state to put back, different from sim's
    before = sim.get_state()
    for change, message in bad_states(sim, new):
        with pytest.raises(ValueError, match=message):
            sim.set_state(**{**new, **change})
        after = sim.get_state()
        for key in ("positions", "velocities", "ids"):
            np.testing.assert_array_equal(after[key], before[key], err_msg=f"{key} changed by a bad {change}")
        assert (after["time"], after["steps"]) == (before["time"], before["steps"])
    sim.set_state(**new)  # and a good one is put back whole
    np.testing.assert_array_equal(sim.positions, other.positions)
    assert sim.steps == 7


def test_set_state_with_bodies_checks_the_poses_first():
    from sphpy import geometry as solids

    fluid = sampling.box((0.5, 0.5), (2.5, 2.5), 0.25)
    body = solids.Body(solids.Circle((5.0, 5.0), 0.6), density=500.0)
    sim = sphpy.Simulation(
        fluid, domain=DOMAIN, params=sphpy.Parameters(h=0.25, eta=0.1, dt=2e-4), bodies=[body], threads=1
    )
    sim.step(5)
    state = sim.get_state()
    positions = sim.positions.copy()
    bad_pose = state["body_poses"].copy()
    bad_pose[0, 0] = np.inf
    for poses, message in (
        (None, r"body_poses: expected 1 poses \(one per body\), got none"),
        (bad_pose, r"body_poses\[0\]: not finite"),
        (state["body_poses"][:, :3], r"body_poses\[0\]: expected 6 numbers"),
        (state["body_poses"][0], r"body_poses: expected shape \(1, 6\)"),
    ):
        moved = {**state, "positions": state["positions"] + 0.01, "body_poses": poses}
        with pytest.raises(ValueError, match=message):
            sim.set_state(**moved)
        np.testing.assert_array_equal(sim.positions, positions)

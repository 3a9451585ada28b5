"""Every pass bound on sim.core is safe to call, in any order, under both solvers and both dimensions.

A pass either runs, or raises RuntimeError naming the set-up it misses (the
pass to call first, or the solver it belongs to): never a crash. The passes
are those cpp/bindings/bind_solver.cpp binds one at a time for teaching.
"""

import random

import numpy as np
import pytest

import sphpy
from sphpy import geometry as solids
from sphpy.geometry import sampling

WCSPH_ONLY = {"computePressure", "applyPressureForce"}
DFSPH_ONLY = {"computeAlpha", "divergenceSolve", "pressureSolve"}
#: Each scheme's own order (its step without the health check and the time step).
STEP_ORDER = {
    "wcsph": [
        "buildNeighbor",
        "computeDensity",
        "computePressure",
        "applyBodyForce",
        "applyPressureForce",
        "applyViscousForce",
        "computeBodyForces",
        "integrateBodies",
        "integrate",
        "moveBodies",
        "resolveCollision",
    ],
    "dfsph": [
        "buildNeighbor",
        "computeDensity",
        "computeAlpha",
        "divergenceSolve",
        "applyBodyForce",
        "applyViscousForce",
        "pressureSolve",
        "computeBodyForces",
        "integrateBodies",
        "integrate",
        "moveBodies",
        "resolveCollision",
    ],
}
#: The passes of SphSolver bound one at a time (cpp/bindings/bind_solver.cpp): both schemes' together.
PASSES = tuple(dict.fromkeys(STEP_ORDER["wcsph"] + STEP_ORDER["dfsph"]))
H = 0.05


def simulation(dim: int, solver: str, boundary: bool, body: bool) -> sphpy.Simulation:
    """A small column (a few hundred particles), in a tank of boundary particles or within the push-back walls."""
    lo, hi = (0.2,) * dim, (0.6,) + (0.4,) * (dim - 1)
    fluid = sampling.box(lo, hi, H)
    domain = ((-0.2,) * dim, (1.2,) * dim)
    walls = None
    if boundary:
        w = 3 * H
        lattice = sampling.box((-w,) * dim, (1.0 + w,) + (0.8,) * (dim - 1), H)
        outside = (lattice < 0).any(axis=1) | (lattice[:, 0] > 1.0)
        if dim == 3:
            outside |= lattice[:, 2] > 1.0
        walls = lattice[outside]
    bodies = []
    if body:
        if dim == 2:
            bodies = [solids.Body(solids.Box((0.7, 0.1), (0.8, 0.2)), density=500.0)]
        else:
            bodies = [solids.Body(solids.Box((0.7, 0.1, 0.1), (0.8, 0.2, 0.2)))]
    params = sphpy.Parameters(h=H, nu=0.01, solver=solver, dt=1e-4, eta=0.1)  # c0 = 98 m/s: CFL 0.49
    return sphpy.Simulation(fluid, walls, domain=domain, params=params, bodies=bodies, threads=1)


def call(sim: sphpy.Simulation, name: str) -> str | None:
    """Runs one pass; returns the message of the RuntimeError it raised, if any, after checking that it names a fix."""
    try:
        getattr(sim.core, name)()
    except RuntimeError as err:
        message = str(err)
        assert message.startswith(name) or "buildNeighbor() first" in message, message
        assert "call " in message or "solver" in message, message
        return message
    return None


CASES = [
    (dim, solver, boundary, body)
    for dim in (2, 3)
    for solver in ("wcsph", "dfsph")
    for boundary, body in ((False, False), (True, False), (True, True))
]


def orders(solver: str):
    yield "step", STEP_ORDER[solver]
    yield "listed", list(PASSES)
    yield "reversed", list(reversed(PASSES))
    for seed in range(3):
        shuffled = list(PASSES) * 2
        random.Random(seed).shuffle(shuffled)
        yield f"shuffled-{seed}", shuffled


@pytest.mark.parametrize("dim, solver, boundary, body", CASES)
def test_every_bound_pass_runs_or_names_what_it_misses_in_any_order(dim, solver, boundary, body):
    for label, order in orders(solver):
        sim = simulation(dim, solver, boundary, body)
        for name in order:
            call(sim, name)
        # The solver still steps from whatever the passes left (or reports it unstable).
        try:
            sim.core.update()
        except RuntimeError as err:  # sphpy._core.SimulationUnstable
            assert str(err).startswith("unstable"), f"{label}: {err}"


@pytest.mark.parametrize("dim, solver, boundary, body", CASES)
def test_the_step_order_runs_every_pass_of_the_scheme(dim, solver, boundary, body):
    sim = simulation(dim, solver, boundary, body)
    for name in STEP_ORDER[solver]:
        assert call(sim, name) is None, name
    assert np.isfinite(sim.core.positions).all()


@pytest.mark.parametrize("dim", (2, 3))
def test_a_pass_of_the_other_solver_names_the_solver(dim):
    wc = simulation(dim, "wcsph", True, False)
    for name in DFSPH_ONLY:
        with pytest.raises(RuntimeError, match=f"^{name}: a pass of the dfsph solver"):
            getattr(wc.core, name)()
    df = simulation(dim, "dfsph", True, False)
    for name in WCSPH_ONLY:
        with pytest.raises(RuntimeError, match=f"^{name}: a pass of the wcsph solver"):
            getattr(df.core, name)()


@pytest.mark.parametrize("dim", (2, 3))
def test_dfsph_passes_name_the_pass_that_sets_up_their_pairs(dim):
    sim = simulation(dim, "dfsph", True, False)
    with pytest.raises(RuntimeError, match="buildNeighbor"):
        sim.core.computeDensity()
    sim.core.buildNeighbor()
    with pytest.raises(RuntimeError, match=r"computeAlpha: .*call computeDensity\(\) first"):
        sim.core.computeAlpha()
    for name in ("divergenceSolve", "pressureSolve", "applyViscousForce"):
        with pytest.raises(RuntimeError, match=rf"{name}: .*computeAlpha\(\)"):
            getattr(sim.core, name)()
    sim.core.computeDensity()
    sim.core.computeAlpha()
    sim.core.applyViscousForce()  # the viscous force under dfsph: its pairs, no null pointer
    sim.core.divergenceSolve()
    sim.core.pressureSolve()
    sim.core.integrate()  # the particles moved: the pairs are stale
    with pytest.raises(RuntimeError, match="pressureSolve: "):
        sim.core.pressureSolve()


@pytest.mark.parametrize("solver", ("wcsph", "dfsph"))
def test_every_pass_is_bound(solver):
    sim = simulation(2, solver, False, False)
    assert len(PASSES) == 14
    for name in PASSES:
        assert callable(getattr(sim.core, name)), name

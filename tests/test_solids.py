"""Solids made of boundary particles, checked against physics (sphpy.geometry, the core's bodies).

Each test states the physical law it checks, the measure, and why its
tolerance is what it is. Measured figures (h = 0.02 m unless said; this
machine, December 2026) are quoted so that a change in them is noticed.

Archimedes. Boxes 0.2 x 0.1 m (8 x 4 particles at h = 0.025 m) of density s rho0, s =
0.25, 0.5 and 0.75, are dropped 0.15 m onto water 0.5 m deep in a 2 m tank
(as the built-in floating scene does); each comes to rest with a fraction
d / H_b of its height under the free surface, which Archimedes puts at s.
The free surface is the level of the water's volume, its SPH volume sum
m / max(rho, rho0) (the water is 0.7 % compressed at the bottom, which the
sum counts; the free-surface rows read less than rho0 for want of
neighbours and count as h^2) plus the submerged parts of the boxes, over the
tank's width. The fraction is the mean over 2.5-3.5 s (the water still
sloshes by a few % of a box's height). Measured: 0.25 -> 0.260, 0.5 ->
0.502, 0.75 -> 0.738; at h = 0.02 m (10 x 5 particles) over 4-5 s, 0.261,
0.497, 0.739, and 0.3, 0.6, 0.75 -> 0.315, 0.602, 0.728: all within 2.5 %
of a box's height, against the 5 % the issue asks. Measured
against the level at rest density (n h^2, which ignores the compression)
they read 3-5 % deeper, and against the top particles plus h/2 (which sit
0.27 h under the level the pressure extrapolates to) shallower. At eta =
0.25 (c0 = 39 m/s, 0.3 % compression, as the built-in floating scene) the
measures agree: 0.3, 0.6, 0.75 -> 0.334, 0.608, 0.744 against the level at
rest density, 0.322, 0.596, 0.732 against the volume level (twice the steps:
this test keeps eta = 0.5 and the volume level). With DFSPH (solver =
"dfsph", dt from the flow speed up to 0.1 h s/m, the fluid's force the
reaction of both solves' boundary terms): 0.227, 0.479, 0.708 over the same
2.5-3.5 s, in 2240 steps against WCSPH's 6860 (7.3 s against 9.2 s of wall
time), the light box rocking by up to 0.12 rad; over 2.5-4.5 s 0.236,
0.476, 0.700: DFSPH floats the 0.75 rho0 box 4-5 % of its height high, at
the edge of the bound (a limitation, measured; WCSPH 1.2 %).

Placed, not dropped. A box laid gently on still water (a lattice at rest)
sinks to the same depth, slowly: the water under it must flow out around
it, so at nu = 0.05 m^2/s a 0.75 rho0 box is at 0.63 after 2 s (which we
had first read as the lattice's rigidity holding it up) and at 0.745-0.752
after 8-10 s; at nu = 0.01 m^2/s, 0.757 (0.4 rho0: 0.417) over 8-10 s. The
test measures there. Under DFSPH the placed 0.75 box levels off at 0.72
(8-10 s, nu = 0.05 m^2/s), 4 % of its height high, as dropped.

Momentum. Newton's third law per pair: the force of the fluid on each
body particle is the exact reaction of the one it puts on the fluid
(cpp/tests/test_bodies.cpp checks that to rounding). A box with walls is
not a closed system (the walls are immovable and take momentum), so the
closed tank is periodic on both axes with no gravity: two dynamic bodies
thrown through still water. Without viscosity the total momentum drifts by
5e-7 of itself in 0.5 s (float32 rounding), with DFSPH by 3e-7 (its
divergence solve's impulse on the bodies counted: without it 17-25 %); the
test allows 1e-4. With the
course's viscosity (eq. 5) it drifts by 2.4-2.5 % of itself over 0.5-2 s at
nu = 0.08 m^2/s (0.5 % at nu = 0.01): eq. 5 weighs a pair by m_j / rho_j on
one side and m_i / rho_i on the other, so it is not antisymmetric where
densities differ (here, in the gaps left around the bodies), between fluid
particles, bodies or not. With Parameters(symmetric_viscosity=True), both
sides weigh m_j (1/rho_i + 1/rho_j) / 2 (Morris et al. 1997) and the drift
is rounding again: 1e-7 to 5e-7 over 2 s at nu = 0.08 and 0.01.
"""

import math

import numpy as np
import pytest

from sphpy import geometry as solids
from sphpy import reference
from sphpy import scenes as S
from sphpy.geometry import sampling
from sphpy.simulation import Parameters, Simulation

RHO0 = 1000.0
G = 9.8


# --- Archimedes ------------------------------------------------------------------------

TANK_W, DEPTH, TANK_H = 1.0, 0.4, 0.8
BOX_W, BOX_H = 0.24, 0.12
H = 0.02


def floating_box(ratio: float, bottom: float = DEPTH, nu: float = 0.05):
    """Water DEPTH deep in a TANK_W tank of boundary particles, a box of density ratio x rho0 at `bottom`."""
    h = H
    walls = solids.wall(solids.Box((0.0, 0.0), (TANK_W, TANK_H)), h, sides=("bottom", "left", "right"))
    shape = solids.Box((TANK_W / 2 - BOX_W / 2, bottom), (TANK_W / 2 + BOX_W / 2, bottom + BOX_H))
    body = solids.Body(shape, density=ratio * RHO0)
    fluid = solids.remove_overlap(sampling.box((0.0, 0.0), (TANK_W, DEPTH), h), [shape], h)
    eta = 0.5  # c0 = 19.6 m/s: ten times the speed the box falls onto the water with
    params = Parameters(h=h, eta=eta, nu=nu, dt=0.4 * h / (G / eta), gravity_ramp=0.5, wall_friction="free-slip")
    return Simulation(fluid, walls, bodies=[body], domain=((-3 * h, -3 * h), (TANK_W + 3 * h, TANK_H)), params=params)


RATIOS = (0.25, 0.5, 0.75)
DROP_W, DROP_DEPTH, DROP_BOX = 2.0, 0.5, (0.2, 0.1)


def dropped_boxes(ratios=RATIOS, h: float = 0.025, solver: str = "wcsph"):
    """Boxes of density ratio x rho0 dropped 0.15 m onto water 0.5 m deep in a 2 m tank (see the docstring).

    solver "dfsph": the same scene with DFSPH, its dt from the flow speed up to 0.1 h s/m (README).
    """
    walls = solids.wall(solids.Box((0.0, 0.0), (DROP_W, 1.2)), h, sides=("bottom", "left", "right"))
    w, b = DROP_BOX
    x0 = np.linspace(0.3, DROP_W - 0.3 - w, len(ratios))
    bodies = [
        solids.Body(solids.Box((x, DROP_DEPTH + 0.15), (x + w, DROP_DEPTH + 0.15 + b)), density=r * RHO0)
        for x, r in zip(x0, ratios)
    ]
    fluid = sampling.box((0.0, 0.0), (DROP_W, DROP_DEPTH), h)
    eta = 0.5  # c0 = 19.6 m/s, ten times the 1.7 m/s the boxes hit the water with
    step = {"dt": 0.4 * h / (G / eta)} if solver == "wcsph" else {"solver": solver, "dt": "adaptive", "dt_max": 0.1 * h}
    params = Parameters(h=h, eta=eta, nu=0.05, wall_friction="free-slip", **step)
    return Simulation(fluid, walls, bodies=bodies, domain=((-3 * h, -3 * h), (DROP_W + 3 * h, 1.2)), params=params)


def submerged_fractions(sim, width: float = DROP_W, box=DROP_BOX, depth: float = DROP_DEPTH) -> list[float]:
    """d / H_b of each box (w x b) in a tank `width` wide: its bottom's depth under the free surface (the water's
    volume level), over its height; depth starts the search for the level."""
    w, b = box
    states = [sim.body_state(k) for k in range(sim.n_bodies)]
    bottoms = [s.position[1] - b / 2 for s in states]
    rho = sim.densities[: sim.n_fluid].astype(np.float64)
    volume = float(np.sum(sim.mass / np.maximum(rho, sim.params.rho0)))  # SPH volume, compression counted
    level = depth
    for _ in range(50):  # width level = volume + the boxes' submerged areas, by fixed point
        level = (volume + sum(w * min(max(level - y, 0.0), b) for y in bottoms)) / width
    return [(level - y) / b for y in bottoms]


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_dropped_boxes_float_with_the_fraction_of_their_height_archimedes_says(solver):
    sim = dropped_boxes(solver=solver)
    sim.run(2.4)
    fractions = []
    for k in range(11):
        sim.run(2.5 + 0.1 * k)
        # upright: rectangles (under DFSPH the 0.25 rho0 box rocks, up to 0.12 rad measured)
        assert all(abs(sim.body_state(i).angle) < (0.05 if solver == "wcsph" else 0.15) for i in range(sim.n_bodies))
        fractions.append(submerged_fractions(sim))
    np.testing.assert_allclose(np.mean(fractions, axis=0), RATIOS, atol=0.05)


@pytest.mark.parametrize("ratio", [0.4, 0.75])
def test_a_box_laid_gently_on_still_water_sinks_to_where_archimedes_says(ratio):
    """A box laid on the surface of still water (its bottom at the surface, the water a lattice at
    rest) comes to rest with the fraction of its height under the volume level that Archimedes
    puts at its density ratio (within 5 % of its height, as for the dropped boxes).

    It sinks slowly, as the water under it must flow out around it: at nu = 0.01 m^2/s the 0.75
    box reads 0.62, 0.69, 0.75 at 1, 2, 3 s and 0.757 from 8 to 10 s, the 0.4 box 0.417; at nu =
    0.05 m^2/s the 0.75 box is still creeping at 2 s (0.63, which an earlier version of this test
    took for the lattice's rigidity holding it up) and reaches 0.745-0.752 at 8-10 s. Measured over
    8-10 s at nu = 0.01: 0.757 and 0.415, each steady within 0.004 of its height (at rest: the box
    only bobs with the water's slosh, at up to 2 cm/s), tilted at most 0.019 rad."""
    sim = floating_box(ratio, nu=0.01)
    sim.run(8.0)
    fractions = []
    for k in range(5):
        sim.run(8.0 + 0.5 * (k + 1))
        fractions.append(submerged_fractions(sim, TANK_W, (BOX_W, BOX_H), DEPTH)[0])
        assert abs(sim.body_state(0).angle) < 0.05  # upright, as the dropped boxes
    assert np.mean(fractions) == pytest.approx(ratio, abs=0.05)
    assert np.ptp(fractions) < 0.02  # at rest, not passing through on its way down


def test_a_heavy_box_sinks_to_the_floor_and_stays():
    """A box of 2 rho0 let go in mid-water sinks onto the floor and rests there.

    A flat box settling on a flat floor must squeeze out the film under it,
    which slows it as the gap closes (lubrication); at nu = 0.05 m^2/s that
    takes seconds, so this run uses nu = 0.01 m^2/s. Resting, its bottom is
    0.63 h above the floor (measured), on what is left of the film: 7
    particles in one row squeezed to 0.8 h from the floor's and the box's
    particles, which the box's weight holds in place (the last row of a
    film of particles does not drain; its pressure carries the box, the
    contacts, at h, never touch). The test allows at most that one row.
    On its film the box still rides the water's slosh sideways: by up to
    3 mm (0.15 H) over 1-3 s, at up to 2.2 cm/s (measured, with this core
    and the one before it), while its height stays within 0.1 mm.
    """
    sim = floating_box(2.0, bottom=0.1, nu=0.01)
    sim.run(1.0)
    rest = sim.body_state(0).position.copy()
    for k in range(5):
        sim.run(1.0 + 0.1 * (k + 1))
        b = sim.body_state(0)
        assert 0.0 <= b.position[1] - BOX_H / 2 < H
        assert abs(b.position[1] - rest[1]) < 0.1 * H  # on the floor: neither bouncing nor sinking
        assert abs(b.position[0] - rest[0]) < 0.25 * H and np.linalg.norm(b.velocity) < 0.03  # the slosh
        assert abs(b.angle) < 0.02
    under = sim.positions[: sim.n_fluid]
    under = under[(np.abs(under[:, 0] - TANK_W / 2) < BOX_W / 2) & (under[:, 1] < sim.body_state(0).position[1])]
    assert len(under) <= BOX_W / H and np.all(under[:, 1] < 0.5 * H)  # at most one row of film, squeezed thin


# --- momentum --------------------------------------------------------------------------


@pytest.mark.parametrize("solver, nu", [("wcsph", 0.0), ("dfsph", 0.0), ("wcsph", 0.08), ("dfsph", 0.08)])
def test_fluid_and_bodies_conserve_momentum_in_a_closed_periodic_tank(solver, nu):
    h, L = 0.025, 1.0
    a = solids.Body(solids.Box((0.2, 0.4), (0.45, 0.55)), density=500.0, velocity=(1.0, 0.3))
    b = solids.Body(solids.Circle((0.7, 0.7), 0.1), density=2000.0, velocity=(-0.3, -0.8))
    fluid = solids.remove_overlap(sampling.box((0.0, 0.0), (L, L), h), [a.shape, b.shape], h)
    c0 = 20.0
    step = {"dt": 0.38 * h / c0} if solver == "wcsph" else {"solver": solver, "dt": "adaptive", "dt_max": 0.1 * h}
    # with viscosity, eq. 5 in its symmetric form (Parameters.symmetric_viscosity; the course's drifts, see above)
    params = Parameters(h=h, g=(0.0, 0.0), k=RHO0 * c0**2 / 7, nu=nu, symmetric_viscosity=nu > 0, **step)
    sim = Simulation(fluid, None, bodies=[a, b], domain=((0.0, 0.0), (L, L)), params=params, walls=False, periodic=True)

    def momentum():
        fluid_p = sim.mass * sim.velocities[: sim.n_fluid].astype(np.float64).sum(axis=0)
        return fluid_p + sum(
            body.mass * sim.body_state(k).velocity.astype(np.float64) for k, body in enumerate(sim.bodies)
        )

    p0 = momentum()
    moved = 0.0
    for k in range(6):
        sim.run(0.05 * (k + 1))
        moved = max(moved, float(np.linalg.norm(sim.mass * sim.velocities[: sim.n_fluid].astype(np.float64).sum(0))))
        assert np.linalg.norm(momentum() - p0) <= 1e-4 * np.linalg.norm(p0)
    assert moved > 0.2 * np.linalg.norm(p0)  # the bodies did hand momentum to the water


def test_symmetric_viscosity_must_be_true_or_false():
    fluid = sampling.box((0.0, 0.0), (0.5, 0.5), 0.05)
    with pytest.raises(ValueError, match=r"symmetric_viscosity = 'yes': expected true or false"):
        Simulation(fluid, domain=((0.0, 0.0), (1.0, 1.0)), params=Parameters(h=0.05, symmetric_viscosity="yes"))


# --- moving solids, one-way coupling ------------------------------------------------------


def wave_tank(moving: bool):
    """A paddle 3 particles thick at the left of a 2 m tank of water 0.3 m deep (boundary particles,
    free-slip), oscillating 0.1 m once a second, or standing still. The tank's walls are a static
    body (body 0) so that the core reports their force on the water too; the paddle is body 1."""
    h = H
    walls = solids.wall(solids.Box((0.0, 0.0), (2.0, 0.6)), h, sides=("bottom", "left", "right"))
    shape = solids.Box((0.04, 0.0), (0.1, 0.5))
    motion = solids.Oscillation(0.05, 1.0, start=tuple(shape.centroid)) if moving else None
    bodies = [solids.Body(particles=walls, name="tank"), solids.Body(shape, motion=motion, name="paddle")]
    fluid = sampling.box((0.1, 0.0), (2.0, 0.3), h)
    params = Parameters(
        h=h, eta=0.5, nu=0.01, dt=0.4 * h / (G / 0.5 + 0.32), wall_friction="free-slip", gravity_ramp=0.1
    )
    return Simulation(fluid, None, bodies=bodies, domain=((-3 * h, -3 * h), (2.0 + 3 * h, 0.6)), params=params)


def test_a_moving_paddle_moves_the_fluid_by_the_impulse_it_gives():
    """A paddle's forward stroke (0.5 s) sets the water moving along x; the water's momentum is the
    impulse the paddle and the tank give it, -sum (F_paddle + F_tank)_x dt, Newton's third law
    pair by pair (gravity has no x component). A paddle standing still sets nothing moving: the
    tank's far wall then holds the water's hydrostatic push on it, and the two impulses cancel.
    Measured: momentum 50.84 against impulse 50.90 kg m/s per metre (0.14 %); standing still,
    -0.007; the stroke's extra push on the water, 243.4 - 191.9 = 51.5 (1.3 % over)."""
    momenta, impulses, pushes = [], [], []
    for moving in (True, False):
        sim = wave_tank(moving)
        impulse = push = 0.0
        while sim.time < 0.5:
            sim.step()
            paddle, tank = sim.body_state(1).force[0], sim.body_state(0).force[0]
            impulse -= sim.dt * float(paddle + tank)
            push -= sim.dt * float(paddle)
        momenta.append(sim.mass * float(np.sum(sim.velocities[: sim.n_fluid, 0].astype(np.float64))))
        impulses.append(impulse)
        pushes.append(push)
        if moving:
            # the water it pushed is a wave ahead of it: the surface near the paddle is higher than far away
            x = sim.positions[: sim.n_fluid]
            near, far = x[(x[:, 0] > 0.2) & (x[:, 0] < 0.5)], x[x[:, 0] > 1.6]
            assert near[:, 1].max() > far[:, 1].max() + H
    assert momenta[0] > 5.0  # [kg m/s per metre]: the water moves
    assert momenta[0] == pytest.approx(impulses[0], rel=0.01)
    assert abs(momenta[1]) < 0.02 * momenta[0] and abs(impulses[1] - momenta[1]) < 0.01 * momenta[0]
    assert pushes[0] - pushes[1] == pytest.approx(momenta[0], rel=0.1)  # the stroke's push is what moves it


def test_a_kinematic_body_carries_its_velocity_into_the_fluid():
    """A disc spinning at omega in still water (no gravity, periodic): its particles move at
    omega x r, and through the no-slip viscous term they drag the water round with them (the
    water's angular momentum about the centre takes omega's sign); free-slip, they do not."""
    h, L, omega, radius = 0.025, 1.0, 4.0, 0.15
    c = (0.5, 0.5)

    def spin(wall_friction):
        disc = solids.Body(solids.Circle(c, radius), motion=solids.Rotation(omega, c))
        fluid = solids.remove_overlap(sampling.box((0.0, 0.0), (L, L), h), [disc.shape], h)
        c0 = 20.0
        params = Parameters(
            h=h,
            g=(0.0, 0.0),
            k=RHO0 * c0**2 / 7,
            nu=0.01,
            wall_friction=wall_friction,
            dt=0.35 * h / (c0 + omega * radius),
        )
        sim = Simulation(
            fluid, None, bodies=[disc], domain=((0.0, 0.0), (L, L)), params=params, walls=False, periodic=True
        )
        sim.run(0.3)
        rows = sim.body_rows(0)
        r = sim.positions[rows].astype(np.float64) - c
        v = sim.velocities[rows].astype(np.float64)
        np.testing.assert_allclose(v, omega * np.column_stack([-r[:, 1], r[:, 0]]), atol=1e-5)
        x = sim.positions[: sim.n_fluid].astype(np.float64) - c
        u = sim.velocities[: sim.n_fluid].astype(np.float64)
        return sim.mass * float(np.sum(x[:, 0] * u[:, 1] - x[:, 1] * u[:, 0]))

    dragged, slipping = spin("no-slip"), spin("free-slip")
    assert dragged > 0.05  # [kg m^2/s per metre]
    assert abs(slipping) < 0.05 * dragged


# --- no leaks ---------------------------------------------------------------------------------


def thin_wall_dam_break(a: float, tank: float, h: float = 0.025):
    """A stiff dam break (c0 = 98 m/s, as dam-break) against a wall of ONE column of boundary particles.

    A column a wide and 2a high at the left of a tank `tank` long: floor and left wall three layers
    (sphpy.geometry.wall), the right wall a single column of particles at x = tank + h/2, reaching the
    domain's top; behind it, half a metre of empty domain, so a particle that got through would show.
    """
    height = 2 * a + 0.5
    walls = solids.wall(solids.Box((0.0, 0.0), (tank, height)), h, sides=("bottom", "left"))
    ys = np.arange(-2.5 * h, height, h)  # down through the floor's layers: no gap at the corner
    column = np.column_stack([np.full_like(ys, tank + 0.5 * h), ys]).astype(np.float32)
    thin = solids.Body(particles=column, name="thin wall")
    fluid = sampling.box((0.0, 0.0), (a, 2 * a), h)
    params = Parameters(h=h, eta=0.1, nu=0.01, dt=1e-4)
    return Simulation(fluid, walls, bodies=[thin], domain=((-3 * h, -3 * h), (tank + 0.5, height)), params=params)


def tank_penetration(sim, tank: float) -> float:
    """How far [in h] the deepest fluid centre is past a wall's face: the thin wall's (x = tank),
    the left wall's (x = 0) or the floor's (y = 0). Resting fluid is h/2 short of a face (-0.5); a
    particle is in a wall past 0.5 (beyond its first layer of particles) and through the thin wall
    past 1."""
    x = sim.positions[: sim.n_fluid]
    return float(max((x[:, 0] - tank).max(), -x[:, 0].min(), -x[:, 1].min())) / sim.params.h


def run_watching(sim, until: float, measure, every: int = 25) -> tuple[float, int]:
    """Step to `until`, measuring every `every` steps: (the largest value seen, the checks made)."""
    worst, checks = -math.inf, 0
    while sim.time < until - 1e-9:
        sim.step(every)
        worst = max(worst, measure(sim))
        checks += 1
    return worst, checks


def test_a_dam_break_leaks_nothing_through_a_thin_wall_smoke():
    """The first 0.6 s of the thin-wall dam break (the surge hits the wall at 0.2 s and runs up it):
    no fluid centre ever reaches a wall's particles, at any of 240 checks (measured: the deepest
    stays 0.04 h short of a wall's face, the surge's first row pressed against the thin wall)."""
    sim = thin_wall_dam_break(a=0.5, tank=1.0)
    worst, checks = run_watching(sim, 0.6, lambda s: tank_penetration(s, 1.0))
    assert checks >= 240 and worst < 0.5
    assert sim.positions[: sim.n_fluid, 0].max() > 1.0 - sim.params.h  # the water did reach the wall


@pytest.mark.slow
def test_a_long_stiff_dam_break_leaks_nothing_through_a_thin_wall():
    """10 s of a 1 x 2 m column (3,200 particles, h = 0.025 m, the dam-break scene's resolution and
    stiffness) in a 2 m tank whose right wall is one column of boundary particles: no fluid centre
    ever reaches a wall's particles, at 2,000 checks."""
    sim = thin_wall_dam_break(a=1.0, tank=2.0)
    worst, checks = run_watching(sim, 10.0, lambda s: tank_penetration(s, 2.0), every=50)
    assert checks >= 2000 and worst < 0.5


def test_the_obstacle_scene_keeps_the_water_out_of_the_box_and_the_walls():
    """The built-in obstacle scene for 0.6 s (the surge, at 4-6 m/s, hits the box at about 0.35 s):
    no fluid centre reaches the particles of the box or of the tank (h/2 inside their faces).
    Measured: the deepest, at the impact on the box's upstream face, 0.02 h past the face, 0.48 h
    short of the box's first layer of particles."""
    scene = S.load("obstacle")
    box = scene.solids[0].shape
    (x0, y0), (x1, _) = scene.domain
    sim = scene.build()
    h = scene.params.h

    def penetration(s):
        x = s.positions[: s.n_fluid]
        into = max(-box.signed_distance(x).min(), x0 - x[:, 0].min(), x[:, 0].max() - x1, y0 - x[:, 1].min())
        return float(into) / h

    worst, _ = run_watching(sim, 0.6, penetration)
    assert worst < 0.5
    x = sim.positions[: sim.n_fluid]
    assert np.any(box.signed_distance(x) < 2 * h)  # the water is at the box


# --- the hydrostatic tank with boundary particles ---------------------------------------------------


def test_a_tank_of_boundary_particles_holds_water_at_hydrostatic_pressure():
    """Water 0.5 m deep in a 1 m tank of boundary particles (sphpy.geometry.wall, free-slip), gravity
    ramped in over 1 s (Parameters.gravity_ramp), measured as means over 1.5-2 s:

    - the floor's load, the vertical force of the water on the floor's particles per metre of
      width (the bottom pressure the tank feels), within 0.1 % of rho0 |g| H, as the README states
      (measured: mean +0.035 %, the ten samples from -0.04 % to +0.10 %);
    - the bottom fluid layer's own pressure against rho0 |g| (H - y_b) (sphpy.reference's
      hydrostatic error), within 5 % (measured +3.1 %: at c0 = 98 m/s that is a density excess of
      1.2e-4 in the row next to the floor, the limit of the wall volumes' accuracy; it is the
      floor's load that Newton's law fixes);
    - the free surface (the top particle of each column plus h/2) stays within one spacing of H
      (measured +0.007 h): no volume is lost.
    H is the depth at rest density, n h^2 over the width (sphpy.reference.hydrostatic_depth).
    """
    h, width, depth = 0.025, 1.0, 0.5
    walls = solids.wall(solids.Box((0.0, 0.0), (width, 1.5 * depth)), h, sides=("bottom", "left", "right"))
    tank = solids.Body(particles=walls, name="tank")  # a static body: the core reports its load
    fluid = sampling.box((0.0, 0.0), (width, depth), h)
    params = Parameters(h=h, eta=0.1, nu=0.1, dt=0.4 * h / (G / 0.1), gravity_ramp=1.0, wall_friction="free-slip")
    sim = Simulation(fluid, None, bodies=[tank], domain=((-3 * h, -3 * h), (width + 3 * h, 1.5 * depth)), params=params)
    n = sim.n_fluid
    H_rest = reference.hydrostatic_depth(n, h, width)
    floor = sim.positions[sim.body_rows(0), 1] < 0
    loads, layers, surfaces = [], [], []
    sim.run(1.5)
    for k in range(10):
        sim.run(1.5 + 0.05 * (k + 1))
        loads.append(-float(sim.body_particle_forces[floor, 1].astype(np.float64).sum()) / width)
        layers.append(
            reference.hydrostatic_error(
                sim.positions[:n], sim.pressures[:n], rho0=RHO0, g=G, floor=0.0, width=width, h=h
            )
        )
        x = sim.positions[:n]
        column = np.floor(x[:, 0] / h).astype(int)
        tops = np.full(column.max() + 1, -np.inf)
        np.maximum.at(tops, column, x[:, 1])
        surfaces.append(float(np.mean(tops)) + h / 2)
    p_bottom = RHO0 * G * H_rest
    assert np.mean(loads) == pytest.approx(p_bottom, rel=1e-3)
    assert abs(np.mean(layers)) < 0.05
    assert np.all(np.abs(np.array(surfaces) - H_rest) < h)


def test_the_stiff_fast_impact_case_leaks_nothing_through_boundary_particle_walls():
    """The stability issue's fast impact (sphpy.stability: a 4 x 3.5 m drop falling 25 m onto a
    thin pool in the course's 48 x 32 m box, c0 = 980 m/s) in a closed tank of boundary particles
    (three layers, sphpy.geometry.wall), the push-back walls off so that the particles alone hold
    the water: it hits at 22 m/s, and no fluid centre reaches a wall's particles at any check
    (measured: 279 checks, the deepest 0.06 h past the floor's face, splashes up to 47 m/s)."""
    from sphpy.validation import stability

    h = 0.5
    lo, hi = np.array([0.0, 0.0]), np.array([48.0, 32.0])
    walls = solids.wall(solids.Box(lo, hi), h)
    params = Parameters(dt="adaptive")  # the course's physics: h = 0.5, eta = 0.01 (c0 = 980 m/s)
    sim = Simulation(stability._fluid("impact", h), walls, domain=(lo - 3 * h, hi + 3 * h), params=params, walls=False)

    def penetration(s):
        x = s.positions[: s.n_fluid]
        return float(max((lo - x.min(axis=0)).max(), (x.max(axis=0) - hi).max())) / h

    worst, checks = run_watching(sim, 2.8, penetration, every=50)
    speed = float(np.abs(sim.velocities[: sim.n_fluid]).max())
    assert worst < 0.5 and checks > 100
    assert sim.time >= 2.8 and speed > 5.0  # the splash is under way


# --- contacts ----------------------------------------------------------------------------------


def test_dynamic_bodies_stack_without_interpenetrating():
    """Two boxes dropped in air onto a floor of boundary particles, the second onto the first:
    they come to rest stacked, surface on surface (contacts act where particle centres are one
    spacing apart, which is where the surfaces meet), no particle of one closer than that to the
    other's."""
    h = 0.02
    floor = solids.wall(solids.Box((0.0, 0.0), (1.0, 1.0)), h, sides=("bottom",))
    lower = solids.Body(solids.Box((0.4, 0.1), (0.6, 0.2)), density=500.0)
    upper = solids.Body(solids.Box((0.45, 0.4), (0.55, 0.5)), density=800.0)
    water = np.array([[0.05, 0.9]], np.float32)  # one fluid particle, far away: this test is dry
    sim = Simulation(
        water,
        floor,
        bodies=[lower, upper],
        domain=((-3 * h, -3 * h), (1.0, 1.0)),
        params=Parameters(h=h, eta=0.5, nu=0.0, dt=2e-4),
    )
    sim.run(1.0)
    a, b = sim.body_state(0), sim.body_state(1)
    assert a.position[1] - 0.05 == pytest.approx(0.0, abs=0.25 * h)  # on the floor
    assert (b.position[1] - 0.05) - (a.position[1] + 0.05) == pytest.approx(0.0, abs=0.25 * h)  # on the lower box
    assert np.linalg.norm(a.velocity) < 0.01 and np.linalg.norm(b.velocity) < 0.01
    xa, xb = sim.positions[sim.body_rows(0)], sim.positions[sim.body_rows(1)]
    assert np.linalg.norm(xa[:, None] - xb[None], axis=2).min() > 0.9 * h

"""The Python face of the C++ solver: parameters, a simulation, its state.

    sim = sphpy.Simulation(fluid, domain=((0, 0), (48, 32)))
    sim.run(until=1.0)
    sim.positions          # (N, 2) float32 view of the solver's memory

State arrays are numpy views over the solver's own memory, not copies: they
change as the simulation steps, and writing to a writable one (positions,
velocities) changes the simulation. Each view keeps the solver alive.
Particles are fixed when the simulation is made, so no view is ever
invalidated. Fluid particles come first, then boundary particles.

Rows are not particles: every `sort_every` steps the fluid rows are
reordered by grid cell so that neighbours sit close in memory (a mixed flow
runs 3-4x slower without it). `ids[row]` is the particle a row holds (its
index in the arrays the simulation was made from); `by_id(array)` returns a
copy in that order.

Solids (sphpy.solids.Body: static, kinematic or dynamic) come after the
walls, each body's boundary particles in rows body_rows(k) that never move
in the arrays; body_state(k) reads a body's pose, velocity and the fluid's
force and torque on it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, fields

import numpy as np

from sphpy import _core
from sphpy import geometry as solids
from sphpy.errors import ConvergenceWarning, SimulationUnstable, StabilityWarning

_SOLVERS = {2: (_core.Parameters2, _core.SphSolver2), 3: (_core.Parameters3, _core.SphSolver3)}
_BODY_SPECS = {2: _core.BodySpec2, 3: _core.BodySpec3}
#: Numbers in a body's flat pose (a row of get_state()["body_poses"]):
#: 2D x, y, angle, vx, vy, omega; 3D x, y, z, R (9, row by row), vx, vy, vz, wx, wy, wz.
POSE_SIZE = {2: 6, 3: 18}
ADAPTIVE = "adaptive"
#: The pressure solvers, by name (Parameters.solver).
SOLVERS = ("wcsph", "dfsph")
_WALL_FRICTION = {"no-slip": 1.0, "free-slip": 0.0}


@dataclass
class Parameters:
    """Physics and time stepping, with the course's symbols and defaults (SI units).

    h: particle spacing and smoothing length [m] (kernel support 2h).
    rho0: rest density [kg/m^D]. g: gravity [m/s^2], one entry per axis;
        None: 9.8 m/s^2 down the y axis ((0, -9.8) in 2D, (0, -9.8, 0) in 3D).
    gravity_ramp: gravity is ramped in over this many seconds, g (sin((t/t_d -
        1/2) pi) + 1) / 2 for t < t_d, so that fluid at rest takes up its weight
        without ringing (validation.md); 0 (the default): full gravity from t = 0.
    nu: kinematic viscosity of the course's eq. 5 [m^2/s]; 0 removes the pass.
    wall_friction: viscosity against boundary particles as a fraction of nu:
        "no-slip" (1.0, the default), "free-slip" (0.0) or a number in between.
    symmetric_viscosity: weigh eq. 5's pair (i, j) by m_j (1/rho_i + 1/rho_j) / 2
        (Morris et al. 1997) instead of the course's m_j / rho_j: the same where
        densities agree, and it conserves momentum where they do not (default
        False: the course's formula).
    eta: compressibility, speed of sound c0 = |g| / eta; or give k directly.
    k: Tait stiffness [Pa]; None derives k = rho0 c0^2 / gamma.
    gamma: Tait exponent.
    dt: time step [s], or "adaptive": each step takes the largest dt the
        acoustic (cfl h / (c0 + |v|max)), viscous (viscous_factor h^2 / nu)
        and force (force_factor sqrt(h / |a|max)) conditions allow, within
        [dt_min, dt_max].
    clamp_pressure: clamp the EOS at p >= 0 (the course scene needs it, see README).
    max_density_error: health check bound on compression rho/rho0 - 1.
    check_every: health checks every this many steps (0 turns them off).
    sort_every: fluid rows are reordered by cell every this many steps, for
        memory locality (0: never); `Simulation.ids` says which particle each row holds.
    solver: the pressure solver, "wcsph" (the course's Tait EOS, the default)
        or "dfsph" (divergence-free SPH, Bender & Koschier 2017: implicit, so
        dt = "adaptive" takes cfl h / |v|max, the flow speed's CFL condition,
        rather than the sound speed's; eta, k and gamma are then unused).
    density_tolerance: DFSPH stops its constant-density solve once the average
        density error max(rho*/rho0 - 1, 0) is under this (0.001: 0.1 %) and
        its largest under peak_density_tolerance (0.01: 1 %; for the push-back
        walls, which are outside the solve and let a corner pile up).
    divergence_tolerance: DFSPH stops its divergence solve once the average
        max(D rho/Dt, 0) dt / rho0, the density change the divergence left
        would make over one step, is under this (0.001: 0.1 % per step, as
        SPlisHSPlasH's maxErrorV).
    max_iterations, max_divergence_iterations: DFSPH's sweep limits; a solve
        that reaches one warns (sphpy.errors.ConvergenceWarning) and the step
        goes on (the health checks still apply). max_divergence_iterations = 0
        turns the divergence solve off.
    """

    h: float = 0.5
    rho0: float = 1000.0
    g: tuple | None = None
    gravity_ramp: float = 0.0
    nu: float = 0.08
    wall_friction: float | str = 1.0
    symmetric_viscosity: bool = False
    eta: float = 0.01
    k: float | None = None
    gamma: float = 7.0
    dt: float | str = 0.0005
    clamp_pressure: bool = True
    cfl: float = 0.4
    viscous_factor: float = 0.125
    force_factor: float = 0.25
    dt_min: float = 1e-7
    dt_max: float = 0.01
    max_density_error: float = 0.3
    check_every: int = 1
    sort_every: int = 25
    solver: str = "wcsph"
    density_tolerance: float = 0.001
    peak_density_tolerance: float = 0.01
    divergence_tolerance: float = 0.001
    max_iterations: int = 100
    max_divergence_iterations: int = 100

    @property
    def adaptive(self) -> bool:
        return self.dt == ADAPTIVE

    def as_dict(self) -> dict:
        return asdict(self)


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: expected a number")
    return float(value)


def _time(value) -> float:
    """`until` of run() and step_toward(): a finite number of seconds."""
    until = _number("until", value)
    if not math.isfinite(until):
        raise ValueError(f"until = {until}: must be finite")
    return until


def _points(name: str, values, dim: int | None) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=np.float32)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: expected an (N, D) array of positions ({err})") from None
    if arr.ndim != 2 or arr.shape[1] not in _SOLVERS or (dim is not None and arr.shape[1] != dim):
        want = f"(N, {dim})" if dim else "(N, 2) or (N, 3)"
        raise ValueError(f"{name}: expected an {want} array of positions, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def _corners(domain, dim: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        lo, hi = (np.asarray(c, dtype=np.float64).ravel() for c in domain)
    except (TypeError, ValueError):
        raise ValueError(f"domain = {domain!r}: expected (lower corner, upper corner)") from None
    if lo.size != dim or hi.size != dim:
        raise ValueError(f"domain = {domain!r}: each corner needs {dim} coordinates")
    return lo, hi


def _axis_flags(name: str, value, dim: int) -> list[bool]:
    values = [value] * dim if isinstance(value, (bool, np.bool_)) else value
    try:
        values = list(values)
    except TypeError:
        values = []
    if len(values) != dim or not all(isinstance(v, (bool, np.bool_)) for v in values):
        raise ValueError(f"{name} = {value!r}: expected true/false, or one true/false per axis ({dim})")
    return [bool(v) for v in values]


def _core_parameters(params: Parameters, dim: int, domain, walls: bool, periodic):
    core = _SOLVERS[dim][0]()
    for f in fields(Parameters):
        value = getattr(params, f.name)
        if f.name == "g":
            if value is None:
                value = (0.0, -9.8, 0.0)[:dim]
            try:
                g = np.asarray(value, dtype=np.float64).ravel() if not isinstance(value, str) else np.array([])
            except (TypeError, ValueError):
                g = np.array([])
            if g.size != dim:
                raise ValueError(f"g = {value!r}: expected {dim} components")
            core.g = g.astype(np.float32)
        elif f.name == "k":
            core.k = 0.0 if value is None else _number("k", value)
        elif f.name in ("clamp_pressure", "symmetric_viscosity"):
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{f.name} = {value!r}: expected true or false")
            setattr(core, f.name, bool(value))
        elif f.name == "dt" and isinstance(value, str):
            if value != ADAPTIVE:
                raise ValueError(f"dt = {value!r}: expected a number of seconds or {ADAPTIVE!r}")
            core.adaptive = True
        elif f.name == "wall_friction" and isinstance(value, str):
            if value not in _WALL_FRICTION:
                raise ValueError(f"wall_friction = {value!r}: expected 'no-slip', 'free-slip' or a number >= 0")
            core.wall_friction = _WALL_FRICTION[value]
        elif f.name == "solver":
            if value not in SOLVERS:
                raise ValueError(f"solver = {value!r}: expected one of {', '.join(map(repr, SOLVERS))}")
            core.solver = value
        elif f.name in ("check_every", "sort_every", "max_iterations", "max_divergence_iterations"):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"{f.name} = {value!r}: expected a whole number of steps")
            setattr(core, f.name, int(value))
        else:
            setattr(core, f.name, _number(f.name, value))
    lo, hi = _corners(domain, dim)
    core.domain_min = lo.astype(np.float32)
    core.domain_max = hi.astype(np.float32)
    core.walls = bool(walls)
    core.periodic = _axis_flags("periodic", periodic, dim)
    core.validate()  # raises ValueError naming the bad parameter
    return core


class Simulation:
    """A weakly compressible SPH simulation (the course's method).

    fluid: (N, D) positions of the fluid particles [m], D = 2 or 3 (y is up).
    boundary: (M, D) positions of boundary particles (walls that never move), or None.
    bodies: solids (sphpy.solids.Body): static, kinematic (a given motion) or
        dynamic (2D: moved by gravity and the fluid), sampled at spacing h.
    domain: (lower corner, upper corner) [m]; every particle must lie inside
        (default: the course's 48 x 32 m, or 48 x 32 x 48 m in 3D).
    params: Parameters (the course's defaults if None).
    walls: the course's push-back walls (resolveCollision) half a spacing inside the domain.
    periodic: True/False per axis (or one bool for all): a particle leaving one
        side enters at the other and neighbours are found across the seam; the
        walls act only along axes that are not periodic.
    threads: OpenMP threads (0 follows OMP_NUM_THREADS).

    Bad input raises ValueError naming the parameter and the value.
    """

    def __init__(
        self,
        fluid,
        boundary=None,
        *,
        domain=None,
        params: Parameters | None = None,
        walls: bool = True,
        periodic=False,
        threads: int = 0,
        bodies=(),
    ):
        self.params = Parameters() if params is None else params
        if not isinstance(self.params, Parameters):
            raise ValueError(f"params = {params!r}: expected a sphpy.Parameters")
        fluid = _points("fluid", fluid, None)
        dim = fluid.shape[1]
        boundary = np.empty((0, dim), np.float32) if boundary is None else _points("boundary", boundary, dim)
        self.dimension = dim
        if domain is None:
            domain = ((0.0, 0.0), (48.0, 32.0)) if dim == 2 else ((0.0, 0.0, 0.0), (48.0, 32.0, 48.0))
        core_params = _core_parameters(self.params, dim, domain, walls, periodic)
        try:
            self.bodies = tuple(bodies)
        except TypeError:
            raise ValueError(f"bodies = {bodies!r}: expected a list of sphpy.solids.Body") from None
        specs = [_body_spec(k, b, dim, float(core_params.h)) for k, b in enumerate(self.bodies)]
        self.core = _SOLVERS[dim][1](core_params, fluid, boundary, specs)
        self.domain = (tuple(core_params.domain_min.tolist()), tuple(core_params.domain_max.tolist()))
        self.walls = bool(walls)
        self.periodic = tuple(core_params.periodic)
        self.threads = threads
        if not self.params.adaptive:
            self._warn_if_acoustic_limit_broken()

    def _warn_if_acoustic_limit_broken(self) -> None:
        limit = self.core.time_step_limits()["acoustic"]  # at rest: cfl h / c0
        if self.dt > limit * (1 + 1e-6):
            p = self.core.parameters
            warnings.warn(
                f"dt = {self.dt:.3g} s breaks the acoustic condition dt <= cfl h / c0 = {p.cfl:g} * {p.h:g} / "
                f"{self.sound_speed:.4g} = {limit:.3g} s (CFL number {self.dt * self.sound_speed / p.h:.2f}); "
                f"use a smaller dt or dt = 'adaptive'",
                StabilityWarning,
                stacklevel=3,
            )

    # --- stepping -------------------------------------------------------------
    def step(self, n: int = 1) -> Simulation:
        """Advance n time steps. The GIL is released while the core steps.

        Raises SimulationUnstable when a health check fails; the simulation is
        then back at its last good state and may be stepped on (with a smaller dt).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n = {n!r}: expected a whole number >= 0")
        return self._guarded(self.core.step, int(n))

    def step_toward(self, until: float, n: int = 1) -> Simulation:
        """One step (or up to n) toward the time `until` [s]: an adaptive step is shortened so as not to pass it.

        With a fixed dt, one step while `until` is ahead (the last may pass
        it, as run's does), none otherwise. Calling it until `steps` stops
        changing takes the same steps as run(until), one at a time (or n at
        a time: a run loop's chunks of bounded wall time), so that each can be observed.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n = {n!r}: expected a whole number >= 1")
        until, core = _time(until), self.core

        def toward(count: int) -> None:
            for _ in range(count):
                before = core.steps
                core.step_toward(until)
                if core.steps == before:
                    return

        return self._guarded(toward, int(n))

    def run(self, until: float) -> Simulation:
        """Step until the simulated time reaches `until` [s].

        With a fixed dt, ceil((until - time) / dt) steps; adaptive steps land
        on `until` exactly. Raises SimulationUnstable like step().
        """
        return self._guarded(self.core.advance_to, _time(until))

    def _guarded(self, call, arg) -> Simulation:
        before = self.core.solver_stats["unconverged_steps"]
        try:
            call(arg)
        except _core.SimulationUnstable as err:
            raise SimulationUnstable(str(err), **self.core.last_failure) from None
        finally:
            self._warn_if_unconverged(before)
        return self

    def _warn_if_unconverged(self, before: int) -> None:
        stats = self.core.solver_stats
        missed = stats["unconverged_steps"] - before
        if missed <= 0:
            return
        p = self.core.parameters
        warnings.warn(
            f"dfsph: {missed} step(s) stopped at the iteration limit (max_iterations = {p.max_iterations}, "
            f"max_divergence_iterations = {p.max_divergence_iterations}) before reaching the tolerances "
            f"(density_tolerance = {p.density_tolerance:g}, divergence_tolerance = {p.divergence_tolerance:g} per step); "
            f"the last step ended at density error {stats['density_error']:.3g} after {stats['pressure_iterations']} "
            f"sweeps and divergence error {stats['divergence_error']:.3g} 1/s after {stats['divergence_iterations']}; "
            f"raise the limits or use a smaller dt (cfl, dt_max)",
            ConvergenceWarning,
            stacklevel=4,
        )

    @property
    def solver(self) -> str:
        """The pressure solver: "wcsph" or "dfsph"."""
        return self.core.parameters.solver

    @property
    def solver_stats(self) -> dict:
        """DFSPH's last step (pressure_iterations, divergence_iterations, density_error, divergence_error,
        converged) and totals since the start (steps, pressure_iterations_total, divergence_iterations_total,
        unconverged_steps); zeros under WCSPH."""
        return dict(self.core.solver_stats)

    # --- time step ----------------------------------------------------------------
    @property
    def dt(self) -> float:
        """The dt of the last step [s] (the fixed dt before the first step)."""
        return float(self.core.dt)

    @dt.setter
    def dt(self, value) -> None:
        """A number of seconds, or "adaptive"."""
        if isinstance(value, str):
            if value != ADAPTIVE:
                raise ValueError(f"dt = {value!r}: expected a number of seconds or {ADAPTIVE!r}")
            self.core.set_adaptive(True)
        else:
            self.core.set_time_step(_number("dt", value))
            self.core.set_adaptive(False)
        self.params.dt = value

    @property
    def adaptive(self) -> bool:
        return bool(self.core.parameters.adaptive)

    @property
    def dt_reason(self) -> str:
        """What set the last dt: fixed, acoustic, viscous, force, dt_max, dt_min or output."""
        return self.core.dt_reason

    @property
    def dt_min_hits(self) -> int:
        """How many adaptive steps were clamped up to dt_min (each one a step the conditions did not allow)."""
        return self.core.dt_min_hits

    def time_step_limits(self) -> dict[str, float]:
        """The acoustic, viscous and force limits on dt for the current state [s]."""
        return dict(self.core.time_step_limits())

    # --- state for checkpoints ------------------------------------------------------
    def get_state(self) -> dict[str, np.ndarray | float | int]:
        """Copies of what a restart needs: positions, velocities and ids (in row order),
        body_poses (one flat pose per body, POSE_SIZE numbers), time, steps; under DFSPH
        also warm_start (its last kappa per fluid row)."""
        poses = np.array([self.core.body(k).pose for k in range(self.n_bodies)], dtype=np.float64)
        state = {
            "positions": self.positions.copy(),
            "velocities": self.velocities.copy(),
            "ids": self.ids[: self.n_fluid].copy(),
            "body_poses": poses.reshape(self.n_bodies, POSE_SIZE[self.dimension]),
            "time": float(self.time),
            "steps": int(self.steps),
        }
        if self.solver == "dfsph":
            state["warm_start"] = np.array(self.core.warm_start, dtype=np.float32)
        return state

    def set_state(
        self, positions, velocities, time: float, steps: int, ids=None, body_poses=None, warm_start=None
    ) -> None:
        """Puts a saved state back (same particle count and kinds); stepping on from
        it gives the same numbers, bit for bit, as the run it was saved from.

        body_poses: get_state()'s, needed when the simulation has bodies.
        warm_start: get_state()'s under DFSPH (None: start the next solve from zero).
        """
        if warm_start is not None:
            self.core.warm_start = np.asarray(warm_start, dtype=np.float32).ravel().tolist()
        for name, values, view in (
            ("positions", positions, self.positions),
            ("velocities", velocities, self.velocities),
        ):
            arr = np.asarray(values)
            if arr.shape != view.shape:
                raise ValueError(f"{name}: expected shape {view.shape}, got {arr.shape}")
            view[...] = arr
        if ids is not None:
            self.core.set_ids(np.asarray(ids, dtype=np.int32).tolist())
        if self.n_bodies or body_poses is not None:
            want = (self.n_bodies, POSE_SIZE[self.dimension])
            poses = None if body_poses is None else np.asarray(body_poses, dtype=np.float64)
            if poses is None or poses.shape != want:
                got = "none" if poses is None else f"shape {poses.shape}"
                raise ValueError(f"body_poses: expected shape {want} (one pose per body), got {got}")
            self.core.set_body_poses(poses.tolist())
        self.core.set_clock(_number("time", time), int(steps))

    # --- bodies -------------------------------------------------------------------
    @property
    def n_bodies(self) -> int:
        return self.core.body_count

    def body_rows(self, k: int) -> slice:
        """The rows of body k's particles in the state arrays."""
        b = self.core.body(self._body_index(k))
        return slice(b.first, b.first + b.count)

    def body_state(self, k: int) -> solids.BodyState:
        """Body k's pose, velocity and the fluid's force and torque on it (at the last step), as copies."""
        k = self._body_index(k)
        b = self.core.body(k)
        spin = (lambda v: float(v[0])) if self.dimension == 2 else (lambda v: np.array(v))
        return solids.BodyState(
            name=self.bodies[k].name,
            kind=b.motion,
            position=np.array(b.position),
            angle=float(b.angle),
            rotation=np.array(b.rotation),
            velocity=np.array(b.velocity),
            angular_velocity=spin(b.angular_velocity),
            force=np.array(b.force),
            torque=spin(b.torque),
            rows=slice(b.first, b.first + b.count),
        )

    def body_states(self) -> list[solids.BodyState]:
        return [self.body_state(k) for k in range(self.n_bodies)]

    def body_outline(self, k: int) -> np.ndarray | None:
        """Body k's outline at its current pose, an (n, 2) float64 vertex array (2D bodies with a
        shape; None otherwise): the shape as given is the body at t = 0, moved by the pose since."""
        k = self._body_index(k)
        body = self.bodies[k]
        if self.dimension != 2 or body.shape is None:
            return None
        x0, y0, a0 = solids.flat_pose(body.initial_pose(2), 2)[:3]
        b = self.core.body(k)
        turn = float(b.angle) - a0
        c, s = math.cos(turn), math.sin(turn)
        local = body.shape.outline() - (x0, y0)
        return np.column_stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]]) + np.asarray(
            b.position, dtype=np.float64
        )

    @property
    def body_particle_forces(self) -> np.ndarray:
        """(sum of body particles, D) float32 read-only view: the fluid's force on each body particle [N]."""
        return self.core.body_particle_forces

    def _body_index(self, k) -> int:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < self.n_bodies:
            raise ValueError(f"k = {k!r}: expected a body index 0..{self.n_bodies - 1}")
        return int(k)

    # --- state ------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.core.time

    @property
    def steps(self) -> int:
        return self.core.steps

    @property
    def threads(self) -> int:
        return self.core.threads

    @threads.setter
    def threads(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"threads = {n!r}: expected a whole number >= 0 (0: OMP_NUM_THREADS)")
        self.core.threads = int(n)

    @property
    def n_fluid(self) -> int:
        return self.core.fluid_count

    @property
    def n_boundary(self) -> int:
        return self.core.boundary_count

    @property
    def mass(self) -> float:
        """Mass of one fluid particle, m0 = rho0 h^D [kg]."""
        return self.core.mass

    @property
    def sound_speed(self) -> float:
        return self.core.sound_speed

    @property
    def stiffness(self) -> float:
        return self.core.stiffness

    @property
    def positions(self) -> np.ndarray:
        """(N + M, D) float32 view, writable (fluid first, then boundary)."""
        return self.core.positions

    @property
    def velocities(self) -> np.ndarray:
        """(N + M, D) float32 view, writable."""
        return self.core.velocities

    @property
    def accelerations(self) -> np.ndarray:
        """(N + M, D) float32 read-only view of the last step's accelerations."""
        return self.core.accelerations

    @property
    def densities(self) -> np.ndarray:
        """(N + M,) float32 read-only view; boundary particles show rho0."""
        return self.core.densities

    @property
    def pressures(self) -> np.ndarray:
        """(N + M,) float32 read-only view; boundary particles show 0."""
        return self.core.pressures

    @property
    def kinds(self) -> np.ndarray:
        """(N + M,) uint8 read-only view: 0 fluid, 1 boundary."""
        return self.core.kinds

    @property
    def ids(self) -> np.ndarray:
        """(N + M,) int32 read-only view: the particle each row holds."""
        return self.core.ids

    def by_id(self, array) -> np.ndarray:
        """A copy of a per-row array (positions, densities, ...) in particle order."""
        array = np.asarray(array)
        out = np.empty_like(array)
        out[self.ids] = array
        return out

    @property
    def pass_names(self) -> list[str]:
        """The passes one step runs, in order (only those the scene needs)."""
        return list(self.core.pass_names)

    @property
    def pass_seconds(self) -> dict[str, float]:
        """Wall seconds spent in each pass so far."""
        return dict(zip(self.core.pass_names, self.core.pass_seconds))

    def __repr__(self) -> str:
        return (
            f"Simulation(n_fluid={self.n_fluid}, n_boundary={self.n_boundary}, n_bodies={self.n_bodies}, "
            f"time={self.time:.6g}, steps={self.steps}, passes={self.pass_names})"
        )


def _body_spec(k: int, body, dim: int, h: float):
    """The core's BodySpec for bodies[k]: its particles at spacing h, its frame at t = 0, mass and inertia, path."""
    name = f"bodies[{k}]"
    if not isinstance(body, solids.Body):
        raise ValueError(f"{name} = {body!r}: expected a sphpy.solids.Body")
    if dim == 3 and body.kind == "dynamic":
        raise ValueError(f"{name}: dynamic bodies are 2D only (a 3D solid may be static or kinematic)")
    if body.shape is not None and getattr(body.shape, "dim", 2) != dim:
        raise ValueError(
            f"{name}: {body.shape!r} is a {getattr(body.shape, 'dim', 2)}D shape in a {dim}D simulation"
            + (" (3D solids: solids.Cuboid, solids.Sphere, or particles)" if dim == 3 else "")
        )
    try:
        particles = body.sample(h)
    except ValueError as err:
        raise ValueError(f"{name}: {err}") from None
    particles = _points(f"{name}.particles", particles, dim)
    if len(particles) == 0:
        raise ValueError(f"{name}: {body.shape!r} holds no particle at h = {h:g}; make it larger or h smaller")
    pose = solids.flat_pose(body.initial_pose(dim), dim, f"{name}.motion(0)" if body.motion else f"{name}.pose")
    path = None
    if body.motion is not None:
        motion = body.motion

        def path(t: float, _motion=motion, _name=name) -> list[float]:
            return solids.flat_pose(_motion(t), dim, f"{_name}.motion({t:.6g})")

    return _BODY_SPECS[dim](body.kind, particles, pose, body.mass, body.inertia, path)

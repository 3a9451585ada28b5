"""The run loop: a scene, its simulation, and what a run leaves behind.

    result = sphpy.runner.run(sphpy.scene.load("dam-break"), "out/dam-break", video=True)
    print(result.summary())

Frame k is the state at t_k = k * scene.frame_interval() (k = 0 is the
initial state). With a fixed dt a frame is a whole number of steps, and the
loop steps that many; with an adaptive dt it asks the simulation to advance
to t_k, which adaptive steps land on exactly. For each frame
it writes a row of log.csv and, when asked, a PNG, a video frame and a VTK
file; at the end (also after a failure or Ctrl-C) it writes state.npz and
closes the video and the VTK series, so what was done stays usable.

Failing loudly with nothing lost: when a health check fails, the simulation
is back at its last good state; the run writes that as state_last_good.npz
(not state.npz), keeps every frame and log row written before, and raises
sphpy.SimulationUnstable. No output holds a NaN: only checked states are logged.

Checkpoints and restarts: checkpoint_every=T writes checkpoint.npz (the state,
with the frame it belongs to) at the first frame at or past each multiple of
T; resume=DIR continues a run from DIR's checkpoint.npz or state.npz,
whichever is later. A resumed run steps exactly as the uninterrupted one
would have, so its results are the same bit for bit (same build, same
threads).

Under the output directory:
  log.csv               one row per frame (LOG_COLUMNS, then ref_error for
                        scenes with a reference, then BODY_COLUMNS for each
                        dynamic body k as bodyK.x, bodyK.y, ..., then the pass columns)
  frames/frame_00000.png ...
  video.mp4             with video=True (sphpy.video)
  vtk/frame_00000.vtu ... and particles.pvd, with vtk=True (sphpy.vtk);
                        with bodies also vtk/solids_00000.vtu ... and solids.pvd
  state.npz             positions, velocities, densities, pressures, kinds,
                        time, steps, frame and scene (the scene's TOML text),
                        ids (which particle each row holds), and per body
                        (the scene's [[solid]] k is body k) body_poses (the
                        restart pose), body_kind, body_position, body_angle,
                        body_velocity, body_angular_velocity, body_force and
                        body_torque (the fluid's, at the last step)
  state_last_good.npz   the same, after a failed health check (or a kinematic
                        path that left the domain: a SceneError naming the solid)
  checkpoint.npz        the same, with checkpoint_every
"""

from __future__ import annotations

import csv
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sphpy import metrics
from sphpy.scene import Scene, SceneError, loads

#: The log's columns, in order, for every scene.
LOG_COLUMNS = (
    "frame",
    "time",
    "step",
    "dt",
    "dt_reason",
    "dt_min_hits",
    "wall_s",
    "step_s",
    "render_s",
    "output_s",
    "n_fluid",
    "density_err_mean",
    "density_err_max",
    "kinetic_energy",
    "max_speed",
    "solver",
    "iterations",
    "divergence_iterations",
    "unconverged_steps",
)
#: Keys of state.npz.
STATE_KEYS = (
    "positions",
    "velocities",
    "densities",
    "pressures",
    "kinds",
    "time",
    "steps",
    "frame",
    "scene",
    "body_poses",
    "body_kind",
    "body_position",
    "body_angle",
    "body_velocity",
    "body_angular_velocity",
    "body_force",
    "body_torque",
)
#: The log's columns for each dynamic body k, as f"body{k}.{column}": its centroid [m], angle [rad],
#: velocity [m/s], angular velocity [rad/s], and the fluid's force [N] and torque [N m] on it.
BODY_COLUMNS = ("x", "y", "angle", "vx", "vy", "omega", "fx", "fy", "torque")
#: The state files a run may leave, newest first in a resume's choice when times tie.
STATE_FILES = ("state.npz", "checkpoint.npz")


@dataclass
class RunResult:
    """What a run did: counts, clocks and final errors."""

    scene: Scene
    out: Path
    frames: int = 0
    steps: int = 0
    time: float = 0.0
    n_fluid: int = 0
    wall_s: float = 0.0
    step_s: float = 0.0
    render_s: float = 0.0
    output_s: float = 0.0
    density_err_mean: float = math.nan
    density_err_max: float = math.nan
    passes: list[str] = field(default_factory=list)
    pass_seconds: dict[str, float] = field(default_factory=dict)
    video_frames: int | None = None
    dt_min_hits: int = 0

    @property
    def particle_steps_per_second(self) -> float:
        """Fluid-particle-steps per second of stepping (rendering and output excluded)."""
        return self.steps * self.n_fluid / self.step_s if self.step_s > 0 else math.nan

    def summary(self) -> str:
        """The one line `sphpy run` ends with."""
        return (
            f"{self.scene.name}: {self.steps} steps to t = {self.time:.4g} s in {self.wall_s:.1f} s wall "
            f"(stepping {self.step_s:.1f} s, rendering {self.render_s:.1f} s), "
            f"{self.particle_steps_per_second / 1e6:.2f} M fluid-particle-steps/s "
            f"({self.n_fluid} fluid particles), final density error "
            f"{100 * self.density_err_mean:.2f} % mean, {100 * self.density_err_max:.2f} % max"
        )


def save_state(path: str | Path, sim, scene: Scene, frame: int = -1) -> None:
    """Write the simulation's state, the frame it belongs to and the scene's text to an .npz file.

    Written to a temporary file first and renamed, so a crash never leaves half a state.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(
        tmp,
        positions=sim.positions,
        velocities=sim.velocities,
        densities=sim.densities,
        pressures=sim.pressures,
        kinds=sim.kinds,
        ids=sim.ids,
        time=np.float64(sim.time),
        steps=np.int64(sim.steps),
        frame=np.int64(frame),
        scene=np.str_(scene.to_toml()),
        **body_arrays(sim),
        **({"warm_start": np.asarray(sim.core.warm_start, np.float32)} if sim.solver == "dfsph" else {}),
    )
    tmp.replace(path)


def body_arrays(sim) -> dict[str, np.ndarray]:
    """The bodies' state as arrays, one row per body (state.npz's body_* keys; empty without bodies)."""
    d, states = sim.dimension, sim.body_states()
    spin = 1 if d == 2 else 3
    return {
        "body_poses": sim.get_state()["body_poses"],
        "body_kind": np.array([b.kind for b in states], dtype=np.str_),
        "body_position": np.array([b.position for b in states], dtype=np.float64).reshape(-1, d),
        "body_angle": np.array([b.angle for b in states], dtype=np.float64),
        "body_velocity": np.array([b.velocity for b in states], dtype=np.float64).reshape(-1, d),
        "body_angular_velocity": np.array([b.angular_velocity for b in states], dtype=np.float64).reshape(-1, spin),
        "body_force": np.array([b.force for b in states], dtype=np.float64).reshape(-1, d),
        "body_torque": np.array([b.torque for b in states], dtype=np.float64).reshape(-1, spin),
    }


def body_columns(sim) -> list[str]:
    """log.csv's columns for the dynamic bodies (BODY_COLUMNS each, as bodyK.x, ...)."""
    return [f"body{k}.{c}" for k, b in enumerate(sim.bodies) if b.kind == "dynamic" for c in BODY_COLUMNS]


def body_log_row(sim) -> dict[str, float]:
    """The values of body_columns(sim) now (2D: dynamic bodies are 2D only)."""
    row = {}
    for k, b in enumerate(sim.bodies):
        if b.kind != "dynamic":
            continue
        s = sim.body_state(k)
        values = (
            s.position[0],
            s.position[1],
            s.angle,
            s.velocity[0],
            s.velocity[1],
            s.angular_velocity,
            s.force[0],
            s.force[1],
            s.torque,
        )
        row.update({f"body{k}.{c}": float(v) for c, v in zip(BODY_COLUMNS, values)})
    return row


def load_state(path: str | Path) -> dict:
    """The arrays of a state.npz, with time as a float, steps as an int and scene as its TOML text.

    The scene loads back with sphpy.scene.loads(state["scene"]); state_scene() does that.
    """
    with np.load(path, allow_pickle=False) as npz:
        state = {k: npz[k] for k in npz.files}
    state["time"] = float(state["time"])
    state["steps"] = int(state["steps"])
    state["frame"] = int(state.get("frame", -1))
    state["scene"] = str(state["scene"])
    return state


def latest_state(directory: str | Path) -> tuple[Path, dict]:
    """The later of a run directory's state.npz and checkpoint.npz (ValueError if it has neither)."""
    directory = Path(directory)
    found = [(directory / name) for name in STATE_FILES if (directory / name).is_file()]
    if not found:
        raise ValueError(f"--resume = {str(directory)!r}: no state.npz or checkpoint.npz to resume from")
    states = [(path, load_state(path)) for path in found]
    return max(states, key=lambda ps: (ps[1]["steps"], ps[0].name == "state.npz"))


def state_scene(state: dict) -> Scene:
    """The Scene a state.npz was made from."""
    return loads(state["scene"], source="state.npz")


def _clear(directory: Path, pattern: str, keep_below: int = 0) -> None:
    """Remove a previous run's numbered outputs (frame_NNNNN.*) from keep_below on,
    so a shorter run leaves no stale frames and a resumed one keeps the earlier ones."""
    if directory.is_dir():
        for old in directory.glob(pattern):
            if int(old.stem.split("_")[-1]) >= keep_below:
                old.unlink()


def _earlier_log_rows(path: Path, first: int) -> list[dict]:
    """The log rows of frames before `first` from an earlier run's log.csv."""
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [row for row in csv.DictReader(fh) if int(row["frame"]) < first]


def _load_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def run(
    scene: Scene,
    out: str | Path,
    *,
    until: float | None = None,
    frames: int | None = None,
    video: bool = False,
    vtk: bool = False,
    write_frames: bool = True,
    color: str | None = None,
    show_grid: bool = False,
    show_velocities: bool = False,
    width: int = 960,
    threads: int = 0,
    video_seconds: float = 60.0,
    progress: bool = False,
    checkpoint_every: float | None = None,
    resume: dict | None = None,
) -> RunResult:
    """Run a scene and write its outputs under `out` (see the module docstring).

    until: end time [s] (default the scene's); frames: or the number of
    frames, the one at t = 0 included. write_frames: PNG frames; video, vtk:
    also a video / a VTK series. Without frames or video nothing is rendered.
    color: override the scene's output.color. video_seconds: the longest
    video; past it, the video keeps every k-th frame. progress: a tqdm bar on stderr.
    checkpoint_every: write checkpoint.npz every this many simulated seconds.
    resume: a state (load_state / latest_state) of an earlier run of this
    scene into `out`; the run goes on from its frame, keeping the earlier
    frames and log rows.
    Raises what the simulation raises (sphpy.SimulationUnstable) after
    writing the log so far and the last good state (state_last_good.npz).
    """
    from sphpy.errors import SimulationUnstable

    start = _time.perf_counter()
    times = scene.frame_times(until=until, frames=frames)
    if checkpoint_every is not None and not (checkpoint_every > 0 and math.isfinite(checkpoint_every)):
        raise ValueError(f"checkpoint_every = {checkpoint_every!r}: must be a positive number of seconds")
    sim = scene.build(threads=threads)  # the last check of the input: nothing is written before it
    first = 0
    if resume is not None:
        if not 0 <= resume["frame"] < len(times) - 1:
            raise ValueError(
                f"resume: the saved frame {resume['frame']} is not before the last of this run's "
                f"{len(times)} frames (ask for a later --until)"
            )
        first = resume["frame"] + 1
        sim.set_state(
            resume["positions"],
            resume["velocities"],
            resume["time"],
            resume["steps"],
            ids=resume["ids"][: sim.n_fluid],
            body_poses=resume.get("body_poses"),
            warm_start=resume.get("warm_start") if sim.solver == "dfsph" else None,
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("state_last_good.npz",) + (() if resume is not None else STATE_FILES):
        (out / stale).unlink(missing_ok=True)  # a previous run's states must not pass for this one's
    result = RunResult(scene=scene, out=out, n_fluid=sim.n_fluid, passes=sim.pass_names)
    ref_error = scene.reference_evaluator()
    spf = scene.steps_per_frame()

    def advance(t_k: float) -> None:
        # At a fixed dt, count steps: a float32 dt (1e-4 is 9.99999975e-05)
        # would put t_k a hair past a whole number of steps, and cost one more.
        if spf is None:
            sim.run(until=t_k)
        elif t_k > 0:
            sim.step(spf)

    renderer = None
    if write_frames or video:
        from sphpy import render  # matplotlib is imported only when something is drawn

        renderer = render.for_simulation(
            sim,
            title=scene.name,
            color=color or scene.output.color,
            width=width,
            show_grid=show_grid,
            show_velocities=show_velocities,
        )
    frames_dir = out / "frames"
    _clear(frames_dir, "frame_*.png", keep_below=first)
    if write_frames:
        frames_dir.mkdir(exist_ok=True)
    earlier_rows = _earlier_log_rows(out / "log.csv", first) if resume is not None else []
    writer = series = None
    if video:
        from sphpy.video import VideoWriter

        writer = VideoWriter(out / "video.mp4", n_frames=len(times), max_seconds=video_seconds)
        for k in range(first):  # a resumed video starts again from the earlier run's frames
            png = frames_dir / f"frame_{k:05d}.png"
            if not png.is_file():
                raise ValueError(f"--video with resume: the earlier frame {png} is missing (it was run without frames)")
            writer.add(k, _load_png(png))
    _clear(out / "vtk", "frame_*.vtu", keep_below=first)
    _clear(out / "vtk", "solids_*.vtu", keep_below=first)
    if vtk:
        from sphpy.vtk import VtkSeries

        series = VtkSeries(out / "vtk", out / "particles.pvd")
        for row in earlier_rows:  # the earlier run's files stay in the series
            path = out / "vtk" / f"frame_{int(row['frame']):05d}.vtu"
            if path.is_file():
                series.entries.append((float(row["time"]), path))
            solid_path = out / "vtk" / f"solids_{int(row['frame']):05d}.vtu"
            if solid_path.is_file():
                series.solid_entries.append((float(row["time"]), solid_path))
    next_checkpoint = None
    if checkpoint_every is not None:
        next_checkpoint = (math.floor(sim.time / checkpoint_every + 1e-9) + 1) * checkpoint_every

    columns = (
        list(LOG_COLUMNS)
        + (["ref_error"] if ref_error else [])
        + body_columns(sim)
        + ["passes"]
        + [f"pass_s.{name}" for name in sim.pass_names]
    )
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(times), unit="frame", desc=scene.name, leave=False, dynamic_ncols=True)
    failed = False
    try:
        with open(out / "log.csv", "w", newline="") as log_file:
            log = csv.DictWriter(log_file, fieldnames=columns, extrasaction="ignore")
            log.writeheader()
            log.writerows(earlier_rows)
            solver_before = sim.solver_stats
            for k in range(first, len(times)):
                t_k = times[k]
                t0 = _time.perf_counter()
                try:
                    advance(float(t_k))
                except SimulationUnstable:
                    failed = True
                    raise
                except ValueError as err:  # a kinematic path that leaves the domain: the scene's [[solid]] k
                    message = str(err)
                    if not message.startswith("bodies["):
                        raise
                    failed = True  # the run did not end: its state is the last good one, not state.npz
                    raise SceneError(scene.source, why="solid[" + message[len("bodies[") :]) from None
                step_s = _time.perf_counter() - t0
                row = {
                    "frame": k,
                    "time": sim.time,
                    "step": sim.steps,
                    "dt": sim.dt,
                    "dt_reason": sim.dt_reason,
                    "dt_min_hits": sim.dt_min_hits,
                    "n_fluid": sim.n_fluid,
                    "step_s": step_s,
                    **metrics.fluid_metrics(sim),
                    **metrics.solver_metrics(sim, solver_before),
                }
                solver_before = sim.solver_stats
                if ref_error:
                    row["ref_error"] = ref_error(sim)
                row.update(body_log_row(sim))
                render_s = output_s = 0.0
                if renderer is not None:
                    t0 = _time.perf_counter()
                    renderer.update_from(sim)
                    image = renderer.render()
                    t1 = _time.perf_counter()
                    if write_frames:
                        _save_png(frames_dir / f"frame_{k:05d}.png", image)
                    if writer is not None:
                        writer.add(k, image)
                    render_s, output_s = t1 - t0, _time.perf_counter() - t1
                if series is not None:
                    t0 = _time.perf_counter()
                    series.write(k, sim.time, sim)
                    output_s += _time.perf_counter() - t0
                row.update(
                    render_s=render_s,
                    output_s=output_s,
                    wall_s=_time.perf_counter() - start,
                    passes=";".join(sim.pass_names),
                    **{f"pass_s.{n}": s for n, s in sim.pass_seconds.items()},
                )
                log.writerow(row)
                log_file.flush()
                result.frames = k + 1 - first
                result.step_s += step_s
                result.render_s += render_s
                result.output_s += output_s
                result.density_err_mean, result.density_err_max = row["density_err_mean"], row["density_err_max"]
                if next_checkpoint is not None and sim.time >= next_checkpoint - 1e-9 * max(1.0, sim.time):
                    save_state(out / "checkpoint.npz", sim, scene, frame=k)
                    next_checkpoint = (math.floor(sim.time / checkpoint_every + 1e-9) + 1) * checkpoint_every
                if bar is not None:
                    bar.set_postfix_str(f"t={sim.time:.3f} s, err={100 * row['density_err_max']:.2f}%", refresh=False)
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
            result.video_frames = writer.written
        if series is not None:
            series.close()
        if failed:
            save_state(out / "state_last_good.npz", sim, scene)  # between frames: frame -1
        else:
            save_state(out / "state.npz", sim, scene, frame=first + result.frames - 1)
        result.steps, result.time, result.dt_min_hits = sim.steps, sim.time, sim.dt_min_hits
        result.pass_seconds = sim.pass_seconds
        result.wall_s = _time.perf_counter() - start
    return result


def _save_png(path: Path, image: np.ndarray) -> None:
    from PIL import Image

    # zlib level 1: a quarter of the default level's time for a few percent more bytes
    Image.fromarray(image).save(path, compress_level=1)

"""A run's state files: state.npz, state_last_good.npz and checkpoint.npz (one format).

Each holds positions, velocities, densities, pressures, kinds, time, steps,
frame and scene (the scene's TOML text), ids (which particle each row
holds), and per body (the scene's [[solid]] k is body k) body_poses (the
restart pose), body_kind, body_position, body_angle, body_velocity,
body_angular_velocity, body_force and body_torque (the fluid's, at the last
step); a DFSPH run also its warm_start. Files written before load the same.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sphpy.scenes import Scene, loads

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
#: The state files a run may leave, newest first in a resume's choice when times tie.
STATE_FILES = ("state.npz", "checkpoint.npz")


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


def load_state(path: str | Path) -> dict:
    """The arrays of a state.npz, with time as a float, steps as an int and scene as its TOML text.

    The scene loads back with sphpy.scenes.loads(state["scene"]); state_scene() does that.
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


class Checkpoints:
    """checkpoint.npz at the first frame at or past each multiple of `every` simulated seconds (None: never)."""

    def __init__(self, path: Path, every: float | None, time: float):
        self.path, self.every = path, every
        self.next = None if every is None else self._after(time)

    def _after(self, time: float) -> float:
        return (math.floor(time / self.every + 1e-9) + 1) * self.every

    def frame_written(self, sim, scene: Scene, k: int) -> None:
        """Write a checkpoint after frame k if one is due."""
        if self.next is not None and sim.time >= self.next - 1e-9 * max(1.0, sim.time):
            save_state(self.path, sim, scene, frame=k)
            self.next = self._after(sim.time)

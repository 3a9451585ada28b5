"""log.csv: one row per frame (LOG_COLUMNS, then ref_error for scenes with a reference, then
BODY_COLUMNS for each dynamic body k as bodyK.x, bodyK.y, ..., then the pass columns)."""

from __future__ import annotations

import csv
from pathlib import Path

from sphpy import metrics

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
#: The log's columns for each dynamic body k, as f"body{k}.{column}": its centroid [m], angle [rad],
#: velocity [m/s], angular velocity [rad/s], and the fluid's force [N] and torque [N m] on it.
BODY_COLUMNS = ("x", "y", "angle", "vx", "vy", "omega", "fx", "fy", "torque")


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


def earlier_rows(path: Path, first: int) -> list[dict]:
    """The log rows of frames before `first` from an earlier run's log.csv."""
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [row for row in csv.DictReader(fh) if int(row["frame"]) < first]


class RunLog:
    """Writes log.csv row by row (flushed after each), after the earlier run's rows when resuming."""

    def __init__(self, path: Path, sim, *, reference: bool, earlier: list[dict]):
        self.columns = (
            list(LOG_COLUMNS)
            + (["ref_error"] if reference else [])
            + body_columns(sim)
            + ["passes"]
            + [f"pass_s.{name}" for name in sim.pass_names]
        )
        self._file = open(path, "w", newline="")
        self._csv = csv.DictWriter(self._file, fieldnames=self.columns, extrasaction="ignore")
        self._csv.writeheader()
        self._csv.writerows(earlier)
        self._solver_before = sim.solver_stats

    def row(self, k: int, sim, step_s: float, ref_error) -> dict:
        """Frame k's state columns (the timing and pass columns are added by the caller)."""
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
            **metrics.solver_metrics(sim, self._solver_before),
        }
        self._solver_before = sim.solver_stats
        if ref_error:
            row["ref_error"] = ref_error(sim)
        row.update(body_log_row(sim))
        return row

    def write(self, row: dict) -> None:
        self._csv.writerow(row)
        self._file.flush()

    def close(self) -> None:
        self._file.close()

"""log.csv: one row per frame (LOG_COLUMNS, then ref_error for scenes with a reference, then
BODY_COLUMNS for each dynamic body k as bodyK.x, bodyK.y, ..., then the pass columns)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from sphpy import metrics
from sphpy.io.files import failed, replacing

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
    """The log rows of frames before `first` from an earlier run's log.csv (a row cut short is dropped)."""
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        rows = []
        for row in reader:
            if None in row or None in row.values() or not row["frame"].isdigit():
                continue  # cut short (a log written before rows were whole, or a full disk)
            if int(row["frame"]) < first:
                rows.append(row)
        return rows


class RunLog:
    """Writes log.csv row by row, each row whole (one write, undone if it fails), after the earlier
    run's rows when resuming (written with the header to a temporary and renamed in)."""

    def __init__(self, path: Path, sim, *, reference: bool, earlier: list[dict]):
        self.path = path
        self.columns = (
            list(LOG_COLUMNS)
            + (["ref_error"] if reference else [])
            + body_columns(sim)
            + ["passes"]
            + [f"pass_s.{name}" for name in sim.pass_names]
        )
        with replacing(path) as tmp, open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(earlier)
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND)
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
        """Append the row in one write: a killed run leaves it whole or absent; a failed write is undone."""
        text = io.StringIO()
        csv.DictWriter(text, fieldnames=self.columns, extrasaction="ignore").writerow(row)
        data = text.getvalue().encode()
        size = os.fstat(self._fd).st_size
        try:
            if os.write(self._fd, data) != len(data):
                raise OSError(28, "No space left on device (a row written in part)")
        except OSError as err:
            os.ftruncate(self._fd, size)
            raise failed(self.path, err) from err

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

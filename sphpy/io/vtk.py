"""Particle files for ParaView: one .vtu per frame (through meshio) and a .pvd series.

Each frame is an unstructured grid of vertex cells, one per particle (fluid
then boundary), with point data density [kg/m^2 in 2D, kg/m^3 in 3D],
pressure [Pa], velocity [m/s] and kind (0 fluid, 1 boundary). Points and
velocities always have 3 components: a 2D run's lie in the plane z = 0, a
3D run's are written as they are. Point data `body` says which body a
particle belongs to (-1: fluid or walls).

A run with bodies also writes vtk/solids_NNNNN.vtu and solids.pvd: each 2D
body with a shape as one polygon cell at its pose (a body given as
particles, or in 3D, as one vertex at its frame's origin), with cell data
kind (0 static, 1 kinematic, 2 dynamic), angle [rad], velocity [m/s],
angular_velocity [rad/s], force [N] and torque [N m] (the fluid's on it at
the last step; 3 components each, 2D ones in the plane z = 0 and about z).

The .pvd file
is ParaView's collection format: a few XML lines naming each frame's file
and its simulated time, so ParaView plays the series on the run's clock.
Each file is written to a temporary and renamed in; the .pvd files are
rewritten after every frame, so a killed run's series lists what it wrote.
"""

from __future__ import annotations

import math
import time as _time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sphpy.io.files import clear_numbered, numbered, replacing

if TYPE_CHECKING:
    import meshio


#: Wall seconds between rewrites of the .pvd files during a run (each rewrite lists every frame so far).
PVD_SECONDS = 1.0


def _3d(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return np.column_stack([a, np.zeros(len(a))]) if a.shape[1] == 2 else a


def particle_mesh(positions, *, densities, pressures, velocities, kinds, body=None) -> meshio.Mesh:
    """A meshio.Mesh of vertex cells for (N, 2) or (N, 3) particle state arrays (body: (N,) body index or -1)."""
    import meshio  # imported when a run writes VTK, not with every run

    n = len(positions)
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    return meshio.Mesh(
        _3d(positions),
        cells,
        point_data={
            "density": np.asarray(densities, dtype=np.float64),
            "pressure": np.asarray(pressures, dtype=np.float64),
            "velocity": _3d(velocities),
            "kind": np.asarray(kinds, dtype=np.int32),
            "body": np.full(n, -1, dtype=np.int32) if body is None else np.asarray(body, dtype=np.int32),
        },
    )


_KIND_CODES = {"static": 0, "kinematic": 1, "dynamic": 2}


def _spin3(w) -> np.ndarray:
    w = np.atleast_1d(np.asarray(w, dtype=np.float64))
    return np.array([0.0, 0.0, w[0]]) if w.size == 1 else w


def solids_mesh(sim) -> meshio.Mesh:
    """A meshio.Mesh of the simulation's bodies at their poses (see the module docstring)."""
    import meshio

    points, cells = [], []
    data = {k: [] for k in ("kind", "angle", "velocity", "angular_velocity", "force", "torque")}
    for k in range(sim.n_bodies):
        s = sim.body_state(k)
        outline = sim.body_outline(k)
        first = sum(len(p) for p in points)
        if outline is None:
            points.append(_3d(np.asarray(s.position, dtype=np.float64).reshape(1, -1)))
            cells.append(("vertex", np.array([[first]], dtype=np.int64)))
        else:
            points.append(_3d(outline))
            cells.append(("polygon", np.arange(first, first + len(outline), dtype=np.int64).reshape(1, -1)))
        data["kind"].append(np.array([_KIND_CODES[s.kind]], dtype=np.int32))
        data["angle"].append(np.array([s.angle], dtype=np.float64))
        data["velocity"].append(_3d(np.asarray(s.velocity, dtype=np.float64).reshape(1, -1)))
        data["angular_velocity"].append(_spin3(s.angular_velocity).reshape(1, 3))
        data["force"].append(_3d(np.asarray(s.force, dtype=np.float64).reshape(1, -1)))
        data["torque"].append(_spin3(s.torque).reshape(1, 3))
    return meshio.Mesh(np.concatenate(points), cells, cell_data=data)


def body_index(sim) -> np.ndarray:
    """(N + M,) int32: the body each row's particle belongs to, -1 for fluid and walls."""
    out = np.full(sim.n_fluid + sim.n_boundary, -1, dtype=np.int32)
    for k in range(sim.n_bodies):
        out[sim.body_rows(k)] = k
    return out


class VtkSeries:
    """Writes <directory>/frame_NNNNN.vtu per frame and <pvd> listing them with their times."""

    def __init__(self, directory: str | Path, pvd: str | Path, solids_pvd: str | Path | None = None):
        self.directory = Path(directory)
        self.pvd = Path(pvd)
        self.solids_pvd = self.pvd.with_name("solids.pvd") if solids_pvd is None else Path(solids_pvd)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.entries: list[tuple[float, Path]] = []
        self.solid_entries: list[tuple[float, Path]] = []
        self._body = None
        self._listed_at = -math.inf

    def write(self, index: int, time: float, sim) -> Path:
        """Write frame `index` at simulated `time` [s] from a sphpy.Simulation's state."""
        import meshio

        path = self.directory / f"frame_{index:05d}.vtu"
        if self._body is None:
            self._body = body_index(sim)
        mesh = particle_mesh(
            sim.positions,
            densities=sim.densities,
            pressures=sim.pressures,
            velocities=sim.velocities,
            kinds=sim.kinds,
            body=self._body,
        )
        with replacing(path) as tmp:
            meshio.write(tmp, mesh, file_format="vtu")
        self.entries.append((float(time), path))
        if sim.n_bodies:
            solid_path = self.directory / f"solids_{index:05d}.vtu"
            with replacing(solid_path) as tmp:
                meshio.write(tmp, solids_mesh(sim), file_format="vtu")
            self.solid_entries.append((float(time), solid_path))
        if _time.perf_counter() - self._listed_at > PVD_SECONDS:
            self.close()  # a killed run's .pvd lists the frames up to about a second before
        return path

    def close(self) -> None:
        """Write the .pvd collections (files relative to them, so the run directory can move)."""
        self._listed_at = _time.perf_counter()
        _write_pvd(self.pvd, self.entries)
        if self.solid_entries:
            _write_pvd(self.solids_pvd, self.solid_entries)


def _write_pvd(pvd: Path, entries) -> None:
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, path in entries:
        rel = path.resolve().relative_to(pvd.resolve().parent)
        ET.SubElement(collection, "DataSet", timestep=repr(time), group="", part="0", file=rel.as_posix())
    ET.indent(root)
    with replacing(pvd) as tmp:
        ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)


class VtkOutput:
    """The run's VTK series under out/vtk (particles.pvd, and solids.pvd with bodies).

    A resumed run clears the files from its first frame on and keeps the
    earlier run's files (those of `earlier` log rows) in the series. Making
    one writes nothing; start() clears and starts the series.
    """

    def __init__(self, out: Path, *, first: int, enabled: bool, earlier: list[dict]):
        self.out, self.first, self.enabled, self.earlier = out, first, enabled, earlier
        self.series = None

    def start(self) -> None:
        out = self.out
        clear_numbered(out / "vtk", "frame", "vtu", keep_below=self.first)
        clear_numbered(out / "vtk", "solids", "vtu", keep_below=self.first)
        if not self.enabled:
            return
        self.series = VtkSeries(out / "vtk", out / "particles.pvd")
        for row in self.earlier:
            k, t = int(row["frame"]), float(row["time"])
            if numbered(out / "vtk", "frame", k, "vtu").is_file():
                self.series.entries.append((t, numbered(out / "vtk", "frame", k, "vtu")))
            if numbered(out / "vtk", "solids", k, "vtu").is_file():
                self.series.solid_entries.append((t, numbered(out / "vtk", "solids", k, "vtu")))

    def write(self, k: int, sim) -> float:
        """Write frame k; the seconds it took."""
        if self.series is None:
            return 0.0
        t0 = _time.perf_counter()
        self.series.write(k, sim.time, sim)
        return _time.perf_counter() - t0

    def close(self) -> None:
        if self.series is not None:
            self.series.close()


def read_series(pvd: str | Path) -> list[tuple[float, meshio.Mesh]]:
    """(time, mesh) for each frame of a .pvd series (as ParaView would read it)."""
    import meshio

    pvd = Path(pvd)
    root = ET.parse(pvd).getroot()
    return [(float(d.get("timestep")), meshio.read(pvd.parent / d.get("file"))) for d in root.iter("DataSet")]

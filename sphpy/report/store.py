"""The report's measurements on disk: measurements.json beside the study's results.csv and run logs.

load_report() reads a report directory back into a Report, so the PDF can
be written again without running anything.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from sphpy.validation import CASES, study

#: The exercise's tasks and what each screenshot shows.
TASKS = {
    "density": "2 Density: computed, the particles turn blueish",
    "body_force": "3.1 Body force: the block falling",
    "pressure": "3.2 Pressure: the block spreading",
    "viscosity": "3.3 Viscosity: nu = 5 m^2/s",
    "viscosity_small": "3.3 ... beside the course's nu = 0.08 m^2/s",
    "boundary": "5 Boundary particles: the walls as particles",
}


@dataclass
class Report:
    out: Path
    pdf: Path
    study: study.StudyResult
    stability_map: list[dict] = field(default_factory=list)
    extremes: list[dict] = field(default_factory=list)
    clamp: list[dict] = field(default_factory=list)
    screenshots: dict[str, Path] = field(default_factory=dict)
    video: Path | None = None


MEASUREMENTS = "measurements.json"


def _plain(value):
    return value.item() if hasattr(value, "item") else str(value)


def save_measurements(rep: Report, *, quick: bool) -> Path:
    """measurements.json: what results.csv and the logs do not hold (stability, executor, quick)."""
    r = rep.study
    path = rep.out / MEASUREMENTS
    path.write_text(
        json.dumps(
            {
                "quick": quick,
                "executor": r.executor,
                "workers": r.workers,
                "concurrency": r.concurrency,
                "stability_map": rep.stability_map,
                "extremes": rep.extremes,
                "clamp": rep.clamp,
            },
            default=_plain,
            indent=1,
        )
    )
    return path


def _local_log(out: Path, row: dict) -> str:
    """The run's log.csv under `out` (runs/<case>/<rule>-<i>/), else the path results.csv recorded."""
    mine = out / "runs" / row["case"] / f"{row['dt_rule']}-{row['resolution']}" / "log.csv"
    return str(mine) if mine.exists() else row["log"]


def load_report(out: str | Path) -> tuple[Report, bool]:
    """A Report (and whether it was the quick study) from a report directory's files: results.csv, the
    runs' logs, screenshots/, video.mp4 and measurements.json (without it: no stability sections, and
    quick is inferred from the resolutions)."""
    out = Path(out)
    rows = study.read_csv(out / "results.csv")
    for r in rows:
        if r["log"]:
            r["log"] = _local_log(out, r)
    meta_path = out / MEASUREMENTS
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    if "quick" in meta:
        quick = bool(meta["quick"])
    else:
        quick = all(any(math.isclose(r["h"], h) for h in CASES[r["case"]].resolutions(True)) for r in rows)
    workers = len({r["worker"] for r in rows if r.get("worker")})
    result = study.StudyResult(
        rows=rows,
        csv=out / "results.csv",
        workers=meta.get("workers", 0),
        concurrency=meta.get("concurrency", study.max_concurrency(rows)),
        executor=meta.get("executor", f"{workers} worker processes"),
    )
    rep = Report(
        out=out,
        pdf=out / "report.pdf",
        study=result,
        stability_map=meta.get("stability_map", []),
        extremes=meta.get("extremes", []),
        clamp=meta.get("clamp", []),
    )
    rep.screenshots = {
        k: out / "screenshots" / f"{k}.png" for k in TASKS if (out / "screenshots" / f"{k}.png").exists()
    }
    rep.video = out / "video.mp4" if (out / "video.mp4").exists() else None
    return rep, quick

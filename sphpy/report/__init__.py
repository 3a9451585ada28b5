"""`sphpy report`: the study, the stability measurements, screenshots of the
exercise's tasks and a video, written up as a two-page PDF.

    from sphpy import report
    report.make_report("out/report", quick=True, cases=["hydrostatic", "poiseuille"])

Under the output directory: report.pdf (two A4 pages, matplotlib's PDF
backend), results.csv and work_precision_<case>.png (sphpy.validation.study),
error_vs_time.png, stability_map.png, screenshots/<task>.png, video.mp4,
measurements.json (the stability measurements and the study's executor) and
runs/ with every run's log.csv. rerender(out) writes the PDF and the plots
again from those files, without running anything.

Modules: build (running the study and the stability measurements,
screenshots, the video), store (measurements.json, reading a report back),
plots, layout (page layout in inches), pdf (the two pages), cli (`sphpy report`).
"""

from sphpy.report.build import make_report, make_video, render, rerender, screenshots
from sphpy.report.pdf import write_pdf
from sphpy.report.store import MEASUREMENTS, TASKS, Report, load_report, save_measurements

__all__ = [
    "MEASUREMENTS",
    "TASKS",
    "Report",
    "load_report",
    "make_report",
    "make_video",
    "render",
    "rerender",
    "save_measurements",
    "screenshots",
    "write_pdf",
]

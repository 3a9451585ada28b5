"""report.pdf: two A4 pages laid out with matplotlib (page 1: summary, screenshots, error tables;
page 2: work-precision diagrams, errors against time, the stability map and the extreme cases)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sphpy.report.layout import A4, MARGIN, Page, draw_table, layout_table, line_height
from sphpy.report.plots import draw_error_vs_time, draw_stability_map
from sphpy.report.store import TASKS, Report
from sphpy.validation import CASES, study


def finest_rows(rows) -> list[dict]:
    """Per case and dt rule, the finest resolution's row."""
    best = {}
    for r in rows:
        key = (r["case"], r["dt_rule"])
        if key not in best or r["resolution"] > best[key]["resolution"]:
            best[key] = r
    return [best[k] for k in sorted(best, key=lambda k: (list(CASES).index(k[0]), k[1]))]


def summary_text(rep: Report, *, quick: bool) -> str:
    """Page 1's paragraph (unwrapped: the page wraps it to its width)."""
    r = rep.study
    return (
        "sphpy is the weakly compressible SPH solver of the course exercise (cubic spline, Tait EOS with p >= 0 "
        "clamp, the viscosity of eq. 5, symplectic Euler, grid neighbour search, boundary particles, periodic "
        "axes, adaptive dt) as a C++17/Eigen core driven from Python. This page shows each task of the exercise; "
        "the next measures the error against published references and what each answer costs: each case at "
        f"{'the quick' if quick else 'the full'} study's resolutions (spacing halved each time) with a fixed "
        f"and an adaptive dt; run times are stepping seconds on one core, measured in each worker; {r.concurrency} "
        f"runs ran at once ({r.executor})."
    )


def _errors_table_rows(rows):
    cells = []
    for r in finest_rows(rows):
        case = CASES[r["case"]]
        tgt = r["target_error"]
        reached = "yes" if math.isfinite(tgt) and abs(tgt) <= case.TARGET else "no"
        cells.append(
            [
                case.TITLE,
                r["dt_rule"],
                f"{r['h']:.4g}",
                f"{r['particles']}",
                f"{r['steps']}",
                f"{r['wall_s']:.1f}",
                f"{r['error']:.3g}",
                f"{tgt:+.3g} (target {case.TARGET:g}) {reached}",
                case.REFERENCE,
            ]
        )
    return cells


ERRORS_HEADER = ["case", "dt", "h [m]", "fluid", "steps", "run [s]", "error", "target error", "reference"]
CLAMP_HEADER = ["case", "clamp", "error", "target error", "clumped (< h/2)", "status"]
HEADING = 10  # section headings [pt]
BODY = 7.5  # the paragraph [pt]
TABLE = 6.5  # table cells [pt]


def _page1(rep: Report, *, quick: bool):
    from PIL import Image

    page = Page()
    r = page.renderer
    page.text("sphpy: an SPH liquid simulator, validated", 14, "bold", gap=0.08)
    page.text(summary_text(rep, quick=quick), BODY, gap=0.18)
    errors = layout_table(r, ERRORS_HEADER, _errors_table_rows(rep.study.rows), page.width, TABLE)
    clamp = None
    if rep.clamp:
        clamp = layout_table(
            r,
            CLAMP_HEADER,
            [
                [
                    c["case"],
                    "on" if c["clamp"] else "off",
                    f"{c['error']:.3g}",
                    f"{c['target_error']:+.3g}",
                    f"{100 * c['clumping']:.2f} %",
                    c["status"],
                ]
                for c in rep.clamp
            ],
            page.width,
            TABLE,
        )
    heading_h = line_height(HEADING) + 0.06
    below = heading_h + errors.height + (0.25 + heading_h + clamp.height if clamp else 0) + 0.25
    # the screenshot grid: 3 columns, as large as the space left allows
    keys = list(TASKS)
    ncols, gap = 3, 0.15
    col_w = (page.width - (ncols - 1) * gap) / ncols
    nrows = math.ceil(len(keys) / ncols)
    images = {k: np.asarray(Image.open(rep.screenshots[k])) for k in keys if k in rep.screenshots}
    aspect = max((im.shape[0] / im.shape[1] for im in images.values()), default=352 / 480)
    caption_h = [
        max(page.paragraph_height(TASKS[k], 7, width=col_w) for k in keys[i * ncols : (i + 1) * ncols])
        for i in range(nrows)
    ]
    room = page.y - MARGIN - below - sum(caption_h) - nrows * 0.05 - (nrows - 1) * 0.15
    img_h = min(col_w * aspect, room / nrows)
    img_w = img_h / aspect
    for i in range(nrows):
        for j, key in enumerate(keys[i * ncols : (i + 1) * ncols]):
            x = MARGIN + j * (col_w + gap)
            page.text(TASKS[key], 7, x=x, width=col_w, top=page.y)
            ax = page.fig.add_axes(
                (x / A4[0], (page.y - caption_h[i] - 0.05 - img_h) / A4[1], img_w / A4[0], img_h / A4[1])
            )
            ax.set_axis_off()
            if key in images:
                ax.imshow(images[key], aspect="auto")
        page.y -= caption_h[i] + 0.05 + img_h + 0.15
    page.y -= 0.1
    page.text("Finest-resolution errors against the targets", HEADING, "bold")
    draw_table(page.fig, errors, MARGIN, page.y)
    page.y -= errors.height + 0.25
    if clamp:
        page.text("Pressure clamp p >= 0 (finest quick h, fixed dt)", HEADING, "bold")
        draw_table(page.fig, clamp, MARGIN, page.y)
        page.y -= clamp.height
    return page.fig


def _page2(rep: Report):
    """Page 2; if the extreme-case table would run past the bottom margin, again with its section taller."""
    extra = 0.0
    for _ in range(4):
        fig, short = _page2_at(rep, extra)
        if short <= 0:
            break
        extra += short + 0.05
    return fig


def _page2_at(rep: Report, extra: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = rep.study.rows
    cases = list(dict.fromkeys(r["case"] for r in rows))[:4]
    fig = Figure(figsize=A4, layout="constrained")
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.get_layout_engine().set(
        w_pad=0.04,
        h_pad=0.04,
        hspace=0.02,
        wspace=0.02,
        rect=(0.4 / A4[0], 0.3 / A4[1], 1 - 0.8 / A4[0], 1 - 0.6 / A4[1]),
    )
    avail = A4[1] - 0.9
    extremes = None
    stab_h = 0.0
    if rep.stability_map:
        by_case = {}
        for e in rep.extremes:
            by_case.setdefault(e["case"], {})["adaptive" if e["adaptive"] else "fixed"] = e["outcome"]
        ext_header = ["extreme case", "fixed dt", "adaptive dt"]
        ext_rows = [[n, o.get("fixed", ""), o.get("adaptive", "")] for n, o in by_case.items()]
        extremes = layout_table(renderer, ext_header, ext_rows, 0.45 * (A4[0] - 0.8), 6)
        stab_h = max(3.0, extremes.height + 0.55) + extra
    wp_rows = math.ceil(len(cases) / 2)
    wp_h = min(2.6, (avail - stab_h - 2.1) / max(wp_rows, 1) if stab_h else 3.0) * wp_rows + 0.3
    evt_h = 2.1
    heights = [wp_h, evt_h] + ([stab_h] if stab_h else [])
    subs = fig.subfigures(len(heights), 1, height_ratios=heights, hspace=0.0)
    hd = dict(fontsize=HEADING, weight="bold", x=0.01, ha="left")

    subs[0].suptitle("Error against run time (work-precision; order = slope of log error on log h)", **hd)
    ncols = 2 if len(cases) > 1 else 1
    for i, c in enumerate(cases):
        study.draw_work_precision(
            subs[0].add_subplot(wp_rows, ncols, i + 1), rows, c, fontsize=6.5, legend_outside=True
        )

    subs[1].suptitle("Error against simulated time (finest fixed-dt run; wall time on top)", **hd)
    for i, c in enumerate(cases):
        draw_error_vs_time(subs[1].add_subplot(1, max(len(cases), 2), i + 1), rows, c)

    if stab_h:
        sf = subs[2]
        sf.suptitle("Stability", **hd)
        gs = sf.add_gridspec(1, 3, width_ratios=[0.37, 0.13, 0.50])
        a = sf.add_subplot(gs[0, 0])
        b = sf.add_subplot(gs[0, 1], sharey=a)
        draw_stability_map(a, rep.stability_map, b)
        b.tick_params(labelleft=False)
        holder = sf.add_subplot(gs[0, 2])
        holder.set_axis_off()
        fig.draw_without_rendering()  # the layout: where the table's column is
        box = holder.get_window_extent().transformed(fig.dpi_scale_trans.inverted())  # inches
        extremes = layout_table(renderer, ext_header, ext_rows, box.width, 6)
        top = min(box.y1 + 0.2, sf.bbox.transformed(fig.dpi_scale_trans.inverted()).y1 - 0.3)
        tab = draw_table(fig, extremes, box.x0, top)
        tab.set_in_layout(False)
        return fig, 0.3 - (top - extremes.height)
    return fig, 0.0


def write_pdf(rep: Report, *, quick: bool) -> Path:
    """report.pdf: page 1 summary, screenshots, errors table; page 2 the plots and the stability tables."""
    from matplotlib.backends.backend_pdf import PdfPages

    with PdfPages(rep.pdf) as pdf:
        pdf.savefig(_page1(rep, quick=quick))
        pdf.savefig(_page2(rep))
    return rep.pdf

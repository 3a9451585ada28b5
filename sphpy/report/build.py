"""`sphpy report`: the study, the stability measurements, screenshots of the
exercise's tasks and a video, written up as a two-page PDF.

    from sphpy import report
    report.make_report("out/report", quick=True, cases=["hydrostatic", "poiseuille"])

Under the output directory: report.pdf (two A4 pages, matplotlib's PDF
backend), results.csv and work_precision_<case>.png (sphpy.study),
error_vs_time.png, stability_map.png, screenshots/<task>.png, video.mp4,
measurements.json (the stability measurements and the study's executor) and
runs/ with every run's log.csv. rerender(out) writes the PDF and the plots
again from those files, without running anything.
"""

from __future__ import annotations

import json
import math
import shutil
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sphpy import sampling, stability, study
from sphpy.errors import StabilityWarning
from sphpy.simulation import Parameters, Simulation
from sphpy.validation import CASES, read_log

#: The exercise's tasks and what each screenshot shows.
TASKS = {
    "density": "2 Density: computed, the particles turn blueish",
    "body_force": "3.1 Body force: the block falling",
    "pressure": "3.2 Pressure: the block spreading",
    "viscosity": "3.3 Viscosity: nu = 5 m^2/s",
    "viscosity_small": "3.3 ... beside the course's nu = 0.08 m^2/s",
    "boundary": "5 Boundary particles: the walls as particles",
}
COURSE_DOMAIN = ((0.0, 0.0), (48.0, 32.0))


def _course(fluid_lo=(0.0, 0.0), fluid_hi=(16.0, 16.0), **changes) -> Simulation:
    params = Parameters(**changes)
    with warnings.catch_warnings():  # the course's dt is about one CFL: it warns, by design
        warnings.simplefilter("ignore", StabilityWarning)
        return Simulation(
            sampling.box(fluid_lo, fluid_hi, params.h), domain=COURSE_DOMAIN, params=params, walls=True, threads=1
        )


def screenshots(out: str | Path, *, width: int = 480) -> dict[str, Path]:
    """Render one frame per exercise task (the course's colour rule) from short runs of the course scene."""
    from PIL import Image

    from sphpy import render, scene

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    shots = {}

    def shoot(key, sim, until, title):
        sim.run(until=until)
        r = render.for_simulation(sim, title=title, color="course", width=width)
        r.update_from(sim)
        path = out / f"{key}.png"
        Image.fromarray(r.render()).save(path)
        shots[key] = path

    shoot("density", _course(), 0.0005, "course scene, first step")
    shoot("body_force", _course((0.0, 14.0), (16.0, 30.0)), 0.8, "block released 14 m up")
    shoot("pressure", _course(), 2.0, "course scene")
    shoot("viscosity", _course(nu=5.0), 2.0, "nu = 5")
    shoot("viscosity_small", _course(), 2.0, "nu = 0.08")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        walled = scene.load("course", {"particles": True}).build(threads=1)
    shoot("boundary", walled, 2.0, "boundary-particle walls")
    return shots


def make_video(out: str | Path, *, quick: bool, scene_spec: str = "dam-break") -> Path:
    """video.mp4 of the dam break (or any scene): at most a minute; coarser (h = 0.05) with quick."""
    from sphpy import runner, scene

    overrides = {"h": 0.05, "dt": 2e-4} if quick and scene_spec == "dam-break" else {}
    sc = scene.load(scene_spec, overrides)
    run_dir = Path(out) / "runs" / "video"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        runner.run(sc, run_dir, video=True, write_frames=False, width=640, threads=1, video_seconds=60.0)
    target = Path(out) / "video.mp4"
    shutil.copyfile(run_dir / "video.mp4", target)
    return target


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


def make_report(
    out: str | Path, *, quick: bool, cases=None, executor=None, scene: str = "dam-break", stability_runs: bool = True
) -> Report:
    """Run the study (and the stability measurements), render, and write report.pdf under `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases = list(CASES) if cases is None else list(cases)
    own = executor is None
    if own:
        executor = study.local_pool()
    try:
        result = study.run_study(cases, quick=quick, executor=executor, out=out)
        pool, _, _ = study._as_executor(executor)
        smap = stability.stability_map(quick=quick, executor=pool) if stability_runs else []
        extremes = stability.extreme_cases(executor=pool) if stability_runs else []
        clamp = stability.clamp_study(executor=pool) if stability_runs else []
    finally:
        if own:
            executor.shutdown()
    rep = Report(out=out, pdf=out / "report.pdf", study=result, stability_map=smap, extremes=extremes, clamp=clamp)
    rep.screenshots = screenshots(out / "screenshots")
    rep.video = make_video(out, quick=quick, scene_spec=scene)
    save_measurements(rep, quick=quick)
    render(rep, quick=quick)
    return rep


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


def render(rep: Report, *, quick: bool) -> Path:
    """The report's own plots and report.pdf from a Report (nothing is run)."""
    if rep.stability_map:
        plot_stability_map(rep.stability_map, rep.out / "stability_map.png")
    plot_error_vs_time(rep.study.rows, rep.out / "error_vs_time.png")
    return write_pdf(rep, quick=quick)


def rerender(out: str | Path) -> Path:
    """Write report.pdf (and error_vs_time.png, stability_map.png) again from a report directory."""
    rep, quick = load_report(out)
    return render(rep, quick=quick)


# --- plots ---------------------------------------------------------------------------


def _figure(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _log_row(rows, case):
    """The finest fixed-dt run of a case (the one whose log the report plots)."""
    mine = [r for r in rows if r["case"] == case and r["log"] and r["dt_rule"] == "fixed"]
    return max(mine, key=lambda r: r["resolution"]) if mine else None


def draw_error_vs_time(ax, rows, case) -> None:
    row = _log_row(rows, case)
    if row is None or not Path(row["log"]).exists():
        return
    log = read_log(row["log"])
    t = np.array([r["time"] for r in log])
    e = np.abs(np.array([r["ref_error"] for r in log]))
    w = np.array([r["wall_s"] for r in log])
    ax.semilogy(t, np.where(e > 0, e, np.nan), color="C0", linewidth=0.9)
    ax.set_xlabel("simulated time [s]", fontsize=6)
    ax.set_ylabel("|error| at t", fontsize=6)
    ax.set_title(f"{CASES[case].TITLE}\nh = {row['h']:.3g}", fontsize=7)
    ax.tick_params(which="both", labelsize=6)
    top = ax.secondary_xaxis(
        "top", functions=(lambda x, t=t, w=w: np.interp(x, t, w), lambda y, t=t, w=w: np.interp(y, w, t))
    )
    # wall time runs unevenly against simulated time: thin the top ticks so that no two labels meet
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(4))
    lo, hi = ax.get_xlim()
    kept, last = [], -math.inf
    for v in MaxNLocator(5).tick_values(w.min(), w.max()):
        x = float(np.interp(v, w, t))
        if w.min() <= v <= w.max() and x - last >= 0.17 * (hi - lo):
            kept.append(v)
            last = x
    top.set_xticks(kept)
    top.set_xlabel("wall time [s]", fontsize=6)
    top.tick_params(which="both", labelsize=5.5)


def plot_error_vs_time(rows, path) -> Path:
    cases = list(dict.fromkeys(r["case"] for r in rows))
    fig = _figure(1.9 * max(len(cases), 1), 1.9)
    for i, c in enumerate(cases):
        draw_error_vs_time(fig.add_subplot(1, len(cases), i + 1), rows, c)
    fig.savefig(path)
    return Path(path)


def draw_stability_map(ax, cells, ax_cost=None) -> None:
    fixed = [c for c in cells if c["dt"] != "adaptive"]
    marks = {
        "stable": ("o", "tab:green"),
        "compression": ("x", "tab:red"),
        "speed": ("^", "tab:red"),
        "outside-domain": ("s", "tab:red"),
        "non-finite": ("*", "tab:red"),
    }
    for key, (m, col) in marks.items():
        sel = [
            c
            for c in fixed
            if (c["outcome"] == "stable") == (key == "stable") and (key == "stable" or c["check"] == key)
        ]
        if sel:
            ax.scatter(
                [c["dt"] for c in sel],
                [c["eta"] for c in sel],
                marker=m,
                color=col,
                s=18,
                label=key if key == "stable" else f"unstable: {key}",
            )
    etas = np.array(sorted({c["eta"] for c in cells}))
    e = np.geomspace(etas.min() / 1.5, etas.max() * 1.5, 50)
    ax.loglog(0.4 * stability.MAP_H * e / stability.G, e, color="0.3", linewidth=0.8, label="acoustic limit 0.4 h / c0")
    ax.set_xlabel("fixed dt [s]", fontsize=6)
    ax.set_ylabel("stiffness eta = |g| / c0", fontsize=6)
    ax.set_title(f"Dam-break stability (h = {stability.MAP_H} m, t <= {stability.MAP_END} s)", fontsize=7)
    ax.tick_params(labelsize=6)
    # below the x label, where neither the points nor the limit line are
    from matplotlib.transforms import ScaledTranslation

    ax.legend(
        fontsize=5.5,
        frameon=False,
        loc="upper left",
        ncol=2,
        borderaxespad=0,
        bbox_to_anchor=(0, 0),
        bbox_transform=ax.transAxes + ScaledTranslation(0, -0.42, ax.figure.dpi_scale_trans),
    )
    if ax_cost is not None:
        ad = sorted([c for c in cells if c["dt"] == "adaptive"], key=lambda c: c["eta"])
        ax_cost.loglog([c["steps"] for c in ad], [c["eta"] for c in ad], "D-", color="tab:blue", markersize=3)
        for c in ad:
            ax_cost.annotate(
                f"{c['wall_s']:.2g} s" + ("" if c["outcome"] == "stable" else " (unstable)"),
                (c["steps"], c["eta"]),
                xytext=(3, 0),
                textcoords="offset points",
                fontsize=5,
                va="center",
            )
        ax_cost.set_xlabel("adaptive: steps", fontsize=6)
        ax_cost.set_title("adaptive cost", fontsize=7)
        ax_cost.tick_params(labelsize=6)
        ax_cost.margins(x=0.6)


def plot_stability_map(cells, path) -> Path:
    fig = _figure(4.2, 2.4)
    gs = fig.add_gridspec(1, 3)
    a = fig.add_subplot(gs[0, :2])
    draw_stability_map(a, cells, fig.add_subplot(gs[0, 2], sharey=a))
    fig.savefig(path)
    return Path(path)


# --- the PDF ---------------------------------------------------------------------------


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


# The page layout works in inches; text is measured with the figure's renderer and wrapped to fit.
A4 = (8.27, 11.69)
MARGIN = 0.55  # left, right and bottom margin [in]
TOP = 0.45  # top margin [in]
LINESPACING = 1.2


def _text_width(renderer, s: str, fontsize: float, weight="normal") -> float:
    """Width of one line of text in inches."""
    from matplotlib.font_manager import FontProperties

    w, _, _ = renderer.get_text_width_height_descent(s, FontProperties(size=fontsize, weight=weight), ismath=False)
    return w / renderer.dpi


def wrap(renderer, text: str, width: float, fontsize: float, weight="normal") -> list[str]:
    """Greedy word wrap of `text` to lines at most `width` inches wide (a word too long is cut by characters)."""
    lines = []
    for para in str(text).split("\n"):
        line = ""
        for word in para.split(" "):
            trial = f"{line} {word}" if line else word
            if _text_width(renderer, trial, fontsize, weight) <= width:
                line = trial
                continue
            if line:
                lines.append(line)
            while _text_width(renderer, word, fontsize, weight) > width and len(word) > 1:
                k = len(word)
                while k > 1 and _text_width(renderer, word[:k], fontsize, weight) > width:
                    k -= 1
                lines.append(word[:k])
                word = word[k:]
            line = word
        lines.append(line)
    return lines


def _line_height(fontsize: float) -> float:
    return fontsize * LINESPACING / 72


CELL_PAD = 0.05  # a table cell's text inset, left and right [in]


@dataclass
class _Table:
    """A table laid out for a width: wrapped cells, column widths and row heights in inches."""

    cells: list[list[str]]  # header first
    widths: list[float]
    heights: list[float]
    fontsize: float

    @property
    def height(self) -> float:
        return sum(self.heights)


def layout_table(renderer, header, rows, width: float, fontsize: float = 6.5) -> _Table:
    """Column widths by water filling (short columns keep their natural width, long ones share the rest
    and wrap), every cell wrapped to its column, each row as tall as its tallest cell."""
    grid = [list(map(str, header))] + [list(map(str, r)) for r in rows]
    pad = 2 * CELL_PAD
    slack = 0.02
    ncol = len(header)

    def natural(j):
        return (
            max(
                _text_width(renderer, ln, fontsize, "bold" if i == 0 else "normal")
                for i, r in enumerate(grid)
                for ln in r[j].split("\n")
            )
            + slack
        )

    need = [natural(j) + pad for j in range(ncol)]
    if sum(need) <= width:
        widths = [n * width / sum(need) for n in need]
    else:
        lo, hi = 0.0, width
        for _ in range(50):
            cap = (lo + hi) / 2
            lo, hi = (cap, hi) if sum(min(n, cap) for n in need) <= width else (lo, cap)
        widths = [min(n, lo) for n in need]
        spare = width - sum(widths)
        widths = [w + spare / ncol for w in widths]
    lh = _line_height(fontsize)
    cache = {}

    def lines(i, j, w):
        key = (i, j, round(w, 3))
        if key not in cache:
            cache[key] = wrap(renderer, grid[i][j], w - pad - slack, fontsize, "bold" if i == 0 else "normal")
        return cache[key]

    def height(ws):  # the table's lines, then (fewer wrapped cells) all cells' lines
        per = [[len(lines(i, j, w)) for j, w in enumerate(ws)] for i in range(len(grid))]
        return sum(map(max, per)), sum(map(sum, per))

    # then move width from column to column while that saves lines (the table gets shorter)
    best = height(widths)
    for _ in range(100):
        moves = [
            (height(t), t)
            for step in (0.04, 0.1, 0.2, 0.4)
            for a in range(ncol)
            for b in range(ncol)
            if a != b and widths[a] > step + 0.1
            for t in [[w - step if k == a else w + step if k == b else w for k, w in enumerate(widths)]]
        ]
        h, t = min(moves, key=lambda m: m[0]) if moves else (best, widths)
        if h >= best:
            break
        best, widths = h, t
    cells, heights = [], []
    for i in range(len(grid)):
        wrapped = [lines(i, j, w) for j, w in enumerate(widths)]
        cells.append(["\n".join(w) for w in wrapped])
        heights.append(max(len(w) for w in wrapped) * lh + 0.55 * fontsize / 72)
    return _Table(cells, widths, heights, fontsize)


def draw_table(fig, table: _Table, left: float, top: float):
    """Draw a laid-out table with its top-left corner at (left, top) inches from the page's bottom-left."""
    W, H = fig.get_size_inches()
    ax = fig.add_axes((left / W, (top - table.height) / H, sum(table.widths) / W, table.height / H))
    ax.set_axis_off()
    t = ax.table(
        cellText=table.cells[1:],
        colLabels=table.cells[0],
        cellLoc="left",
        colLoc="left",
        colWidths=[w / sum(table.widths) for w in table.widths],
        bbox=[0, 0, 1, 1],
    )
    t.auto_set_font_size(False)
    t.set_fontsize(table.fontsize)
    for (row, col), cell in t.get_celld().items():
        cell.set_height(table.heights[row] / table.height)
        cell.PAD = CELL_PAD / table.widths[col]  # the same inset in every column
        cell.set_linewidth(0.3)
        cell.get_text().set_linespacing(LINESPACING)
        if row == 0:
            cell.set_text_props(weight="bold")
            cell.set_facecolor("0.93")
    return ax


class _Page:
    """Page 1's layout: a cursor moving down the page from the top margin."""

    def __init__(self):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.fig = Figure(figsize=A4)
        self.renderer = FigureCanvasAgg(self.fig).get_renderer()
        self.width = A4[0] - 2 * MARGIN
        self.y = A4[1] - TOP

    def paragraph_height(self, text, fontsize, weight="normal", width=None) -> float:
        return len(wrap(self.renderer, text, width or self.width, fontsize, weight)) * _line_height(fontsize)

    def text(self, text, fontsize, weight="normal", *, x=MARGIN, width=None, top=None, gap=0.06) -> float:
        lines = wrap(self.renderer, text, width or self.width, fontsize, weight)
        y = self.y if top is None else top
        self.fig.text(
            x / A4[0],
            y / A4[1],
            "\n".join(lines),
            fontsize=fontsize,
            weight=weight,
            va="top",
            ha="left",
            linespacing=LINESPACING,
        )
        h = len(lines) * _line_height(fontsize)
        if top is None:
            self.y -= h + gap
        return h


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

    page = _Page()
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
    heading_h = _line_height(HEADING) + 0.06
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

"""The report's own plots: error against simulated time, and the dam break's stability map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sphpy.validation import CASES, read_log, stability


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

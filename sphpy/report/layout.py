"""Page layout for the PDF, in inches: text measured with the figure's renderer and wrapped to fit,
and tables whose columns share the page's width."""

from __future__ import annotations

from dataclasses import dataclass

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


def line_height(fontsize: float) -> float:
    return fontsize * LINESPACING / 72


CELL_PAD = 0.05  # a table cell's text inset, left and right [in]


@dataclass
class Table:
    """A table laid out for a width: wrapped cells, column widths and row heights in inches."""

    cells: list[list[str]]  # header first
    widths: list[float]
    heights: list[float]
    fontsize: float

    @property
    def height(self) -> float:
        return sum(self.heights)


def layout_table(renderer, header, rows, width: float, fontsize: float = 6.5) -> Table:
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
    lh = line_height(fontsize)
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
    return Table(cells, widths, heights, fontsize)


def draw_table(fig, table: Table, left: float, top: float):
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


class Page:
    """Page 1's layout: a cursor moving down the page from the top margin."""

    def __init__(self):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.fig = Figure(figsize=A4)
        self.renderer = FigureCanvasAgg(self.fig).get_renderer()
        self.width = A4[0] - 2 * MARGIN
        self.y = A4[1] - TOP

    def paragraph_height(self, text, fontsize, weight="normal", width=None) -> float:
        return len(wrap(self.renderer, text, width or self.width, fontsize, weight)) * line_height(fontsize)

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
        h = len(lines) * line_height(fontsize)
        if top is None:
            self.y -= h + gap
        return h

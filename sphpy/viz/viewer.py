"""The course's viewer: a window that steps and redraws, driven by the course's keys.

    sphpy view dam-break

Ten solver steps per redraw, as the course's update(). The window is sized
like the course's kViewScale: `scale` pixels per grid cell (cells are 2h
wide; the course scene's 48 x 32 cells at 15 px make 720 x 480). Keys:

    P  pause / resume        S  save a screenshot (PNG, in the current directory)
    V  velocities on / off   G  grid on / off
    H  help on / off         Q  quit

The key handling lives in Viewer, which works on any matplotlib figure (the
tests drive it with synthetic key events on an Agg figure); show() opens
the window with an interactive backend.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import matplotlib

from sphpy.viz import render

STEPS_PER_REDRAW = 10
DEFAULT_SCALE = 15
KEYS = {"p": "pause", "s": "screenshot", "v": "velocities", "g": "grid", "h": "help", "q": "quit"}
HELP = "P pause   S screenshot   V velocities   G grid   H help   Q quit"
#: Interactive backends to try, in order, when MPLBACKEND does not name one.
GUI_BACKENDS = (
    ("MacOSX", "QtAgg", "TkAgg", "GTK4Agg", "GTK3Agg", "WXAgg")
    if sys.platform == "darwin"
    else ("QtAgg", "TkAgg", "GTK4Agg", "GTK3Agg", "WXAgg")
)


class NoDisplay(RuntimeError):
    """No window can be opened here (no display, or no interactive matplotlib backend)."""


class Viewer:
    """Steps a simulation and redraws its Renderer; handles the course's keys.

    sim: a sphpy.Simulation; renderer: a sphpy.viz.render.Renderer drawing into
    the figure to watch; name: used in screenshot file names; directory:
    where screenshots go; max_redraws: quit after this many redraws (None:
    run until Q or the window closes); on_quit: called to close the window.
    """

    def __init__(
        self,
        sim,
        renderer: render.Renderer,
        *,
        name: str = "scene",
        directory: str | Path = ".",
        steps_per_redraw: int = STEPS_PER_REDRAW,
        max_redraws: int | None = None,
        on_quit=None,
    ):
        self.sim, self.renderer, self.name = sim, renderer, name
        self.directory = Path(directory)
        self.steps_per_redraw = steps_per_redraw
        self.max_redraws = max_redraws
        self.paused = False
        self.redraws = 0
        self.screenshots: list[Path] = []
        self.closed = False
        self.canvas_size: tuple[int, int] | None = None  # as the window drew it, at the first redraw
        self._on_quit = on_quit
        fig = renderer.figure
        self._help = fig.text(
            0.01,
            0.01,
            HELP,
            fontsize=10,
            ha="left",
            va="bottom",
            visible=False,
            bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.6"},
        )
        fig.canvas.mpl_connect("key_press_event", self.on_key)
        renderer.update_from(sim)

    @property
    def show_help(self) -> bool:
        return self._help.get_visible()

    def on_key(self, event) -> None:
        """matplotlib key_press_event handler."""
        if event.key:
            self.handle(event.key)

    def handle(self, key: str) -> str | None:
        """Act on one key ("p", "P", ...); returns the action's name, or None for other keys."""
        action = KEYS.get(key.lower())
        if action == "pause":
            self.paused = not self.paused
        elif action == "screenshot":
            self.screenshot()
        elif action == "velocities":
            self.renderer.show_velocities = not self.renderer.show_velocities
            self.renderer.update_from(self.sim)  # draw the segments of the state on screen now
        elif action == "grid":
            self.renderer.show_grid = not self.renderer.show_grid
        elif action == "help":
            self._help.set_visible(not self._help.get_visible())
            if self._help.get_visible():
                print(HELP)
        elif action == "quit":
            self.quit()
        if action is not None and action != "quit":
            self.renderer.figure.canvas.draw_idle()
        return action

    def screenshot(self) -> Path:
        """Save the current frame as <name>_<steps>.png in the directory (the course's key S)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / f"{self.name}_{self.sim.steps:08d}.png"
        self.renderer.figure.savefig(path, dpi=render.DPI)
        self.screenshots.append(path)
        return path

    def advance(self) -> None:
        """One redraw: ten solver steps (unless paused), then the new state on screen."""
        if self.closed:
            return
        if self.canvas_size is None:
            self.canvas_size = tuple(self.renderer.figure.canvas.get_width_height())
        if not self.paused:
            self.sim.step(self.steps_per_redraw)
            self.renderer.update_from(self.sim)
            self.redraws += 1
            self.renderer.figure.canvas.draw_idle()
        if self.max_redraws is not None and self.redraws >= self.max_redraws:
            self.quit()

    def quit(self) -> None:
        self.closed = True
        if self._on_quit is not None:
            self._on_quit()


def window_width(domain, h: float, scale: int) -> int:
    """Pixel width of the domain in the window: scale pixels per grid cell of 2h."""
    (x0, _), (x1, _) = domain
    return math.ceil((x1 - x0) / (2 * h)) * scale


def display_available() -> bool:
    """Whether a window can be shown: a display on X11/Wayland; assumed on macOS and Windows."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _interactive_pyplot():
    """pyplot on an interactive backend, or NoDisplay saying why not."""
    if not display_available():
        raise NoDisplay("no display (DISPLAY is not set); `sphpy run` writes frames without one")
    import matplotlib.pyplot as plt
    from matplotlib.backends import BackendFilter, backend_registry

    interactive = {b.lower() for b in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}
    wanted = os.environ.get("MPLBACKEND")
    if wanted and wanted.lower() not in interactive:
        raise NoDisplay(f"MPLBACKEND = {wanted} is not an interactive matplotlib backend")
    errors = []
    for name in [wanted] if wanted else GUI_BACKENDS:
        try:
            plt.switch_backend(name)
            return plt
        except (ImportError, RuntimeError) as err:
            errors.append(f"{name}: {err}")
    raise NoDisplay("no interactive matplotlib backend works here (" + "; ".join(errors) + ")")


def show(
    scene,
    *,
    scale: int = DEFAULT_SCALE,
    color: str | None = None,
    frames: int | None = None,
    threads: int = 0,
    directory: str | Path = ".",
) -> Viewer:
    """Open the window for a scene and run until Q, the window closes, or `frames` redraws.

    Raises NoDisplay when no window can be opened.
    """
    plt = _interactive_pyplot()
    sim = scene.build(threads=threads)
    removed = {
        k: [key for key in v if key.lower() not in KEYS]
        for k, v in matplotlib.rcParams.items()
        if k.startswith("keymap.")
    }
    with matplotlib.rc_context({"toolbar": "None", **removed}):  # the course's keys, not matplotlib's
        fig = plt.figure(num=f"sphpy view {scene.name}")
        renderer = render.for_simulation(
            sim,
            title=scene.name,
            color=color or scene.output.color,
            width=window_width(sim.domain, sim.params.h, scale),
            figure=fig,
        )
        viewer = Viewer(
            sim, renderer, name=scene.name, directory=directory, max_redraws=frames, on_quit=lambda: plt.close(fig)
        )
        fig.canvas.mpl_connect("close_event", lambda _event: setattr(viewer, "closed", True))
        timer = fig.canvas.new_timer(interval=1)
        timer.add_callback(viewer.advance)
        timer.start()
        plt.show()
        timer.stop()
    return viewer

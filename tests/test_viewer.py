"""The course's viewer: its keys on a figure without a display, and its window under Xvfb."""

import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import unexpected_warnings
from matplotlib.backend_bases import KeyEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from sphpy import scenes as S
from sphpy.viz import render, viewer


@pytest.fixture
def view(tmp_path):
    """A Viewer of the course scene on an Agg figure: (viewer, figure, quit calls)."""
    sim = S.load("course").build()
    fig = Figure()
    FigureCanvasAgg(fig)
    r = render.for_simulation(
        sim, title="course", figure=fig, width=viewer.window_width(sim.domain, sim.params.h, viewer.DEFAULT_SCALE)
    )
    quits = []
    v = viewer.Viewer(sim, r, name="course", directory=tmp_path, on_quit=lambda: quits.append(1))
    return v, fig, quits


def press(fig, key):
    fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", fig.canvas, key))


def test_window_is_sized_like_kviewscale(view):
    v, fig, _ = view
    # the course scene: 48 x 32 grid cells of 2h = 1 m at 15 px each, under the title strip
    assert v.renderer.domain_px == (720, 480)
    assert fig.canvas.get_width_height() == (720, 480 + render.TITLE_PX)


def test_each_redraw_runs_ten_solver_steps(view):
    v, _, _ = view
    v.advance()
    v.advance()
    assert v.sim.steps == 20 and v.redraws == 2
    np.testing.assert_array_equal(v.renderer._fluid.get_offsets(), v.sim.positions[: v.sim.n_fluid])


def test_p_pauses_and_resumes(view):
    v, fig, _ = view
    press(fig, "p")
    v.advance()
    assert v.paused and v.sim.steps == 0
    press(fig, "P")  # either case, as the course's glut keys
    v.advance()
    assert not v.paused and v.sim.steps == 10


def test_v_and_g_toggle_velocities_and_grid(view):
    v, fig, _ = view
    assert not v.renderer.show_velocities and not v.renderer.show_grid
    press(fig, "v")
    press(fig, "g")
    assert v.renderer.show_velocities and v.renderer.show_grid
    press(fig, "V")
    press(fig, "G")
    assert not v.renderer.show_velocities and not v.renderer.show_grid


def test_s_saves_a_screenshot_of_the_frame(view, tmp_path):
    v, fig, _ = view
    v.advance()
    press(fig, "s")
    (shot,) = v.screenshots
    assert shot.parent == tmp_path and shot.name == "course_00000010.png"
    with Image.open(shot) as image:
        assert image.size == fig.canvas.get_width_height()


def test_h_toggles_help_and_prints_the_keys(view, capsys):
    v, fig, _ = view
    press(fig, "h")
    assert v.show_help and "P pause" in capsys.readouterr().out
    press(fig, "h")
    assert not v.show_help


def test_q_quits_and_other_keys_do_nothing(view):
    v, fig, quits = view
    assert v.handle("x") is None and v.handle("shift") is None
    assert not quits and not v.paused
    press(fig, "q")
    assert quits == [1] and v.closed
    v.advance()
    assert v.sim.steps == 0  # a closed viewer steps no more


def test_max_redraws_quits(view):
    v, _, quits = view
    v.max_redraws = 3
    for _ in range(5):
        v.advance()
    assert v.redraws == 3 and quits == [1]


def test_view_without_a_display_says_so_in_one_line(monkeypatch, cli):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    code, out, err = cli("view", "course")
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [
        "sphpy: error: view: no display (DISPLAY is not set); `sphpy run` writes frames without one"
    ]


#: CI (CI=true, as .ci/run sets it) must run the window tests: there a missing Xvfb fails them.
IN_CI = os.environ.get("CI") == "true"


@pytest.fixture(scope="module")
def xvfb_display():
    """A virtual X display for this module's window tests: its DISPLAY value (":N")."""
    if shutil.which("Xvfb") is None:
        if IN_CI:
            pytest.fail("Xvfb is not installed, and CI must run the window tests (.ci/run installs it)")
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    xvfb = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    try:
        with os.fdopen(read) as f:
            display = f.readline().strip()  # Xvfb writes its display number once it is ready
        assert display, "Xvfb did not start"
        yield f":{display}"
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=30)


def _view(display, cwd, *argv):
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"} | {"DISPLAY": display}
    proc = subprocess.run(
        [sys.executable, "-m", "sphpy", "view", *argv], env=env, cwd=cwd, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert not unexpected_warnings(proc.stderr), proc.stderr
    return proc.stdout


def test_view_opens_a_window_under_xvfb(tmp_path, xvfb_display):
    out = _view(xvfb_display, tmp_path, "course", "--frames", "5")
    assert out.startswith("view course: 5 redraws, 50 steps to t = 0.025 s, window 720 x 512 px"), out


def test_view_options_reach_the_window_under_xvfb(tmp_path, xvfb_display):
    """--scale 10 makes the course's 32 cells 320 px high, 352 with the toolbar's 32 (at 15 px:
    480 + 32 = 512; the width has the toolbar's minimum, so it is not checked); --set dt=1e-4
    makes ten steps per redraw 1 ms; --color and --threads are accepted by the window's run."""
    out = _view(
        xvfb_display,
        tmp_path,
        "course",
        "--frames",
        "2",
        "--scale",
        "10",
        "--set",
        "dt=1e-4",
        "--color",
        "pressure",
        "--threads",
        "1",
    )
    assert re.match(r"view course: 2 redraws, 20 steps to t = 0\.002 s, window \d+ x 352 px", out), out


def test_view_passes_scale_color_threads_and_overrides_to_the_window(monkeypatch, cli):
    """Without a display: what `sphpy view` hands to viewer.show, option by option."""
    seen = {}

    class Shown:
        redraws, screenshots, canvas_size = 0, [], (1, 1)

    def show(scene, **kwargs):
        seen.update(kwargs, nu=scene.params.nu)
        shown = Shown()
        shown.sim = scene.build(threads=1)
        return shown

    monkeypatch.setattr(viewer, "show", show)
    code, out, err = cli("view", "course", "--scale", "7", "--color", "speed", "--threads", "2", "--set", "nu=0.25")
    assert code == 0 and not unexpected_warnings(err), err
    assert seen == {"scale": 7, "color": "speed", "frames": None, "threads": 2, "nu": 0.25}
    assert out.startswith("view course: 0 redraws, 0 steps")


def test_view_with_a_non_interactive_backend_says_so_in_one_line(monkeypatch, cli):
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setenv("MPLBACKEND", "agg")
    code, out, err = cli("view", "course")
    assert code == 2 and out == ""
    assert err.strip().splitlines() == ["sphpy: error: view: MPLBACKEND = agg is not an interactive matplotlib backend"]

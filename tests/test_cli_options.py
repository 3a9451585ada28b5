"""Command-line options and exit codes that tests/test_cli.py does not reach, each with its outcome.

--version; run --grid, --velocities, --width, --until, --color; exit code 1
(an output cannot be written) and 130 (interrupted); report --scene, --dask,
--no-stability. Runs are the course scene's first frames (one solver thread).
"""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomllib
from conftest import COURSE_DT_WARNING, unexpected_warnings
from PIL import Image

import sphpy
from sphpy import io as runner
from sphpy.validation import study

ROOT = Path(__file__).resolve().parents[1]
THREADS = ("--threads", "1")


def test_version_prints_the_package_version_from_pyproject(cli):
    code, out, err = cli("--version")
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert (code, out, err) == (0, f"sphpy {version}\n", "")
    assert sphpy.__version__ == version


def course_frames(tmp_path, cli, name, *options):
    """Two frames of the course scene with the options: (the last frame as an RGB array, the state)."""
    out = tmp_path / name
    code, _, err = cli("run", "course", "--frames", 2, "--out", out, "--quiet", *THREADS, *options)
    assert code == 0, err
    frame = np.asarray(Image.open(out / "frames" / "frame_00001.png").convert("RGB"), dtype=np.int16)
    return frame, runner.load_state(out / "state.npz")


@pytest.fixture
def plain(tmp_path, cli):
    return course_frames(tmp_path, cli, "plain")


@pytest.mark.parametrize("option, share", [("--grid", 0.01), ("--velocities", 0.002)])
def test_drawing_options_change_the_frame_but_not_the_simulation(tmp_path, cli, plain, option, share):
    """--grid draws the neighbour grid's lines (measured: 2.5 % of the pixels change), --velocities a
    segment per particle (0.5 % at t = 5 ms, the block falling at 5 cm/s): at least 2/5 of that
    changes, and the state is the same bit for bit (drawing never touches the solver)."""
    frame, state = course_frames(tmp_path, cli, option.strip("-"), option)
    assert frame.shape == plain[0].shape
    changed = np.any(frame != plain[0], axis=2)
    assert changed.mean() > share, changed.mean()
    assert np.array_equal(state["positions"], plain[1]["positions"])


def test_color_pressure_adds_a_colour_bar_and_recolours_the_fluid(tmp_path, cli, plain):
    """--color pressure: the frame grows by its colour bar (1056 px against 960) and the fluid's
    pixels change colour; the state is the same bit for bit."""
    frame, state = course_frames(tmp_path, cli, "pressure", "--color", "pressure")
    assert frame.shape[0] == plain[0].shape[0] and frame.shape[1] > plain[0].shape[1]
    fluid = np.any(plain[0] != 255, axis=2)  # the plain frame's non-white pixels: the block
    left = frame[:, : plain[0].shape[1]]
    assert np.mean(np.any(left[fluid] != plain[0][fluid], axis=1)) > 0.5
    assert np.array_equal(state["positions"], plain[1]["positions"])


def test_grid_lines_lie_on_the_cell_edges(tmp_path, cli, plain):
    """The course's 48 x 32 m domain in cells of 2 h = 1 m: 48 columns, so the pixels --grid changes
    repeat every 1/48 of the domain's width; most changed pixel columns are near those lines."""
    frame, _ = course_frames(tmp_path, cli, "grid", "--grid")
    cols = np.flatnonzero(np.any(frame != plain[0], axis=2).sum(axis=0) > 0.5 * frame.shape[0] * 0.5)
    assert len(cols) >= 20  # full-height lines, not a few particles
    spacing = np.diff(cols)
    spacing = spacing[spacing > 2]  # one line may be two pixels wide
    assert np.ptp(spacing) <= 2, spacing  # evenly spaced


def test_width_sets_the_frame_width_in_pixels(tmp_path, cli, plain):
    """--width 480: frames 480 px wide (the default 960), the domain 480 x 32 / 48 = 320 px high
    under the 32 px title line (960: 640 + 32)."""
    frame, _ = course_frames(tmp_path, cli, "narrow", "--width", 480)
    assert frame.shape[:2] == (320 + 32, 480) and plain[0].shape[:2] == (640 + 32, 960)


def test_until_ends_the_run_at_that_time_with_its_frames(tmp_path, cli):
    """--until 0.01 at the course's dt (5e-4 s) and 10 steps per frame: 20 steps, frames at 0, 0.005, 0.01 s."""
    code, out, err = cli("run", "course", "--until", 0.01, "--out", tmp_path / "u", "--quiet", *THREADS)
    assert code == 0, err
    assert "20 steps to t = 0.01 s" in out
    state = runner.load_state(tmp_path / "u" / "state.npz")
    assert state["steps"] == 20 and state["time"] == pytest.approx(0.01, rel=1e-6)
    assert sorted(p.name for p in (tmp_path / "u" / "frames").iterdir()) == [f"frame_{k:05d}.png" for k in range(3)]


def test_an_output_that_cannot_be_written_exits_1_in_one_line(tmp_path, cli):
    """A file where the frames directory must go: the run stops, exit 1, one line naming the path."""
    out = tmp_path / "blocked"
    out.mkdir()
    (out / "frames").write_text("not a directory")
    code, stdout, err = cli("run", "course", "--frames", 2, "--out", out, "--quiet", *THREADS)
    assert code == 1 and stdout == ""
    lines = [line for line in err.strip().splitlines() if not COURSE_DT_WARNING.match(line)]
    assert len(lines) == 1 and lines[0] == f"sphpy: error: {out / 'frames'}: File exists", lines


def test_an_interrupted_run_exits_130_in_one_line(tmp_path):
    """SIGINT (Ctrl-C) once the run is stepping (its first log row written): exit 130 and
    one line "sphpy: interrupted by SIGINT; ...state.npz holds frame K and on", no traceback."""
    out = tmp_path / "long"
    argv = [sys.executable, "-m", "sphpy", "run", "dam-break", "--no-frames", "--quiet", "--out", str(out), *THREADS]
    # A shell's background job inherits SIGINT ignored, and so would the run: give it the default.
    default_sigint = lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)  # noqa: E731
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    with subprocess.Popen(argv, preexec_fn=default_sigint, cwd=tmp_path, **pipes) as proc:
        try:
            deadline = time.monotonic() + 300  # start-up and the first frame, on a loaded machine
            while not (out / "log.csv").exists() and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
            assert proc.poll() is None, "the run ended before it could be interrupted"
            assert (out / "log.csv").exists(), "the run did not start stepping within 300 s"
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert proc.returncode == 130, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("sphpy: interrupted by SIGINT; ") and "state.npz holds frame" in last, err
    assert "Traceback" not in err


def test_report_runs_on_dask_without_the_stability_runs_and_films_the_scene_given(tmp_path, cli):
    """report --quick --cases poiseuille --no-stability --dask ADDRESS --scene FILE: the study's
    runs (study.plan's six) on the dask scheduler at ADDRESS (its name in the output and measurements.json), no stability
    map or extreme cases, and video.mp4 filmed from FILE (the course scene to 0.1 s, a frame every 10
    steps of 5e-4 s: 21 frames, where the default dam break would give hundreds)."""
    distributed = pytest.importorskip("distributed")
    scene = tmp_path / "short.toml"
    scene.write_text((ROOT / "sphpy" / "scenes" / "course.toml").read_text().replace("until = 1.0", "until = 0.1"))
    out = tmp_path / "report"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as c:
        code, stdout, err = cli(
            "report", "--quick", "--cases", "poiseuille", "--no-stability", "--dask", c.scheduler_address,
            "--scene", scene, "--out", out,
        )  # fmt: skip
    assert code == 0, err
    runs = len(study.plan(["poiseuille"], quick=True))
    assert stdout.startswith(f"report: {runs} runs of 1 cases") and "dask" in stdout, stdout
    rows = study.read_csv(out / "results.csv")
    assert len(rows) == runs and {r["case"] for r in rows} == {"poiseuille"} and all(r["status"] == "ok" for r in rows)
    import json

    measured = json.loads((out / "measurements.json").read_text())
    assert "dask" in measured["executor"]
    assert measured["stability_map"] == measured["extremes"] == measured["clamp"] == []
    assert not (out / "stability_map.png").exists()
    import imageio.v2 as imageio

    reader = imageio.get_reader(out / "video.mp4", format="FFMPEG")
    assert reader.count_frames() == 21
    reader.close()


def test_report_with_an_unknown_scene_is_one_line_and_exit_2(tmp_path, cli):
    code, out, err = cli("report", "--quick", "--scene", "nope", "--out", tmp_path)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sphpy: error: nope") and not unexpected_warnings(err)
    assert not any(tmp_path.iterdir())  # nothing ran

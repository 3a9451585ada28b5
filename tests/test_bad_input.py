"""Bad input and silently accepted values (issue 16): each refused with one line naming it, before any work."""

import csv
import dataclasses
import re
import subprocess
import sys
import textwrap

import pytest
from test_scene import MINIMAL, write  # a 4 x 3 m tank holding a 1 x 1 m block (h = 0.1, eta = 0.1, dt = 2e-4)

import sphpy
from sphpy import scenes as S

THREADS = ("--threads", "1")


def refused(cli, tmp_path, *argv):
    """Run `sphpy run ARGV` into tmp_path/out: it must exit 2 with one line and leave no output; the line."""
    out = tmp_path / "out"
    args = ["run", *argv, *THREADS, "--quiet"]
    if "--out" not in argv:
        args += ["--out", out]
    code, stdout, stderr = cli(*args)
    lines = stderr.strip().splitlines()
    assert code == 2, stderr
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert lines[0].startswith("sphpy: error: ") and stdout == ""
    assert not out.exists()
    return lines[0]


def scene_error(text, overrides=(), tmp_path=None) -> str:
    with pytest.raises(S.SceneError) as info:
        S.loads(text, source="scene.toml", overrides=overrides).build()
    message = str(info.value)
    assert "\n" not in message
    return message


# --- 3: a scene file is a regular file of a few MB at most -----------------------------
def test_a_scene_that_is_not_a_regular_file_or_too_big_is_refused(tmp_path, cli):
    line = refused(cli, tmp_path, "/dev/zero")
    assert re.search(r"/dev/zero: not a regular file", line), line
    assert re.search(r": not a regular file", refused(cli, tmp_path, tmp_path))  # a directory
    big = tmp_path / "big.toml"
    big.write_bytes(MINIMAL.encode() + b"#" * 4 * 2**20)
    line = refused(cli, tmp_path, big)
    assert re.search(r"big\.toml: 4\.0 MB: a scene file is at most 4 MB", line), line


# --- 4: the memory a scene needs, against what the machine has ---------------------------
def test_a_scene_that_needs_more_memory_than_the_machine_has_is_refused(tmp_path, cli, monkeypatch):
    from sphpy.scenes import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 200e6)
    line = refused(cli, tmp_path, "course", "--set", "h=0.01")  # 2.56 million particles
    assert re.search(
        r"course: needs about 0\.\d+ GB of memory \(2\.56e\+06 particles, \d+ grid cells\) "
        r"but the machine has 0\.2 GB available",
        line,
    ), line
    assert (
        cli(
            "run",
            "course",
            "--set",
            "h=0.25",
            "--set",
            "dt=1e-4",
            "--frames",
            2,
            "--out",
            tmp_path / "ok",
            "--quiet",
            *THREADS,
        )[0]
        == 0
    )


def test_the_memory_estimate_covers_what_a_build_and_a_step_take(tmp_path):
    # A fresh interpreter, its peak resident size reset (clear_refs 5) just before the build.
    script = textwrap.dedent(
        """
        import sphpy
        from sphpy import scenes
        from sphpy.scenes import memory
        def status(key):
            return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(key))
        scene = scenes.loads('''
        [domain]
        min = [0.0, 0.0]
        max = [3.3, 3.3]
        [physics]
        h = 0.01
        dt = 1e-5
        [[fluid]]
        box = { min = [0.0, 0.0], max = [3.2, 3.2] }
        ''')
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        before = status("VmRSS:")
        sim = scene.build(threads=1)
        sim.step(2)
        print(memory.estimate(scene).bytes / (status("VmHWM:") - before), sim.n_fluid)
        """
    )
    result = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    ratio, n = result.stdout.split()
    assert int(n) == 320 * 320
    assert 1.0 <= float(ratio) < 1.5, ratio


def test_the_memory_estimate_counts_fluid_walls_and_grid_without_sampling():
    from sphpy.scenes import memory

    scene = S.load("hydrostatic")  # a box of fluid in a tank of boundary particles
    e = memory.estimate(scene)
    sim = scene.build(threads=1)
    assert e.n_fluid == sim.n_fluid
    assert sim.n_boundary <= e.n_boundary < 1.3 * sim.n_boundary
    assert e.cells == sim.core.resX() * sim.core.resY()


# --- 5: dt = 0 -------------------------------------------------------------------------
def test_a_zero_time_step_is_one_line_not_a_zero_division(tmp_path, cli):
    assert "physics.dt = 0: must be positive" in refused(cli, tmp_path, "course", "--set", "dt=0")
    assert "physics.dt = 0" in scene_error(MINIMAL.replace("dt = 2e-4", "dt = 0"))
    scene = S.load("course")
    zero = dataclasses.replace(scene, params=dataclasses.replace(scene.params, dt=0.0))
    with pytest.raises(ValueError, match=r"physics\.dt = 0\.0: must be positive"):
        zero.frame_times()


# --- 7: the number of frames is bounded ------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("--until", "1e12"), r"--until = 1e12: 2e\+14 frames"),
        (("--frames", "99999999999999"), r"--frames = 99999999999999: "),
        (("--until", "1e300"), r"--until = 1e300: 2e\+302 frames"),
    ],
)
def test_the_number_of_frames_is_bounded(tmp_path, cli, argv, message):
    line = refused(cli, tmp_path, "course", *argv)
    assert re.search(message, line) and "at most 1000000 frames" in line, line


# --- 16: a scene's name is a name, --out is a directory --------------------------------
@pytest.mark.parametrize("name", ["/tmp/elsewhere", "../../x", ".hidden", "", "a b", "x/y", "é" * 3, "n" * 101])
def test_a_scene_name_is_letters_digits_and_dot_dash_underscore(name):
    message = scene_error(f"name = {name!r}\n".replace("'", '"') + MINIMAL)
    assert message.startswith("scene.toml: name = "), message
    assert "letters, digits" in message


def test_a_scene_file_name_that_is_no_name_gives_a_clean_default(tmp_path):
    assert S.load(write(tmp_path, MINIMAL, name="my tank (v2).toml")).name == "my_tank__v2_"
    assert S.load(write(tmp_path, MINIMAL, name=".hidden.toml")).name == "hidden"


def test_an_empty_out_is_refused(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "frame_00000.png").write_bytes(b"mine")
    line = refused(cli, tmp_path, "course", "--out", "")
    assert '--out = "": ' in line, line
    assert (tmp_path / "frames" / "frame_00000.png").read_bytes() == b"mine"
    with pytest.raises(ValueError, match=r'^out = "": '):
        sphpy.run_scene(S.load("course"), "", frames=2)


# --- 20: values as the user typed them; a byte order mark --------------------------------
def test_values_are_echoed_as_given_not_after_float32(tmp_path, cli):
    line = refused(cli, tmp_path, "course", "--set", "rho0=1e39")
    assert "physics.rho0 = 1e+39: " in line and "inf" not in line, line
    line = refused(cli, tmp_path, "course", "--set", "dt=1e-300")
    assert "physics.dt = 1e-300: " in line, line
    message = scene_error(MINIMAL.replace("eta = 0.1", "eta = 0.1\nnu = -0.1"))
    assert "physics.nu = -0.1: " in message, message


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + MINIMAL.encode())
    assert S.load(path).params.h == 0.1
    assert S.loads("\ufeff" + MINIMAL).params.h == 0.1


# --- 21: run_scene's arguments -----------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"until": -1}, r"^until = -1: must be positive"),
        ({"until": True}, r"^until = true: "),
        ({"frames": 0}, r"^frames = 0: must be a whole number >= 1"),
        ({"frames": -3}, r"^frames = -3: must be a whole number >= 1"),
        ({"frames": 2.5}, r"^frames = 2\.5: must be a whole number >= 1"),
        ({"frames": 10**7}, r"^frames = 10000000: at most 1000000 frames"),
        ({"width": 0}, r"^width = 0: must be a whole number of pixels from 16 to 8192"),
        ({"width": 50000}, r"^width = 50000: must be a whole number of pixels from 16 to 8192"),
        ({"video_seconds": 0}, r"^video_seconds = 0: must be positive"),
        ({"checkpoint_every": -1}, r"^checkpoint_every = -1: must be positive"),
        ({"color": "red"}, r'^color = "red": unknown \(known: course'),
        ({"until": 1, "frames": 2}, r"^until = 1, frames = 2: give one or the other"),
    ],
)
def test_run_scene_refuses_bad_arguments_before_writing(tmp_path, kwargs, message):
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=message):
        sphpy.run_scene(S.load("course"), out, **kwargs)
    assert not out.exists()


def test_a_frame_taller_than_the_bound_is_refused_when_rendered(tmp_path):
    tall = S.loads(MINIMAL.replace("max = [4.0, 3.0]", "max = [1.0, 100.0]"))
    with pytest.raises(ValueError, match=r"^width = 960: the frame would be 960 x 96000 px"):
        sphpy.run_scene(tall, tmp_path / "out", frames=1)
    assert not (tmp_path / "out").exists()
    sphpy.run_scene(tall, tmp_path / "out", frames=1, write_frames=False)  # nothing drawn: no frame size


# --- 22: health checks off ---------------------------------------------------------------
def test_health_checks_off_are_said_once_at_start_and_in_the_log(tmp_path, cli):
    code, _, stderr = cli(
        "run", "course", "--set", "check_every=0", "--frames", 3, "--out", tmp_path, "--quiet", warns=True
    )
    assert code == 0
    warnings = [line for line in stderr.splitlines() if "health checks are off" in line]
    assert len(warnings) == 1 and warnings[0].startswith("sphpy: warning: check_every = 0: "), stderr
    with open(tmp_path / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and all("checkHealth" not in row["passes"] for row in rows)
    code, _, stderr = cli("run", "course", "--frames", 2, "--out", tmp_path / "on", "--quiet")
    assert "health checks" not in stderr
    with open(tmp_path / "on" / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and all("checkHealth" in row["passes"].split(";") for row in rows)


# --- 23: values accepted without a bound -------------------------------------------------
@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("dimension = 2.0\n" + MINIMAL, r"^scene\.toml: dimension = 2\.0: expected 2 or 3"),
        (MINIMAL + "[boundary]\nparticles = true\nsides = []\n", r"boundary\.sides = \[\]: .*at least one side"),
        (MINIMAL + "[output]\nfps = 1e-300\n", r"output\.fps = 1e-300: too small for float32"),
        (MINIMAL + "[output]\nfps = 1e-10\n", r"output\.fps = 1e-10: a frame every 5e\+13 steps"),
        (MINIMAL + "[output]\nsteps_per_frame = 3000000000\n", r"output\.steps_per_frame = 3000000000: must be <="),
    ],
)
def test_unbounded_scene_values_are_refused(text, message):
    with pytest.raises(S.SceneError) as info:
        scene = S.loads(text, source="scene.toml")
        scene.frame_times()
    assert re.search(message, str(info.value)), str(info.value)


def test_a_frame_wider_than_the_bound_is_refused(tmp_path, cli):
    line = refused(cli, tmp_path, "course", "--width", "50000")
    assert "--width = 50000: must be a whole number of pixels from 16 to 8192" in line, line
    assert "--width = 8: " in refused(cli, tmp_path, "course", "--width", "8")

"""A run's files under bad state files, failed writes, foreign resumes and bad input (in this process)."""

import csv
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sphpy import io as runner
from sphpy import scenes as S
from sphpy.io import files, loop
from sphpy.io.log import RunLog

THREADS = ("--threads", "1")
RUN = ("--no-frames", "--quiet", *THREADS)


def _run(cli, out, *args, frames=6):
    code, stdout, err = cli("run", "course", "--frames", frames, "--out", out, *RUN, *args)
    return code, stdout, err


def _state(path):
    s = runner.load_state(path)
    return {k: s[k] for k in ("positions", "velocities", "ids", "time", "steps")}


def _same(a, b):
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.fixture(scope="module")
def finished(tmp_path_factory, cli):
    """A 6-frame course run with a checkpoint at frame 2 or 3 (no frames)."""
    out = tmp_path_factory.mktemp("finished")
    code, _, err = _run(cli, out, "--checkpoint-every", 0.012)
    assert code == 0, err
    return out


def _corruptions(good: bytes):
    flipped = bytearray(good)
    for i in range(len(flipped) // 3, len(flipped) // 3 + 64):
        flipped[i] ^= 0xFF
    return {
        "truncated": good[: len(good) // 2],
        "byte-flipped": bytes(flipped),
        "empty": b"",
        "random bytes": np.random.default_rng(1).bytes(4096),
    }


@pytest.mark.parametrize("kind", ["truncated", "byte-flipped", "empty", "random bytes", "no ids"])
def test_a_corrupt_state_file_is_named_in_one_line_with_what_is_wrong(tmp_path, cli, finished, kind):
    good = (finished / "state.npz").read_bytes()
    bad = tmp_path / "state.npz"
    if kind == "no ids":
        with np.load(finished / "state.npz") as npz:
            np.savez(bad, **{k: npz[k] for k in npz.files if k != "ids"})
    else:
        bad.write_bytes(_corruptions(good)[kind])
    with pytest.raises(runner.StateFileError, match="state.npz: "):
        runner.load_state(bad)
    code, _, err = cli("run", "course", "--frames", 9, "--resume", tmp_path, *RUN)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and str(bad) in lines[0] and "Traceback" not in err, err
    assert ("no ids" in lines[0]) if kind == "no ids" else ("not a readable state file" in lines[0])


def test_a_corrupt_state_npz_beside_a_good_checkpoint_resumes_from_the_checkpoint_and_says_so(tmp_path, cli, finished):
    code, _, err = _run(cli, tmp_path / "straight", frames=9)
    assert code == 0, err
    broken = tmp_path / "broken"
    code, _, err = _run(cli, broken, "--checkpoint-every", 0.012)
    assert code == 0, err
    (broken / "state.npz").write_bytes((broken / "state.npz").read_bytes()[:500])
    code, _, err = cli("run", "course", "--frames", 9, "--resume", broken, *RUN, warns=True)
    assert code == 0, err
    assert "state.npz: not a readable state file" in err and "resuming from checkpoint.npz" in err
    _same(_state(tmp_path / "straight" / "state.npz"), _state(broken / "state.npz"))


def test_a_state_with_nan_positions_is_refused_at_load_and_no_last_good_state_holds_nan(tmp_path, cli, finished):
    with np.load(finished / "state.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["positions"] = arrays["positions"].copy()
    arrays["positions"][7, 1] = np.nan
    np.savez(tmp_path / "state.npz", **arrays)
    code, _, err = cli("run", "course", "--frames", 9, "--resume", tmp_path, *RUN)
    assert code == 2 and "positions not finite (row 7" in err, err
    assert not (tmp_path / "state_last_good.npz").exists()


def test_a_resume_from_another_scenes_state_is_refused(tmp_path, cli, finished):
    other = tmp_path / "drop"
    code, _, err = cli("run", "drop", "--frames", 3, "--out", other, *RUN)
    assert code == 0, err
    # course's state into drop's directory: the log there is another scene's
    code, _, err = cli("run", "course", "--frames", 9, "--resume", finished, "--out", other, *RUN)
    assert code == 2 and "holds a run of another scene" in err, err
    # SCENE names another scene than the state's
    code, _, err = cli("run", "drop", "--frames", 9, "--resume", finished, *RUN)
    assert code == 2 and "holds a run of scene 'course'" in err, err
    # through the API: course's state into a course with another particle count
    state = runner.load_state(finished / "state.npz")
    scene = S.load("course", ["nu=0.05"])
    with pytest.raises(ValueError, match="another scene"):
        runner.run(scene, tmp_path / "x", frames=9, write_frames=False, resume=state, threads=1)
    assert not (tmp_path / "x").exists()


def test_a_resume_with_another_particle_count_is_refused(tmp_path, finished):
    state = runner.load_state(finished / "state.npz")
    state["positions"] = state["positions"][:-3]
    state["velocities"] = state["velocities"][:-3]
    with pytest.raises(ValueError, match="particles, scene 'course' has"):
        runner.run(S.load("course"), tmp_path, frames=9, write_frames=False, resume=state, threads=1)


def test_bad_input_deletes_nothing_of_the_previous_run(tmp_path, cli):
    code, _, err = cli("run", "course", "--frames", 3, "--out", tmp_path, "--quiet", "--width", 64, *THREADS)
    assert code == 0, err
    mine = tmp_path / "frames" / "frame_notes.png"  # not a file a run writes
    mine.write_bytes(b"mine")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(ValueError, match='color = "red"'):
        runner.run(S.load("course"), tmp_path, frames=3, color="red", threads=1)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    code, _, err = cli("run", "course", "--frames", 2, "--out", tmp_path, "--quiet", "--width", 64, *THREADS)
    assert code == 0, err
    assert mine.read_bytes() == b"mine" and not (tmp_path / "frames" / "frame_00002.png").exists()


def test_a_resumed_run_reports_the_throughput_of_its_own_steps(tmp_path, finished):
    state = runner.load_state(finished / "checkpoint.npz")
    result = runner.run(S.load("course"), tmp_path, frames=9, write_frames=False, resume=state, threads=1)
    assert result.steps == 80 - state["steps"]
    assert "M fluid-particle-steps/s" in result.summary()
    assert result.summary().startswith(f"course: {80 - state['steps']} steps")


@pytest.mark.parametrize("dt", [5e-4, "adaptive"])
def test_stepping_in_chunks_takes_the_same_steps_as_one_call(tmp_path, monkeypatch, dt):
    scene = S.load("course", [f"dt={dt!r}" if dt == "adaptive" else f"dt={dt}"])
    one = scene.build(threads=1)
    times = scene.frame_times(frames=5)
    for t in times:  # the loop as it was: one call per frame
        if scene.steps_per_frame() is None:
            one.run(until=float(t))
        elif t > 0:
            one.step(scene.steps_per_frame())
    monkeypatch.setattr(loop, "CHUNK_SECONDS", 1e-9)  # chunks of one step
    runner.run(scene, tmp_path, frames=5, write_frames=False, threads=1)
    got = _state(tmp_path / "state.npz")
    assert got["steps"] == one.steps
    _same({k: got[k] for k in ("positions", "velocities", "ids")}, one.get_state())


def test_a_failed_write_leaves_neither_the_file_nor_its_temporary(tmp_path):
    target = tmp_path / "frame_00001.png"
    with pytest.raises(files.WriteFailed) as caught, files.replacing(target) as tmp:
        tmp.write_bytes(b"half a frame")
        raise OSError(28, "No space left on device")
    assert caught.value.filename == str(target) and "No space left" in str(caught.value)
    assert list(tmp_path.iterdir()) == []


def test_a_log_row_that_fails_to_write_is_undone(tmp_path, monkeypatch):
    sim = S.load("course").build(threads=1)
    log = RunLog(tmp_path / "log.csv", sim, reference=False, earlier=[])
    log.write({"frame": 0, "time": 0.0})
    size = os.path.getsize(tmp_path / "log.csv")
    real = os.write
    monkeypatch.setattr(os, "write", lambda fd, data: real(fd, data[:5]))  # a disk that fills mid-row
    with pytest.raises(files.WriteFailed, match="log.csv"):
        log.write({"frame": 1, "time": 0.1})
    monkeypatch.setattr(os, "write", real)
    log.close()
    assert os.path.getsize(tmp_path / "log.csv") == size
    with open(tmp_path / "log.csv", newline="") as fh:
        assert [r["frame"] for r in csv.DictReader(fh)] == ["0"]


def test_a_run_refuses_a_directory_another_run_holds(tmp_path):
    lock = files.DirectoryLock(tmp_path)
    try:
        with pytest.raises(files.RunDirectoryBusy, match=f"pid {os.getpid()}"):
            runner.run(S.load("course"), tmp_path, frames=2, write_frames=False, threads=1)
    finally:
        lock.release()
    runner.run(S.load("course"), tmp_path, frames=2, write_frames=False, threads=1)
    assert zipfile.is_zipfile(tmp_path / "state.npz")


def test_a_video_is_encoded_under_a_temporary_name_and_renamed_when_closed(tmp_path):
    from sphpy.io.video import VideoWriter

    writer = VideoWriter(tmp_path / "video.mp4", n_frames=2)
    writer.add(0, np.zeros((16, 16, 3), np.uint8))
    assert not (tmp_path / "video.mp4").exists()  # a killed run leaves no half video under its name
    writer.close()
    assert (tmp_path / "video.mp4").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["video.mp4"]


def test_a_state_file_of_the_core_before_the_split_resumes_as_a_straight_run(tmp_path, cli):
    """tests/golden/course-state-before.npz is the course scene's state.npz at frame 2 (20 steps),
    written by the build before the core was split and before state files carried a scene_id:
    it still loads, and a run resumed from it ends where a straight run of today's build ends."""
    old = runner.load_state(Path(__file__).parent / "golden" / "course-state-before.npz")
    assert (old["frame"], old["steps"]) == (2, 20)
    resumed = tmp_path / "resumed"
    resumed.mkdir()
    shutil.copy(Path(__file__).parent / "golden" / "course-state-before.npz", resumed / "state.npz")
    code, _, err = cli("run", "course", "--frames", 6, "--resume", resumed, *RUN, warns=True)
    assert code == 0, err
    code, _, err = _run(cli, tmp_path / "straight")
    assert code == 0, err
    _same(_state(tmp_path / "straight" / "state.npz"), _state(resumed / "state.npz"))

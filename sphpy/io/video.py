"""H.264 video of a run's frames, through imageio and the ffmpeg binary that
PyPI's imageio-ffmpeg ships (no system ffmpeg needed).

The video plays at 30 frames per second and lasts at most a minute: a run
with more frames than that keeps every k-th frame (k = stride(n_frames)).
Frames must have even width and height (yuv420p halves both for colour);
sphpy.viz.render makes them so. The video is encoded to a temporary
(.video.tmp.mp4) and renamed to its name when closed: a killed run leaves
no half video (an .mp4 cut short has no index and does not play).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from sphpy.io.files import failed, temporary

FPS = 30
MAX_SECONDS = 60


def stride(n_frames: int, *, fps: int = FPS, max_seconds: float = MAX_SECONDS) -> int:
    """Keep every stride-th frame so that n_frames last at most max_seconds at fps."""
    return max(1, math.ceil(n_frames / (fps * max_seconds)))


def kept_frames(n_frames: int, *, fps: int = FPS, max_seconds: float = MAX_SECONDS) -> int:
    """How many of n_frames the video holds."""
    return math.ceil(n_frames / stride(n_frames, fps=fps, max_seconds=max_seconds))


class VideoWriter:
    """Appends frames (H, W, 3) uint8 to an H.264 (libx264, yuv420p) .mp4 file.

    n_frames: how many frames the run will offer, which sets the stride.
    """

    def __init__(self, path: str | Path, *, n_frames: int, fps: int = FPS, max_seconds: float = MAX_SECONDS):
        self.path = Path(path)
        self._tmp = temporary(self.path)
        self.stride = stride(n_frames, fps=fps, max_seconds=max_seconds)
        self.written = 0
        # macro_block_size=2: frames are already even, so imageio must not
        # resize them to multiples of 16 (it would, and warn).
        self._writer = imageio.get_writer(
            self._tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=["-movflags", "+faststart"],
        )

    def add(self, index: int, frame: np.ndarray) -> None:
        """Offer frame number `index` (0, 1, ...); it is kept if index is a multiple of the stride."""
        if index % self.stride:
            return
        h, w = frame.shape[:2]
        if h % 2 or w % 2:
            raise ValueError(f"frame {index}: {w} x {h} pixels; H.264 (yuv420p) needs an even width and height")
        try:
            self._writer.append_data(frame)
        except (OSError, RuntimeError) as err:  # ffmpeg gone: a full disk, a broken pipe
            self._abandon()
            raise failed(self.path, err) from err
        self.written += 1

    def close(self) -> None:
        """Finish the file and rename it to its name."""
        if self._writer is None:
            return
        try:
            self._writer.close()
            os.replace(self._tmp, self.path)
        except (OSError, RuntimeError) as err:
            self._abandon()
            raise failed(self.path, err) from err
        self._writer = None

    def _abandon(self) -> None:
        writer, self._writer = self._writer, None
        try:
            if writer is not None:
                writer.close()
        except (OSError, RuntimeError):
            pass
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

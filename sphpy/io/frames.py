"""Frames of a run: one rendered image per frame, written as PNG files and offered to the video.

matplotlib (through sphpy.viz.render) and imageio are imported only when a
run draws something.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from sphpy.io.files import clear_numbered, numbered, replacing


def save_png(path: Path, image: np.ndarray) -> None:
    """Write a PNG whole or not at all (a temporary renamed in)."""
    from PIL import Image

    with replacing(path) as tmp:
        # zlib level 1: a quarter of the default level's time for a few percent more bytes
        Image.fromarray(image).save(tmp, format="PNG", compress_level=1)


def load_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


class Frames:
    """Renders each frame once and hands the image to frames/frame_NNNNN.png and to video.mp4.

    first: the first frame of this run (a resumed run keeps the PNG files
    before it, and its video starts again from them). Making one checks the
    options and writes nothing; start() clears the stale frames and opens the video.
    """

    def __init__(
        self,
        sim,
        out: Path,
        *,
        first: int,
        png: bool,
        video: bool,
        n_frames: int,
        video_seconds: float,
        **render_options,
    ):
        self.dir = out / "frames"
        self.png = png
        self.renderer = None
        if png or video:
            from sphpy.viz import render

            self.renderer = render.for_simulation(sim, **render_options)
        self.first, self.video = first, None
        self._video_args = (out / "video.mp4", n_frames, video_seconds) if video else None
        if video:
            for k in range(first):  # a resumed video starts again from the earlier run's frames
                png_k = numbered(self.dir, "frame", k, "png")
                if not png_k.is_file():
                    raise ValueError(
                        f"--video with resume: the earlier frame {png_k} is missing (it was run without frames)"
                    )

    def start(self) -> None:
        """Clear a previous run's frames from `first` on and open the video."""
        clear_numbered(self.dir, "frame", "png", keep_below=self.first)
        if self.png:
            self.dir.mkdir(exist_ok=True)
        if self._video_args is not None:
            self.video = _video(*self._video_args, self.dir, self.first)

    def write(self, k: int, sim) -> tuple[float, float]:
        """Render and write frame k: (render seconds, output seconds)."""
        if self.renderer is None:
            return 0.0, 0.0
        t0 = time.perf_counter()
        self.renderer.update_from(sim)
        image = self.renderer.render()
        t1 = time.perf_counter()
        if self.png:
            save_png(numbered(self.dir, "frame", k, "png"), image)
        if self.video is not None:
            self.video.add(k, image)
        return t1 - t0, time.perf_counter() - t1

    def close(self) -> int | None:
        """Close the video; how many frames it holds (None without one)."""
        if self.video is None:
            return None
        self.video.close()
        return self.video.written


def _video(path: Path, n_frames: int, max_seconds, frames_dir: Path, first: int):
    from sphpy.io.video import VideoWriter

    writer = VideoWriter(path, n_frames=n_frames, max_seconds=max_seconds)
    for k in range(first):  # a resumed video starts again from the earlier run's frames
        writer.add(k, load_png(numbered(frames_dir, "frame", k, "png")))
    return writer

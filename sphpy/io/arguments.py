"""The checks of a run's arguments (run_scene's and `sphpy run`'s), made before anything is written.

Each bad argument raises a SceneError (a ValueError) naming it and its value:
"frames = 0: must be a whole number >= 1"; with option=True it is named as
the command line's option ("--frames = 0: ...").
"""

from __future__ import annotations

import math

from sphpy.scenes import COLOR_MODES, Scene, SceneError, show
from sphpy.scenes.model import frame_number

#: A frame's domain is at least this many pixels wide, and at most this many a side
#: (8K; a frame of 8192 x 5500 px takes a few seconds to draw and 1 GB to encode).
MIN_WIDTH, MAX_FRAME_PX = 16, 8192


def check_run_arguments(
    scene: Scene,
    out,
    *,
    until=None,
    frames=None,
    width=960,
    video_seconds=60.0,
    checkpoint_every=None,
    color=None,
    rendered: bool = True,
    option: bool = False,
) -> None:
    """Refuse bad run arguments (see the module docstring); rendered: whether frames are drawn (PNG or video)."""

    def name(key: str) -> str:
        return "--" + key.replace("_", "-") if option else key

    if str(out) == "":
        raise SceneError("", name("out"), str(out), "an empty path would be the current directory: name a directory")
    if until is not None and frames is not None:
        both = f"{name('until')} = {show(until)}, {name('frames')} = {show(frames)}"
        raise SceneError("", why=f"{both}: give one or the other")
    if until is not None:
        _positive(name("until"), until)
        scene.frame_count(until, key=name("until"))  # at most MAX_FRAMES
    if frames is not None:
        frame_number(name("frames"), frames)
    scene.frame_count()  # the scene's own until, fps and dt: bounded too
    _positive(name("video_seconds"), video_seconds)
    if checkpoint_every is not None:
        _positive(name("checkpoint_every"), checkpoint_every)
    if color is not None and color not in COLOR_MODES:
        raise SceneError("", name("color"), color, f"unknown (known: {', '.join(COLOR_MODES)})")
    _frame_size(scene, name("width"), width, rendered)


def _positive(key: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value > 0 and math.isfinite(value)):
        raise SceneError("", key, value, "must be positive and finite")


def _frame_size(scene: Scene, key: str, width, rendered: bool) -> None:
    if isinstance(width, bool) or not isinstance(width, int) or not MIN_WIDTH <= width <= MAX_FRAME_PX:
        raise SceneError("", key, width, f"must be a whole number of pixels from {MIN_WIDTH} to {MAX_FRAME_PX}")
    if not rendered:
        return
    lo, hi = scene.simulation_domain(grow_for_walls=False)
    height = width * (hi[1] - lo[1]) / (hi[0] - lo[0])
    if height > MAX_FRAME_PX:
        raise SceneError(
            "",
            key,
            width,
            f"the frame would be {width} x {round(height)} px (the domain is {height / width:.3g} times taller "
            f"than wide); at most {MAX_FRAME_PX} px a side: lower the width",
        )

"""Running a scene and what a run leaves behind: the run loop and its writers.

    result = sphpy.io.run(sphpy.scenes.load("dam-break"), "out/dam-break", video=True)

Modules: loop (run and its frame loop), log (log.csv), frames (PNG frames), video
(video.mp4), vtk (ParaView files), state (state.npz and checkpoints), files
(writing each file whole or not at all, the run directory's lock).
"""

from sphpy.io.files import RunDirectoryBusy, WriteFailed
from sphpy.io.log import BODY_COLUMNS, LOG_COLUMNS, body_columns, body_log_row
from sphpy.io.loop import STOP_SIGNALS, Interrupted, RunResult, run
from sphpy.io.state import (
    STATE_FILES,
    STATE_KEYS,
    StateFileError,
    body_arrays,
    latest_state,
    load_state,
    save_state,
    scene_id,
    state_scene,
)

__all__ = [
    "BODY_COLUMNS",
    "LOG_COLUMNS",
    "STATE_FILES",
    "STOP_SIGNALS",
    "STATE_KEYS",
    "Interrupted",
    "RunDirectoryBusy",
    "RunResult",
    "StateFileError",
    "WriteFailed",
    "body_arrays",
    "body_columns",
    "body_log_row",
    "latest_state",
    "load_state",
    "run",
    "save_state",
    "scene_id",
    "state_scene",
]

"""Files a run numbers by frame (frame_00000.png, frame_00000.vtu, ...)."""

from __future__ import annotations

from pathlib import Path


def clear_numbered(directory: Path, pattern: str, keep_below: int = 0) -> None:
    """Remove a previous run's numbered outputs (frame_NNNNN.*) from keep_below on,
    so a shorter run leaves no stale frames and a resumed one keeps the earlier ones."""
    if directory.is_dir():
        for old in directory.glob(pattern):
            if int(old.stem.split("_")[-1]) >= keep_below:
                old.unlink()


def numbered(directory: Path, stem: str, k: int, suffix: str) -> Path:
    """directory / f"{stem}_{k:05d}.{suffix}": frame k's file."""
    return directory / f"{stem}_{k:05d}.{suffix}"

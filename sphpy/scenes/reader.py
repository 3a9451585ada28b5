"""Reading scenes: a TOML file or a built-in name, into a validated Scene."""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, from PyPI
    import tomli as tomllib

from sphpy.scenes.checker import check
from sphpy.scenes.model import Scene
from sphpy.scenes.overrides import apply_overrides
from sphpy.scenes.schema import MAX_NAME_LENGTH, MAX_SCENE_BYTES, SceneError

_UTF8_BOM = "\ufeff"


def builtin_names() -> list[str]:
    """Names of the built-in scenes (the .toml files in sphpy/scenes)."""
    return sorted(p.name[:-5] for p in resources.files("sphpy.scenes").iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scene."""
    return (resources.files("sphpy.scenes") / f"{name}.toml").read_text(encoding="utf-8")


def read(spec: str | Path) -> tuple[str, str, str]:
    """(source, default name, text) of a scene given as a file path or a built-in name."""
    spec_text = str(spec)
    path = Path(spec_text)
    if isinstance(spec, Path) or spec_text.endswith(".toml") or "/" in spec_text or path.is_file():
        raw = _read_scene_file(spec_text, path)
        try:
            return spec_text, _name_from_stem(path.stem), raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise SceneError(spec_text, why=f"not UTF-8 text (byte {err.start})") from None
    if spec_text in builtin_names():
        return spec_text, spec_text, builtin_text(spec_text)
    raise SceneError(spec_text, why=f"no such scene file or built-in scene (built-in: {', '.join(builtin_names())})")


def _read_scene_file(spec_text: str, path: Path) -> bytes:
    """The bytes of a scene file: a regular file (not a device, pipe or directory) of at most MAX_SCENE_BYTES."""
    mb = MAX_SCENE_BYTES / 2**20
    try:
        # Checked before opening (a FIFO would block the open); the read is bounded in any case.
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise SceneError(spec_text, why="not a regular file (a scene is a .toml file)")
        with open(path, "rb") as f:
            raw = f.read(MAX_SCENE_BYTES + 1)
    except OSError as err:
        raise SceneError(spec_text, why=f"cannot read the scene file ({err.strerror or err})") from None
    if len(raw) > MAX_SCENE_BYTES:
        size = os.path.getsize(path) / 2**20
        raise SceneError(spec_text, why=f"{size:.1f} MB: a scene file is at most {mb:g} MB")
    return raw


def _name_from_stem(stem: str) -> str:
    """A scene name from a file's stem: characters a name may not hold become "_", leading dots go."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip(".")
    return name[:MAX_NAME_LENGTH] or "scene"


def load(spec: str | Path, overrides: Iterable[str] | Mapping[str, object] = ()) -> Scene:
    """A validated Scene from a file path or a built-in name, with `--set` overrides applied."""
    source, stem, text = read(spec)
    return loads(text, source=source, default_name=stem, overrides=overrides)


def loads(
    text: str,
    *,
    source: str = "<scene>",
    default_name: str = "scene",
    overrides: Iterable[str] | Mapping[str, object] = (),
) -> Scene:
    """A validated Scene from TOML text (a UTF-8 byte order mark at its start is skipped)."""
    text = text.removeprefix(_UTF8_BOM)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(source, why=f"malformed TOML: {err}") from None
    data.setdefault("name", default_name)
    data, origins = apply_overrides(data, overrides)
    return from_dict(data, source=source, origins=origins)


def from_dict(data: Mapping, *, source: str = "<scene>", origins: Mapping[str, str] | None = None) -> Scene:
    """A validated Scene from plain data (as tomllib returns it)."""
    return Scene(**check(data, source=source, origins=origins))

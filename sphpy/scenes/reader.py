"""Reading scenes: a TOML file or a built-in name, into a validated Scene."""

from __future__ import annotations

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
from sphpy.scenes.schema import SceneError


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
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise SceneError(spec_text, why=f"cannot read the scene file ({err.strerror or err})") from None
        try:
            return spec_text, path.stem, raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise SceneError(spec_text, why=f"not UTF-8 text (byte {err.start})") from None
    if spec_text in builtin_names():
        return spec_text, spec_text, builtin_text(spec_text)
    raise SceneError(spec_text, why=f"no such scene file or built-in scene (built-in: {', '.join(builtin_names())})")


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
    """A validated Scene from TOML text."""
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

"""Command-line overrides of scene values: `--set KEY=VALUE`, applied to plain scene data before it is checked."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, from PyPI
    import tomli as tomllib

from sphpy.scenes.schema import (
    BOUNDARY_KEYS,
    DOMAIN_KEYS,
    EXCLUSIVE,
    OUTPUT_KEYS,
    REFERENCE_KEYS,
    SceneError,
    physics_keys,
    show,
)


def override_keys() -> dict[str, tuple[str, str]]:
    """Short `--set` keys and the (section, key) each stands for."""
    keys = {name: ("physics", name) for name in physics_keys()}
    keys.update({k: ("output", k) for k in OUTPUT_KEYS})
    keys.update({k: ("boundary", k) for k in BOUNDARY_KEYS})
    return keys


def parse_value(text: str):
    """A `--set` value read as a TOML value ("1e-4", "true", "[0, -9.8]"), else the plain string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: Iterable[str] | Mapping[str, object]) -> tuple[dict, dict]:
    """Scene data with overrides applied, and {dotted key: "--set"} for error messages.

    An override is "KEY=VALUE" (the value read by parse_value) or a mapping
    entry; KEY is a short key (a Parameters field, "until", "walls", ...) or
    "section.key". Setting one key of a pair (eta/k, fps/steps_per_frame)
    drops the other, so `--set eta=0.1` works on a scene that gave k.
    """
    items = overrides.items() if isinstance(overrides, Mapping) else (_split(o) for o in overrides)
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    origins: dict[str, str] = {}
    short = override_keys()
    sections = {
        "physics": physics_keys(),
        "output": OUTPUT_KEYS,
        "boundary": BOUNDARY_KEYS,
        "reference": REFERENCE_KEYS,
        "domain": DOMAIN_KEYS,
    }
    for key, value in items:
        if key in short:
            section, name = short[key]
        elif key.count(".") == 1 and key.split(".")[0] in sections and key.split(".")[1] in sections[key.split(".")[0]]:
            section, name = key.split(".")
        else:
            known = ", ".join(
                list(short) + [f"reference.{k}" for k in REFERENCE_KEYS] + [f"domain.{k}" for k in DOMAIN_KEYS]
            )
            raise SceneError("--set", key, value, f"not a scene key (known: {known})")
        table = data.get(section)
        if not isinstance(table, dict):
            table = {}
        table[name] = value
        other = EXCLUSIVE.get((section, name))
        if other is not None and other[0] == section:
            table.pop(other[1], None)
        data[section] = table
        origins[f"{section}.{name}"] = "--set"
    return data, origins


def _split(text) -> tuple[str, object]:
    if not isinstance(text, str) or "=" not in text:
        raise SceneError("--set", why=f"{show(text)}: expected KEY=VALUE")
    key, value = text.split("=", 1)
    if not key.strip():
        raise SceneError("--set", why=f"{show(text)}: expected KEY=VALUE")
    return key.strip(), parse_value(value.strip())

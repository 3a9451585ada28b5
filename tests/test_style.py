"""The code keeps its form: ruff (lint and format) for Python, clang-format for C++.

The versions are pinned in pyproject.toml's test extra, since a formatter's
output changes between releases.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CPP = sorted(str(p) for p in (ROOT / "cpp").rglob("*") if p.suffix in {".hpp", ".cpp"})


def _tool(name: str) -> str:
    path = shutil.which(name) or str(Path(sys.executable).with_name(name))
    if not Path(path).exists():
        pytest.skip(f"{name} is not installed (pip install '.[test]' brings it)")
    return path


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


def test_python_passes_ruff_check():
    r = _run(_tool("ruff"), "check", ".")
    assert r.returncode == 0, r.stdout + r.stderr


def test_python_is_ruff_formatted():
    r = _run(_tool("ruff"), "format", "--check", ".")
    assert r.returncode == 0, r.stdout + r.stderr


def test_cpp_is_clang_formatted():
    assert CPP, "no C++ sources found"
    r = _run(_tool("clang-format"), "--dry-run", "--Werror", *CPP)
    assert r.returncode == 0, r.stderr[:4000]

"""examples/dam_break_front.py and benchmarks/taichi_wcsph.py run as their docstrings say."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from sphpy import reference

ROOT = Path(__file__).resolve().parents[1]


def _run(script: Path, *args, cwd):
    proc = subprocess.run(
        [sys.executable, str(script), *map(str, args)], capture_output=True, text=True, timeout=600, cwd=cwd
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr
    return proc.stdout


def test_dam_break_front_example_writes_its_figure_and_the_errors_in_the_window(tmp_path):
    """The docstring's coarse command (h = 0.05, dt = 2e-4): a PNG, then one line per measured point
    with 1 <= T <= 3.3 (sphpy.reference's window: T = 1.219, 1.997, 2.547), each error the printed Z
    against the printed datum. At this h the front runs ahead of the data, measured +10.2, +2.5,
    +6.0 % (the experiment's gate holds its early front back, sphpy.reference): each error lies
    within 15 %, 1.5 times the largest."""
    out = tmp_path / "coarse.png"
    stdout = _run(
        ROOT / "examples" / "dam_break_front.py", "--set", "h=0.05", "--set", "dt=2e-4", "--out", out, cwd=tmp_path
    )
    lines = stdout.strip().splitlines()
    assert lines[0] == f"wrote {out}"
    with Image.open(out) as image:
        width, height = image.size
    assert (width, height) == (720, 504)  # figsize 6 x 4.2 in at 120 dpi
    lo, hi = reference.DAM_BREAK_WINDOW
    data = reference.MARTIN_MOYCE_1952
    expected = [(t, z) for t, z in data if lo <= t <= hi]
    assert len(lines) == 1 + len(expected) == 4
    for line, (t, z_data) in zip(lines[1:], expected):
        m = re.fullmatch(r"T = (\S+): Z = (\S+), measured (\S+), error (\S+) %", line)
        assert m, line
        T, Z, measured, error = map(float, m.groups())
        assert T == pytest.approx(t, abs=5e-4) and measured == pytest.approx(z_data, abs=5e-4)
        assert error == pytest.approx(100 * (Z / measured - 1), abs=0.06)  # printed to 0.1 %
        assert abs(error) < 15.0, line


def test_taichi_baseline_runs_and_reports_its_figures(tmp_path):
    pytest.importorskip(
        "taichi", reason="taichi is not installed (the optional `bench` extra): benchmarks/taichi_wcsph.py not run"
    )
    stdout = _run(ROOT / "benchmarks" / "taichi_wcsph.py", "--n", 400, "--steps", 20, "--threads", 1, cwd=tmp_path)
    figures = json.loads(stdout.strip().splitlines()[-1])
    assert figures["n_fluid"] == 400 and figures["dropped"] == 0  # 20 x 20 particles, none lost by the grid
    assert figures["rate"] > 0 and figures["sim_per_wall"] > 0 and figures["dt"] == 5e-4
    # 20 steps (10 ms) from rest at c0 = 980 m/s: the column has barely begun to take up its weight
    # (|g| H / c0^2 = 1e-4 at rest for its H = 10 m), so the densest particle is within 0.1 % of
    # rho0 (measured -0.045 %: the lattice's own density is below rho0 at this kernel sum)
    assert abs(figures["compression"]) < 1e-3 and abs(figures["compression_p99"]) < 1e-3

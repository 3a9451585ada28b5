"""Smoke test of benchmarks/passes.py: it runs, and each variant lacks exactly its pass.

The cost of a pass is shown by the benchmark itself, not timed here (a timed
assertion on a shared 2-core machine would fail for reasons of load).
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_passes_benchmark_quick_run_drops_each_terms_pass(tmp_path):
    out = tmp_path / "passes.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "passes.py"), "--quick", "--threads", "1", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "M fluid-particle-steps/s" in proc.stdout and "microseconds per step" in proc.stdout
    results = {r["variant"]: r for r in json.loads(out.read_text())["results"]}
    full = results["all terms"]["passes"]
    assert any("Viscous" in p for p in full) and "computeDensity+boundary" in full and "resolveCollision" in full
    assert not any("Viscous" in p for p in results["nu = 0"]["passes"])
    assert not any(p.endswith("+boundary") for p in results["no boundary particles"]["passes"])
    assert set(results["no push-back walls"]["passes"]) == set(full) - {"resolveCollision"}
    for r in results.values():
        assert r["rate"] > 0 and set(r["pass_seconds_per_step"]) == set(r["passes"])
    assert results["all terms"]["ratio"] == 1.0

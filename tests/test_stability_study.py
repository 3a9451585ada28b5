"""The stability measurements: clumping on known packings, a map cell each way, the extreme table."""

import numpy as np
import pytest

from sphpy import metrics
from sphpy.geometry import sampling
from sphpy.validation import stability


def test_clumping_is_zero_on_a_lattice_and_counts_close_pairs():
    x = sampling.box((0, 0), (1, 1), 0.05)
    assert metrics.clumping(x, 0.05) == 0.0
    y = x.copy()
    y[:10] = y[10:20] + 0.01  # ten particles moved 0.2 h from ten others: 20 clumped
    assert metrics.clumping(y, 0.05) == pytest.approx(20 / len(x))
    assert metrics.clumping(np.concatenate([x[:5], x[:5]]), 0.05) == 1.0  # on top of one another


def test_map_cell_within_the_acoustic_limit_is_stable_and_far_past_it_is_not():
    ok = stability.run_cell(stability.MapCell(0.1, 1e-4, end=0.05))
    assert ok["outcome"] == "stable" and ok["dt"] < ok["acoustic_dt"]
    bad = stability.run_cell(stability.MapCell(0.001, 1e-3, end=0.05))  # 50x the acoustic limit
    assert bad["outcome"] == "unstable" and bad["check"]


def test_every_extreme_case_ends_stable_unstable_or_with_a_clear_error():
    fast = [c for c in stability.EXTREMES if c.steps <= 300 and c.fluid not in ("deep",)]
    rows = [stability.run_extreme((c, a)) for c in fast for a in (False, True)]
    for r in rows:
        assert r["finite"], r
        assert r["outcome"] == "stable" or r["outcome"].startswith(("unstable (", "error: ")), r
    by = {(r["case"], r["adaptive"]): r["outcome"] for r in rows}
    assert by[("empty fluid set", False)].startswith("error: fluid: the fluid set is empty")
    assert by[("dt = 1e-2", False)].startswith("unstable")
    assert by[("dt = 1e-2", True)] == "stable"  # adaptive steps ignore the fixed dt

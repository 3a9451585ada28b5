"""The WCSPH validation cases simulated at their smallest resolution, in the default run.

tests/test_validation.py checks the cases' error functions on synthetic
data; here the cases run (sphpy.validation, the study's own code) at the
coarsest spacing of the quick study, with the fixed and the adaptive dt,
and each test asserts what that resolution achieves: the measured figure
and its margin in the docstring, and, where the case's target is missed, a
strict xfail saying so (it fails the day the target is met, to be updated).
DFSPH's coarse dam break is in tests/test_dfsph.py.
"""

import numpy as np
import pytest

from sphpy.validation import dam_break, taylor_green

RULES = ("fixed", "adaptive")


@pytest.fixture(scope="module")
def dam_breaks():
    """The dam break at h = a/10 (the quick study's coarsest, 200 particles, about 1 s each)."""
    h = dam_break.resolutions(quick=True)[0]
    return {rule: dam_break.run(h, rule) for rule in RULES}


@pytest.mark.parametrize("rule", RULES)
def test_wcsph_dam_break_front_follows_martin_and_moyce(dam_breaks, rule):
    """RMS of (Z - Z_ref) / Z_ref at Martin & Moyce's T = 1.219, 1.997, 2.547: measured 0.049 (fixed)
    and 0.054 (adaptive) at a/10, within the case's 10 % target (dam_break.TARGET); 0.07 bounds both
    with 30 % above the larger. At each of the 49 logged T in 1..3.3 the front is within 15 % of the
    interpolated data (measured -7.7 % to +1.4 % fixed, -9.4 % to +0.5 % adaptive: 1.6 times the
    worst), and it reaches past 3.5 a by T = 3.3 (the data: 4.13 at T = 3.345; measured 3.78, 3.73)."""
    result = dam_breaks[rule]
    assert result.status == "ok", result.status
    assert result.error < 0.07 < dam_break.TARGET, result.error
    assert result.errors["final_Z"] > 3.5
    errors = [row["ref_error"] for row in result.log if np.isfinite(row["ref_error"])]
    assert len(errors) >= 40 and max(abs(e) for e in errors) < 0.15


@pytest.fixture(scope="module")
def vortices():
    """The Taylor-Green vortex at h = 1/20 (400 particles, t <= 1 s, about 0.5 s each)."""
    h = taylor_green.resolutions(quick=True)[0]
    return {rule: taylor_green.run(h, rule) for rule in RULES}


def _ratios(result):
    """(t, U_max / (U e^{bt})) of the run's log."""
    t = np.array([row["time"] for row in result.log])
    u = np.array([row["max_speed"] for row in result.log])
    return t, u / taylor_green.exact_max_speed(t)


@pytest.mark.parametrize("rule", RULES)
def test_taylor_green_vortex_decays_as_the_exact_one_at_first(vortices, rule):
    """Up to t = 0.05 the largest speed is the exact U e^{bt} within 4 % (measured 2.4 % at t = 0,
    the lattice's interpolation of the field, and 1.8 % at 0.05); after that the course's method
    loses the vortex (taylor_green.py: the pressure it needs builds up acoustically): by t = 1 s
    a fraction of the exact speed is left (measured 0.12 of it)."""
    result = vortices[rule]
    assert result.status == "ok", result.status
    t, ratio = _ratios(result)
    early = t <= 0.06
    assert early.sum() >= 2 and np.all(np.abs(ratio[early] - 1) < 0.04), ratio[early]
    assert result.errors["final_ratio"] < 0.3


@pytest.mark.xfail(
    strict=True,
    reason="target missed: the L-inf error of U_max over t <= 1 is 0.88 at h = 1/20 against the 5 % target "
    "(docs/report.md: 0.69 at best, at 1/160; the course's method cannot hold the vortex)",
)
@pytest.mark.parametrize("rule", RULES)
def test_taylor_green_vortex_meets_its_target(vortices, rule):
    assert vortices[rule].error < taylor_green.TARGET

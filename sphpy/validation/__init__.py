"""Validation cases with known answers: one module per case.

    from sphpy import validation
    case = validation.CASES["poiseuille"]
    result = case.run(case.resolutions(quick=True)[0], "fixed", out="runs/p0")
    print(result.error, result.wall_s)

Each case module has NAME, TITLE, ERROR (what its error measures), TARGET
(the issue's target for that error; TARGET_ERROR names the entry of
CaseResult.errors it applies to when that is not the study's error),
REFERENCE (the original work), resolutions(quick) (particle spacings, halved
each time), build(h, dt_rule) (the Simulation at t = 0) and run(h, dt_rule,
out=None) -> CaseResult, plus its error functions, pure and tested on
synthetic data (tests/test_validation*.py). Runs write log.csv with the
columns of `sphpy run` and ref_error, the case's error at each output time.
"""

from sphpy.validation import dam_break, hydrostatic, poiseuille, taylor_green
from sphpy.validation.common import ALL_RULES, DFSPH, DT_RULES, CaseResult, observed_order, read_log

#: The cases by name, in the report's order.
CASES = {m.NAME: m for m in (hydrostatic, dam_break, poiseuille, taylor_green)}

__all__ = [
    "CASES",
    "ALL_RULES",
    "DFSPH",
    "DT_RULES",
    "CaseResult",
    "observed_order",
    "read_log",
    "dam_break",
    "hydrostatic",
    "poiseuille",
    "taylor_green",
]

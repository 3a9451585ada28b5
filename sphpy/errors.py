"""The exceptions and warnings sphpy raises beyond ValueError."""

from __future__ import annotations

from sphpy import _core


class SimulationUnstable(_core.SimulationUnstable):
    """A health check failed; the simulation went back to its last good state.

    Attributes (also in the message): check ("non-finite", "outside-domain",
    "compression", "speed"), step and time of the failed state, particle (the
    first offender), values (its state), dt_allowed (the largest dt the
    stability conditions allowed at the last good step), good_step and
    good_time (where the simulation now stands).
    """

    def __init__(
        self,
        message: str,
        *,
        check: str,
        step: int,
        time: float,
        particle: int,
        values: str,
        dt_allowed: float,
        good_step: int,
        good_time: float,
    ):
        super().__init__(message)
        self.check = check
        self.step = step
        self.time = time
        self.particle = particle
        self.values = values
        self.dt_allowed = dt_allowed
        self.good_step = good_step
        self.good_time = good_time


class StabilityWarning(UserWarning):
    """A fixed time step breaks a stability condition (the run may still be stable)."""


class ConvergenceWarning(StabilityWarning):
    """DFSPH stopped a solve at its iteration limit before reaching its tolerance.

    The step went on with the last iterate (the health checks still apply);
    the density or divergence error of those steps is above the tolerance.
    """

"""Poses and motions of bodies.

Motions for kinematic bodies are callables of time t [s] returning a Pose:
the position X of the body frame's origin, its angle, and their rates. The
body frame is the motion's pose at t = 0, so the shape as given is the body
at t = 0. Translation, Rotation, KeyFrames and Oscillation are ready-made;
any function of t returning a Pose will do.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sphpy.geometry.checks import point


class Pose(NamedTuple):
    """Where a 2D body frame is and how it moves: X [m], angle [rad], V [m/s], omega [rad/s]."""

    position: tuple[float, float]
    angle: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0


class Pose3(NamedTuple):
    """A 3D body frame: X [m], rotation (3 x 3, body to world), V [m/s], omega [rad/s]."""

    position: tuple[float, float, float]
    rotation: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


def flat_pose(pose, dim: int, name: str = "pose") -> list[float]:
    """A Pose (2D) or Pose3 (3D) as the core's flat list of numbers, checked."""
    try:
        if dim == 2:
            p = Pose(*pose) if not isinstance(pose, Pose) else pose
            values = [
                *point(f"{name}.position", p.position),
                float(p.angle),
                *point(f"{name}.velocity", p.velocity),
                float(p.angular_velocity),
            ]
        else:
            p = Pose3(*pose) if not isinstance(pose, Pose3) else pose
            rot = np.asarray(p.rotation, dtype=np.float64)
            if rot.shape != (3, 3):
                raise ValueError(f"{name}.rotation: expected a 3 x 3 matrix, got shape {rot.shape}")
            values = [
                *point(f"{name}.position", p.position, 3),
                *rot.ravel().tolist(),
                *point(f"{name}.velocity", p.velocity, 3),
                *point(f"{name}.angular_velocity", p.angular_velocity, 3),
            ]
    except TypeError:
        want = (
            "Pose(position, angle, velocity, angular_velocity)"
            if dim == 2
            else "Pose3(position, rotation, velocity, angular_velocity)"
        )
        raise ValueError(f"{name} = {pose!r}: expected a {want}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} = {pose!r}: not finite")
    return values


@dataclass(frozen=True)
class Translation:
    """Constant velocity [m/s]: X(t) = start + velocity t, no rotation (2D or 3D)."""

    velocity: tuple
    start: tuple | None = None

    def __call__(self, t: float):
        v = np.asarray(self.velocity, dtype=np.float64)
        x0 = np.zeros_like(v) if self.start is None else np.asarray(self.start, dtype=np.float64)
        x = tuple((x0 + v * t).tolist())
        return Pose(x, 0.0, tuple(v.tolist()), 0.0) if len(v) == 2 else Pose3(x, velocity=tuple(v.tolist()))


@dataclass(frozen=True)
class Rotation:
    """Turning at `rate` [rad/s] about `center` [m]: X = center, angle = angle0 + rate t."""

    rate: float
    center: tuple[float, float]
    angle0: float = 0.0

    def __call__(self, t: float) -> Pose:
        return Pose(tuple(self.center), self.angle0 + self.rate * t, (0.0, 0.0), self.rate)


@dataclass(frozen=True, eq=False)
class KeyFrames:
    """A path through key frames: positions [m] (and angles [rad]) at increasing times [s].

    Between two key frames the pose moves linearly, with the velocity of that
    segment; before the first and after the last it holds still.
    """

    times: Sequence[float]
    positions: Sequence[Sequence[float]]
    angles: Sequence[float] | None = None

    def __post_init__(self):
        t = np.asarray(self.times, dtype=np.float64)
        x = np.asarray(self.positions, dtype=np.float64)
        a = np.zeros(len(t)) if self.angles is None else np.asarray(self.angles, dtype=np.float64)
        if t.ndim != 1 or len(t) < 1 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ValueError(f"times = {list(self.times)!r}: expected one or more increasing, finite times")
        if x.shape != (len(t), 2) or not np.all(np.isfinite(x)):
            raise ValueError(f"positions: expected one finite [x, y] per time ({len(t)}), got shape {x.shape}")
        if a.shape != t.shape or not np.all(np.isfinite(a)):
            raise ValueError(f"angles: expected one finite angle per time ({len(t)})")
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_a", a)

    def __call__(self, t: float) -> Pose:
        ts, xs, an = self._t, self._x, self._a
        if t <= ts[0] or len(ts) == 1:
            return Pose(tuple(xs[0]), float(an[0]))
        if t >= ts[-1]:
            return Pose(tuple(xs[-1]), float(an[-1]))
        i = int(np.searchsorted(ts, t, side="right")) - 1  # the segment [t_i, t_i+1) holding t
        span = ts[i + 1] - ts[i]
        s = (t - ts[i]) / span
        v = (xs[i + 1] - xs[i]) / span
        w = (an[i + 1] - an[i]) / span
        return Pose(tuple(xs[i] + s * (xs[i + 1] - xs[i])), float(an[i] + s * (an[i + 1] - an[i])), tuple(v), float(w))


@dataclass(frozen=True)
class Oscillation:
    """A wave maker's stroke: X(t) = start + amplitude (1 - cos(2 pi t / period)) direction.

    It starts at rest at `start` and swings to start + 2 amplitude direction
    and back every `period` [s] (a sinusoid that begins without a jolt).
    """

    amplitude: float
    period: float
    direction: tuple = (1.0, 0.0)
    start: tuple = (0.0, 0.0)

    def __call__(self, t: float):
        """A Pose, or a Pose3 when direction and start have three components (no rotation either way)."""
        w = 2 * math.pi / self.period
        d = np.asarray(self.direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        x = np.asarray(self.start, dtype=np.float64) + self.amplitude * (1 - math.cos(w * t)) * d
        v = self.amplitude * w * math.sin(w * t) * d
        if len(d) == 3:
            return Pose3(tuple(x.tolist()), velocity=tuple(v.tolist()))
        return Pose(tuple(x), 0.0, tuple(v), 0.0)

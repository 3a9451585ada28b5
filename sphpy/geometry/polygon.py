"""Polygon arithmetic on (n, 2) vertex arrays: area, moments, signed distance, edge crossings."""

from __future__ import annotations

import numpy as np


def segments_cross(p1, p2, q1, q2) -> bool:
    """Whether segments p1-p2 and q1-q2 cross at a point inside both."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return d1 * d2 < 0 and d3 * d4 < 0


def signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_moments(v: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar second moment about the centroid of a CCW polygon.

    The shoelace sums over edges (x_i, y_i) -> (x_j, y_j), with c_i = x_i y_j - x_j y_i:
      A = sum c_i / 2,  C = sum (p_i + p_j) c_i / (6A),
      J_0 = sum c_i (x_i^2 + x_i x_j + x_j^2 + y_i^2 + y_i y_j + y_j^2) / 12,
    taken about the first vertex for accuracy, then J_C = J_0 - A |C - p_0|^2
    (parallel axis theorem).
    """
    o = v[0]
    p = v - o
    q = np.roll(p, -1, axis=0)
    c = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    area = 0.5 * float(c.sum())
    centroid = (p + q).T @ c / (6 * area)
    j0 = float(
        np.sum(c * (p[:, 0] ** 2 + p[:, 0] * q[:, 0] + q[:, 0] ** 2 + p[:, 1] ** 2 + p[:, 1] * q[:, 1] + q[:, 1] ** 2))
        / 12
    )
    return area, centroid + o, j0 - area * float(centroid @ centroid)


def signed_distance(v: np.ndarray, points) -> np.ndarray:
    x = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a, b = v, np.roll(v, -1, axis=0)
    ab = b - a
    # distance to each edge segment: (n points, m edges)
    t = np.clip(np.einsum("nmk,mk->nm", x[:, None, :] - a[None], ab) / np.einsum("mk,mk->m", ab, ab), 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    dist = np.sqrt(np.min(np.sum((x[:, None, :] - nearest) ** 2, axis=2), axis=1))
    # inside by the even-odd rule (a horizontal ray to +x)
    ya, yb = a[:, 1][None], b[:, 1][None]
    crosses = (ya > x[:, 1:2]) != (yb > x[:, 1:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0][None] + (x[:, 1:2] - ya) * (ab[:, 0] / ab[:, 1])[None]
    inside = np.sum(crosses & (x[:, 0:1] < xc), axis=1) % 2 == 1
    return np.where(inside, -dist, dist)

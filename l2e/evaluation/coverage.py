"""Coverage-time metrics of one episode (Explore-Bench's): T90 and T99, and the area under the
coverage curve.

    t90_s = time_to_coverage_s(curve, 0.9)       # None when the episode never got there
    auc = coverage_auc(curve, budget_s)          # mean coverage over [0, budget], 0..1
"""

from __future__ import annotations

import numpy as np

Curve = list[tuple[float, float]]
"""(sim time s, coverage 0..1) after every decision, the first at the start"""


def time_to_coverage_s(curve: Curve, level: float) -> float | None:
    """The first sim time at which the coverage reaches `level`, interpolated linearly between
    the two decisions around it; None when it never does (not the budget: an episode that stops
    short must not read as one that got there at the end)."""
    points = np.asarray(curve, dtype=np.float64).reshape(-1, 2)
    reached = np.flatnonzero(points[:, 1] >= level)
    if len(reached) == 0:
        return None
    k = int(reached[0])
    if k == 0:
        return float(points[0, 0])
    (t0, c0), (t1, c1) = points[k - 1], points[k]
    return float(t0 + (t1 - t0) * (level - c0) / (c1 - c0))


def coverage_auc(curve: Curve, budget_s: float) -> float:
    """The mean coverage over [0, budget_s]: the curve's area (trapezoids between decisions) over
    the budget. An episode that ends early, with nothing left to explore, keeps its last coverage
    to the budget, so finishing sooner scores higher."""
    points = np.asarray(curve, dtype=np.float64).reshape(-1, 2)
    if budget_s <= 0 or len(points) == 0:
        return float("nan")
    t, c = points[:, 0], points[:, 1]
    inside = t <= budget_s
    t, c = t[inside], c[inside]
    if t[-1] < budget_s:
        t, c = np.append(t, budget_s), np.append(c, c[-1])
    return float(np.trapezoid(c, t) / budget_s)

"""The ground path an autopilot flies through a mission's waypoints: straight legs joined by turns.

A fixed-wing autopilot does not fly through a waypoint's corner: it starts its turn a tangent
distance d = R tan(theta / 2) before the waypoint (theta the heading change) and rolls out d
after it, on a circle of radius R tangent to both legs (ArduPlane's and PX4's L1 waypoint logic
turn the same way).  This module builds that path, sampled about `spacing_m` apart, for the
flight check to follow; the radius shrinks at a waypoint whose legs are too short for it (d at
most half of either leg).  Heights follow the legs: linear along each leg, and along a turn
linear between its entry and exit heights.
"""
from __future__ import annotations

import math

import numpy as np


def turn_path(waypoints_xyz_m, radius_m: float, spacing_m: float = 10.0) -> np.ndarray:
    """Legs + turns through `waypoints_xyz_m` (n, 3) -> (m, 3) samples, start and goal included."""
    w = np.asarray(waypoints_xyz_m, dtype=float)
    if len(w) < 3 or radius_m <= 0:
        return _densify(w, spacing_m)
    pieces, start = [], w[0]
    for i in range(1, len(w) - 1):
        turn = _corner(w[i - 1], w[i], w[i + 1], radius_m, spacing_m)
        if turn is None:            # no heading change: the waypoint itself (its height counts)
            turn = w[i:i + 1].copy()
            turn = np.concatenate([turn, turn])
        pieces.append(_densify(np.array([start, turn[0]]), spacing_m)[:-1])
        pieces.append(turn[:-1])
        start = turn[-1]
    pieces.append(_densify(np.array([start, w[-1]]), spacing_m))
    return np.concatenate(pieces)


def _corner(p0, p1, p2, radius_m, spacing_m):
    """The arc tangent to legs p0-p1 and p1-p2 (entry ... exit), or None for a straight corner."""
    a, b = p1[:2] - p0[:2], p2[:2] - p1[:2]
    la, lb = math.hypot(*a), math.hypot(*b)
    if la < 1e-9 or lb < 1e-9:
        return None
    a, b = a / la, b / lb
    cross, dot = a[0] * b[1] - a[1] * b[0], float(a @ b)
    theta = math.atan2(abs(cross), dot)                 # heading change, 0..pi
    if theta < 1e-6:
        return None
    r = min(radius_m, 0.5 * min(la, lb) / math.tan(0.5 * theta))
    d = r * math.tan(0.5 * theta)
    entry = p1[:2] - a * d
    exit_ = p1[:2] + b * d
    left = 1.0 if cross > 0 else -1.0                   # turning counter-clockwise (left)
    centre = entry + left * r * np.array([-a[1], a[0]])
    phi0 = math.atan2(*(entry - centre)[::-1])
    n = max(2, int(math.ceil(r * theta / spacing_m)) + 1)
    phi = phi0 + left * np.linspace(0.0, theta, n)
    z_entry = p1[2] + (p0[2] - p1[2]) * d / la
    z_exit = p1[2] + (p2[2] - p1[2]) * d / lb
    xy = centre + r * np.c_[np.cos(phi), np.sin(phi)]
    return np.c_[xy, np.linspace(z_entry, z_exit, n)]


def _densify(points: np.ndarray, spacing_m: float) -> np.ndarray:
    """A polyline with samples at most `spacing_m` apart horizontally (end points kept)."""
    out = [points[:1]]
    for p, q in zip(points[:-1], points[1:]):
        n = max(1, int(math.ceil(math.hypot(*(q[:2] - p[:2])) / spacing_m)))
        out.append(p + (q - p) * np.linspace(0.0, 1.0, n + 1)[1:, None])
    return np.concatenate(out)

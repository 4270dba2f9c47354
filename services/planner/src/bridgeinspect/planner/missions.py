"""Mission slicing (seed 002): consecutive waypoints are concatenated until one battery's flight time (capture
path, transit from and back to home, dwell, reserve) or the operator's line-of-sight angle (the largest angle
between the mission's waypoints seen from the operator) would be exceeded. Operator stands are recommended
from the region's vertices. Bridge frame, metres and seconds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from .flightpaths import SURFACE_NAMES, PlanParams, Waypoint
from .geodesy import FloatArray, GeometryError

STAND_DISTANCES_M = (5.0, 10.0, 20.0, 40.0, 80.0, 160.0)  # outward from each region vertex


@dataclass
class Mission:
    mission_id: str
    surface: int
    first: int
    count: int
    photo_count: int
    capture_distance_m: float
    transit_distance_m: float
    duration_s: float
    battery_fraction: float
    home: FloatArray
    operator: FloatArray
    operator_recommended: bool
    los_angle_deg: float
    max_operator_distance_m: float


def _bisector(vs: FloatArray, i: int) -> FloatArray:
    n = len(vs)
    a, b, c = vs[i - 1], vs[i], vs[(i + 1) % n]
    d = (b - a) / np.linalg.norm(b - a) - (c - b) / np.linalg.norm(c - b)
    return d / max(np.linalg.norm(d), 1e-12)


def operator_candidates(region: Polygon, p: PlanParams) -> list[FloatArray]:
    """Stand positions (u, v, eye height) outward from each region vertex, nearest first per vertex."""
    vs = np.asarray(region.exterior.coords)[:-1]
    out = []
    for d in STAND_DISTANCES_M:
        if d > p.max_operator_distance_m:
            break
        for i in range(len(vs)):
            uv = vs[i] + _bisector(vs, i) * max(d, p.obstacle_margin_m + p.side_offset_m)
            out.append(np.array([uv[0], uv[1], p.operator_eye_height_m]))
    return out


def home_for(region: Polygon, operator: FloatArray, p: PlanParams) -> FloatArray:
    """The region vertex nearest the operator, offset outward by the obstacle margin, on the ground."""
    vs = np.asarray(region.exterior.coords)[:-1]
    i = int(np.argmin(np.linalg.norm(vs - operator[:2], axis=1)))
    uv = vs[i] + _bisector(vs, i) * (p.obstacle_margin_m + p.side_offset_m)
    return np.array([uv[0], uv[1], 0.0])


def max_angle_deg(operator: FloatArray, points: FloatArray) -> float:
    """Largest angle in degrees between any two points seen from the operator."""
    u = points - operator
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return float(np.degrees(np.arccos(np.clip((u @ u.T).min(), -1.0, 1.0))))


def _extend(pos: FloatArray, photo: FloatArray, cum: FloatArray, i: int, end: int, op: FloatArray,
            home: FloatArray, p: PlanParams) -> int:
    """Largest j such that waypoints i..j-1 fit one battery and the line of sight from `op`."""
    u = pos[i:end] - op
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    horiz = np.linalg.norm((pos[i:end] - op)[:, :2], axis=1)
    cos_lim = math.cos(math.radians(p.los_fov_deg))
    t_in = np.linalg.norm(pos[i] - home) / p.transit_speed_mps
    min_dot = np.ones(end - i)  # smallest cosine between k and every earlier waypoint of the mission
    dwell = np.cumsum(photo[i:end]) * p.dwell_s
    for k in range(end - i):
        if horiz[k] > p.max_operator_distance_m:
            return i + k
        if k:
            dots = u[:k] @ u[k]
            if dots.min() < cos_lim - 1e-12:
                return i + k
        t = t_in + (cum[i + k] - cum[i]) / p.speed_mps + dwell[k] + np.linalg.norm(pos[i + k] - home) / p.transit_speed_mps
        if t > p.usable_battery_s:
            return i + k
    del min_dot
    return end


def slice_missions(waypoints: list[Waypoint], p: PlanParams, region: Polygon, *,
                   operators: list[FloatArray] | None = None, home: FloatArray | None = None) -> list[Mission]:
    """Cut each surface's waypoints into missions; sets every waypoint's mission_id."""
    recommended = not operators
    cands = operators or operator_candidates(region, p)
    pos = np.array([w.position for w in waypoints]).reshape(-1, 3)
    photo = np.array([w.take_photo for w in waypoints], float)
    seg = np.r_[0.0, np.linalg.norm(np.diff(pos, axis=0), axis=1)] if len(pos) else np.zeros(0)
    cum = np.cumsum(seg)
    missions: list[Mission] = []
    i = 0
    counters: dict[int, int] = {}
    while i < len(waypoints):
        surface = waypoints[i].surface
        end = i
        while end < len(waypoints) and waypoints[end].surface == surface:
            end += 1
        best: tuple[int, float, FloatArray, FloatArray] | None = None
        for op in cands:
            h = home if home is not None else home_for(region, op, p)
            j = _extend(pos, photo, cum, i, end, op, h, p)
            dist = float(np.linalg.norm(pos[i:max(j, i + 1)] - op, axis=1).max())
            if best is None or j > best[0] or (j == best[0] and dist < best[1]):
                best = (j, dist, op, h)
        assert best is not None
        j, _, op, h = best
        if j == i:
            t1 = 2 * np.linalg.norm(pos[i] - h) / p.transit_speed_mps + p.dwell_s
            if t1 > p.usable_battery_s:
                raise GeometryError("options.battery_flight_time", f"waypoint {i} cannot be reached and flown "
                                    f"back to home within one battery minus the reserve ({t1:.0f} s needed)")
            raise GeometryError("options.max_operator_distance_m" if recommended else "options.operator_positions",
                                f"waypoint {i} is beyond max_operator_distance_m of every operator position")
        counters[surface] = counters.get(surface, 0) + 1
        mid = f"{SURFACE_NAMES[surface]}-{counters[surface]}"
        for w in waypoints[i:j]:
            w.mission_id = mid
        capture = float(cum[j - 1] - cum[i])
        transit = float(np.linalg.norm(pos[i] - h) + np.linalg.norm(pos[j - 1] - h))
        photos = int(photo[i:j].sum())
        dur = capture / p.speed_mps + transit / p.transit_speed_mps + photos * p.dwell_s
        missions.append(Mission(
            mid, surface, i, j - i, photos, capture, transit, dur, dur / p.usable_battery_s, h, op, recommended,
            max_angle_deg(op, pos[i:j]), float(np.linalg.norm((pos[i:j] - op)[:, :2], axis=1).max()),
        ))  # fmt: skip
        i = j
    return missions

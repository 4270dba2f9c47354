"""Capture paths at the offsets from the region (seed 002): top nadir rows, bottom rows with the camera up,
two side missions with rows canonical to each face, a 45-degree top row on each side for the transition to the
top mission, and gradual heading changes at corners. All positions are in the bridge frame (u along the
heading, v to its left, z height above ground), metres."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import LineString

from .footprints import CameraSpec, spacing, stations
from .geodesy import FloatArray, GeometryError, Region, inside_any

TOP, BOTTOM, LEFT, RIGHT = 1, 2, 3, 4  # bridgeinspect.common.v1.CaptureSurface
SURFACE_NAMES = {TOP: "top", BOTTOM: "bottom", LEFT: "left", RIGHT: "right"}
ALL_SURFACES = (TOP, LEFT, RIGHT, BOTTOM)  # flight order: the side missions' 45-degree rows lead to the top


@dataclass(frozen=True)
class PlanParams:
    """Resolved planning parameters (metres, seconds, degrees, fractions); defaults are seed 002 Table 3."""

    deck_top_m: float
    deck_bottom_m: float
    camera: CameraSpec
    top_offset_m: float = 5.0
    bottom_offset_m: float = 3.0
    side_offset_m: float = 3.0
    min_offset_m: float = 2.0
    obstacle_margin_m: float = 2.0
    front_overlap: float = 0.75
    side_overlap: float = 0.75
    min_pitch_deg: float = -90.0
    max_pitch_deg: float = 90.0
    speed_mps: float = 25 / 3.6
    transit_speed_mps: float = 25 / 3.6
    battery_s: float = 1200.0
    reserve_s: float = 180.0
    dwell_s: float = 2.0
    los_fov_deg: float = 45.0
    max_operator_distance_m: float = 400.0
    surfaces: tuple[int, ...] = ALL_SURFACES
    transition_pitch_deg: float = -45.0
    max_heading_step_deg: float = 15.0
    min_height_agl_m: float = 1.5
    max_height_agl_m: float = 120.0
    operator_eye_height_m: float = 1.7

    @property
    def usable_battery_s(self) -> float:
        return self.battery_s - self.reserve_s


@dataclass
class Waypoint:
    """One waypoint in the bridge frame; `view` is the horizontal unit direction of the heading."""

    surface: int
    position: FloatArray
    view: FloatArray
    pitch_deg: float
    distance_m: float
    gsd_mm: float
    take_photo: bool = True
    row: int = 0
    transition: bool = False
    added_by_optimizer: bool = False
    target_element_id: str = ""
    mission_id: str = ""

    def optical_axis(self) -> FloatArray:
        """Unit viewing direction in the bridge frame."""
        p = math.radians(self.pitch_deg)
        return np.array([self.view[0] * math.cos(p), self.view[1] * math.cos(p), math.sin(p)])


@dataclass
class Coverage:
    """Expected image geometry on one surface (SurfaceCoverage)."""

    surface: int
    offset_m: float
    gsd_mm: float
    footprint_width_m: float
    footprint_height_m: float
    waypoint_spacing_m: float
    row_spacing_m: float
    row_count: int = 0
    photo_count: int = 0
    removed_by_obstacles: int = 0


@dataclass
class Paths:
    waypoints: list[Waypoint] = field(default_factory=list)
    coverage: list[Coverage] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _row_span(region: Region, v: float) -> tuple[float, float] | None:
    """u-interval where the line v = const crosses the (convex) region."""
    (u0, v0, u1, v1) = region.polygon.bounds
    v = min(max(v, v0 + 1e-7), v1 - 1e-7)
    cut = region.polygon.intersection(LineString([(u0 - 1, v), (u1 + 1, v)]))
    if cut.is_empty:
        return None
    xs = np.asarray(cut.bounds)
    return float(xs[0]), float(xs[2])


def _grid_rows(region: Region, *, row_step: float, along_step: float, inset_u: float = 0.0) -> list[FloatArray]:
    """Serpentine rows parallel to the bridge axis over the region; each row is an (n, 2) array of (u, v)."""
    _, v0, _, v1 = region.polygon.bounds
    rows: list[FloatArray] = []
    for v in np.linspace(v0, v1, stations(v1 - v0, row_step)):
        span = _row_span(region, v)
        if span is None or span[1] - span[0] <= 2 * inset_u:
            continue
        ua, ub = span[0] + inset_u, span[1] - inset_u
        us = np.linspace(ua, ub, stations(ub - ua, along_step))
        row = np.stack([us, np.full_like(us, v)], 1)
        rows.append(row[::-1] if len(rows) % 2 else row)
    return rows


def top_mission(region: Region, p: PlanParams) -> tuple[list[Waypoint], Coverage]:
    d = p.top_offset_m
    fw, fh = p.camera.footprint(d)  # heading along the rows: the image height runs along track
    cov = Coverage(TOP, d, p.camera.gsd_mm(d), fw, fh, spacing(fh, p.front_overlap), spacing(fw, p.side_overlap))
    z = p.deck_top_m + d
    if z > p.max_height_agl_m:
        raise GeometryError("options.top_offset_m", f"the top mission at {z:.1f} m is above max_height_agl_m")
    rows = _grid_rows(region, row_step=cov.row_spacing_m, along_step=cov.waypoint_spacing_m)
    wps = [Waypoint(TOP, np.array([u, v, z]), np.array([1.0, 0.0]), -90.0, d, cov.gsd_mm, row=r)
           for r, row in enumerate(rows) for u, v in row]
    cov.row_count = len(rows)
    return wps, cov


def bottom_mission(region: Region, p: PlanParams, warnings: list[str]) -> tuple[list[Waypoint], Coverage]:
    pitch = min(90.0, p.max_pitch_deg)
    if pitch < 10.0:
        raise GeometryError("options.gimbal_limits.max_pitch_deg",
                            "the bottom mission needs a gimbal that pitches at least 10 degrees up")
    z = p.deck_bottom_m - p.bottom_offset_m
    if z < p.min_height_agl_m:
        z = p.min_height_agl_m
        warnings.append(f"bottom mission: raised to min_height_agl_m {z:.2f} m; "
                        f"{p.deck_bottom_m - z:.2f} m below the deck instead of {p.bottom_offset_m:.2f} m")
    clearance = p.deck_bottom_m - z
    if clearance < p.min_offset_m:
        raise GeometryError("options.bottom_offset_m", f"the underside is {clearance:.2f} m above the lowest safe "
                            f"height {z:.2f} m, less than min_offset_m {p.min_offset_m:.2f} m")
    d = clearance / math.sin(math.radians(pitch))
    if pitch < 90.0:
        warnings.append(f"bottom mission: gimbal limit {pitch:+.0f} degrees, underside seen at "
                        f"{90 - pitch:.0f} degrees from its normal, {d:.2f} m along the optical axis")
    fw, fh = p.camera.footprint(d)
    cov = Coverage(BOTTOM, d, p.camera.gsd_mm(d), fw, fh, spacing(fh, p.front_overlap), spacing(fw, p.side_overlap))
    # The region's ends are supports (abutments or piers): keep the rows the obstacle margin inside them.
    rows = _grid_rows(region, row_step=cov.row_spacing_m, along_step=cov.waypoint_spacing_m,
                      inset_u=p.obstacle_margin_m)
    wps: list[Waypoint] = []
    for r, row in enumerate(rows):
        keep = ~inside_any(row, region.piers + region.exclusions, p.obstacle_margin_m)
        cov.removed_by_obstacles += int((~keep).sum())
        wps += [Waypoint(BOTTOM, np.array([u, v, z]), np.array([1.0, 0.0]), pitch, d, cov.gsd_mm, row=r)
                for u, v in row[keep]]
    cov.row_count = len(rows)
    return wps, cov


def _side_chain(region: Region, side: int) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
    """Consecutive region edges (a, b, outward normal) whose normals face left (+v) or right (-v)."""
    vs = region.vertices
    n = len(vs)
    edges = []
    for i in range(n):
        a, b = vs[i], vs[(i + 1) % n]
        t = (b - a) / np.linalg.norm(b - a)
        normal = np.array([t[1], -t[0]])  # outward for a counter-clockwise polygon
        edges.append((a, b, normal))
    want = 1.0 if side == LEFT else -1.0
    flags = [e[2][1] * want > 0.5 for e in edges]
    if not any(flags):
        return []
    start = next(i for i in range(n) if flags[i] and not flags[i - 1]) if not all(flags) else 0
    chain = []
    for k in range(n):
        i = (start + k) % n
        if not flags[i]:
            break
        chain.append(edges[i])
    return chain


def _side_row(chain: list[tuple[FloatArray, FloatArray, FloatArray]], h: float, step: float,
              max_turn_deg: float) -> list[tuple[FloatArray, FloatArray, bool]]:
    """(u, v), inward view, is-photo along the chain offset outward by h; arcs at corners step the heading."""
    out: list[tuple[FloatArray, FloatArray, bool]] = []
    for j, (a, b, nrm) in enumerate(chain):
        pa, pb = a + nrm * h, b + nrm * h
        for s in np.linspace(0.0, 1.0, stations(float(np.linalg.norm(pb - pa)), step)):
            out.append((pa + (pb - pa) * s, -nrm, True))
        if j + 1 < len(chain):
            n2 = chain[j + 1][2]
            a1, a2 = math.atan2(nrm[1], nrm[0]), math.atan2(n2[1], n2[0])
            turn = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi
            k = int(math.ceil(abs(math.degrees(turn)) / max_turn_deg))
            for i in range(1, k):
                ang = a1 + turn * i / k
                dirv = np.array([math.cos(ang), math.sin(ang)])
                out.append((b + dirv * h, -dirv, False))
    return out


def side_mission(region: Region, p: PlanParams, side: int, warnings: list[str]) -> tuple[list[Waypoint], Coverage]:
    d = p.side_offset_m
    fw, fh = p.camera.footprint(d)  # looking at the face: the image width runs along the rows
    cov = Coverage(side, d, p.camera.gsd_mm(d), fw, fh, spacing(fw, p.front_overlap), spacing(fh, p.side_overlap))
    chain = _side_chain(region, side)
    if not chain:
        warnings.append(f"{SURFACE_NAMES[side]} side mission: the region has no edge facing that side")
        return [], cov
    lo = max(p.deck_bottom_m, p.min_height_agl_m)
    if lo > p.deck_bottom_m + 1e-9:
        warnings.append(f"{SURFACE_NAMES[side]} side mission: lowest row raised to min_height_agl_m {lo:.2f} m")
    levels = [(z, 0.0, d) for z in np.linspace(lo, p.deck_top_m, stations(p.deck_top_m - lo, cov.row_spacing_m))]
    tp = max(p.transition_pitch_deg, p.min_pitch_deg)
    levels.append((p.deck_top_m - d * math.sin(math.radians(tp)), tp, d * math.cos(math.radians(tp))))
    wps: list[Waypoint] = []
    for r, (z, pitch, h) in enumerate(levels):
        row = _side_row(chain, h, cov.waypoint_spacing_m, p.max_heading_step_deg)
        if r % 2:
            row = row[::-1]
        transition_row = r == len(levels) - 1
        for uv, view, photo in row:
            wps.append(Waypoint(side, np.array([uv[0], uv[1], z]), view, pitch, d, cov.gsd_mm, take_photo=photo,
                                row=r, transition=transition_row or not photo))
    cov.row_count = len(levels)
    return wps, cov


def capture_paths(region: Region, p: PlanParams) -> Paths:
    """Waypoints of every requested surface in flight order, with coverage per surface and warnings."""
    out = Paths()
    for s in [s for s in ALL_SURFACES if s in p.surfaces]:
        if s == TOP:
            wps, cov = top_mission(region, p)
        elif s == BOTTOM:
            wps, cov = bottom_mission(region, p, out.warnings)
        else:
            wps, cov = side_mission(region, p, s, out.warnings)
        if region.exclusions and s != BOTTOM:
            pts = np.array([w.position[:2] for w in wps]).reshape(-1, 2)
            keep = ~inside_any(pts, region.exclusions, p.obstacle_margin_m)
            cov.removed_by_obstacles += int((~keep).sum())
            wps = [w for w, k in zip(wps, keep, strict=True) if k]
        if region.piers and s != BOTTOM:  # a pier near the region's edge may reach the side rows
            pts = np.array([w.position[:2] for w in wps]).reshape(-1, 2)
            low = np.array([w.position[2] < p.deck_bottom_m + p.obstacle_margin_m for w in wps], bool)
            keep = ~(inside_any(pts, region.piers, p.obstacle_margin_m) & low)
            cov.removed_by_obstacles += int((~keep).sum())
            wps = [w for w, k in zip(wps, keep, strict=True) if k]
        cov.photo_count = sum(w.take_photo for w in wps)
        out.waypoints += wps
        out.coverage.append(cov)
    return out

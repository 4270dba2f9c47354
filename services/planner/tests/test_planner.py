"""Planner algorithms: footprints, seed 002 project 1, bad geometry, exports, and properties on random bridges."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner import exports, plots
from bridgeinspect.planner.flightpaths import BOTTOM, LEFT, RIGHT, TOP, PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS, stations
from bridgeinspect.planner.geodesy import GeometryError, build_region
from bridgeinspect.planner.missions import max_angle_deg
from bridgeinspect.planner.plan import Plan, make_plan, world_to_camera

P4P = CAMERA_PRESETS["dji-phantom-4-pro"]
FRAME = LocalFrame(-33.8166, 150.8710, 30.0, 90.0)


def rect(u0: float, v0: float, u1: float, v1: float) -> np.ndarray:
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], float)


def project1(**kw: Any) -> Plan:
    region = build_region(rect(0, -3, 36, 3), [rect(x - 0.8, -2.7, x + 0.8, 2.7) for x in (12, 24)], [])
    return make_plan(region, PlanParams(deck_top_m=6.8, deck_bottom_m=4.5, camera=P4P, **kw), FRAME)


def test_footprint_gsd_and_spacing_follow_the_camera() -> None:
    w, h = P4P.footprint(5.0)
    assert (round(w, 6), round(h, 6)) == (7.5, 5.0)  # 13.2 mm x 8.8 mm sensor, 8.8 mm lens, at 5 m
    assert P4P.gsd_mm(5.0) == pytest.approx(5000 / 3648)
    assert P4P.distance_for_gsd(P4P.gsd_mm(3.3)) == pytest.approx(3.3)
    assert stations(36.0, 1.25) == 30 and stations(0.0, 1.0) == 1


def test_project1_counts_derive_from_camera_and_parameters() -> None:
    plan = project1()
    top = plan.coverage[0]
    assert top.waypoint_spacing_m == pytest.approx(1.25) and top.row_spacing_m == pytest.approx(1.875)
    assert plan.count(TOP) == stations(6, 1.875) * stations(36, 1.25) == 150
    side_rows = stations(2.3, 0.75) + 1  # level rows over the 2.3 m face plus the 45-degree row
    assert plan.count(LEFT) == plan.count(RIGHT) == side_rows * stations(36, 1.125) == 198
    assert {m.surface for m in plan.missions} == {TOP, LEFT, RIGHT, BOTTOM}
    assert all(m.duration_s <= 17 * 60 and m.los_angle_deg <= 45 + 1e-9 for m in plan.missions)
    top_row = [w for w in plan.waypoints if w.surface == LEFT and w.row == side_rows - 1]
    assert all(w.pitch_deg == -45 and w.transition for w in top_row)
    assert top_row[0].position[2] == pytest.approx(6.8 + 3 * math.sqrt(0.5))
    # camera pointing up (gimbal allowed to +90): the bottom mission sees the underside canonically
    up = project1(max_pitch_deg=90.0)
    assert all(w.pitch_deg == 90 and w.distance_m == pytest.approx(3.0) for w in up.waypoints if w.surface == BOTTOM)
    assert up.coverage[-1].removed_by_obstacles > 0 and not up.warnings


def test_world_to_camera_axes() -> None:
    r = world_to_camera(0.0, -90.0)  # heading north, nadir
    assert r[2] @ [0, 0, -1] == pytest.approx(1.0) and r[1] @ [0, -1, 0] == pytest.approx(1.0)
    r = world_to_camera(90.0, 0.0)  # east, level: image down is world down
    assert r[2] @ [1, 0, 0] == pytest.approx(1.0) and r[1] @ [0, 0, -1] == pytest.approx(1.0)


@pytest.mark.parametrize("region, piers, field, words", [
    (np.array([[0, 0], [10, 5], [10, 0], [0, 5]], float), [], "geometry.region", "self-intersecting"),
    (np.array([[0, 0], [10, 0], [10, 5], [5, 2], [0, 5]], float), [], "geometry.region", "convex"),
    (rect(0, 0, 10, 5), [rect(20, 0, 21, 1)], "geometry.piers[0]", "inside"),
    (np.array([[0, 0], [1, 1]], float), [], "geometry.region.vertices", "3 vertices"),
])  # fmt: skip
def test_bad_polygons_name_field_and_rule(region, piers, field, words) -> None:
    with pytest.raises(GeometryError) as exc:
        build_region(region, piers, [])
    assert exc.value.field == field and words in exc.value.rule


def test_geodesy_round_trip() -> None:
    enu = np.array([[10.0, -20.0, 5.0], [0, 0, 0]])
    assert np.allclose(FRAME.geodetic_to_enu(FRAME.enu_to_geodetic(enu)), enu, atol=1e-6)


def test_exports_parse() -> None:
    plan = project1()
    gj = exports.geojson(plan)
    assert sum(f["properties"]["kind"] == "waypoint" for f in gj["features"]) == len(plan.waypoints)
    root = ET.fromstring(exports.kml(plan))
    assert len(root.findall(".//{http://www.opengis.net/kml/2.2}Folder")) == len(plan.missions)
    qgc = exports.qgc_plans(plan)
    m0 = plan.missions[0]
    items = qgc[f"{m0.mission_id}.plan"]["mission"]["items"]
    assert sum(i["command"] == 16 for i in items) == m0.count
    assert sum(i["command"] == 2000 for i in items) == m0.photo_count
    json.dumps(qgc)
    csv = exports.litchi_csvs(plan)[f"{m0.mission_id}.csv"].splitlines()
    assert csv[0] == exports.LITCHI_HEADER and len(csv) == m0.count + 1
    assert exports.wpml_zip(plan)[:2] == b"PK"
    assert plots.plan_view_png(plan)[:4] == b"\x89PNG" and plots.plan_3d_png(plan)[:4] == b"\x89PNG"


# -- properties on random valid bridges --------------------------------------------------------------------------
@st.composite
def bridges(draw: st.DrawFn) -> tuple[np.ndarray, list[np.ndarray], dict[str, Any]]:
    length = draw(st.floats(15, 120))
    width = draw(st.floats(4, 25))
    skew = draw(st.floats(-0.3, 0.3)) * width
    region = np.array([[0, -width / 2], [length, -width / 2], [length + skew, width / 2], [skew, width / 2]])
    bottom = draw(st.floats(4.0, 25.0))
    top = bottom + draw(st.floats(0.5, 3.0))
    piers = []
    for k in range(draw(st.integers(0, 3))):
        x = (k + 1) * length / (len(range(3)) + 1) + skew / 2
        piers.append(rect(x - 0.5, -width / 4, x + 0.5, width / 4))
    params = dict(
        deck_top_m=top, deck_bottom_m=bottom, camera=P4P, max_pitch_deg=draw(st.sampled_from([30.0, 90.0])),
        top_offset_m=draw(st.floats(3, 10)), bottom_offset_m=draw(st.floats(2, 3)), side_offset_m=draw(st.floats(2.5, 6)),
        front_overlap=draw(st.floats(0.5, 0.9)), side_overlap=draw(st.floats(0.5, 0.9)),
        battery_s=draw(st.floats(600, 1800)), los_fov_deg=draw(st.floats(30, 90)),
    )  # fmt: skip
    return region, piers, params


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bridges())
def test_random_bridges_are_safe_spaced_and_within_battery_and_line_of_sight(bridge) -> None:
    region_uv, piers, kw = bridge
    region = build_region(region_uv, piers, [])
    p = PlanParams(**kw)
    plan = make_plan(region, p, FRAME)
    pos = np.array([w.position for w in plan.waypoints])
    # safety: min_offset_m from the deck block, obstacle margin from every pier below the deck
    for q in pos:
        dh = region.polygon.distance(Point(q[0], q[1]))
        dz = max(p.deck_bottom_m - q[2], q[2] - p.deck_top_m, 0.0)
        assert math.hypot(dh, dz) >= p.min_offset_m - 1e-6
        for pier in region.piers:
            if q[2] < p.deck_bottom_m + p.obstacle_margin_m:
                assert pier.distance(Point(q[0], q[1])) >= p.obstacle_margin_m - 1e-6
        assert p.min_height_agl_m - 1e-9 <= q[2] <= p.max_height_agl_m
    # spacing: consecutive photos along a straight row keep the overlap (never farther apart than the spacing)
    cov = {c.surface: c for c in plan.coverage}
    for a, b in zip(plan.waypoints, plan.waypoints[1:], strict=False):
        if a.surface == b.surface and a.row == b.row and a.take_photo and b.take_photo and np.allclose(a.view, b.view):
            step = np.linalg.norm(b.position - a.position)
            mid = Point(*((a.position[:2] + b.position[:2]) / 2))
            if any(pr.buffer(p.obstacle_margin_m + step).contains(mid) for pr in region.piers):
                continue  # the gap where waypoints inside an inflated pier were removed
            assert step <= cov[a.surface].waypoint_spacing_m + 1e-6
    # missions: within one battery (minus the reserve) and the line-of-sight angle
    for m in plan.missions:
        assert m.duration_s <= p.usable_battery_s + 1e-6
        assert max_angle_deg(m.operator, pos[m.first:m.first + m.count]) <= p.los_fov_deg + 1e-6
    assert sum(m.count for m in plan.missions) == len(plan.waypoints)

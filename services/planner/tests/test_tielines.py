"""Connectivity repair's geometry (issue #15) on seed 002 project 1's plan: seams between groups of photos, tie
chains that turn gradually and stay clear of the structure, and the loop's budget and stop, with a measure that
counts the tie photos bridging each weak link."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner import tielines as tl
from bridgeinspect.planner.flightpaths import PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS
from bridgeinspect.planner.geodesy import build_region
from bridgeinspect.planner.plan import Plan, make_plan
from bridgeinspect.planner.repair import safe


def project1(**kw: Any) -> Plan:
    """Seed 002 project 1: 36 m x 6 m, deck 4.5-6.8 m, piers at 12 and 24 m."""
    box = np.array([[0, -3], [36, -3], [36, 3], [0, 3]], float)
    piers = [box * [0, 0.9] + [[x - 0.8, 0], [x + 0.8, 0], [x + 0.8, 0], [x - 0.8, 0]] for x in (12, 24)]
    return make_plan(build_region(box, piers, []), PlanParams(deck_top_m=6.8, deck_bottom_m=4.5,
                     camera=CAMERA_PRESETS["dji-phantom-4-pro"], **kw), LocalFrame(-33.8166, 150.8710, 30.0, 90.0))


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b, -1.0, 1.0))))


def test_groups_are_missions_and_rows() -> None:
    plan = project1()
    top = tl.group_of(plan, "top-1")
    assert top and all(plan.waypoints[i].mission_id == "top-1" and plan.waypoints[i].take_photo for i in top)
    row = tl.group_of(plan, "left-1/2")
    assert row and {plan.waypoints[i].row for i in row} == {2} and set(row) < set(tl.group_of(plan, "left-1"))


def test_seams_tie_neighbouring_faces_not_opposite_ones() -> None:
    plan = project1()
    pairs = tl.seam(plan, tl.group_of(plan, "top-1"), tl.group_of(plan, "left-1"), 1)
    assert len(pairs) >= 20  # along the 36 m deck edge
    # The left side's seam row is its 45-degree top row, the one seed 002 turns towards the top mission.
    assert {plan.waypoints[j].pitch_deg for _, j in pairs} == {-45.0}
    assert tl.seam(plan, tl.group_of(plan, "left-1"), tl.group_of(plan, "right-1"), 1) == []
    assert tl.seam(plan, tl.group_of(plan, "top-1"), tl.group_of(plan, "bottom-1"), 1) == []  # turned 180 degrees
    assert tl.seam(plan, [], tl.group_of(plan, "top-1"), 1) == []
    every_other = tl.seam(plan, tl.group_of(plan, "top-1"), tl.group_of(plan, "left-1"), 2)
    assert len(every_other) == math.ceil(len(pairs) / 2)


def test_chains_turn_in_small_steps_and_stay_safe() -> None:
    plan = project1(max_pitch_deg=30.0)
    wps = plan.waypoints
    for a, b in (("top-1", "left-1"), ("right-1", "bottom-1"), ("left-1/3", "left-1/4")):
        pairs = tl.seam(plan, tl.group_of(plan, a), tl.group_of(plan, b), 1)
        assert pairs, (a, b)
        for i, j in pairs[::5]:
            c = tl.chain(plan, wps[i], wps[j])
            assert c, (a, b)
            axes = [wps[i].optical_axis()] + [w.optical_axis() for w in c] + [wps[j].optical_axis()]
            turns = [_angle(x, y) for x, y in zip(axes, axes[1:], strict=False)]
            # Each step within STEP_DEG, unless a tie photo skipped for safety leaves a gap of two steps, and
            # the gimbal's +30 degree limit clips the pitch towards the soffit.
            assert max(turns) <= 2 * tl.STEP_DEG + 1e-6 and np.median(turns) <= tl.STEP_DEG + 1e-6, (a, b, turns)
            for w in c:
                assert safe(plan, w.position) and w.added_by_optimizer and w.take_photo
                assert plan.params.min_pitch_deg <= w.pitch_deg <= plan.params.max_pitch_deg


def _bridging(plan: Plan, x: tl.Link) -> tl.Link:
    """A stand-in share: tie photos near both groups' seam over the seam's length (half a share per station
    pair of the seam with a tie photo within a footprint of both ends' targets)."""
    a, b = tl.group_of(plan, x.a.split("~")[0]), tl.group_of(plan, x.b.split("~")[0])
    ties = [w for w in plan.waypoints if w.added_by_optimizer]
    pairs = tl.seam(plan, a, b, 1)
    if not pairs or not ties:
        return x
    t = np.array([w.position + w.optical_axis() * w.distance_m for w in ties])
    hit = 0
    for i, j in pairs:
        mid = 0.5 * (tl._target(plan.waypoints[i]) + tl._target(plan.waypoints[j]))  # noqa: SLF001
        hit += bool((np.linalg.norm(t - mid, axis=1) < 1.0).any())
    return tl.Link(x.kind, x.a, x.b, min(1.0, x.share + 0.5 * hit / len(pairs)))


def test_repair_ties_weak_links_within_budget_and_reports_the_unbridgeable() -> None:
    plan = project1(max_pitch_deg=30.0)
    n0, t0 = plan.photo_count, plan.duration_s
    weak = [tl.Link("consecutive_missions", "top-1", "left-1", 0.12),
            tl.Link("consecutive_missions", "left-1", "right-1", 0.0),
            tl.Link("consecutive_missions", "right-1", "bottom-1", 0.0)]
    calls: list[int] = []

    def measure(p: Plan) -> list[tl.Link]:
        calls.append(p.photo_count)
        return [_bridging(p, x) for x in weak]

    r = tl.repair_ties(plan, measure, links=weak)
    assert r.added == plan.photo_count - n0 > 0 and r.added <= math.ceil(0.25 * n0)
    assert r.added_time_s == plan.duration_s - t0 > 0
    after = {(x.a, x.b): x.share for x in r.links_after}
    assert after[("top-1", "left-1")] >= tl.MIN_SHARE and after[("right-1", "bottom-1")] >= tl.MIN_SHARE
    # Opposite faces have nothing to tie along, unless tie photos under the deck joined the side missions.
    assert {(x.a, x.b) for x in r.unbridged} <= {("left-1", "right-1")}
    assert r.iterations == len(calls) >= 1
    # The plan stays flyable: missions re-sliced over every waypoint, in one battery each.
    assert sum(m.count for m in plan.missions) == len(plan.waypoints)
    assert all(m.duration_s <= plan.params.usable_battery_s + 1e-6 for m in plan.missions)


def test_repair_ties_respects_a_small_budget() -> None:
    plan = project1(max_pitch_deg=30.0)
    n0 = plan.photo_count
    weak = [tl.Link("consecutive_missions", "right-1", "bottom-1", 0.0)]
    r = tl.repair_ties(plan, lambda p: weak, links=weak, max_added=7)
    assert r.added == 7 == plan.photo_count - n0

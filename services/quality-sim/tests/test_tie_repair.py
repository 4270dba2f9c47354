"""Connectivity repair (planner tielines) against quality-sim's own connectivity measure (issue #15): a 12 m deck's
plan evaluated on its block model, weak links tied, and measured again."""

from __future__ import annotations

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner import tielines as tl
from bridgeinspect.planner.flightpaths import PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS
from bridgeinspect.planner.geodesy import build_region
from bridgeinspect.planner.plan import Plan, make_plan, world_to_camera
from bridgeinspect.quality_sim import connectivity as cn
from bridgeinspect.quality_sim import evaluation as ev
from bridgeinspect.quality_sim.render.cameras import Camera

P4P = CAMERA_PRESETS["dji-phantom-4-pro"]
K = Camera(P4P.width_px, P4P.height_px, P4P.fx_px, P4P.fy_px, P4P.cx_px, P4P.cy_px)
BOX = np.array([[0, -3], [12, -3], [12, 3], [0, 3]], float)


def small_plan() -> Plan:
    params = PlanParams(deck_top_m=6.8, deck_bottom_m=4.5, camera=P4P, max_pitch_deg=30.0)
    return make_plan(build_region(BOX, [], []), params, LocalFrame(-33.8166, 150.8710, 30.0, 90.0))


def measure(plan: Plan) -> list[tl.Link]:
    """EvaluatePlan's connectivity of the plan's photo waypoints on the deck's block model (ENU = bridge frame
    here: heading 90 degrees puts the bridge axis east)."""
    model = ev.block_model(plan.to_enu(np.c_[BOX, np.zeros(4)])[:, :2], [], deck_top_m=6.8, deck_bottom_m=4.5)
    pos, hd = plan.positions_enu(), plan.headings_deg()
    photos = [i for i, w in enumerate(plan.waypoints) if w.take_photo]
    frames = [ev.Frame(str(i), world_to_camera(hd[i], plan.waypoints[i].pitch_deg), pos[i]) for i in photos]
    r = ev.evaluate(model, frames, K, ray_grid_columns=48)
    links = cn.plan_connectivity(r.cells_seen, np.array([f.R for f in frames]), ev.HIT_CELL_M,
                                 [plan.waypoints[i].mission_id for i in photos], [plan.waypoints[i].row for i in photos])
    return [tl.Link(x.kind, x.a, x.b, x.share) for x in links]


def test_tie_photos_raise_the_weak_links_of_the_measure() -> None:
    plan = small_plan()
    n0 = plan.photo_count
    r = tl.repair_ties(plan, measure)
    before = {(x.kind, x.a, x.b): x.share for x in r.links_before}
    after = {(x.kind, x.a, x.b): x.share for x in r.links_after}
    weak = {k: v for k, v in before.items() if v < tl.MIN_SHARE}
    assert weak, before  # the plan as seed 002 shapes it leaves some links weak
    assert r.added == plan.photo_count - n0 > 0
    for k, v in weak.items():
        if k in after and (k[1], k[2]) not in {(x.a, x.b) for x in r.unbridged}:
            assert after[k] > v, (k, v, after[k])
    assert sum(v < tl.MIN_SHARE for v in after.values()) < len(weak), (before, after)

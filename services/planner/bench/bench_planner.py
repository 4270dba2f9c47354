"""Benchmark: plan seed 002 project 1 (Table 2/3) and a 200 m project-2-sized bridge; the last line is JSON."""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner import exports
from bridgeinspect.planner.flightpaths import BOTTOM, LEFT, RIGHT, TOP, PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS
from bridgeinspect.planner.geodesy import build_region
from bridgeinspect.planner.plan import make_plan

FRAME = LocalFrame(-33.8166, 150.8710, 30.0, 90.0)
PAPER = {"top": 217, "sides": 693, "bottom": 399, "total": 1309, "distance_m": 1871, "minutes": 64, "batteries": 4}


def rect(u0: float, v0: float, u1: float, v1: float) -> np.ndarray:
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], float)


def project(length: float, width: float, top: float, bottom: float, piers_x: list[float], **kw: Any) -> dict:
    region = build_region(rect(0, -width / 2, length, width / 2),
                          [rect(x - 0.8, -width / 2 + 0.3, x + 0.8, width / 2 - 0.3) for x in piers_x], [])
    t0 = time.perf_counter()
    plan = make_plan(region, PlanParams(deck_top_m=top, deck_bottom_m=bottom, camera=CAMERA_PRESETS["dji-phantom-4-pro"],
                                        **kw), FRAME)
    t_plan = time.perf_counter() - t0
    t0 = time.perf_counter()
    exports.qgc_zip(plan), exports.litchi_zip(plan), exports.kml(plan), exports.geojson(plan)
    t_exp = time.perf_counter() - t0
    return {"waypoints": len(plan.waypoints), "top": plan.count(TOP), "sides": plan.count(LEFT) + plan.count(RIGHT),
            "bottom": plan.count(BOTTOM), "distance_m": round(plan.distance_m, 1),
            "minutes": round(plan.duration_s / 60, 1), "batteries": len(plan.missions),
            "missions": [(m.mission_id, m.count, round(m.duration_s / 60, 1), round(m.los_angle_deg, 1)) for m in plan.missions],
            "plan_s": round(t_plan, 3), "exports_s": round(t_exp, 3)}


def main() -> int:
    p1 = project(36.0, 6.0, 6.8, 4.5, [12.0, 24.0], max_pitch_deg=CAMERA_PRESETS["dji-phantom-4-pro"].max_pitch_deg)
    p1_up = project(36.0, 6.0, 6.8, 4.5, [12.0, 24.0], max_pitch_deg=90.0)
    p2 = project(200.0, 22.5, 19.4, 18.2, [50.0, 100.0, 150.0], max_pitch_deg=30.0)
    print(f"{'':28}{'paper':>8}{'P4P +30':>9}{'camera up':>10}", file=sys.stderr)
    for k in ("top", "sides", "bottom", "waypoints", "distance_m", "minutes", "batteries"):
        print(f"{k:28}{PAPER.get(k, PAPER['total']) if k != 'waypoints' else PAPER['total']:>8}{p1[k]:>9}{p1_up[k]:>10}",
              file=sys.stderr)
    print(f"project 2 (200 m x 22.5 m): {p2['waypoints']} waypoints, {p2['batteries']} missions, plan {p2['plan_s']} s",
          file=sys.stderr)
    print(json.dumps({"project1": p1, "project1_camera_up": p1_up, "project2": p2,
                      "plan_s": p1["plan_s"], "plan_s_project2": p2["plan_s"]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: evaluate a ~1,300-frame plan against the 45-element seed 002 project-1 twin; last line JSON."""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner.flightpaths import PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS
from bridgeinspect.planner.geodesy import build_region
from bridgeinspect.planner.plan import make_plan, world_to_camera
from bridgeinspect.quality_sim import evaluation as ev
from bridgeinspect.quality_sim.render.cameras import Camera
from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

P4P = CAMERA_PRESETS["dji-phantom-4-pro"]
REGION = np.array([[0, -3], [36, -3], [36, 3], [0, 3]], float)
PIERS = [np.array([[x - 0.8, -2.7], [x + 0.8, -2.7], [x + 0.8, 2.7], [x - 0.8, 2.7]]) for x in (12, 24)]


def main() -> int:
    # 80% overlap and the camera pointing up give a plan of the paper's size (about 1,300 photos)
    params = PlanParams(deck_top_m=6.8, deck_bottom_m=4.5, camera=P4P, max_pitch_deg=90.0, front_overlap=0.83,
                        side_overlap=0.83)
    plan = make_plan(build_region(REGION, PIERS, []), params, LocalFrame(-33.8166, 150.8710, 30.0, 90.0))
    pos, hd = plan.positions_enu(), plan.headings_deg()
    frames = [ev.Frame(str(i), world_to_camera(hd[i], w.pitch_deg), pos[i]) for i, w in enumerate(plan.waypoints)
              if w.take_photo]
    model = ev.model_from_twin(build_bridge(preset("seed002-project1")))
    K = Camera(P4P.width_px, P4P.height_px, P4P.fx_px, P4P.fy_px, P4P.cx_px, P4P.cy_px)
    workers = int(os.environ.get("BENCH_WORKERS", "2"))
    ev.evaluate(model, frames[:20], K, workers=workers)  # warm-up
    t0 = time.perf_counter()
    r = ev.evaluate(model, frames, K, roi_enu=REGION, workers=workers)
    dt = time.perf_counter() - t0
    s = r.summary
    print(f"{len(frames)} frames x {len(model.element_ids)} elements, {r.rays_cast:,} rays on {workers} threads: "
          f"{dt:.2f} s ({len(frames) / dt:.0f} frames/s, {r.rays_cast / dt / 1e6:.1f} M rays/s)", file=sys.stderr)
    for m in ev.METRICS:
        print(f"  {m:12}" + "  ".join(f"{c} {s[m][c]['count']} ({s[m][c]['percent']}%)"
                                      for c in ("not_met", "acceptable", "satisfactory")), file=sys.stderr)
    print(json.dumps({"frames": len(frames), "elements": len(model.element_ids), "workers": workers,
                      "evaluate_s": round(dt, 3), "frames_per_s": round(len(frames) / dt, 1),
                      "rays_per_s": round(r.rays_cast / dt), "rays_cast": r.rays_cast, "summary": s}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

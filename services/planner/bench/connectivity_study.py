"""Issue #15 study: the planner's plan for a twin, its connectivity links (quality-sim's EvaluatePlan library
in-process, against the twin's own elements) before and after connectivity repair, and the photos and flight
time the repair adds. The last printed line is one JSON object.

    python services/planner/bench/connectivity_study.py [--preset default --seed 7 --threshold 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

from bridgeinspect.planner import requests as planner_requests
from bridgeinspect.planner import responses as planner_responses
from bridgeinspect.planner import tielines
from bridgeinspect.planner.plan import Plan, make_plan
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim import connectivity, viewpoints
from bridgeinspect.quality_sim import evaluation as ev
from bridgeinspect.quality_sim.requests import PRESETS, twin_from
from bridgeinspect.quality_sim.responses import twin_geometry
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs


def twin_request(preset: str, seed: int) -> tuple[qs.TwinSource, planner_pb2.PlanFlightRequest]:
    code = {v: k for k, v in PRESETS.items()}[preset]
    source = qs.TwinSource(spec=qs.TwinSpec(preset=code, seed=seed))  # type: ignore[arg-type]
    return source, planner_pb2.PlanFlightRequest(geometry=twin_geometry(twin_from(source)))


def plan_for(req: planner_pb2.PlanFlightRequest) -> Plan:
    inputs = planner_requests.checked(req)
    return make_plan(inputs.region, inputs.params, inputs.frame, operators=inputs.operators, home=inputs.home)


class LocalEvaluation:
    """EvaluatePlan's library path on a plan: frames from the plan's FlightPlan message, the twin's elements,
    and the connectivity links of the photo waypoints' missions and rows."""

    def __init__(self, source: qs.TwinSource, req: planner_pb2.PlanFlightRequest, ray_columns: int = 192) -> None:
        self.model = ev.model_from_twin(twin_from(source))
        self.req = req
        self.calls = 0
        self.ray_columns = ray_columns

    @lru_cache(maxsize=8)  # noqa: B019 - a study object, few plans
    def _run(self, key: bytes) -> tuple[list, list]:
        from bridgeinspect.common.v1 import domain_pb2

        fp = domain_pb2.FlightPlan.FromString(key)
        frames, cam, frame, geometry = viewpoints.plan_evaluation_inputs(fp)
        roi = viewpoints.polygon_enu(geometry.region, frame) if geometry is not None and frame is not None else None
        t0 = time.perf_counter()
        result = ev.evaluate(self.model, frames, cam, roi_enu=roi, ray_grid_columns=self.ray_columns)
        wps = viewpoints.photo_waypoints(fp)
        links = connectivity.plan_connectivity(result.cells_seen, np.array([f.R for f in frames]), ev.HIT_CELL_M,
                                               [w.mission_id for w in wps], [w.row for w in wps])
        self.calls += 1
        print(f"  evaluation {self.calls}: {len(frames)} frames in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        return result.elements, links

    def run(self, plan: Plan) -> tuple[list, list]:
        return self._run(planner_responses.flight_plan(plan, self.req.geometry).SerializeToString())


def link_rows(links: list) -> list[dict]:
    return [{"kind": x.kind, "a": x.a, "b": x.b, "percent": round(100 * x.share, 1)} for x in links]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="default")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--threshold", type=float, default=100 * tielines.MIN_SHARE, help="repair links below, percent")
    ap.add_argument("--ray-columns", type=int, default=192, help="EvaluatePlan's ray_grid_columns")
    ap.add_argument("--write-plans", default="", help="folder: write the plan before and after as flight plan JSON")
    a = ap.parse_args()
    source, req = twin_request(a.preset, a.seed)
    plan = plan_for(req)
    evaluation = LocalEvaluation(source, req, a.ray_columns)
    if a.write_plans:
        out = Path(a.write_plans)
        out.mkdir(parents=True, exist_ok=True)
        (out / "plan_before.json").write_text(json.dumps(planner_responses.plan_json(
            planner_responses.flight_plan(plan, req.geometry))))
    photos0, minutes0 = plan.photo_count, plan.duration_s / 60

    def measure(p: Plan) -> list[tielines.Link]:
        return [tielines.Link(x.kind, x.a, x.b, x.share) for x in evaluation.run(p)[1]]

    t0 = time.perf_counter()
    result = tielines.repair_ties(plan, measure, min_share=a.threshold / 100)
    seconds = time.perf_counter() - t0
    after = {(x.kind, x.a, x.b): x for x in result.links_after}
    print(f"plan: {photos0} photos, {minutes0:.1f} min; repaired: {plan.photo_count} photos (+{result.added}), "
          f"{plan.duration_s / 60:.1f} min (+{result.added_time_s / 60:.1f}), {result.iterations} iterations, "
          f"{seconds:.0f} s", file=sys.stderr)
    print(f"{'link':58} before   after", file=sys.stderr)
    for x in result.links_before:
        y = after.get((x.kind, x.a, x.b))
        print(f"  {x.kind:20} {x.a:>14} -> {x.b:<14} {100 * x.share:6.1f} % "
              f"{'' if y is None else f'{100 * y.share:6.1f} %'}", file=sys.stderr)
    for k, y in after.items():
        if not any((x.kind, x.a, x.b) == k for x in result.links_before):
            print(f"  {y.kind:20} {y.a:>14} -> {y.b:<14}      -  {100 * y.share:6.1f} %", file=sys.stderr)
    if a.write_plans:
        (Path(a.write_plans) / "plan_after.json").write_text(json.dumps(planner_responses.plan_json(
            planner_responses.flight_plan(plan, req.geometry))))
    print(json.dumps({"photos_before": photos0, "photos_after": plan.photo_count, "added_photos": result.added,
                      "minutes_before": round(minutes0, 2), "minutes_after": round(plan.duration_s / 60, 2),
                      "added_minutes": round(result.added_time_s / 60, 2), "iterations": result.iterations,
                      "threshold_percent": a.threshold, "missions_after": [m.mission_id for m in plan.missions],
                      "links_before": link_rows(result.links_before), "links_after": link_rows(result.links_after),
                      "unbridged": link_rows(result.unbridged), "seconds": round(seconds, 1)}))


if __name__ == "__main__":
    main()

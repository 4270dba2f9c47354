"""The PlanFlight operation: plan, optionally repair against quality-sim's EvaluatePlan, write the plan JSON,
the exports (GeoJSON, KML, QGroundControl, Litchi, DJI WPML) and the renders."""

from __future__ import annotations

import json
from collections.abc import Callable

import grpc
import numpy as np

from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.planner.v1 import planner_pb2 as pb

from . import exports, plots, requests, responses
from .evaluator import GrpcEvaluator, links_of
from .geodesy import GeometryError
from .plan import Plan, make_plan
from .repair import repair
from .requests import SERVICE
from .tielines import repair_ties


def _optimize(ctx: OperationContext, req: pb.PlanFlightRequest, plan: Plan, channel: grpc.Channel,
              meta: pb.PlanFlightMetadata) -> pb.OptimizationResult:
    """Closed-loop repair of `plan` (in place) with quality-sim's evaluation over `channel`."""
    opts = requests.repair_options(req.options.optimize_options)
    evaluator = GrpcEvaluator(channel, req, ctx)

    def on_iteration(it: int, _elements: object) -> None:
        meta.optimize_iteration = it
        evaluator.percent = 30 + 40 * it / opts.max_iterations
        ctx.progress("optimize", evaluator.percent, f"repair iteration {it}")

    t0 = plan.duration_s
    result = repair(plan, evaluator, max_iterations=opts.max_iterations, max_added_waypoints=opts.max_added_waypoints,
                    max_added_time_s=opts.max_added_time_s, require_all=opts.require_all, on_iteration=on_iteration)
    out = responses.optimization_message(result)
    time_left = (opts.max_added_time_s or 0.5 * t0) - result.added_time_s
    first = evaluator.last_response
    if opts.connectivity and first is not None and time_left > 0:
        evaluator.stage, evaluator.percent = "connectivity", 72.0
        ctx.progress("connectivity", 72, "tie photos where connectivity links are weak")

        def measure(p: Plan) -> list:
            evaluator(p)
            assert evaluator.last_response is not None
            return links_of(evaluator.last_response)

        ties = repair_ties(plan, measure, min_share=opts.min_link_share, max_added=opts.max_tie_photos,
                           max_added_time_s=time_left, links=links_of(first))
        last = evaluator.last_response
        assert last is not None  # the coverage loop's evaluation at least
        responses.add_ties(out, ties, first.connectivity, last.connectivity,
                           [i for i, w in enumerate(plan.waypoints) if w.added_by_optimizer])
    if evaluator.last_response is not None:
        out.final_evaluation.CopyFrom(evaluator.last_response.evaluation_json)
    meta.evaluation_operation = ""
    return out


def _put_exports(ctx: OperationContext, plan: Plan, resp: pb.PlanFlightResponse) -> None:
    resp.geojson.CopyFrom(ctx.put_bytes(json.dumps(exports.geojson(plan)).encode(), "flight_plan.geojson",
                                        role="flight_plan_geojson", media_type="application/geo+json"))
    resp.kml.CopyFrom(ctx.put_bytes(exports.kml(plan).encode(), "flight_plan.kml", role="flight_plan_kml",
                                    media_type="application/vnd.google-earth.kml+xml"))
    resp.qgc_plan.CopyFrom(ctx.put_bytes(exports.qgc_zip(plan), "flight_plan_qgc.zip", role="flight_plan_qgc",
                                         media_type="application/zip"))
    resp.litchi_csv.CopyFrom(ctx.put_bytes(exports.litchi_zip(plan), "flight_plan_litchi.zip",
                                           role="flight_plan_litchi", media_type="application/zip"))
    if plan.params.camera.make == "DJI":
        resp.dji_wpml.CopyFrom(ctx.put_bytes(exports.wpml_zip(plan), "flight_plan_wpml.zip", role="flight_plan_wpml",
                                             media_type="application/zip"))
    ctx.progress("renders", 88, "plan view and 3D")
    resp.plan_view_png.CopyFrom(ctx.put_bytes(plots.plan_view_png(plan), "plan_view.png",
                                              role="flight_plan_plan_view", media_type="image/png"))
    resp.plan_3d_png.CopyFrom(ctx.put_bytes(plots.plan_3d_png(plan), "plan_3d.png", role="flight_plan_3d",
                                            media_type="image/png"))


def plan_flight(ctx: OperationContext, req: pb.PlanFlightRequest, *,
                quality_sim: Callable[[], grpc.Channel] | None = None) -> pb.PlanFlightResponse:
    """The PlanFlight operation; `quality_sim` opens the channel to EvaluatePlan (None: optimize is off)."""
    meta = ctx.metadata
    assert isinstance(meta, pb.PlanFlightMetadata)
    ctx.progress("planning", 5, "capture paths and missions")
    try:
        inputs = requests.checked(req)
        plan = make_plan(inputs.region, inputs.params, inputs.frame, operators=inputs.operators, home=inputs.home)
    except GeometryError as exc:
        raise bad_field(exc.field, exc.rule, service=SERVICE) from None
    meta.waypoints_generated, meta.missions_cut = len(plan.waypoints), len(plan.missions)
    ctx.progress("planning", 30, f"{len(plan.waypoints)} waypoints in {len(plan.missions)} missions")
    resp = pb.PlanFlightResponse(warnings=plan.warnings, resolved_options=requests.resolved_options(req, inputs.params))
    if req.options.optimize:
        assert quality_sim is not None  # the servicer refuses optimize without quality_sim_target
        resp.optimization.CopyFrom(_optimize(ctx, req, plan, quality_sim(), meta))
    fp = responses.flight_plan(plan, req.geometry)
    resp.plan.CopyFrom(fp)
    resp.coverage.extend(responses.coverage(plan))
    seen = set()
    for m in plan.missions:
        key = tuple(np.round(m.operator, 3))
        if key not in seen:
            seen.add(key)
            resp.recommended_operator_positions.append(fp.missions[plan.missions.index(m)].operator_position)
    ctx.progress("exports", 75, "plan JSON")
    resp.plan_json.CopyFrom(ctx.put_json(responses.plan_json(fp), "flight_plan.json", role="flight_plan"))
    if not req.options.skip_exports:
        _put_exports(ctx, plan, resp)
    ctx.progress("done", 100, f"{len(plan.waypoints)} waypoints, {len(plan.missions)} missions")
    return resp

"""planner service, gRPC layer: PlanFlight, flight missions from a map polygon and bridge geometry (seed 002).

The servicer checks the request (contract rules, geometry and parameters) and starts an operation; the handler
plans, writes the exports and renders, and with `optimize` repairs the plan against quality-sim's EvaluatePlan
(over gRPC at `BRIDGEINSPECT_QUALITY_SIM_TARGET`). Algorithms live in the sibling modules and know no gRPC.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import grpc
import numpy as np
from google.longrunning import operations_grpc_pb2 as lro_grpc
from google.longrunning import operations_proto_pb2 as lro
from pydantic import Field

from bridgeinspect.core.channels import open_channel
from bridgeinspect.core.config import ServiceSettings
from bridgeinspect.core.errors import ServiceError, bad_field, from_rpc_error
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import start_operation
from bridgeinspect.core.validation import check_request
from bridgeinspect.planner.v1 import planner_pb2 as pb
from bridgeinspect.planner.v1 import planner_pb2_grpc
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qpb

from . import exports, plots, requests, responses
from .geodesy import GeometryError
from .plan import Plan, make_plan
from .repair import RepairResult, repair

SERVICE = "planner"
EVALUATE_TIMEOUT_S = 600.0


class PlannerSettings(ServiceSettings):
    """Planner settings: the shared ones plus where quality-sim's EvaluatePlan is served."""

    quality_sim_target: str = Field(default="", description="host:port of quality-sim for optimize; empty: off.")


def _checked(req: pb.PlanFlightRequest):  # noqa: ANN202
    """Region, parameters and frame of a request; GeometryError names the field."""
    params = requests.plan_params(req)
    frame, ground = requests.frame_of(req.geometry)
    region = requests.region_of(req.geometry, frame, ground)
    ops, home = requests.stands(req, frame, ground, params.operator_eye_height_m)
    return params, frame, region, ops, home


class PlannerServicer(planner_pb2_grpc.PlannerServiceServicer):
    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def PlanFlight(self, request: pb.PlanFlightRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        if request.HasField("geometry"):
            try:
                _checked(request)
            except GeometryError as exc:
                v.add(exc.field, exc.rule)
        v.raise_if_any()
        if request.options.optimize and not getattr(self.runtime.settings, "quality_sim_target", ""):
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_NOT_CONFIGURED",
                               "options.optimize needs BRIDGEINSPECT_QUALITY_SIM_TARGET (quality-sim EvaluatePlan)",
                               SERVICE, {"setting": "BRIDGEINSPECT_QUALITY_SIM_TARGET"})
        return start_operation(self.runtime, request, service=SERVICE)


# -- plan repair through quality-sim ---------------------------------------------------------------------------
@dataclass
class RemoteElement:
    element_id: str
    centroid: np.ndarray
    normal: np.ndarray
    in_roi: bool
    observations: int
    visibility_class: int
    resolution_class: int
    orientation_class: int


class GrpcEvaluator:
    """evaluate(plan) through quality-sim's EvaluatePlan over gRPC (an operation followed to its end)."""

    def __init__(self, channel: grpc.Channel, req: pb.PlanFlightRequest, ctx: OperationContext) -> None:
        self.channel = channel
        self.req, self.ctx = req, ctx
        self.last_response: qpb.EvaluatePlanResponse | None = None

    def __call__(self, plan: Plan) -> list[RemoteElement]:
        from bridgeinspect.quality_sim.v1 import quality_sim_pb2_grpc

        opt = self.req.options.optimize_options
        q = qpb.EvaluatePlanRequest(inspection=self.req.inspection,
                                    flight_plan=responses.flight_plan(plan, self.req.geometry))
        if opt.HasField("prior_model"):
            q.prior_model.CopyFrom(opt.prior_model)
        else:
            q.prior_model.block_model_geometry.CopyFrom(self.req.geometry)
        q.options.CopyFrom(opt.evaluation)
        q.options.skip_renders = True
        try:
            op = quality_sim_pb2_grpc.QualitySimServiceStub(self.channel).EvaluatePlan(q, timeout=30)
            ops = lro_grpc.OperationsStub(self.channel)
            deadline = time.monotonic() + EVALUATE_TIMEOUT_S
            meta: pb.PlanFlightMetadata = self.ctx.metadata  # type: ignore[assignment]
            meta.evaluation_operation = op.name
            while not op.done and time.monotonic() < deadline:
                self.ctx.check_cancelled()
                op = ops.WaitOperation(lro.WaitOperationRequest(name=op.name), timeout=30)
        except grpc.RpcError as err:
            e = from_rpc_error(err)
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_UNAVAILABLE",
                               f"quality-sim EvaluatePlan failed: {e.message}", SERVICE, {"upstream_reason": e.reason}) from None
        if not op.done:
            raise ServiceError(grpc.StatusCode.DEADLINE_EXCEEDED, "EVALUATION_TIMEOUT", "EvaluatePlan did not finish",
                               SERVICE)
        if op.HasField("error"):
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_FAILED",
                               f"EvaluatePlan failed: {op.error.message}", SERVICE)
        resp = qpb.EvaluatePlanResponse()
        op.response.Unpack(resp)
        self.last_response = resp
        v = lambda m: np.array([m.x, m.y, m.z])  # noqa: E731
        return [RemoteElement(e.element_id, v(e.centroid_enu), v(e.normal_enu), e.in_region_of_interest,
                              e.observations, e.visibility_class, e.resolution_class, e.orientation_class)
                for e in resp.elements]


def summary_message(s: dict) -> qpb.EvaluationSummary:
    """repair.table4 dict -> EvaluationSummary."""
    out = qpb.EvaluationSummary(element_count=s["element_count"],
                                region_of_interest_element_count=s["region_of_interest_element_count"])
    for metric, enum in (("visibility", qpb.QUALITY_METRIC_VISIBILITY), ("resolution", qpb.QUALITY_METRIC_RESOLUTION),
                         ("orientation", qpb.QUALITY_METRIC_ORIENTATION)):
        m = out.metrics.add(metric=enum, element_count=s[metric]["element_count"])
        for name, cls in (("not_met", qpb.QUALITY_CLASS_NOT_MET), ("acceptable", qpb.QUALITY_CLASS_ACCEPTABLE),
                          ("satisfactory", qpb.QUALITY_CLASS_SATISFACTORY)):
            m.classes.add(quality_class=cls, count=s[metric][name]["count"], percent=s[metric][name]["percent"])
    out.all_satisfactory = all(s[m]["satisfactory"]["count"] == s[m]["element_count"] for m in ("visibility", "resolution", "orientation"))
    return out


def optimization_message(r: RepairResult) -> pb.OptimizationResult:
    out = pb.OptimizationResult(iterations=r.iterations, stop_reason=r.stop_reason,
                                summary_before=summary_message(r.summary_before),
                                summary_after=summary_message(r.summary_after), added_waypoint_count=r.added,
                                changed_waypoint_indices=r.changed_indices, unsatisfied_element_ids=r.unsatisfied)
    out.added_flight_time.FromNanoseconds(int(max(r.added_time_s, 0.0) * 1e9))
    return out


# -- the operation ---------------------------------------------------------------------------------------------
def plan_flight(ctx: OperationContext, req: pb.PlanFlightRequest, *,
                quality_sim: Callable[[], grpc.Channel] | None = None) -> pb.PlanFlightResponse:
    meta: pb.PlanFlightMetadata = ctx.metadata  # type: ignore[assignment]
    ctx.progress("planning", 5, "capture paths and missions")
    try:
        params, frame, region, ops, home = _checked(req)
        plan = make_plan(region, params, frame, operators=ops, home=home)
    except GeometryError as exc:
        raise bad_field(exc.field, exc.rule, service=SERVICE) from None
    meta.waypoints_generated, meta.missions_cut = len(plan.waypoints), len(plan.missions)
    ctx.progress("planning", 30, f"{len(plan.waypoints)} waypoints in {len(plan.missions)} missions")
    resp = pb.PlanFlightResponse(warnings=plan.warnings, resolved_options=requests.resolved_options(req, params))
    o = req.options
    if o.optimize:
        opt = o.optimize_options
        assert quality_sim is not None  # the servicer refuses optimize without quality_sim_target
        evaluator = GrpcEvaluator(quality_sim(), req, ctx)

        def on_iteration(it: int, _elements: object) -> None:
            meta.optimize_iteration = it
            ctx.progress("optimize", 30 + 40 * it / (opt.max_iterations or 8), f"repair iteration {it}")

        added_t = opt.max_added_flight_time.seconds + opt.max_added_flight_time.nanos * 1e-9 if opt.HasField("max_added_flight_time") else 0.0
        result = repair(plan, evaluator, max_iterations=opt.max_iterations or 8,
                        max_added_waypoints=opt.max_added_waypoints, max_added_time_s=added_t,
                        require_all=opt.require_all_metrics_satisfactory, on_iteration=on_iteration)
        resp.optimization.CopyFrom(optimization_message(result))
        if evaluator.last_response is not None:
            resp.optimization.final_evaluation.CopyFrom(evaluator.last_response.evaluation_json)
        meta.evaluation_operation = ""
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
    if not o.skip_exports:
        resp.geojson.CopyFrom(ctx.put_bytes(__import__("json").dumps(exports.geojson(plan)).encode(), "flight_plan.geojson",
                                            role="flight_plan_geojson", media_type="application/geo+json"))
        resp.kml.CopyFrom(ctx.put_bytes(exports.kml(plan).encode(), "flight_plan.kml", role="flight_plan_kml",
                                        media_type="application/vnd.google-earth.kml+xml"))
        resp.qgc_plan.CopyFrom(ctx.put_bytes(exports.qgc_zip(plan), "flight_plan_qgc.zip", role="flight_plan_qgc",
                                             media_type="application/zip"))
        resp.litchi_csv.CopyFrom(ctx.put_bytes(exports.litchi_zip(plan), "flight_plan_litchi.zip",
                                               role="flight_plan_litchi", media_type="application/zip"))
        if params.camera.make == "DJI":
            resp.dji_wpml.CopyFrom(ctx.put_bytes(exports.wpml_zip(plan), "flight_plan_wpml.zip", role="flight_plan_wpml",
                                                 media_type="application/zip"))
        ctx.progress("renders", 88, "plan view and 3D")
        resp.plan_view_png.CopyFrom(ctx.put_bytes(plots.plan_view_png(plan), "plan_view.png",
                                                  role="flight_plan_plan_view", media_type="image/png"))
        resp.plan_3d_png.CopyFrom(ctx.put_bytes(plots.plan_3d_png(plan), "plan_3d.png", role="flight_plan_3d",
                                                media_type="image/png"))
    ctx.progress("done", 100, f"{len(plan.waypoints)} waypoints, {len(plan.missions)} missions")
    return resp


def register(server: grpc.Server, runtime: Runtime) -> None:
    target = getattr(runtime.settings, "quality_sim_target", "")

    def quality_sim() -> grpc.Channel:
        return open_channel(target, runtime.settings)

    runtime.operations.register(OperationSpec(
        pb.PlanFlightRequest, pb.PlanFlightResponse, pb.PlanFlightMetadata,
        lambda ctx, req: plan_flight(ctx, req, quality_sim=quality_sim if target else None)))
    planner_pb2_grpc.add_PlannerServiceServicer_to_server(PlannerServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["PlannerService"].full_name,),
    register=register,
    settings_type=PlannerSettings,
)

"""planner service, gRPC layer: PlanFlight, flight missions from a map polygon and bridge geometry (seed 002).

The servicer checks the request (contract rules, geometry and parameters, `requests`) and starts an operation;
the handler (`operations`) plans, writes the exports and renders, and with `optimize` repairs the plan against
quality-sim's EvaluatePlan (`evaluator`, over gRPC at `BRIDGEINSPECT_QUALITY_SIM_TARGET`). Algorithms live in
the sibling modules and know no gRPC.
"""

from __future__ import annotations

import grpc

from bridgeinspect.core.channels import open_channel
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.planner.v1 import planner_pb2 as pb
from bridgeinspect.planner.v1 import planner_pb2_grpc

from . import requests
from .operations import plan_flight
from .requests import SERVICE
from .settings import PlannerSettings


def _quality_sim_configured(servicer: OperationServicer, request: pb.PlanFlightRequest) -> None:
    if request.options.optimize and not getattr(servicer.runtime.settings, "quality_sim_target", ""):
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_NOT_CONFIGURED",
                           "options.optimize needs BRIDGEINSPECT_QUALITY_SIM_TARGET (quality-sim EvaluatePlan)",
                           SERVICE, {"setting": "BRIDGEINSPECT_QUALITY_SIM_TARGET"})


class PlannerServicer(OperationServicer, planner_pb2_grpc.PlannerServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    PlanFlight = long_running(requests.check_plan_flight, then=_quality_sim_configured)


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

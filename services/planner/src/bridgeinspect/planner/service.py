"""planner service, gRPC layer: flight missions from a map polygon and bridge geometry."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.planner.v1 import planner_pb2, planner_pb2_grpc

SERVICE = "planner"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "PlanFlight": Pending("flight planning from the region polygon and bridge geometry (seed 002)", 4),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(planner_pb2_grpc.PlannerServiceServicer, service=SERVICE, pending=PENDING)
    planner_pb2_grpc.add_PlannerServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(planner_pb2.DESCRIPTOR.services_by_name["PlannerService"].full_name,),
    register=register,
    default_grpc_port=50061,
    default_metrics_port=9161,
)

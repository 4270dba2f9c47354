"""reporter service, gRPC layer: agency-compliant inspection reports."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.reporter.v1 import reporter_pb2, reporter_pb2_grpc

SERVICE = "reporter"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "BuildReport": Pending("agency-compliant inspection reports"),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(reporter_pb2_grpc.ReporterServiceServicer, service=SERVICE, pending=PENDING)
    reporter_pb2_grpc.add_ReporterServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(reporter_pb2.DESCRIPTOR.services_by_name["ReporterService"].full_name,),
    register=register,
)

"""echo service, gRPC layer: Echo (scratch, reverted)."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.validation import validate
from bridgeinspect.echo.v1 import echo_pb2 as pb
from bridgeinspect.echo.v1 import echo_pb2_grpc

SERVICE = "echo"


class EchoServicer(echo_pb2_grpc.EchoServiceServicer):
    """Answers each request's text."""

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def Echo(self, request: pb.EchoRequest, context: grpc.ServicerContext) -> pb.EchoResponse:
        validate(request, service=SERVICE)
        return pb.EchoResponse(text=request.text)


def register(server: grpc.Server, runtime: Runtime) -> None:
    echo_pb2_grpc.add_EchoServiceServicer_to_server(EchoServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["EchoService"].full_name,),
    register=register,
)

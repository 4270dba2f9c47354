"""sfm service, gRPC layer: structure from motion and dense reconstruction."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.sfm.v1 import sfm_pb2, sfm_pb2_grpc

SERVICE = "sfm"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "Reconstruct": Pending("structure from motion and CPU dense reconstruction", 5),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(sfm_pb2_grpc.SfmServiceServicer, service=SERVICE, pending=PENDING)
    sfm_pb2_grpc.add_SfmServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(sfm_pb2.DESCRIPTOR.services_by_name["SfmService"].full_name,),
    register=register,
    default_grpc_port=50063,
    default_metrics_port=9163,
)

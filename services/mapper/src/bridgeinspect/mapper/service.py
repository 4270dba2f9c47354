"""mapper service, gRPC layer: detections into 3D."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.mapper.v1 import mapper_pb2, mapper_pb2_grpc

SERVICE = "mapper"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "LocateObjects": Pending("multi-view bounding-box intersection by least squares (seed 000)"),
    "MapDetections": Pending("3D spatial mapping of detections (seed 002 Algorithm 1)"),
    "RenderOrthoview": Pending("orthoview rendering of bridge surfaces"),
    "SegmentComponents": Pending("component recognition in point clouds (seed 001)"),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(mapper_pb2_grpc.MapperServiceServicer, service=SERVICE, pending=PENDING)
    mapper_pb2_grpc.add_MapperServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(mapper_pb2.DESCRIPTOR.services_by_name["MapperService"].full_name,),
    register=register,
)

"""detector service, gRPC layer: defect and bolt detection in images."""

from __future__ import annotations

import grpc

from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.detector.v1 import detector_pb2, detector_pb2_grpc

SERVICE = "detector"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "Detect": Pending("defect and bolt detection with YOLOv8-format ONNX models"),
    "RegisterModel": Pending("the detection model registry"),
    "GetModel": Pending("the detection model registry"),
    "ListModels": Pending("the detection model registry"),
    "UpdateModel": Pending("the detection model registry"),
    "DeleteModel": Pending("the detection model registry"),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(detector_pb2_grpc.DetectorServiceServicer, service=SERVICE, pending=PENDING)
    detector_pb2_grpc.add_DetectorServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(detector_pb2.DESCRIPTOR.services_by_name["DetectorService"].full_name,),
    register=register,
)

"""quality-sim service, gRPC layer: digital twin, capture simulation and pre-flight plan evaluation."""

from __future__ import annotations

import grpc
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending
from bridgeinspect.quality_sim.v1 import quality_sim_pb2, quality_sim_pb2_grpc

SERVICE = "quality-sim"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "EvaluatePlan": Pending("pre-flight visual quality evaluation of a plan (seed 002 Table 4)", 4),
    "SimulateCapture": Pending("rendering synthetic captures along a plan", 3),
    "GenerateTwin": Pending("the parametric synthetic bridge digital twin", 3),
    "GenerateDataset": Pending("named synthetic datasets (splice-plate, girder-span, detector-train/val)", 3),
    "SamplePointCloud": Pending("point clouds sampled from the digital twin", 3),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(quality_sim_pb2_grpc.QualitySimServiceServicer, service=SERVICE, pending=PENDING)
    quality_sim_pb2_grpc.add_QualitySimServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(quality_sim_pb2.DESCRIPTOR.services_by_name["QualitySimService"].full_name,),
    register=register,
    default_grpc_port=50062,
    default_metrics_port=9162,
)

"""quality-sim service, gRPC layer: digital twin, capture simulation, point clouds, datasets and plan evaluation.

The servicer checks each request (contract-level rules, then the service rules of `requests`, naming the
field) and starts a long-running operation; the handlers in `operations` convert the messages with `requests`
and `viewpoints`, run the library and answer with `responses`. Algorithms know no gRPC.
"""

from __future__ import annotations

import grpc

from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2_grpc

from . import operations, requests
from .requests import SERVICE


class QualitySimServicer(OperationServicer, quality_sim_pb2_grpc.QualitySimServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    EvaluatePlan = long_running(requests.check_evaluate_plan)
    SimulateCapture = long_running(requests.check_simulate_capture)
    GenerateTwin = long_running(requests.check_generate_twin)
    GenerateDataset = long_running(requests.check_generate_dataset)
    SamplePointCloud = long_running(requests.check_sample_point_cloud)


def register(server: grpc.Server, runtime: Runtime) -> None:
    ops = runtime.operations
    ops.register(OperationSpec(pb.EvaluatePlanRequest, pb.EvaluatePlanResponse, pb.EvaluatePlanMetadata, operations.evaluate_plan,
                               resumable=True))  # fmt: skip
    ops.register(OperationSpec(pb.SimulateCaptureRequest, pb.SimulateCaptureResponse, pb.SimulateCaptureMetadata,
                               operations.simulate_capture))  # fmt: skip
    ops.register(OperationSpec(pb.GenerateTwinRequest, pb.GenerateTwinResponse, pb.GenerateTwinMetadata, operations.generate_twin,
                               resumable=True))  # fmt: skip
    ops.register(OperationSpec(pb.GenerateDatasetRequest, pb.GenerateDatasetResponse, pb.GenerateDatasetMetadata,
                               operations.generate_dataset))  # fmt: skip
    ops.register(OperationSpec(pb.SamplePointCloudRequest, pb.SamplePointCloudResponse, pb.SamplePointCloudMetadata,
                               operations.sample_cloud, resumable=True))  # fmt: skip
    quality_sim_pb2_grpc.add_QualitySimServiceServicer_to_server(QualitySimServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["QualitySimService"].full_name,),
    register=register,
)

"""quality-sim service, gRPC layer: digital twin, capture simulation, point clouds, datasets and plan evaluation.

The servicer checks each request (contract-level rules, then the service rules of `requests`, naming the
field) and starts a long-running operation; the handlers in `operations` convert the messages with `requests`
and `viewpoints`, run the library and answer with `responses`. Algorithms know no gRPC.
"""

from __future__ import annotations

import grpc
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import start_operation
from bridgeinspect.core.validation import check_request
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2_grpc

from . import operations, requests
from .requests import SERVICE


class QualitySimServicer(quality_sim_pb2_grpc.QualitySimServiceServicer):
    """Validates each request and hands it to the operation manager."""

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def EvaluatePlan(self, request: pb.EvaluatePlanRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_evaluate_plan(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def SimulateCapture(self, request: pb.SimulateCaptureRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_simulate_capture(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def GenerateTwin(self, request: pb.GenerateTwinRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_generate_twin(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def GenerateDataset(self, request: pb.GenerateDatasetRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_generate_dataset(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def SamplePointCloud(self, request: pb.SamplePointCloudRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_sample_point_cloud(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)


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

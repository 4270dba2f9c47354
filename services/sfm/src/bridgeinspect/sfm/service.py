"""sfm service, gRPC layer: Reconstruct, structure from motion and CPU dense reconstruction (seeds 002, 000).

The servicer checks the request (`requests`) and starts an operation; its handler (`operations`) streams the
images into its work folder, runs the library and answers with `responses`. Algorithms know no gRPC.
"""

from __future__ import annotations

import grpc

from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc

from . import requests
from .operations import reconstruct
from .requests import SERVICE


class SfmServicer(OperationServicer, sfm_pb2_grpc.SfmServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    Reconstruct = long_running(requests.check_reconstruct, then=lambda _, request: requests.check_dense_mode(request))


def register(server: grpc.Server, runtime: Runtime) -> None:
    runtime.operations.register(OperationSpec(
        pb.ReconstructRequest, pb.ReconstructResponse, pb.ReconstructMetadata, reconstruct,
    ))
    sfm_pb2_grpc.add_SfmServiceServicer_to_server(SfmServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["SfmService"].full_name,),
    register=register,
)

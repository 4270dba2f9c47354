"""sfm service, gRPC layer: Reconstruct, structure from motion and CPU dense reconstruction (seeds 002, 000), and
the internal MapSubmodel (one sub-model of a split capture, for a coordinating Reconstruct on another replica).

The servicer checks the request (`requests`, `submodel_rpc`) and starts an operation; its handler (`operations`)
streams the images into its work folder, runs the library and answers with `responses`; with
BRIDGEINSPECT_SFM_SUBMODEL_TARGET set, a split capture's sub-models go to the replicas there
(`submodel_rpc.peer_mapping`). Algorithms know no gRPC.
"""

from __future__ import annotations

import grpc

from bridgeinspect.core.channels import open_channel
from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc

from . import requests, submodel_rpc
from .operations import reconstruct
from .requests import SERVICE
from .settings import SfmSettings


class SfmServicer(OperationServicer, sfm_pb2_grpc.SfmServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    Reconstruct = long_running(requests.check_reconstruct, then=lambda _, request: requests.check_dense_mode(request))
    MapSubmodel = long_running(submodel_rpc.check_map_submodel)


def register(server: grpc.Server, runtime: Runtime) -> None:
    settings = runtime.settings
    assert isinstance(settings, SfmSettings)
    submodels = submodel_rpc.peer_mapping(
        settings, lambda target: open_channel(target, settings, submodel_rpc.PEER_CHANNEL_OPTIONS))
    runtime.operations.register(OperationSpec(
        pb.ReconstructRequest, pb.ReconstructResponse, pb.ReconstructMetadata,
        lambda ctx, req: reconstruct(ctx, req, submodels=submodels),
    ))
    runtime.operations.register(OperationSpec(
        pb.MapSubmodelRequest, pb.MapSubmodelResponse, pb.MapSubmodelMetadata, submodel_rpc.map_submodel,
    ))
    sfm_pb2_grpc.add_SfmServiceServicer_to_server(SfmServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["SfmService"].full_name,),
    register=register,
    settings_type=SfmSettings,
)

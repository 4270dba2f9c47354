"""mapper service, gRPC layer: LocateObjects (seed 000 §3.3.2), MapDetections (seed 002 Algorithm 1),
RenderOrthoview (seed 002 Fig. 6 and 8c) and SegmentComponents (seed 001's region-growing baseline).

The servicer checks each request (`requests`, `orthorequests`, `segrequests`) and starts an operation; the
operations (`locating`, `detectionmapping`, `rendering`, `segmenting`) read their inputs from the store, check
what only the stored inputs can show before any work, run the library, write the artifacts and fill the
response.
"""

from __future__ import annotations

import grpc

from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.mapper.v1 import mapper_pb2 as pb
from bridgeinspect.mapper.v1 import mapper_pb2_grpc

from . import orthorequests, rendering, requests, segrequests
from .detectionmapping import map_detections
from .inputs import SERVICE, _scratch
from .locating import locate_objects
from .segmenting import segment_components

render_orthoview = _scratch(rendering.render_orthoview)


class MapperServicer(OperationServicer, mapper_pb2_grpc.MapperServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    LocateObjects = long_running(requests.check_locate_objects)
    MapDetections = long_running(requests.check_map_detections)
    RenderOrthoview = long_running(orthorequests.check_render_orthoview)
    SegmentComponents = long_running(segrequests.check_segment_components,
                                     then=lambda _, request: segrequests.check_method_runs(request))


def register(server: grpc.Server, runtime: Runtime) -> None:
    runtime.operations.register(OperationSpec(
        pb.LocateObjectsRequest, pb.LocateObjectsResponse, pb.LocateObjectsMetadata, locate_objects))
    runtime.operations.register(OperationSpec(
        pb.MapDetectionsRequest, pb.MapDetectionsResponse, pb.MapDetectionsMetadata, map_detections))
    runtime.operations.register(OperationSpec(
        pb.RenderOrthoviewRequest, pb.RenderOrthoviewResponse, pb.RenderOrthoviewMetadata, render_orthoview))
    runtime.operations.register(OperationSpec(
        pb.SegmentComponentsRequest, pb.SegmentComponentsResponse, pb.SegmentComponentsMetadata, segment_components))
    mapper_pb2_grpc.add_MapperServiceServicer_to_server(MapperServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["MapperService"].full_name,),
    register=register,
)

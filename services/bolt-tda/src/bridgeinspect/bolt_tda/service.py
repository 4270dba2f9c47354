"""bolt-tda service, gRPC layer: missing bolts by persistent homology."""

from __future__ import annotations

import grpc

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2, bolt_tda_pb2_grpc
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, with_pending

SERVICE = "bolt-tda"
# RPCs whose algorithms land with later issues answer UNIMPLEMENTED (after request validation).
PENDING = {
    "FindMissingBolts": Pending("missing-bolt detection by Alpha-complex persistent homology (seed 000)", 6),
}


def register(server: grpc.Server, runtime: Runtime) -> None:
    servicer = with_pending(bolt_tda_pb2_grpc.BoltTdaServiceServicer, service=SERVICE, pending=PENDING)
    bolt_tda_pb2_grpc.add_BoltTdaServiceServicer_to_server(servicer(), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(bolt_tda_pb2.DESCRIPTOR.services_by_name["BoltTdaService"].full_name,),
    register=register,
    default_grpc_port=50066,
    default_metrics_port=9166,
)

"""google.longrunning.Operations and OperationWatchService over one service's OperationManager.

Every service serves both; the gateway's are scoped to the caller's tenant (see _Scoped).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import empty_pb2

from bridgeinspect.common.v1 import operations_pb2, operations_pb2_grpc
from bridgeinspect.core.errors import not_found
from bridgeinspect.core.operations import OperationManager, inspection_of

# Resolves a call to the name prefix of the resources its caller may see ("tenants/{tenant}/"); None means all.
Scope = Callable[[grpc.ServicerContext], str]


class _Scoped:
    """Operation lookups limited to the caller's scope (the gateway's tenants); unlimited when scope is None.

    An operation belongs to the tenant of its inspection; one outside the caller's tenant, or with no
    inspection at all, answers NOT_FOUND, the same as a missing one, so a key learns nothing of others.
    """

    def __init__(self, manager: OperationManager, scope: Scope | None) -> None:
        self.manager = manager
        self.scope = scope

    def prefix(self, context: grpc.ServicerContext) -> str | None:
        return self.scope(context) if self.scope is not None else None

    def owned(self, name: str, context: grpc.ServicerContext) -> lro.Operation:
        prefix = self.prefix(context)
        op = self.manager.get(name)
        if prefix is not None and not inspection_of(op).startswith(prefix):
            raise not_found("operation", name, service=self.manager.service)
        return op


class OperationsServicer(operations_grpc_pb2.OperationsServicer):
    """google.longrunning.Operations for one service's operations."""

    def __init__(self, manager: OperationManager, scope: Scope | None = None) -> None:
        self.manager = manager
        self.scoped = _Scoped(manager, scope)

    def ListOperations(self, request: lro.ListOperationsRequest, context: grpc.ServicerContext) -> lro.ListOperationsResponse:
        ops, token = self.manager.list(filter_=request.filter, page_size=request.page_size,
                                       page_token=request.page_token, scope=self.scoped.prefix(context))
        return lro.ListOperationsResponse(operations=ops, next_page_token=token)

    def GetOperation(self, request: lro.GetOperationRequest, context: grpc.ServicerContext) -> lro.Operation:
        return self.scoped.owned(request.name, context)

    def DeleteOperation(self, request: lro.DeleteOperationRequest, context: grpc.ServicerContext) -> empty_pb2.Empty:
        self.scoped.owned(request.name, context)
        self.manager.delete(request.name)
        return empty_pb2.Empty()

    def CancelOperation(self, request: lro.CancelOperationRequest, context: grpc.ServicerContext) -> empty_pb2.Empty:
        self.scoped.owned(request.name, context)
        self.manager.cancel(request.name)
        return empty_pb2.Empty()

    def WaitOperation(self, request: lro.WaitOperationRequest, context: grpc.ServicerContext) -> lro.Operation:
        self.scoped.owned(request.name, context)
        timeout = request.timeout.ToTimedelta().total_seconds() if request.HasField("timeout") else 60.0
        remaining = context.time_remaining()
        if remaining is not None:
            timeout = min(timeout, max(0.0, remaining - 0.05))
        return self.manager.wait(request.name, timeout)


class OperationWatchServicer(operations_pb2_grpc.OperationWatchServiceServicer):
    """Server stream of one operation's changes."""

    def __init__(self, manager: OperationManager, scope: Scope | None = None) -> None:
        self.manager = manager
        self.scoped = _Scoped(manager, scope)

    def WatchOperation(
        self, request: operations_pb2.WatchOperationRequest, context: grpc.ServicerContext
    ) -> Iterator[operations_pb2.WatchOperationResponse]:
        stop = threading.Event()
        context.add_callback(stop.set)
        self.scoped.owned(request.name, context)  # NOT_FOUND before the stream starts
        for op in self.manager.watch(request.name, stop=stop):
            yield operations_pb2.WatchOperationResponse(operation=op)


def add_operation_services(server: grpc.Server, manager: OperationManager, *, scope: Scope | None = None
                           ) -> list[str]:
    """Serve both operation services; returns their full names (for reflection and health).

    `scope`, when given, limits every call to the operations of the caller's tenant (see _Scoped).
    """
    operations_grpc_pb2.add_OperationsServicer_to_server(OperationsServicer(manager, scope), server)
    operations_pb2_grpc.add_OperationWatchServiceServicer_to_server(OperationWatchServicer(manager, scope), server)
    return [
        lro.DESCRIPTOR.services_by_name["Operations"].full_name,
        operations_pb2.DESCRIPTOR.services_by_name["OperationWatchService"].full_name,
    ]

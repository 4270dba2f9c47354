"""Checks every service's contract must pass; each tests/contract/<service>/ calls them."""

from __future__ import annotations

import urllib.request
import uuid
from collections.abc import Callable

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message as pb_message
from google.rpc import error_details_pb2
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc
from grpc_status import rpc_status

from bridgeinspect.common.v1 import operations_pb2, operations_pb2_grpc
from bridgeinspect.core.localstack import ServiceProcess

GOOD_INSPECTION = "tenants/acme/bridges/br-1/inspections/in-1"


def decode_error(err: grpc.RpcError) -> tuple[error_details_pb2.ErrorInfo, list[str]]:
    """The ErrorInfo and the fields named in BadRequest of a rich gRPC error."""
    status = rpc_status.from_call(err)
    assert status is not None, f"no rich status in {err}"
    info = error_details_pb2.ErrorInfo()
    fields: list[str] = []
    for detail in status.details:
        if detail.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
            detail.Unpack(info)
        elif detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            detail.Unpack(bad)
            fields += [v.field for v in bad.field_violations]
    return info, fields


def check_health_and_reflection(channel: grpc.Channel, service_name: str) -> None:
    health = health_pb2_grpc.HealthStub(channel)
    for name in ("", service_name):
        resp = health.Check(health_pb2.HealthCheckRequest(service=name), timeout=5)
        assert resp.status == health_pb2.HealthCheckResponse.SERVING, name
    watch = health.Watch(health_pb2.HealthCheckRequest(service=service_name), timeout=5)
    assert next(iter(watch)).status == health_pb2.HealthCheckResponse.SERVING
    watch.cancel()
    refl = reflection_pb2_grpc.ServerReflectionStub(channel)
    responses = refl.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(list_services="")]),
                                          timeout=5)
    listed = {s.name for r in responses for s in r.list_services_response.service}
    assert {service_name, "google.longrunning.Operations", "grpc.health.v1.Health",
            "bridgeinspect.common.v1.OperationWatchService"} <= listed, listed


def call(channel: grpc.Channel, service_name: str, method: str, request: pb_message.Message,
         response_type: type[pb_message.Message] = lro.Operation) -> pb_message.Message:
    stub = channel.unary_unary(f"/{service_name}/{method}", request_serializer=type(request).SerializeToString,
                               response_deserializer=response_type.FromString)
    return stub(request, timeout=10)


def expect_error(code: grpc.StatusCode, fn: Callable[..., object], *args: object) -> tuple[error_details_pb2.ErrorInfo, list[str], str]:
    try:
        fn(*args)
    except grpc.RpcError as err:
        assert err.code() == code, f"expected {code}, got {err.code()}: {err.details()}"
        info, fields = decode_error(err)
        return info, fields, err.details() or ""
    raise AssertionError(f"expected {code}, the call succeeded")


def check_malformed_named(channel: grpc.Channel, service_name: str, method: str,
                          request_type: type[pb_message.Message]) -> None:
    """A bad inspection name and a bad request_id are INVALID_ARGUMENT naming those fields."""
    fields_of = request_type.DESCRIPTOR.fields_by_name
    if "inspection" in fields_of:
        req = request_type(inspection="not/a/resource")
        info, fields, _ = expect_error(grpc.StatusCode.INVALID_ARGUMENT, call, channel, service_name, method, req)
        assert "inspection" in fields and info.reason == "INVALID_ARGUMENT"
        assert info.domain.endswith(".bridgeinspect.dev")
    if "request_id" in fields_of:
        req = request_type(request_id="not-a-uuid")
        _, fields, _ = expect_error(grpc.StatusCode.INVALID_ARGUMENT, call, channel, service_name, method, req)
        assert "request_id" in fields


def check_pending(channel: grpc.Channel, service_name: str, method: str, request: pb_message.Message,
                  capability_word: str) -> None:
    """A well-formed request to an RPC not built yet answers UNIMPLEMENTED naming its capability."""
    info, _, message = expect_error(grpc.StatusCode.UNIMPLEMENTED, call, channel, service_name, method, request)
    assert info.reason == "NOT_IMPLEMENTED_YET"
    assert capability_word.lower() in message.lower(), message


def check_operations_service(channel: grpc.Channel, metadata: tuple[tuple[str, str], ...] = ()) -> None:
    """The shared Operations and watch services answer (with `metadata`, e.g. the gateway's API key)."""
    md = list(metadata)
    ops = operations_grpc_pb2.OperationsStub(channel)
    listed = ops.ListOperations(lro.ListOperationsRequest(page_size=10), timeout=5, metadata=md)
    assert isinstance(listed, lro.ListOperationsResponse)
    missing = f"operations/{uuid.uuid4().hex}"
    expect_error(grpc.StatusCode.NOT_FOUND, lambda: ops.GetOperation(lro.GetOperationRequest(name=missing),
                                                                      timeout=5, metadata=md))
    expect_error(grpc.StatusCode.NOT_FOUND, lambda: ops.CancelOperation(lro.CancelOperationRequest(name=missing),
                                                                         timeout=5, metadata=md))
    _, fields, _ = expect_error(grpc.StatusCode.INVALID_ARGUMENT, lambda: ops.ListOperations(
        lro.ListOperationsRequest(filter="colour=red"), timeout=5, metadata=md))
    assert fields == ["filter"]
    watch = operations_pb2_grpc.OperationWatchServiceStub(channel)

    def first_watch() -> None:
        next(iter(watch.WatchOperation(operations_pb2.WatchOperationRequest(name=missing), timeout=5,
                                       metadata=md)))

    expect_error(grpc.StatusCode.NOT_FOUND, first_watch)


def check_metrics(proc: ServiceProcess, method_fragment: str) -> None:
    with urllib.request.urlopen(f"http://127.0.0.1:{proc.metrics_port}/metrics", timeout=5) as resp:
        text = resp.read().decode()
    assert "bridgeinspect_rpc_total" in text
    assert method_fragment in text, f"{method_fragment} not counted in /metrics"


def check_graceful_stop(proc: ServiceProcess) -> None:
    assert proc.process is not None
    code = proc.process.stop(grace_s=15)
    assert code == 0, f"exit code {code} on SIGTERM\n{proc.process.tail()}"


def _fill_required(msg: pb_message.Message, depth: int = 0) -> None:
    """Set every REQUIRED field to a plausible value so a request passes contract-level checks."""
    from google.api import field_behavior_pb2
    from google.protobuf import descriptor

    for field in msg.DESCRIPTOR.fields:
        opts = field.GetOptions()
        if field_behavior_pb2.REQUIRED not in opts.Extensions[field_behavior_pb2.field_behavior]:
            continue
        repeated = field.is_repeated
        if field.type == descriptor.FieldDescriptor.TYPE_MESSAGE:
            sub = getattr(msg, field.name).add() if repeated else getattr(msg, field.name)
            sub.SetInParent()
            if depth < 6:
                _fill_required(sub, depth + 1)
            continue
        if field.type == descriptor.FieldDescriptor.TYPE_STRING:
            value: object = GOOD_INSPECTION if field.name.endswith("inspection") else "x"
        elif field.type == descriptor.FieldDescriptor.TYPE_BOOL:
            value = True
        elif field.type == descriptor.FieldDescriptor.TYPE_ENUM:
            value = 1
        elif field.type in (descriptor.FieldDescriptor.TYPE_BYTES,):
            value = b"x"
        else:
            value = 1
        if repeated:
            getattr(msg, field.name).append(value)
        else:
            setattr(msg, field.name, value)


def minimal_request(request_type: type[pb_message.Message]) -> pb_message.Message:
    req = request_type()
    fields = request_type.DESCRIPTOR.fields_by_name
    if "inspection" in fields:
        req.inspection = GOOD_INSPECTION  # type: ignore[attr-defined]
    if "request_id" in fields:
        req.request_id = str(uuid.uuid4())  # type: ignore[attr-defined]
    _fill_required(req)
    return req


def run_contract(proc: ServiceProcess, channel: grpc.Channel, service_module: object, service_name: str,
                 pending: dict[str, str]) -> None:
    """The whole contract for a service whose RPCs in `pending` (method -> capability word) are not built."""
    check_health_and_reflection(channel, service_name)
    service_desc = service_module.DESCRIPTOR.services_by_name[service_name.rsplit(".", 1)[1]]  # type: ignore[attr-defined]
    from google.protobuf import message_factory

    for method in service_desc.methods:
        request_type = message_factory.GetMessageClass(method.input_type)
        response_type = message_factory.GetMessageClass(method.output_type)
        check_malformed_named(channel, service_name, method.name, request_type)
        if method.name in pending:
            info, _, message = expect_error(grpc.StatusCode.UNIMPLEMENTED, call, channel, service_name,
                                            method.name, minimal_request(request_type), response_type)
            assert info.reason == "NOT_IMPLEMENTED_YET"
            assert pending[method.name].lower() in message.lower(), message
    check_operations_service(channel)
    check_metrics(proc, service_desc.methods[0].name)
    check_graceful_stop(proc)


def follow(channel: grpc.Channel, op: lro.Operation, timeout_s: float = 180) -> lro.Operation:
    """Follow an operation on the OperationWatchService stream to its end; the result agrees with GetOperation."""
    last = op
    watch = operations_pb2_grpc.OperationWatchServiceStub(channel)
    for update in watch.WatchOperation(operations_pb2.WatchOperationRequest(name=op.name), timeout=timeout_s):
        last = update.operation
        if last.done:
            break
    assert last.done, f"{op.name} did not finish in {timeout_s} s"
    got = operations_grpc_pb2.OperationsStub(channel).GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)
    assert got.done and got.SerializeToString() == last.SerializeToString()
    return got

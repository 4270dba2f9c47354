"""Command-line twin of every RPC, shared by all services.

    python -m bridgeinspect.<service>                      # serve (same as `serve`)
    python -m bridgeinspect.<service> methods              # list the RPCs
    python -m bridgeinspect.<service> call Method REQUEST  # REQUEST: protobuf JSON, @file.json or - (stdin)
    python -m bridgeinspect.<service> operations list|get|cancel|wait|watch [NAME]

`call` prints the response as JSON. For a long-running RPC it follows the operation with a progress bar
on stderr (stage and percent from its metadata) and prints the final response, or the error as a JSON
problem document with exit status 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import any_pb2, json_format, message_factory, symbol_database
from google.protobuf.descriptor import MethodDescriptor
from google.protobuf.message import Message

from bridgeinspect.common.v1 import operations_pb2, operations_pb2_grpc
from bridgeinspect.core.errors import from_rpc_error, from_status
from bridgeinspect.core.server import ServiceDefinition, run_service

TARGET_ENV = "BRIDGEINSPECT_TARGET"
API_KEY_ENV = "BRIDGEINSPECT_API_KEY"


def _methods(definition: ServiceDefinition) -> dict[str, tuple[str, MethodDescriptor]]:
    pool = symbol_database.Default().pool
    found: dict[str, tuple[str, MethodDescriptor]] = {}
    for full in definition.grpc_services:
        service = pool.FindServiceByName(full)
        for method in service.methods:
            found[method.name] = (full, method)
    return found


def _to_json(msg: Message) -> str:
    return json_format.MessageToJson(msg, preserving_proto_field_name=False, indent=2)


def _unpack_any(packed: any_pb2.Any) -> Message:
    cls = symbol_database.Default().GetSymbol(packed.TypeName())
    msg = cls()
    packed.Unpack(msg)
    return msg


def _read_request(text: str) -> str:
    if text == "-":
        return sys.stdin.read()
    if text.startswith("@"):
        with open(text[1:], encoding="utf-8") as fh:
            return fh.read()
    return text


def _progress_of(op: lro.Operation) -> tuple[float, str]:
    if not op.HasField("metadata"):
        return 0.0, ""
    meta = _unpack_any(op.metadata)
    info = getattr(meta, "info", None)
    if info is None:
        return 0.0, ""
    return info.progress.percent, f"{info.progress.stage}: {info.progress.message}"[:60]


def follow(channel: grpc.Channel, op: lro.Operation, *, quiet: bool = False) -> lro.Operation:
    """Watch an operation to its end with a progress bar on stderr; returns the finished operation."""
    from tqdm import tqdm

    watch = operations_pb2_grpc.OperationWatchServiceStub(channel)
    bar = tqdm(total=100.0, unit="%", file=sys.stderr, disable=quiet, bar_format="{l_bar}{bar}| {n:.0f}% {desc}")
    try:
        last = op
        for update in watch.WatchOperation(operations_pb2.WatchOperationRequest(name=op.name)):
            last = update.operation
            percent, desc = _progress_of(last)
            bar.n = percent
            bar.set_description_str(desc, refresh=False)
            bar.refresh()
            if last.done:
                break
        return last
    finally:
        bar.close()


def _print_operation_result(op: lro.Operation) -> int:
    if op.HasField("error"):
        print(json.dumps({"operation": op.name, "error": from_status(op.error).to_problem()}, indent=2))
        return 1
    if op.HasField("response"):
        print(_to_json(_unpack_any(op.response)))
        return 0
    print(_to_json(op))
    return 0


def _call(definition: ServiceDefinition, channel: grpc.Channel, ns: argparse.Namespace) -> int:
    methods = _methods(definition)
    if ns.method not in methods:
        print(f"unknown method {ns.method!r}; one of: {', '.join(sorted(methods))}", file=sys.stderr)
        return 2
    service, method = methods[ns.method]
    req_cls = message_factory.GetMessageClass(method.input_type)
    resp_cls = message_factory.GetMessageClass(method.output_type)
    try:
        request = json_format.Parse(_read_request(ns.request), req_cls())
    except (json_format.ParseError, json.JSONDecodeError, OSError) as exc:
        print(json.dumps({"error": f"request is not a valid {method.input_type.full_name}: {exc}"}), file=sys.stderr)
        return 2
    path = f"/{service}/{method.name}"
    if method.server_streaming:
        stream = channel.unary_stream(path, request_serializer=req_cls.SerializeToString,
                                      response_deserializer=resp_cls.FromString)
        for item in stream(request, timeout=ns.timeout):
            print(_to_json(item), flush=True)
        return 0
    call = channel.unary_unary(path, request_serializer=req_cls.SerializeToString,
                               response_deserializer=resp_cls.FromString)
    response = call(request, timeout=ns.timeout)
    if isinstance(response, lro.Operation) and not ns.no_wait:
        return _print_operation_result(follow(channel, response, quiet=ns.quiet))
    print(_to_json(response))
    return 0


def _operations(channel: grpc.Channel, ns: argparse.Namespace) -> int:
    from google.longrunning import operations_grpc_pb2

    stub = operations_grpc_pb2.OperationsStub(channel)
    if ns.action == "list":
        resp = stub.ListOperations(lro.ListOperationsRequest(filter=ns.filter or "", page_size=ns.page_size))
        print(_to_json(resp))
        return 0
    if not ns.name:
        print("an operation name is needed", file=sys.stderr)
        return 2
    if ns.action == "get":
        print(_to_json(stub.GetOperation(lro.GetOperationRequest(name=ns.name))))
    elif ns.action == "cancel":
        stub.CancelOperation(lro.CancelOperationRequest(name=ns.name))
        print(json.dumps({"cancel_requested": ns.name}))
    elif ns.action in ("wait", "watch"):
        op = stub.GetOperation(lro.GetOperationRequest(name=ns.name))
        return _print_operation_result(follow(channel, op, quiet=ns.quiet))
    return 0


# What a client interceptor calls to go on with the (amended) call; it returns the call, also a future.
_Continuation = Callable[[grpc.ClientCallDetails, Message], grpc.Call]


class _ApiKey(grpc.UnaryUnaryClientInterceptor, grpc.UnaryStreamClientInterceptor):
    """Adds the x-api-key metadata entry to every call."""

    def __init__(self, key: str) -> None:
        self.key = key

    def _details(self, details: grpc.ClientCallDetails) -> grpc.ClientCallDetails:
        metadata = list(details.metadata or []) + [("x-api-key", self.key)]
        return details._replace(metadata=metadata) if hasattr(details, "_replace") else _Details(
            details.method, details.timeout, metadata, details.credentials, details.wait_for_ready,
            details.compression)

    def intercept_unary_unary(self, continuation: _Continuation, details: grpc.ClientCallDetails,
                              request: Message) -> grpc.Call:
        return continuation(self._details(details), request)

    def intercept_unary_stream(self, continuation: _Continuation, details: grpc.ClientCallDetails,
                               request: Message) -> grpc.Call:
        return continuation(self._details(details), request)


class _Details(grpc.ClientCallDetails):
    def __init__(self, method: str, timeout: float | None, metadata: Sequence[tuple[str, str | bytes]] | None,
                 credentials: grpc.CallCredentials | None, wait_for_ready: bool | None,
                 compression: grpc.Compression | None) -> None:
        self.method, self.timeout, self.metadata = method, timeout, metadata
        self.credentials, self.wait_for_ready, self.compression = credentials, wait_for_ready, compression


def _channel(ns: argparse.Namespace) -> grpc.Channel:
    """Plaintext, TLS (--tls-ca) or mutual TLS (--tls-ca with --tls-cert and --tls-key), as the stack serves."""
    if not ns.tls_ca:
        return grpc.insecure_channel(ns.target)
    creds = grpc.ssl_channel_credentials(
        root_certificates=Path(ns.tls_ca).read_bytes(),
        private_key=Path(ns.tls_key).read_bytes() if ns.tls_key else None,
        certificate_chain=Path(ns.tls_cert).read_bytes() if ns.tls_cert else None)
    return grpc.secure_channel(ns.target, creds)


def main(definition: ServiceDefinition, argv: list[str] | None = None) -> int:
    """Entry point of `python -m bridgeinspect.<service>` and its console script."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] == "serve":
        return run_service(definition, argv[1:])
    parser = argparse.ArgumentParser(prog=f"bridgeinspect-{definition.name}", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    defaults = {"target": os.environ.get(TARGET_ENV, f"127.0.0.1:{definition.default_grpc_port}"),
                "timeout": 60.0, "quiet": False, "api_key": os.environ.get(API_KEY_ENV, ""),
                **{f"tls_{k}": os.environ.get(f"BRIDGEINSPECT_OUTBOUND_TLS_{k.upper()}_FILE", "")
                   for k in ("ca", "cert", "key")}}

    def common(p: argparse.ArgumentParser, default: Callable[[str], object]) -> None:
        # The same options before or after the sub-command; SUPPRESS keeps a sub-command from resetting them.
        p.add_argument("--target", default=default("target"), help="host:port of the service")
        p.add_argument("--timeout", type=float, default=default("timeout"), help="deadline in seconds")
        p.add_argument("--quiet", action="store_true", default=default("quiet"), help="no progress bar")
        p.add_argument("--api-key", default=default("api_key"),
                       help=f"tenant API key sent as x-api-key (gateway; default ${API_KEY_ENV})")
        for part, what in (("ca", "CA of the service's certificate: TLS"), ("cert", "client certificate: mTLS"),
                           ("key", "key of --tls-cert")):
            p.add_argument(f"--tls-{part}", default=default(f"tls_{part}"),
                           help=f"PEM {what} (default $BRIDGEINSPECT_OUTBOUND_TLS_{part.upper()}_FILE)")

    common(parser, defaults.get)
    shared = argparse.ArgumentParser(add_help=False)
    common(shared, lambda _: argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("methods", help="list the RPCs", parents=[shared])
    call = sub.add_parser("call", help="call one RPC with a protobuf-JSON request", parents=[shared])
    call.add_argument("method")
    call.add_argument("request", nargs="?", default="{}", help="JSON, @file.json or - for stdin")
    call.add_argument("--no-wait", action="store_true", help="print the operation, do not follow it")
    ops = sub.add_parser("operations", help="google.longrunning.Operations", parents=[shared])
    ops.add_argument("action", choices=["list", "get", "cancel", "wait", "watch"])
    ops.add_argument("name", nargs="?")
    ops.add_argument("--filter", default="")
    ops.add_argument("--page-size", type=int, default=50)
    ns = parser.parse_args(argv)
    if ns.command == "methods":
        for name, (service, method) in sorted(_methods(definition).items()):
            print(f"{service}/{name}({method.input_type.full_name}) -> {method.output_type.full_name}")
        return 0
    with _channel(ns) as raw:
        channel = grpc.intercept_channel(raw, _ApiKey(ns.api_key)) if ns.api_key else raw
        try:
            if ns.command == "call":
                return _call(definition, channel, ns)
            return _operations(channel, ns)
        except grpc.RpcError as err:
            print(json.dumps({"error": from_rpc_error(err).to_problem()}, indent=2))
            return 1

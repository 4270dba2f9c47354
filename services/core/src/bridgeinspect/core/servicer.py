"""Building a service's servicer from its generated base class.

Implemented RPCs are methods of the subclass. An RPC that starts a long-running operation is one line,
``Method = long_running(check, ...)`` on an `OperationServicer`: the contract-level checks, the service's own
rules, then the operation manager, the same for every service. RPCs whose algorithm lands with a later issue
are listed in ``pending`` and answer UNIMPLEMENTED naming that capability and issue, after the contract-level
request checks (so a malformed request is still INVALID_ARGUMENT, naming its field).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, NoReturn, TypeVar

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import unimplemented
from bridgeinspect.core.server import Runtime
from bridgeinspect.core.validation import Violations, check_request, validate

R = TypeVar("R", bound=pb_message.Message)


@dataclass(frozen=True)
class Pending:
    """An RPC not built yet: what it will do, and the issue that brings it."""

    capability: str
    issue: int | None = None


def _pending_method(service: str, method: str, pending: Pending) -> Callable[..., Any]:
    def handler(self: object, request: pb_message.Message, context: grpc.ServicerContext) -> NoReturn:
        validate(request, service=service)
        raise unimplemented(f"{method}: {pending.capability}", pending.issue, service=service)

    handler.__name__ = method
    handler.__doc__ = f"Not implemented yet: {pending.capability} (issue #{pending.issue})."
    return handler


def with_pending(base: type, *, service: str, pending: Mapping[str, Pending]) -> type:
    """A subclass of `base` whose `pending` methods answer UNIMPLEMENTED after request validation."""
    attrs = {name: _pending_method(service, name, p) for name, p in pending.items()}
    return type(f"{base.__name__}WithPending", (base,), attrs)


def start_operation(runtime: Runtime, request: pb_message.Message, *, service: str) -> lro.Operation:
    """Validate a long-running request and hand it to the operation manager."""
    validate(request, service=service)
    return runtime.operations.start(
        request,
        inspection=getattr(request, "inspection", ""),
        request_id=getattr(request, "request_id", ""),
    )


class OperationServicer:
    """Base of a servicer whose RPCs start long-running operations; `service` names it in every error."""

    service: ClassVar[str]

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime


RpcMethod = Callable[[OperationServicer, R, grpc.ServicerContext], lro.Operation]


def long_running(*checks: Callable[[R, Violations], None],
                 then: Callable[[OperationServicer, R], None] | None = None) -> RpcMethod[R]:
    """An RPC method that checks the request and starts its operation.

    The contract-level rules and each of `checks` add to one collector, so INVALID_ARGUMENT names every bad
    field at once; `then` runs after those hold, for rules that need them (or the runtime) and raise their
    own status.
    """

    def method(self: OperationServicer, request: R, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=self.service)
        for check in checks:
            check(request, v)
        v.raise_if_any()
        if then is not None:
            then(self, request)
        # Checked once above: the operation manager is handed the request directly.
        return self.runtime.operations.start(
            request,
            inspection=getattr(request, "inspection", ""),
            request_id=getattr(request, "request_id", ""),
        )

    return method

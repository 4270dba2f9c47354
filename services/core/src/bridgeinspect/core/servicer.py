"""Building a service's servicer from its generated base class.

Implemented RPCs are methods of the subclass; RPCs whose algorithm lands with a later issue are listed in
``pending`` and answer UNIMPLEMENTED naming that capability and issue, after the contract-level request
checks (so a malformed request is still INVALID_ARGUMENT, naming its field).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NoReturn

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import unimplemented
from bridgeinspect.core.server import Runtime
from bridgeinspect.core.validation import validate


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

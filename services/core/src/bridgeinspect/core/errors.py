"""Errors as google.rpc.Status with one ErrorInfo (AIP-193), raised through one helper.

Handlers raise :class:`ServiceError` (or the helpers below); the server interceptor turns it into a gRPC
status with rich details, and the HTTP gateway into a JSON problem body (RFC 9457) carrying the same
reason and field violations.
"""

from __future__ import annotations

import errno
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import grpc
from google.protobuf import any_pb2
from google.rpc import error_details_pb2, status_pb2
from grpc_status import rpc_status

DOMAIN_SUFFIX = ".bridgeinspect.dev"


@dataclass(frozen=True)
class FieldViolation:
    """One bad field: its path in the request (e.g. "region.vertices[2].latitude_deg") and the rule."""

    field: str
    description: str


@dataclass
class ServiceError(Exception):
    """An error with a gRPC code, an UPPER_SNAKE_CASE reason and optional field violations."""

    code: grpc.StatusCode
    reason: str
    message: str
    service: str = "core"
    metadata: Mapping[str, str] = field(default_factory=dict)
    violations: tuple[FieldViolation, ...] = ()

    def __post_init__(self) -> None:
        super().__init__(self.message)
        if not self.reason.replace("_", "").isupper():
            raise ValueError(f"reason {self.reason!r} must be UPPER_SNAKE_CASE")

    @property
    def domain(self) -> str:
        return f"{self.service}{DOMAIN_SUFFIX}"

    def to_status(self) -> status_pb2.Status:
        """The google.rpc.Status with ErrorInfo first, then BadRequest when fields are named."""
        details = []
        info = error_details_pb2.ErrorInfo(reason=self.reason, domain=self.domain, metadata=dict(self.metadata))
        packed = any_pb2.Any()
        packed.Pack(info)
        details.append(packed)
        if self.violations:
            bad = error_details_pb2.BadRequest(
                field_violations=[
                    error_details_pb2.BadRequest.FieldViolation(field=v.field, description=v.description)
                    for v in self.violations
                ]
            )
            packed = any_pb2.Any()
            packed.Pack(bad)
            details.append(packed)
        return status_pb2.Status(code=self.code.value[0], message=self.message, details=details)

    def to_grpc_status(self) -> grpc.Status:
        return rpc_status.to_status(self.to_status())

    def to_problem(self) -> dict[str, object]:
        """An RFC 9457 problem document with the same content."""
        return {
            "type": f"https://{self.domain}/errors/{self.reason.lower()}",
            "title": self.reason,
            "status": HTTP_STATUS.get(self.code, 500),
            "detail": self.message,
            "reason": self.reason,
            "domain": self.domain,
            "metadata": dict(self.metadata),
            "field_violations": [{"field": v.field, "description": v.description} for v in self.violations],
        }

    def with_service(self, service: str) -> ServiceError:
        return ServiceError(self.code, self.reason, self.message, service, self.metadata, self.violations)


HTTP_STATUS: dict[grpc.StatusCode, int] = {
    grpc.StatusCode.INVALID_ARGUMENT: 400,
    grpc.StatusCode.FAILED_PRECONDITION: 400,
    grpc.StatusCode.OUT_OF_RANGE: 400,
    grpc.StatusCode.UNAUTHENTICATED: 401,
    grpc.StatusCode.PERMISSION_DENIED: 403,
    grpc.StatusCode.NOT_FOUND: 404,
    grpc.StatusCode.ALREADY_EXISTS: 409,
    grpc.StatusCode.ABORTED: 409,
    grpc.StatusCode.RESOURCE_EXHAUSTED: 429,
    grpc.StatusCode.CANCELLED: 499,
    grpc.StatusCode.UNIMPLEMENTED: 501,
    grpc.StatusCode.UNAVAILABLE: 503,
    grpc.StatusCode.DEADLINE_EXCEEDED: 504,
}


def invalid_argument(violations: Iterable[FieldViolation], *, service: str = "core") -> ServiceError:
    """INVALID_ARGUMENT naming every offending field and rule."""
    items = tuple(violations)
    summary = "; ".join(f"{v.field}: {v.description}" for v in items)
    return ServiceError(
        grpc.StatusCode.INVALID_ARGUMENT,
        "INVALID_ARGUMENT",
        f"invalid request: {summary}",
        service,
        {"fields": ",".join(v.field for v in items)},
        items,
    )


def bad_field(field_path: str, rule: str, *, service: str = "core") -> ServiceError:
    """INVALID_ARGUMENT for one field."""
    return invalid_argument([FieldViolation(field_path, rule)], service=service)


def not_found(what: str, name: str, *, service: str = "core") -> ServiceError:
    return ServiceError(
        grpc.StatusCode.NOT_FOUND, f"{what.upper()}_NOT_FOUND", f"{what} {name!r} not found", service,
        {"resource": name},
    )


def unimplemented(capability: str, issue: int | None, *, service: str) -> ServiceError:
    """UNIMPLEMENTED for a capability whose algorithm lands with a later issue (None: not yet filed)."""
    lands = f"issue #{issue}" if issue is not None else "a later issue"
    return ServiceError(
        grpc.StatusCode.UNIMPLEMENTED,
        "NOT_IMPLEMENTED_YET",
        f"{capability} is not implemented yet in {service}; it lands with {lands}",
        service,
        {"capability": capability, "issue": str(issue) if issue is not None else ""},
    )


def from_status(status: status_pb2.Status) -> ServiceError:
    """Rebuild a ServiceError from a google.rpc.Status (e.g. a failed operation's error)."""
    reason, domain, metadata = "UNKNOWN", "core" + DOMAIN_SUFFIX, {}
    violations: list[FieldViolation] = []
    for detail in status.details:
        if detail.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
            info = error_details_pb2.ErrorInfo()
            detail.Unpack(info)
            reason, domain, metadata = info.reason, info.domain, dict(info.metadata)
        elif detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            detail.Unpack(bad)
            violations = [FieldViolation(v.field, v.description) for v in bad.field_violations]
    code = next((c for c in grpc.StatusCode if c.value[0] == status.code), grpc.StatusCode.UNKNOWN)
    return ServiceError(code, reason, status.message, domain.removesuffix(DOMAIN_SUFFIX), metadata,
                        tuple(violations))


def from_rpc_error(err: grpc.RpcError) -> ServiceError:
    """Decode the rich status a peer service sent (falls back to code and message only)."""
    status = rpc_status.from_call(err)
    if status is not None:
        return from_status(status)
    code = err.code()
    return ServiceError(code, code.name, err.details() or code.name, "core")


def work_dir_full(exc: BaseException, service: str, work_dir: object) -> ServiceError | None:
    """RESOURCE_EXHAUSTED WORK_DIR_FULL (retryable: on another replica, or once space is freed) for a full disk
    or quota (ENOSPC, EDQUOT); None for any other error."""
    if not isinstance(exc, OSError) or exc.errno not in (errno.ENOSPC, errno.EDQUOT):
        return None
    return ServiceError(grpc.StatusCode.RESOURCE_EXHAUSTED, "WORK_DIR_FULL",
                        f"no space left in the {service} work dir ({exc.strerror}); retry on another replica or "
                        "once space is freed", service, {"retryable": "true", "work_dir": str(work_dir)})

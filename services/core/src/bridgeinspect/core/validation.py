"""Request validation shared by every service: contract-declared rules checked before any work.

``check_request`` reads the contract itself: fields annotated ``(google.api.field_behavior) = REQUIRED``
must be set, ``inspection`` must be a valid resource name, ``request_id`` a UUID, and no float may be NaN
or infinite. Service-specific rules add :class:`FieldViolation` entries through ``Violations``.
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Iterator

from google.api import field_behavior_pb2
from google.protobuf import descriptor
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import FieldViolation, invalid_argument
from bridgeinspect.core.names import InspectionName

_FLOATS = {descriptor.FieldDescriptor.TYPE_DOUBLE, descriptor.FieldDescriptor.TYPE_FLOAT}
_MAX_DEPTH = 12


class Violations:
    """Collects field violations and raises them together as one INVALID_ARGUMENT."""

    def __init__(self, service: str) -> None:
        self.service = service
        self.items: list[FieldViolation] = []

    def add(self, field: str, rule: str) -> None:
        self.items.append(FieldViolation(field, rule))

    def check(self, condition: bool, field: str, rule: str) -> None:
        if not condition:
            self.add(field, rule)

    def raise_if_any(self) -> None:
        if self.items:
            raise invalid_argument(self.items, service=self.service)


def _required(field: descriptor.FieldDescriptor) -> bool:
    opts = field.GetOptions()
    behaviors = opts.Extensions[field_behavior_pb2.field_behavior] if opts is not None else []
    return field_behavior_pb2.REQUIRED in behaviors


def _walk(msg: pb_message.Message, path: str, depth: int) -> Iterator[FieldViolation]:
    if depth > _MAX_DEPTH:
        return
    for field in msg.DESCRIPTOR.fields:
        name = f"{path}{field.name}"
        is_repeated = field.is_repeated
        is_message = field.type == descriptor.FieldDescriptor.TYPE_MESSAGE
        value = getattr(msg, field.name)
        if _required(field):
            present = (len(value) > 0) if is_repeated else (
                msg.HasField(field.name) if is_message else value != field.default_value
            )
            if not present:
                yield FieldViolation(name, "is required")
        if field.type in _FLOATS:
            values = list(value) if is_repeated else [value]
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    yield FieldViolation(f"{name}[{i}]" if is_repeated else name, "must be a finite number")
        if is_message and not (field.message_type.GetOptions().map_entry):
            if is_repeated:
                for i, item in enumerate(value):
                    yield from _walk(item, f"{name}[{i}].", depth + 1)
            elif msg.HasField(field.name) and not field.message_type.full_name.startswith("google.protobuf."):
                yield from _walk(value, f"{name}.", depth + 1)


def check_request(request: pb_message.Message, *, service: str) -> Violations:
    """Check the contract-level rules; returns the collector so callers can add their own rules."""
    v = Violations(service)
    v.items.extend(_walk(request, "", 0))
    fields = request.DESCRIPTOR.fields_by_name
    if "inspection" in fields and fields["inspection"].type == descriptor.FieldDescriptor.TYPE_STRING:
        inspection = request.inspection
        if inspection:
            try:
                InspectionName.parse(inspection)
            except ValueError as exc:
                v.add("inspection", str(exc))
    if "request_id" in fields:
        request_id = request.request_id
        if request_id:
            try:
                uuid.UUID(request_id)
            except ValueError:
                v.add("request_id", "must be a UUID (AIP-155)")
    return v


def validate(request: pb_message.Message, *, service: str) -> None:
    """check_request and raise INVALID_ARGUMENT when anything is wrong."""
    check_request(request, service=service).raise_if_any()

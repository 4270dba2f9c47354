"""Hypothesis strategies for the gateway's fuzzers: hostile strings, JSON bodies, and protobuf messages of any
type built from its descriptor (valid and invalid values alike), seeded through hypothesis' derandomize."""

from __future__ import annotations

from typing import Any

from google.protobuf.descriptor import Descriptor, FieldDescriptor
from google.protobuf.message import Message
from hypothesis import strategies as st

from bridgeinspect.gateway.v1 import gateway_pb2 as gw

HOSTILE = ["..", "../..", "%2e%2e", "..%2f..", "/", "\\", ".", "./x", "a/../../b", "\x00", "\n", "😀", " ",
           "a" * 300, "A-B", "-a", "1a", "tenants/x/bridges/y", "images/../../../etc/passwd", "%00", "*", "?",
           "null", "true", "-1", "1e309", "NaN", "9" * 40]
FIELD_NAMES = sorted({f.name for m in gw.DESCRIPTOR.message_types_by_name.values() for f in m.fields})


def hostile_text(valid: list[str]) -> st.SearchStrategy[str]:
    """A's valid values, hostile path segments, or arbitrary text."""
    return st.one_of(st.sampled_from(valid or ["x"]), st.sampled_from(HOSTILE),
                     st.text(max_size=40), st.text(alphabet="abcdefghij-0123456789", min_size=1, max_size=70))


JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=30)
    | st.sampled_from(HOSTILE),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=10), inner, max_size=4),
    max_leaves=12)


def json_body() -> st.SearchStrategy[dict[str, Any]]:
    """A JSON object keyed mostly by real field names of the gateway's messages, with values of any type."""
    key = st.one_of(st.sampled_from(FIELD_NAMES), st.text(max_size=12))
    return st.dictionaries(key, JSON, max_size=6)


def _scalar(fd: FieldDescriptor, names: list[str]) -> st.SearchStrategy[Any]:
    t = fd.type
    if t == FieldDescriptor.TYPE_STRING:
        return hostile_text(names)
    if t == FieldDescriptor.TYPE_BYTES:
        return st.binary(max_size=64)
    if t == FieldDescriptor.TYPE_BOOL:
        return st.booleans()
    if t in (FieldDescriptor.TYPE_DOUBLE, FieldDescriptor.TYPE_FLOAT):
        return st.floats(width=32 if t == FieldDescriptor.TYPE_FLOAT else 64)
    if t == FieldDescriptor.TYPE_ENUM:
        return st.one_of(st.sampled_from([v.number for v in fd.enum_type.values]), st.integers(-5, 1000))
    unsigned = t in (FieldDescriptor.TYPE_UINT32, FieldDescriptor.TYPE_UINT64, FieldDescriptor.TYPE_FIXED32,
                     FieldDescriptor.TYPE_FIXED64)
    bits = 32 if t in (FieldDescriptor.TYPE_INT32, FieldDescriptor.TYPE_SINT32, FieldDescriptor.TYPE_SFIXED32,
                       FieldDescriptor.TYPE_UINT32, FieldDescriptor.TYPE_FIXED32) else 64
    lo, hi = (0, 2**bits - 1) if unsigned else (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    return st.one_of(st.integers(lo, hi), st.sampled_from([lo, hi, 0, 1, -1 if lo < 0 else 2]))


@st.composite
def message(draw: st.DrawFn, desc: Descriptor, names: list[str], depth: int = 0) -> dict[str, Any]:
    """Field values of a `desc` message as a dict for fill(): a random subset of fields, any legal wire value."""
    out: dict[str, Any] = {}
    fields = [f for f in desc.fields if f.message_type is None or depth < 3]
    for fd in draw(st.lists(st.sampled_from(fields), unique=True, max_size=len(fields))) if fields else []:
        if fd.message_type is not None and fd.message_type.GetOptions().map_entry:
            key_fd, val_fd = fd.message_type.fields_by_name["key"], fd.message_type.fields_by_name["value"]
            if val_fd.message_type is not None:
                continue
            out[fd.name] = draw(st.dictionaries(_scalar(key_fd, names), _scalar(val_fd, names), max_size=3))
        elif fd.message_type is not None:
            if fd.message_type.full_name.startswith("google.protobuf.") and fd.message_type.name in (
                    "Any", "Struct", "Value", "ListValue", "FieldMask"):
                continue  # well-known types with their own rules; the fields around them are fuzzed
            sub = message(desc=fd.message_type, names=names, depth=depth + 1)
            out[fd.name] = draw(st.lists(sub, max_size=3)) if fd.is_repeated else draw(sub)
        else:
            val = _scalar(fd, names)
            out[fd.name] = draw(st.lists(val, max_size=3)) if fd.is_repeated else draw(val)
    return out


def fill(msg: Message, values: dict[str, Any]) -> Message:
    """Set the drawn values on a message instance (recursively); returns it."""
    for name, value in values.items():
        fd = msg.DESCRIPTOR.fields_by_name[name]
        if fd.message_type is not None and fd.message_type.GetOptions().map_entry:
            getattr(msg, name).update(value)
        elif fd.message_type is not None:
            if fd.is_repeated:
                for item in value:
                    fill(getattr(msg, name).add(), item)
            else:
                fill(getattr(msg, name), value)
                getattr(msg, name).SetInParent()
        elif fd.is_repeated:
            getattr(msg, name).extend(value)
        else:
            setattr(msg, name, value)
    return msg

"""Gateway resources persisted as protobuf JSON documents in the object store.

The gateway keeps no resource state in memory: every bridge, inspection, upload and run is a document
under its resource name, so any gateway replica (or a restarted one) serves the same view.
"""

from __future__ import annotations

import base64
import hashlib
from typing import TypeVar

from google.protobuf import json_format
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import bad_field, not_found
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore
from bridgeinspect.gateway.tenancy import SERVICE, require_in_tenant

M = TypeVar("M", bound=pb_message.Message)
DOC = "_resource.json"


def doc_key(name: str) -> str:
    """Object key of a resource's document: {resource name}/_resource.json."""
    return f"{name}/{DOC}"


def etag_of(msg: pb_message.Message) -> str:
    """A checksum of the resource without its etag (AIP-154)."""
    copy = type(msg)()
    copy.CopyFrom(msg)
    if "etag" in copy.DESCRIPTOR.fields_by_name:
        setattr(copy, "etag", "")  # noqa: B010 - any resource message with an etag field
    return hashlib.sha256(copy.SerializeToString(deterministic=True)).hexdigest()[:20]


def save(store: ArtifactStore, msg: M) -> M:
    """Write a resource document (its etag refreshed); returns the stored message."""
    if "etag" in msg.DESCRIPTOR.fields_by_name:
        setattr(msg, "etag", etag_of(msg))  # noqa: B010
    data = json_format.MessageToJson(msg, preserving_proto_field_name=True, indent=1).encode()
    store.put_bytes(data, doc_key(getattr(msg, "name")), media_type="application/json",  # noqa: B009
                    role="resource")
    return msg


def load(store: ArtifactStore, cls: type[M], name: str) -> M | None:
    try:
        data = store.get_bytes(doc_key(name))
    except ArtifactNotFound:
        return None
    return json_format.Parse(data, cls(), ignore_unknown_fields=True)


def child_names(store: ArtifactStore, parent: str, collection: str) -> list[str]:
    """Names of the direct children of `parent` in `collection`, sorted."""
    prefix = f"{parent}/{collection}/"
    names = []
    for key in store.list(prefix):
        rest = key[len(prefix):]
        parts = rest.split("/")
        if len(parts) == 2 and parts[1] == DOC:
            names.append(f"{prefix}{parts[0]}")
    return sorted(names)


def page(names: list[str], page_size: int, page_token: str, *, default: int = 50, maximum: int = 1000
         ) -> tuple[list[str], str]:
    """AIP-158 pagination over a sorted name list; the token is the last name of the previous page."""
    size = default if page_size <= 0 else min(page_size, maximum)
    start = 0
    if page_token:
        try:
            after = base64.urlsafe_b64decode(page_token.encode() + b"==").decode()
        except (ValueError, UnicodeDecodeError):
            raise ValueError("page_token is not a token this API returned") from None
        start = next((i for i, n in enumerate(names) if n > after), len(names))
    chunk = names[start:start + size]
    more = start + size < len(names) and chunk
    token = base64.urlsafe_b64encode(chunk[-1].encode()).decode().rstrip("=") if more else ""
    return chunk, token


def get_owned(store: ArtifactStore, tenant: str, cls: type[M], name: str, *, what: str) -> M:
    """The caller's resource by name; NOT_FOUND when missing or in another tenant."""
    require_in_tenant(tenant, name, what=what)
    doc = load(store, cls, name)
    if doc is None:
        raise not_found(what, name, service=SERVICE)
    return doc


def list_children(store: ArtifactStore, cls: type[M], parent: str, collection: str, page_size: int,
                  page_token: str) -> tuple[list[M], str, int]:
    """One AIP-158 page of a parent's children: (items, next_page_token, total count)."""
    if page_size < 0:
        raise bad_field("page_size", "must not be negative", service=SERVICE)
    names = child_names(store, parent, collection)
    try:
        chunk, token = page(names, page_size, page_token)
    except ValueError as exc:
        raise bad_field("page_token", str(exc), service=SERVICE) from None
    items = [doc for doc in (load(store, cls, n) for n in chunk) if doc is not None]
    return items, token, len(names)

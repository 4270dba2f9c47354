"""Reading a service's operations (OperationManager's part): get, list with filters, watch and wait.

An operation this instance runs is read from memory (a consistent snapshot under its lock); any other from the
object store, so every replica answers for every operation.
"""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Protocol

from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import operations_pb2
from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.operation_context import LiveOperation, pack_any, unpack_any
from bridgeinspect.core.storage import ArtifactStore

OPERATION_NAME = re.compile(r"operations/[A-Za-z0-9-]{1,100}")


class QueriesMixin:
    """Get, list, watch and wait of OperationManager (which holds the state below)."""

    if TYPE_CHECKING:
        service: str
        store: ArtifactStore
        _live: dict[str, LiveOperation]
        _lock: threading.Lock
        _prefix: str

        def _load(self, name: str) -> operations_pb2.StoredOperation | None: ...

    def _snapshot(self, live: LiveOperation) -> lro.Operation:
        with live.cond:
            copy = lro.Operation()
            copy.CopyFrom(live.operation)
            copy.metadata.CopyFrom(pack_any(live.metadata))
            return copy

    def get(self, name: str) -> lro.Operation:
        """The operation by name, from memory when this instance runs it, else from the store."""
        with self._lock:
            live = self._live.get(name)
        if live is not None:
            return self._snapshot(live)
        if not OPERATION_NAME.fullmatch(name):
            raise bad_field("name", "must be operations/{id}, an id this service returned", service=self.service)
        stored = self._load(name)
        if stored is None:
            raise not_found("operation", name, service=self.service)
        return stored.operation

    def list(self, *, filter_: str = "", page_size: int = 0, page_token: str = "", scope: str | None = None
             ) -> tuple[list[lro.Operation], str]:
        """Operations newest first, with AIP-160-style filters `done=true|false` and `inspection="..."`.

        `scope`, when given, keeps only operations whose inspection starts with it (a tenant's prefix).
        """
        want_done, want_inspection = _parse_filter(filter_, self.service)
        if page_size < 0:
            raise bad_field("page_size", "must not be negative", service=self.service)
        page_size = 50 if page_size == 0 else min(page_size, 500)
        keys = sorted(self.store.list(f"{self._prefix}ops/"), reverse=True)
        start = 0
        if page_token:
            try:
                start = keys.index(page_token) + 1
            except ValueError:
                raise bad_field("page_token", "unknown or expired page token", service=self.service) from None
        out: list[lro.Operation] = []
        last = ""
        for key in keys[start:]:
            name = "operations/" + key.rsplit("/", 1)[1].removesuffix(".pb")
            try:
                op = self.get(name)
            except ServiceError:
                continue
            last = key
            if want_done is not None and op.done != want_done:
                continue
            if scope is not None and not inspection_of(op).startswith(scope):
                continue
            if want_inspection is not None and inspection_of(op) != want_inspection:
                continue
            out.append(op)
            if len(out) == page_size:
                break
        more = bool(out) and len(out) == page_size and last != keys[-1]
        return out, (last if more else "")

    def watch(self, name: str, *, poll_s: float = 0.5, stop: StopSignal | None = None) -> Iterator[lro.Operation]:
        """Yield the operation now and on every change until it is done."""
        with self._lock:
            live = self._live.get(name)
        if live is None:
            last = b""
            while stop is None or not stop.is_set():
                op = self.get(name)
                data = op.SerializeToString()
                if data != last:
                    last = data
                    yield op
                if op.done:
                    return
                time.sleep(poll_s)
            return
        seen = -1
        while stop is None or not stop.is_set():
            with live.cond:
                if live.version == seen:
                    live.cond.wait(timeout=poll_s)
                if live.version == seen:
                    continue
                seen = live.version
            op = self._snapshot(live)
            yield op
            if op.done:
                return

    def wait(self, name: str, timeout_s: float) -> lro.Operation:
        """Block until done or the timeout passes; returns the latest state either way."""
        # The deadline stops the watch itself: an operation that makes no progress yields nothing, and a check
        # only between yields let WaitOperation outlive its caller's deadline (DEADLINE_EXCEEDED under load).
        op = self.get(name)
        for op in self.watch(name, poll_s=0.2, stop=_Until(time.monotonic() + max(0.0, timeout_s))):
            if op.done:
                break
        return op



class StopSignal(Protocol):
    """What stops a watch: a threading.Event, or a deadline."""

    def is_set(self) -> bool: ...


class _Until:
    """Set once a monotonic deadline passes (a watch's stop without a timer thread)."""

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline

    def is_set(self) -> bool:
        return time.monotonic() >= self.deadline


def _parse_filter(text: str, service: str) -> tuple[bool | None, str | None]:
    done: bool | None = None
    inspection: str | None = None
    for clause in filter(None, (c.strip() for c in text.replace(" and ", " AND ").split(" AND "))):
        key, sep, value = clause.partition("=")
        key, value = key.strip(), value.strip().strip('"')
        if not sep:
            raise bad_field("filter", f"clause {clause!r} must be key=value", service=service)
        if key == "done" and value in ("true", "false"):
            done = value == "true"
        elif key == "inspection":
            inspection = value
        else:
            raise bad_field("filter", f"unsupported clause {clause!r}; use done=true|false or inspection=\"...\"",
                            service=service)
    return done, inspection


def inspection_of(op: lro.Operation) -> str:
    """The inspection an operation belongs to ("" when none), from its metadata's OperationInfo."""
    try:
        return str(unpack_any(op.metadata).info.inspection)
    except Exception:
        return ""

"""What a running operation's handler sees: its request's scope, progress, cancellation and artifact writes.

Split from the OperationManager (core.operations), which creates one OperationContext per run of a handler.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import any_pb2, symbol_database, timestamp_pb2
from google.protobuf import message as pb_message

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.events.v1 import events_pb2

if TYPE_CHECKING:
    from bridgeinspect.core.operations import OperationManager

CANCEL_POLL_S = 2.0


class OperationCancelled(Exception):
    """Raised inside a handler by :meth:`OperationContext.check_cancelled` once a cancel was requested."""


Handler = Callable[["OperationContext", pb_message.Message], pb_message.Message]


@dataclass(frozen=True)
class OperationSpec:
    """How to run one long-running request type."""

    request_type: type[pb_message.Message]
    response_type: type[pb_message.Message]
    metadata_type: type[pb_message.Message]
    handler: Handler
    # A resumable handler is safe to run again after a crash (it skips work whose outputs exist).
    resumable: bool = False


def now_timestamp() -> timestamp_pb2.Timestamp:
    ts = timestamp_pb2.Timestamp()
    ts.GetCurrentTime()
    return ts


def pack_any(msg: pb_message.Message) -> any_pb2.Any:
    packed = any_pb2.Any()
    packed.Pack(msg)
    return packed


def unpack_any(packed: any_pb2.Any) -> pb_message.Message:
    type_name = packed.TypeName()
    cls = symbol_database.Default().GetSymbol(type_name)
    msg = cls()
    packed.Unpack(msg)
    return msg


@dataclass
class LiveOperation:
    """An operation this instance runs (or ran), with what watchers wait on."""

    operation: lro.Operation
    request: pb_message.Message
    metadata: pb_message.Message
    spec: OperationSpec
    cond: threading.Condition = field(default_factory=threading.Condition)
    version: int = 0
    cancel: threading.Event = field(default_factory=threading.Event)
    last_persist: float = 0.0
    last_event: float = 0.0
    stage_started: float = field(default_factory=time.monotonic)

    @property
    def info(self) -> common_pb2.OperationInfo:
        return self.metadata.info


class OperationContext:
    """What a handler gets: its request's scope, progress reporting, cancellation and artifact writes."""

    def __init__(self, manager: OperationManager, live: LiveOperation) -> None:
        self._manager = manager
        self._live = live
        self.name = live.operation.name
        self.id = self.name.split("/", 1)[1]
        self.inspection = live.info.inspection
        self.attempt = live.info.attempt
        self.store = manager.store
        self.bus = manager.bus
        self.service = manager.service
        self._last_cancel_poll = time.monotonic()

    @property
    def shutting_down(self) -> bool:
        """True once this instance is stopping; a resumable handler should leave its work to the next start."""
        return self._manager._shutting_down.is_set()

    @property
    def metadata(self) -> pb_message.Message:
        """The operation's metadata message; handlers may set their own counters on it, then call progress."""
        return self._live.metadata

    @property
    def artifact_prefix(self) -> str:
        """Object-store prefix that holds this operation's outputs."""
        return self._manager.artifact_prefix(self.inspection, self.id)

    def work_dir(self) -> Path:
        """A scratch folder for this operation on local disk (removed by the caller when done)."""
        path = self._manager.work_dir / self.id
        path.mkdir(parents=True, exist_ok=True)
        return path

    def progress(self, stage: str, percent: float, message: str = "", *, done: int = 0, total: int = 0) -> None:
        """Report progress; percent in [0, 100] for the whole operation."""
        self.check_cancelled()
        self._manager._progress(self._live, stage, percent, message, done, total)

    def check_cancelled(self) -> None:
        """Raise OperationCancelled when a cancel was requested (here or through another replica)."""
        if self._live.cancel.is_set():
            raise OperationCancelled(self.name)
        now = time.monotonic()
        if now - self._last_cancel_poll > CANCEL_POLL_S:
            self._last_cancel_poll = now
            if self._manager.store.exists(self._manager.cancel_key(self.name)):
                self._live.cancel.set()
                self._live.info.cancel_requested = True
                raise OperationCancelled(self.name)

    def artifact_key(self, name: str) -> str:
        if not name or name.startswith("/") or ".." in name.split("/"):
            raise ValueError(f"artifact name {name!r} must be a relative path without '..'")
        return f"{self.artifact_prefix}{name}"

    def _announce(self, ref: common_pb2.ArtifactRef) -> common_pb2.ArtifactRef:
        if self.bus is not None:
            self.bus.publish_event(
                service=self.service, event="artifact", inspection=self.inspection,
                message=events_pb2.ArtifactEvent(
                    artifact=ref, service=self.service, operation=self.name, inspection=self.inspection,
                    event_time=now_timestamp(),
                ),
            )
        return ref

    def put_file(self, path: Path, name: str, *, role: str, media_type: str | None = None) -> common_pb2.ArtifactRef:
        """Store a local file as one of this operation's artifacts and announce it."""
        return self._announce(self.store.put_file(path, self.artifact_key(name), media_type=media_type, role=role))

    def put_bytes(self, data: bytes, name: str, *, role: str, media_type: str) -> common_pb2.ArtifactRef:
        return self._announce(self.store.put_bytes(data, self.artifact_key(name), media_type=media_type, role=role))

    def put_json(self, obj: object, name: str, *, role: str) -> common_pb2.ArtifactRef:
        return self._announce(self.store.put_json(obj, self.artifact_key(name), role=role))

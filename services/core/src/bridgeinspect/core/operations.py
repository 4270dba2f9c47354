"""Long-running operations (AIP-151) persisted in the object store.

A service registers one :class:`OperationSpec` per long-running request type. ``start`` stores the
operation before any work begins, runs the handler on a worker thread and records each change of state
or progress in the store and on the event bus. A service restarted mid-operation finds its unfinished
operations in the store: resumable ones run again (attempt + 1), the others are marked failed with
``OPERATION_INTERRUPTED`` and ``retryable=true`` — never forgotten. A live replica does the same, within
about 20 s, for the operations of a replica that died (core.takeover: heartbeats, exclusive claims). Artifacts an operation writes go under
its own prefix, which is deleted when it fails or is cancelled, so nothing half-written looks complete:
an operation's outputs are exactly those its stored response names.
"""

from __future__ import annotations

import hashlib
import logging
import shutil
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message as pb_message
from google.rpc import code_pb2, status_pb2

from bridgeinspect.common.v1 import common_pb2, operations_pb2
from bridgeinspect.core import names
from bridgeinspect.core.bus import EventBus
from bridgeinspect.core.errors import ServiceError, bad_field, not_found, work_dir_full
from bridgeinspect.core.logs import log_context
from bridgeinspect.core.metrics import Metrics
from bridgeinspect.core.operation_context import (
    LiveOperation,
    OperationCancelled,
    OperationContext,
    OperationSpec,
    now_timestamp,
    pack_any,
    unpack_any,
)
from bridgeinspect.core.operation_queries import OPERATION_NAME, QueriesMixin, StopSignal, inspection_of
from bridgeinspect.core.operation_recovery import RecoveryMixin
from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore
from bridgeinspect.events.v1 import events_pb2

# The public names of operations, wherever they are defined (callers import them all from here).
__all__ = [
    "OPERATION_NAME",
    "LiveOperation",
    "OperationCancelled",
    "OperationContext",
    "OperationManager",
    "OperationSpec",
    "StopSignal",
    "inspection_of",
]

log = logging.getLogger(__name__)

State = common_pb2.OperationState
PERSIST_INTERVAL_S = 1.0
EVENT_INTERVAL_S = 0.2
TERMINAL_PERSIST_S = 3600.0  # how long a finished operation's end state is retried while the store is down
TERMINAL = {State.OPERATION_STATE_SUCCEEDED, State.OPERATION_STATE_FAILED, State.OPERATION_STATE_CANCELLED}


class OperationManager(QueriesMixin, RecoveryMixin):
    """Runs, persists, lists, cancels and recovers one service's operations (queries: core.operation_queries,
    recovery: core.operation_recovery)."""

    def __init__(
        self,
        *,
        service: str,
        store: ArtifactStore,
        bus: EventBus | None,
        instance_id: str,
        workers: int = 2,
        metrics: Metrics | None = None,
        work_dir: Path = Path("/tmp/bridgeinspect"),
    ) -> None:
        self.service = service
        self.store = store
        self.bus = bus
        self.instance_id = instance_id
        self.metrics = metrics or Metrics(service)
        self.work_dir = Path(work_dir) / service
        self._specs: dict[str, OperationSpec] = {}
        self._live: dict[str, LiveOperation] = {}
        self._lock = threading.Lock()
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=f"{service}-op")
        self._prefix = f"_operations/{service}/"
        self._shutting_down = threading.Event()
        self._adopt_lock = threading.Lock()

    # -- registration and keys ----------------------------------------------------------------------------
    def register(self, spec: OperationSpec) -> None:
        self._specs[spec.request_type.DESCRIPTOR.full_name] = spec

    def artifact_prefix(self, inspection: str, op_id: str) -> str:
        scope = f"{inspection}/" if inspection else "_unscoped/"
        return f"{scope}{self.service}/{op_id}/"

    def _key(self, name: str) -> str:
        return f"{self._prefix}ops/{name.split('/', 1)[1]}.pb"

    def _request_key(self, inspection: str, request_type: str, request_id: str) -> str:
        digest = hashlib.sha256(f"{inspection}\n{request_type}\n{request_id}".encode()).hexdigest()
        return f"{self._prefix}requests/{digest}"

    # -- persistence --------------------------------------------------------------------------------------
    def _save(self, live: LiveOperation) -> None:
        live.operation.metadata.CopyFrom(pack_any(live.metadata))
        stored = operations_pb2.StoredOperation(operation=live.operation, request=pack_any(live.request))
        self.store.put_bytes(
            stored.SerializeToString(), self._key(live.operation.name), media_type="application/x-protobuf",
            role="operation",
        )
        live.last_persist = time.monotonic()

    def _load(self, name: str) -> operations_pb2.StoredOperation | None:
        key = self._key(name)
        try:
            data = self.store.get_bytes(key)
        except ArtifactNotFound:
            return None
        stored = operations_pb2.StoredOperation()
        stored.ParseFromString(data)
        return stored

    def _notify(self, live: LiveOperation, *, force_persist: bool = False, force_event: bool = False) -> None:
        now = time.monotonic()
        live.info.update_time.CopyFrom(now_timestamp())
        live.operation.metadata.CopyFrom(pack_any(live.metadata))
        if force_persist or now - live.last_persist >= PERSIST_INTERVAL_S:
            self._save(live)
        if self.bus is not None and (force_event or now - live.last_event >= EVENT_INTERVAL_S):
            live.last_event = now
            event = events_pb2.OperationEvent(
                operation=live.operation.name, service=self.service, info=live.info, event_time=now_timestamp(),
                request_type=live.request.DESCRIPTOR.full_name,
            )
            if live.operation.HasField("error"):
                event.error.CopyFrom(live.operation.error)
            self.bus.publish_event(
                service=self.service, event="operation", inspection=live.info.inspection, message=event
            )
        with live.cond:
            live.version += 1
            live.cond.notify_all()

    # -- lifecycle ----------------------------------------------------------------------------------------
    def start(self, request: pb_message.Message, *, inspection: str = "", request_id: str = "",
              initial_metadata: pb_message.Message | None = None) -> lro.Operation:
        """Accept a request: store its operation (PENDING) and queue the handler.

        `initial_metadata` (of the spec's metadata type) is merged in first, so clients see it from the start.
        """
        type_name = request.DESCRIPTOR.full_name
        spec = self._specs.get(type_name)
        if spec is None:
            raise RuntimeError(f"no operation registered for {type_name}")
        if inspection:
            try:
                names.InspectionName.parse(inspection)
            except ValueError as exc:
                raise bad_field("inspection", str(exc), service=self.service) from None
        if request_id:
            try:
                uuid.UUID(request_id)
            except ValueError:
                raise bad_field("request_id", "must be a UUID (AIP-155)", service=self.service) from None
            request_key = self._request_key(inspection, type_name, request_id)
            existing = self.store.stat(request_key)
            if existing is not None:
                name = self.store.get_bytes(request_key).decode()
                return self.get(name)
        op_id = f"{int(time.time() * 1000):013d}-{uuid.uuid4().hex[:12]}"
        metadata = spec.metadata_type()
        if initial_metadata is not None:
            metadata.MergeFrom(initial_metadata)
        info: common_pb2.OperationInfo = metadata.info
        info.state = State.OPERATION_STATE_PENDING
        info.service = self.service
        info.inspection = inspection
        info.create_time.CopyFrom(now_timestamp())
        info.update_time.CopyFrom(info.create_time)
        info.instance_id = self.instance_id
        info.attempt = 1
        info.request_id = request_id
        info.progress.stage = "queued"
        live = LiveOperation(lro.Operation(name=f"operations/{op_id}"), request, metadata, spec)
        with self._lock:
            self._live[live.operation.name] = live
        self._notify(live, force_persist=True, force_event=True)
        self.store.put_bytes(b"", self._running_key(live.operation.name), media_type="text/plain",
                             role="operation_running")
        if request_id:
            self.store.put_bytes(
                live.operation.name.encode(), self._request_key(inspection, type_name, request_id),
                media_type="text/plain", role="operation_request_id",
            )
        self.metrics.operations_in_flight.labels(self.service).inc()
        self._executor.submit(self._run, live)
        return self._snapshot(live)

    def _run(self, live: LiveOperation) -> None:
        name = live.operation.name
        ctx = OperationContext(self, live)
        type_name = live.request.DESCRIPTOR.full_name
        with log_context(inspection=live.info.inspection, operation=name):
            try:
                if live.cancel.is_set():
                    raise OperationCancelled(name)
                live.info.state = State.OPERATION_STATE_RUNNING
                live.info.instance_id = self.instance_id
                live.stage_started = time.monotonic()
                self._progress(live, "started", 0.0, "started", 0, 0, force=True)
                log.info("operation started", extra={"fields": {"type": type_name}})
                response = live.spec.handler(ctx, live.request)
                self._finish(live, response=response)
            except OperationCancelled:
                if self._shutting_down.is_set():
                    self._interrupted(live)
                else:
                    self._finish(live, error=status_pb2.Status(code=code_pb2.CANCELLED,
                                                               message="cancelled on request"))
            except ServiceError as exc:
                self._finish(live, error=exc.with_service(self.service).to_status())
            except Exception as exc:  # a bug or an unexpected failure: report it, never leave it RUNNING
                err = work_dir_full(exc, self.service, self.work_dir)  # a full disk: clear and retryable
                if err is None:
                    log.exception("operation failed")
                    err = ServiceError(grpc.StatusCode.INTERNAL, "INTERNAL_ERROR", f"{type(exc).__name__}: {exc}",
                                       self.service)
                self._finish(live, error=err.to_status())

    def _progress(
        self, live: LiveOperation, stage: str, percent: float, message: str, done: int, total: int, *, force: bool = False
    ) -> None:
        progress = live.info.progress
        stage_changed = stage != progress.stage
        if stage_changed:
            elapsed = time.monotonic() - live.stage_started
            if progress.stage not in ("", "queued", "started"):
                self.metrics.stage_seconds.labels(
                    self.service, live.request.DESCRIPTOR.name, progress.stage
                ).observe(elapsed)
            live.stage_started = time.monotonic()
        progress.stage = stage
        progress.percent = max(0.0, min(100.0, float(percent)))
        progress.message = message
        progress.stage_done = done
        progress.stage_total = total
        self._notify(live, force_persist=force or stage_changed, force_event=force or stage_changed)

    def _finish(
        self, live: LiveOperation, *, response: pb_message.Message | None = None, error: status_pb2.Status | None = None
    ) -> None:
        info = live.info
        # Cleanup before any end state is set: a watcher that snapshots the operation between `done` and the
        # notify below would see an end without its final update_time (a stream and GetOperation disagreeing).
        shutil.rmtree(self.work_dir / live.operation.name.split("/", 1)[1], ignore_errors=True)
        if info.cancel_requested:  # nothing is left to a finished operation
            try:
                self.store.delete(self.cancel_key(live.operation.name))
            except Exception:
                log.warning("could not remove the cancel marker", exc_info=True)
        if response is not None:
            if not isinstance(response, live.spec.response_type):
                raise TypeError(f"handler returned {type(response).__name__}, not {live.spec.response_type}")
            live.operation.response.CopyFrom(pack_any(response))
            info.state = State.OPERATION_STATE_SUCCEEDED
            info.progress.percent = 100.0
            info.progress.stage = "done"
        else:
            assert error is not None
            live.operation.error.CopyFrom(error)
            info.state = (
                State.OPERATION_STATE_CANCELLED if error.code == code_pb2.CANCELLED else State.OPERATION_STATE_FAILED
            )
            info.progress.stage = "cancelled" if error.code == code_pb2.CANCELLED else "failed"
            self._discard_outputs(live)
        info.end_time.CopyFrom(now_timestamp())
        live.operation.done = True
        self.metrics.operations_total.labels(
            self.service, live.request.DESCRIPTOR.name, State.Name(info.state)
        ).inc()
        self.metrics.operations_in_flight.labels(self.service).dec()
        self._persist_terminal(live)
        try:
            self.store.delete(self._running_key(live.operation.name))
        except Exception:  # the scan drops a stale marker of a finished operation anyway
            log.warning("could not remove the running marker", exc_info=True)
        log.info("operation finished", extra={"fields": {"state": State.Name(info.state)}})

    def _persist_terminal(self, live: LiveOperation) -> None:
        """Store the finished state, trying again while the store is down: a terminal state that is only in
        memory would leave the stored operation RUNNING for good (its instance is alive, nothing takes it over)."""
        give_up = time.monotonic() + TERMINAL_PERSIST_S
        while True:
            try:
                self._notify(live, force_persist=True, force_event=True)
                return
            except Exception:
                if self._shutting_down.is_set() or time.monotonic() > give_up:
                    raise
                log.warning("could not store the finished operation; retrying", exc_info=True)
                time.sleep(2.0)

    def _discard_outputs(self, live: LiveOperation) -> None:
        prefix = self.artifact_prefix(live.info.inspection, live.operation.name.split("/", 1)[1])
        try:
            removed = self.store.delete_prefix(prefix)
            if removed:
                log.info("removed partial outputs", extra={"fields": {"prefix": prefix, "objects": removed}})
        except Exception:
            log.exception("could not remove partial outputs", extra={"fields": {"prefix": prefix}})

    def cancel(self, name: str) -> None:
        """Request cancellation; takes effect at the handler's next step."""
        with self._lock:
            live = self._live.get(name)
        if live is not None:
            if not live.operation.done:
                live.cancel.set()
                live.info.cancel_requested = True
                self._notify(live, force_persist=True, force_event=True)
            return
        stored = self._load(name)
        if stored is None:
            raise not_found("operation", name, service=self.service)
        if stored.operation.done:
            return
        # A marker of its own, which the running replica polls and never writes: the cancel_requested flag below is
        # overwritten by that replica's next progress save (about a second later), so alone it was often lost.
        self.store.put_bytes(b"", self.cancel_key(name), media_type="text/plain", role="operation_cancel")
        meta = unpack_any(stored.operation.metadata)
        meta.info.cancel_requested = True
        stored.operation.metadata.CopyFrom(pack_any(meta))
        self.store.put_bytes(
            stored.SerializeToString(), self._key(name), media_type="application/x-protobuf", role="operation"
        )

    def delete(self, name: str) -> None:
        op = self.get(name)
        if not op.done:
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "OPERATION_RUNNING",
                               f"{name} is still running; cancel it first", self.service)
        self.store.delete(self._key(name))
        with self._lock:
            self._live.pop(name, None)

    def cancel_key(self, name: str) -> str:
        """Where a cancel requested through another replica is marked for the one running the operation."""
        return f"{self._prefix}cancels/{name.split('/', 1)[1]}"

    def _running_key(self, name: str) -> str:
        return f"{self._prefix}running/{name.split('/', 1)[1]}"

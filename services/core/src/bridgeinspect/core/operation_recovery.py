"""What happens to a service's operations when an instance stops, restarts or dies (OperationManager's part).

At start-up (`recover`) and periodically for replicas that died (`take_over`, driven by core.takeover), every
stored unfinished operation of a dead instance that this instance wins an exclusive claim on is resumed
(resumable specs: attempt + 1) or failed with OPERATION_INTERRUPTED and retryable=true. On SIGTERM (`shutdown`)
running handlers get a grace period, then resumable ones go back to PENDING for the next start.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import grpc
from google.protobuf import message as pb_message
from google.rpc import status_pb2

from bridgeinspect.common.v1 import common_pb2, operations_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.metrics import Metrics
from bridgeinspect.core.operation_context import LiveOperation, OperationSpec, unpack_any
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.core.takeover import claim

State = common_pb2.OperationState


class RecoveryMixin:
    """Recovery, takeover and shutdown of OperationManager (which holds the state below)."""

    if TYPE_CHECKING:
        service: str
        store: ArtifactStore
        instance_id: str
        metrics: Metrics
        _specs: dict[str, OperationSpec]
        _live: dict[str, LiveOperation]
        _lock: threading.Lock
        _adopt_lock: threading.Lock
        _prefix: str
        _executor: ThreadPoolExecutor
        _shutting_down: threading.Event

        def _load(self, name: str) -> operations_pb2.StoredOperation | None: ...
        def _notify(self, live: LiveOperation, *, force_persist: bool = False, force_event: bool = False) -> None: ...
        def _run(self, live: LiveOperation) -> None: ...
        def _running_key(self, name: str) -> str: ...
        def _finish(self, live: LiveOperation, *, response: pb_message.Message | None = None,
                    error: status_pb2.Status | None = None) -> None: ...

    def recover(self, alive_instances: set[str] | None = None) -> dict[str, str]:
        """At start-up: every stored unfinished operation of a dead instance (one full scan). Name -> action."""
        ids = (key.rsplit("/", 1)[1].removesuffix(".pb") for key in self.store.list(f"{self._prefix}ops/"))
        return self._adopt(tuple(ids), alive_instances)

    def take_over(self, alive_instances: set[str]) -> dict[str, str]:
        """Periodically (core.takeover): the unfinished operations of instances that died since. Name -> action."""
        ids = [key.rsplit("/", 1)[1] for key in self.store.list(f"{self._prefix}running/")]
        return self._adopt(ids, alive_instances)

    def _adopt(self, op_ids: Sequence[str], alive_instances: set[str] | None) -> dict[str, str]:
        """Resume or fail the unfinished operations of dead instances that this instance wins a claim on.

        An operation this instance runs is left alone; one of an instance in `alive_instances` too, unless
        that is this instance's own id (a restart with a fixed id: its old process is gone).
        """
        alive = set(alive_instances or ()) - {self.instance_id}
        actions: dict[str, str] = {}
        with self._adopt_lock:
            for op_id in op_ids:
                name = f"operations/{op_id}"
                with self._lock:
                    # Finished here but not yet stored (the store was down) is still ours: OperationManager
                    # keeps writing its end state; adopting it would run it again.
                    mine = name in self._live
                if mine:
                    continue
                stored = self._load(name)
                if stored is None or stored.operation.done:
                    self.store.delete(self._running_key(name))
                    continue
                meta = unpack_any(stored.operation.metadata)
                info: common_pb2.OperationInfo = meta.info
                if info.instance_id in alive:
                    continue  # another replica is still running it
                if not claim(self.store, self.service, op_id, info.attempt, self.instance_id):
                    continue  # another replica took it over first
                actions[name] = self._resume_or_fail(name, stored, meta)
        return actions

    def _resume_or_fail(self, name: str, stored: operations_pb2.StoredOperation, meta: pb_message.Message) -> str:
        info: common_pb2.OperationInfo = getattr(meta, "info")  # noqa: B009 - every metadata type has info
        request = unpack_any(stored.request)
        spec = self._specs.get(request.DESCRIPTOR.full_name)
        live = LiveOperation(stored.operation, request, meta, spec or OperationSpec(
            type(request), type(request), type(meta), lambda c, r: r))
        with self._lock:
            self._live[name] = live
        self.metrics.operations_in_flight.labels(self.service).inc()
        if spec is not None and spec.resumable and not info.cancel_requested:
            previous = info.instance_id
            info.attempt += 1
            info.state = State.OPERATION_STATE_PENDING
            info.progress.message = f"resuming after instance {previous} stopped (attempt {info.attempt})"
            self._notify(live, force_persist=True, force_event=True)
            self.store.put_bytes(b"", self._running_key(name), media_type="text/plain", role="operation_running")
            self._executor.submit(self._run, live)
            return "resumed"
        err = ServiceError(
            grpc.StatusCode.UNAVAILABLE, "OPERATION_INTERRUPTED",
            f"the {self.service} instance {info.instance_id} stopped while running this operation; "
            "start it again (it is safe to retry)",
            self.service, {"retryable": "true", "previous_instance": info.instance_id},
        )
        self._finish(live, error=err.to_status())
        return "failed"

    def _interrupted(self, live: LiveOperation) -> None:
        """The instance is stopping: leave a resumable operation for the next start, fail the others."""
        if live.spec.resumable:
            live.info.state = State.OPERATION_STATE_PENDING
            live.info.progress.message = "interrupted by shutdown; resumes when the service restarts"
            self._notify(live, force_persist=True, force_event=True)
            return
        err = ServiceError(
            grpc.StatusCode.UNAVAILABLE, "OPERATION_INTERRUPTED",
            f"the {self.service} instance shut down while running this operation; start it again",
            self.service, {"retryable": "true", "previous_instance": self.instance_id},
        )
        self._finish(live, error=err.to_status())

    def shutdown(self, *, grace_s: float = 0.0) -> None:
        """Stop: running handlers get `grace_s` seconds, then see a cancel and end as interrupted."""
        self._executor.shutdown(wait=False, cancel_futures=False)
        deadline = time.monotonic() + grace_s
        while time.monotonic() < deadline and any(not lv.operation.done for lv in list(self._live.values())):
            time.sleep(0.1)
        self._shutting_down.set()
        with self._lock:
            running = [lv for lv in self._live.values() if not lv.operation.done]
        for live in running:
            live.cancel.set()
            if live.info.state == State.OPERATION_STATE_PENDING:  # queued, never started
                self._interrupted(live)
        self._executor.shutdown(wait=True, cancel_futures=True)

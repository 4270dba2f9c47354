"""Inspection events from Zenoh, for the gRPC WatchInspectionEvents stream and the HTTP SSE feed."""

from __future__ import annotations

import queue

from bridgeinspect.core.bus import Event, EventBus
from bridgeinspect.core.names import inspection_events
from bridgeinspect.events.v1 import events_pb2
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

_KIND = {
    events_pb2.OperationEvent.DESCRIPTOR.full_name: (gw.EVENT_KIND_OPERATION, "operation_event"),
    events_pb2.ArtifactEvent.DESCRIPTOR.full_name: (gw.EVENT_KIND_ARTIFACT, "artifact_event"),
    events_pb2.UploadEvent.DESCRIPTOR.full_name: (gw.EVENT_KIND_UPLOAD, "upload_event"),
    events_pb2.RunEvent.DESCRIPTOR.full_name: (gw.EVENT_KIND_RUN, "run_event"),
}
QUEUE_LIMIT = 10_000


class EventFeed:
    """Events of one inspection, queued for one consumer; close() when done."""

    def __init__(self, bus: EventBus, inspection: str, *, kinds: set[int] | None = None,
                 services: set[str] | None = None) -> None:
        self.inspection = inspection
        self.kinds = kinds or set()
        self.services = services or set()
        self.queue: queue.Queue[gw.WatchInspectionEventsResponse] = queue.Queue(QUEUE_LIMIT)
        self.dropped = 0
        self._bus = bus
        self._sub = bus.subscribe(inspection_events(inspection), self._on_event)

    def _on_event(self, event: Event) -> None:
        if event.message is None or event.type_name not in _KIND:
            return
        kind, field = _KIND[event.type_name]
        service = event.key.split("/")[-2]
        if (self.kinds and kind not in self.kinds) or (self.services and service not in self.services):
            return
        resp = gw.WatchInspectionEventsResponse(key_expr=event.key, inspection=self.inspection)
        getattr(resp, field).CopyFrom(event.message)
        try:
            self.queue.put_nowait(resp)
        except queue.Full:  # a consumer that stopped reading loses the oldest events, not the gateway
            self.dropped += 1
            try:
                self.queue.get_nowait()
                self.queue.put_nowait(resp)
            except (queue.Empty, queue.Full):
                pass

    def get(self, timeout_s: float) -> gw.WatchInspectionEventsResponse | None:
        try:
            return self.queue.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def close(self) -> None:
        self._bus.unsubscribe(self._sub)

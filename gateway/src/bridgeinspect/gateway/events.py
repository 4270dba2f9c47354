"""Inspection events from Zenoh, for the gRPC WatchInspectionEvents stream and the HTTP SSE feed; the stored log
of run events that the SSE feed serves with ids (Last-Event-ID)."""

from __future__ import annotations

import asyncio
import hashlib
import json
import queue
import re
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Iterator

from google.protobuf import timestamp_pb2

from bridgeinspect.core.bus import Event, EventBus
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.names import event_key, inspection_events
from bridgeinspect.core.storage import ArtifactStore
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


# -- the stored run events: what an SSE client that reconnects with Last-Event-ID gets again -----------------
# Zenoh keeps nothing: an event published while the router restarts, or while a client is away, is gone. The
# runner therefore stores every RunEvent under its inspection before publishing it, and the SSE feed serves run
# events from that log (a live one on Zenoh only wakes it), in id order, so a reconnecting client misses none.
EVENT_LOG = "_events/"
EVENT_ID = re.compile(r"^[0-9]{19}-[0-9a-f]{8}$")
CATCH_UP_S = 2.0  # the log is read this often even without a wake-up (events published during a bus outage)


def event_id(event: events_pb2.RunEvent) -> str:
    """Sortable id of a run event: its time in ns, then 8 hex digits of its digest."""
    digest = hashlib.sha256(event.SerializeToString(deterministic=True)).hexdigest()[:8]
    return f"{event.event_time.ToNanoseconds():019d}-{digest}"


def store_run_event(store: ArtifactStore, inspection: str, event: events_pb2.RunEvent) -> str:
    eid = event_id(event)
    store.put_bytes(event.SerializeToString(), f"{inspection}/{EVENT_LOG}{eid}.pb",
                    media_type="application/x-protobuf", role="run_event")
    return eid


def stored_run_events(store: ArtifactStore, inspection: str, after: str = "") -> list[tuple[str, events_pb2.RunEvent]]:
    """The inspection's stored run events after id `after` ("" for all), oldest first."""
    prefix = f"{inspection}/{EVENT_LOG}"
    out = []
    for key in store.list(prefix, start_after=f"{prefix}{after}.pb" if after else None):
        eid = key[len(prefix):].removesuffix(".pb")
        if EVENT_ID.fullmatch(eid):
            out.append((eid, events_pb2.RunEvent.FromString(store.get_bytes(key))))
    return out


def newest_event_id(store: ArtifactStore, inspection: str) -> str:
    """The id of the inspection's newest stored run event, "" when none (keys listed, no event read)."""
    prefix = f"{inspection}/{EVENT_LOG}"
    ids = [k[len(prefix):].removesuffix(".pb") for k in store.list(prefix)]
    return max((i for i in ids if EVENT_ID.fullmatch(i)), default="")


def check_last_event_id(value: str, field: str = "Last-Event-ID") -> str:
    """The id a client sent back ("" when none); INVALID_ARGUMENT naming `field` for an id never sent."""
    if value and not EVENT_ID.fullmatch(value):
        raise bad_field(field, "must be an id this feed sent (19 digits, '-', 8 hex digits)", service="gateway")
    return value


def watch_stream(store: ArtifactStore, feed: EventFeed, *, last_id: str, heartbeat_s: float,
                 stopped: Callable[[], bool]) -> Iterator[gw.WatchInspectionEventsResponse]:
    """The gRPC WatchInspectionEvents stream: run events from the stored log after `last_id`, each with its
    event_id (a live one on Zenoh only wakes the loop; the log is read every CATCH_UP_S regardless, so events
    stored while the bus was down arrive too), the other kinds live; a heartbeat every heartbeat_s when idle."""
    key_expr = event_key(service="gateway", event="run", inspection=feed.inspection)
    wants_runs = (not feed.kinds or gw.EVENT_KIND_RUN in feed.kinds) and (
        not feed.services or "gateway" in feed.services)
    last_sent, since_log = time.monotonic(), CATCH_UP_S
    while not stopped():
        event = feed.get(0.5)
        since_log += 0.5 if event is None else 0.0
        is_run = event is not None and event.WhichOneof("event") == "run_event"
        if wants_runs and (is_run or since_log >= CATCH_UP_S):
            since_log = 0.0
            for eid, run_event in stored_run_events(store, feed.inspection, last_id):
                last_id = eid
                last_sent = time.monotonic()
                yield gw.WatchInspectionEventsResponse(key_expr=key_expr, inspection=feed.inspection,
                                                       run_event=run_event, event_id=eid)
        if event is not None and not is_run:
            last_sent = time.monotonic()
            yield event
        elif time.monotonic() - last_sent >= heartbeat_s:
            last_sent = time.monotonic()
            beat = timestamp_pb2.Timestamp()
            beat.GetCurrentTime()
            yield gw.WatchInspectionEventsResponse(heartbeat_time=beat, inspection=feed.inspection)


async def sse_stream(store: ArtifactStore, feed: EventFeed, *, last_id: str, heartbeat_s: float, max_events: int,
                     disconnected: Callable[[], Awaitable[bool]],
                     render: Callable[[gw.WatchInspectionEventsResponse], dict]) -> AsyncIterator[bytes]:
    """Server-Sent Events of one inspection: run events from the stored log with their ids (after `last_id`),
    the others live from Zenoh without ids; a heartbeat comment every heartbeat_s when idle."""
    key_expr = event_key(service="gateway", event="run", inspection=feed.inspection)
    sent, idle, since_log = 0, 0.0, CATCH_UP_S

    def frame(resp: gw.WatchInspectionEventsResponse, eid: str = "") -> bytes:
        kind = resp.WhichOneof("event") or "event"
        head = f"id: {eid}\n" if eid else ""
        return f"{head}event: {kind}\ndata: {json.dumps(render(resp))}\n\n".encode()

    try:
        yield b": connected\n\n"
        while not await disconnected():
            event = await asyncio.to_thread(feed.get, 0.5)
            since_log += 0.5 if event is None else 0.0
            is_run = event is not None and event.WhichOneof("event") == "run_event"
            if is_run or since_log >= CATCH_UP_S:
                since_log = 0.0
                for eid, run_event in await asyncio.to_thread(stored_run_events, store, feed.inspection, last_id):
                    last_id = eid
                    yield frame(gw.WatchInspectionEventsResponse(key_expr=key_expr, inspection=feed.inspection,
                                                                 run_event=run_event), eid)
                    sent += 1
                    if max_events and sent >= max_events:
                        return
            if event is None:
                idle += 0.5
                if idle >= heartbeat_s:
                    idle = 0.0
                    yield b": heartbeat\n\n"
                continue
            idle = 0.0
            if is_run:
                continue  # served from the log above, with its id
            yield frame(event)
            sent += 1
            if max_events and sent >= max_events:
                return
    finally:
        feed.close()

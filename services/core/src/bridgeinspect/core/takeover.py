"""Operations of a dead replica taken over by a live one: heartbeats, exclusive claims and the periodic scan.

Every instance of a service writes a heartbeat document every HEARTBEAT_S seconds and holds a Zenoh
liveliness token. An instance counts as dead only when both say so: its token is gone *and* its heartbeat is
older than STALE_S (a Zenoh hiccup alone must not hand a live replica's work to another). A replica that
finds an unfinished operation of a dead instance first claims it with an exclusive create in the object
store (`claims/{operation}-{attempt}`, If-None-Match: *): of several replicas scanning at once exactly one
wins, and only the winner resumes it (resumable handlers) or fails it as interrupted and retryable.
So a killed replica's operations move to a live one within STALE_S + HEARTBEAT_S seconds (20 s by default;
STALE_S is three heartbeat intervals).
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Callable

from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore

log = logging.getLogger(__name__)

HEARTBEAT_S = 5.0
STALE_S = 15.0


class Heartbeats:
    """The instances of one service that wrote a heartbeat lately (`_operations/{service}/instances/`)."""

    def __init__(self, store: ArtifactStore, service: str, instance_id: str) -> None:
        self.store = store
        self.prefix = f"_operations/{service}/instances/"
        self.instance_id = instance_id

    def beat(self) -> None:
        self.store.put_json({"instance": self.instance_id, "time": time.time()}, f"{self.prefix}{self.instance_id}.json",
                            role="heartbeat")

    def stop(self) -> None:
        """A graceful stop removes the heartbeat, so nothing waits STALE_S for this instance."""
        self.store.delete(f"{self.prefix}{self.instance_id}.json")

    def fresh(self, *, now_s: float | None = None, stale_s: float = STALE_S) -> set[str]:
        now_s = time.time() if now_s is None else now_s
        out = set()
        for key in self.store.list(self.prefix):
            try:
                doc = self.store.get_json(key)
            except (ArtifactNotFound, ValueError):
                continue
            if isinstance(doc, dict) and now_s - float(doc.get("time", 0)) < stale_s:
                out.add(str(doc.get("instance", "")))
        return out


def claim(store: ArtifactStore, service: str, operation_id: str, attempt: int, instance_id: str) -> bool:
    """Claim attempt `attempt` of an orphaned operation for this instance; True for exactly one claimant."""
    doc = {"operation": operation_id, "abandoned_attempt": attempt, "claimed_by": instance_id, "time": time.time()}
    return store.create_exclusive(json.dumps(doc).encode(), f"_operations/{service}/claims/{operation_id}-{attempt}.json")


class TakeoverLoop:
    """Beats this instance's heartbeat and takes over dead instances' operations, on a daemon thread.

    `take_over(alive)` is the manager's scan (OperationManager.take_over); `live_tokens()` the instances whose
    Zenoh liveliness token is up (empty without a bus: the heartbeats decide alone).
    """

    def __init__(self, heartbeats: Heartbeats, take_over: Callable[[set[str]], dict[str, str]],
                 live_tokens: Callable[[], set[str]], *, interval_s: float = HEARTBEAT_S) -> None:
        self.heartbeats = heartbeats
        self.take_over = take_over
        self.live_tokens = live_tokens
        self.interval_s = interval_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="operation-takeover", daemon=True)

    def start(self) -> None:
        self.heartbeats.beat()
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            try:
                self.heartbeats.beat()
                alive = self.live_tokens() | self.heartbeats.fresh(stale_s=3 * self.interval_s)
                actions = self.take_over(alive)
                if actions:
                    log.info("took over operations", extra={"fields": {"actions": actions}})
            except Exception:
                log.exception("operation takeover scan failed; retried at the next interval")

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)
        try:
            self.heartbeats.stop()
        except Exception:
            log.warning("could not remove the heartbeat", exc_info=True)

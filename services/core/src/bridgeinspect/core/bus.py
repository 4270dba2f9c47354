"""Event bus on Eclipse Zenoh: protobuf events on the documented key-expression scheme.

Payloads are protobuf messages from proto/bridgeinspect/events; each sample's encoding is
``application/protobuf;<full message name>`` so a subscriber can decode without guessing. One liveliness
token per running instance lets the gateway see which services are up.
"""

from __future__ import annotations

import contextlib
import json
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

import zenoh
from google.protobuf import message as pb_message
from google.protobuf import symbol_database

from bridgeinspect.core import names

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BusConfig:
    mode: str = "client"
    connect: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    listen: tuple[str, ...] = ()
    multicast_scouting: bool = False

    @classmethod
    def from_settings(cls, settings: object) -> BusConfig:
        s = settings
        return cls(
            mode=s.zenoh_mode,  # type: ignore[attr-defined]
            connect=tuple(s.endpoints("connect")),  # type: ignore[attr-defined]
            listen=tuple(s.endpoints("listen")),  # type: ignore[attr-defined]
            multicast_scouting=s.zenoh_multicast_scouting,  # type: ignore[attr-defined]
        )

    def to_zenoh(self) -> zenoh.Config:
        conf = zenoh.Config()
        conf.insert_json5("mode", json.dumps(self.mode))
        if self.connect:
            conf.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        if self.listen:
            conf.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        conf.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        return conf


@dataclass(frozen=True)
class Event:
    """A decoded event: the key it arrived on and its protobuf message (None when undecodable)."""

    key: str
    message: pb_message.Message | None
    type_name: str


def decode(key: str, payload: bytes, encoding: str) -> Event:
    """Decode a sample published by :meth:`EventBus.publish`."""
    _, _, type_name = encoding.partition(";")
    try:
        cls = symbol_database.Default().GetSymbol(type_name)
    except KeyError:
        return Event(key, None, type_name)
    msg = cls()
    msg.ParseFromString(payload)
    return Event(key, msg, type_name)


class EventBus:
    """A Zenoh session with publish/subscribe helpers; use as a context manager or call close()."""

    def __init__(self, config: BusConfig) -> None:
        self.config = config
        self.session = zenoh.open(config.to_zenoh())
        self._lock = threading.Lock()
        self._tokens: list[object] = []
        self._subscribers: list[object] = []

    def __enter__(self) -> EventBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        with self._lock:
            for declared in [*self._tokens, *self._subscribers]:
                with contextlib.suppress(Exception):  # already gone with the session
                    declared.undeclare()  # type: ignore[attr-defined]
            self._tokens.clear()
            self._subscribers.clear()
        self.session.close()

    def publish(self, key: str, message: pb_message.Message) -> None:
        """Publish a protobuf message on `key`; failures are logged, never raised into business code."""
        encoding = zenoh.Encoding.APPLICATION_PROTOBUF.with_schema(message.DESCRIPTOR.full_name)
        try:
            self.session.put(key, message.SerializeToString(), encoding=encoding)
        except Exception:
            log.exception("event publish failed", extra={"fields": {"key": key}})

    def publish_event(self, *, service: str, event: str, inspection: str, message: pb_message.Message) -> str:
        """Publish on the scheme's key for (inspection, service, event); returns the key used."""
        key = names.event_key(service=service, event=event, inspection=inspection)
        self.publish(key, message)
        return key

    def subscribe(self, key_expr: str, callback: Callable[[Event], None]) -> object:
        """Subscribe with a callback; the subscriber stays declared until close() or undeclare()."""

        def on_sample(sample: zenoh.Sample) -> None:
            try:
                callback(decode(str(sample.key_expr), bytes(sample.payload.to_bytes()), str(sample.encoding)))
            except Exception:
                log.exception("event callback failed")

        sub = self.session.declare_subscriber(key_expr, on_sample)
        with self._lock:
            self._subscribers.append(sub)
        return sub

    def unsubscribe(self, sub: object) -> None:
        with self._lock:
            if sub in self._subscribers:
                self._subscribers.remove(sub)
        sub.undeclare()  # type: ignore[attr-defined]

    def declare_liveliness(self, service: str, instance: str) -> None:
        """Announce this instance as alive until the session closes or the process dies."""
        token = self.session.liveliness().declare_token(names.liveliness_key(service, instance))
        with self._lock:
            self._tokens.append(token)

    def alive_instances(self, timeout_s: float = 1.0) -> dict[str, list[str]]:
        """Running instances by service, from the liveliness tokens currently declared."""
        alive: dict[str, list[str]] = {}
        for reply in self.session.liveliness().get(names.LIVELINESS_ALL, timeout=timeout_s):
            if reply.ok is None:
                continue
            parts = str(reply.ok.key_expr).split("/")
            if len(parts) >= 5:
                alive.setdefault(parts[3], []).append(parts[4])
        return alive

"""A stand-in for OperationContext: the parts a handler uses, artifacts kept in memory (tests run handlers
without a store or a bus)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from google.protobuf.message import Message

from bridgeinspect.common.v1 import common_pb2


class Ctx:
    """The parts of OperationContext a handler uses; artifacts kept in memory."""

    def __init__(self, meta: Message) -> None:
        self.metadata = meta
        self.dir = Path(tempfile.mkdtemp())
        self.files: dict[str, tuple[str, bytes]] = {}
        self.progress_calls: list[tuple[str, float, int, int]] = []

    def work_dir(self) -> Path:
        return self.dir

    def progress(self, stage: str, percent: float, message: str = "", *, done: int = 0, total: int = 0) -> None:
        self.progress_calls.append((stage, percent, done, total))

    def check_cancelled(self) -> None:
        pass

    def put_bytes(self, data: bytes, name: str, *, role: str, media_type: str) -> common_pb2.ArtifactRef:
        self.files[name] = (role, data)
        return common_pb2.ArtifactRef(key=name, role=role, size_bytes=len(data), media_type=media_type)

    def put_file(self, path: Path, name: str, *, role: str, media_type: str | None = None) -> common_pb2.ArtifactRef:
        return self.put_bytes(Path(path).read_bytes(), name, role=role, media_type=media_type or "")

    def put_json(self, obj: object, name: str, *, role: str) -> common_pb2.ArtifactRef:
        return self.put_bytes(json.dumps(obj).encode(), name, role=role, media_type="application/json")

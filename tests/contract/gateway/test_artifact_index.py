"""The artifact index (gateway/artifact_index.py) on a real MinIO: journal, folding, conditional writes,
concurrent writers and readers, rebuild of an inspection from before the index."""

from __future__ import annotations

import threading

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway import artifact_index as ai
from bridgeinspect.gateway import conditional

INSPECTION = "tenants/t1/bridges/b1/inspections/i1"


def _put(store: ArtifactStore, rel: str, data: bytes = b"x", role: str = "r") -> common_pb2.ArtifactRef:
    return store.put_bytes(data, f"{INSPECTION}/{rel}", media_type="application/json", role=role)


def test_only_recorded_objects_are_listed_and_folding_keeps_them(store: ArtifactStore) -> None:
    ai.create(store, INSPECTION)
    done = [_put(store, f"planner/op1/f{i:02d}.json", bytes([i])) for i in range(ai.COMPACT_AT + 3)]
    _put(store, "planner/op2/half-written.json")  # an operation still running: written, not recorded
    for ref in done:
        assert ai.record(store, INSPECTION, [ref]) == 1
    journal = f"{INSPECTION}/{ai.JOURNAL}"
    assert len(list(store.list(journal))) == len(done)
    first = ai.entries(store, INSPECTION)  # folds the journal (past COMPACT_AT) into the manifest
    assert sorted(first) == sorted(r.key for r in done)
    assert first[done[3].key] == (done[3].sha256, 1, "application/json", "r")
    assert list(store.list(journal)) == []
    assert ai.entries(store, INSPECTION) == first


def test_hidden_objects_are_not_indexed(store: ArtifactStore) -> None:
    ai.create(store, INSPECTION)
    refs = [_put(store, "gateway/op9/viewer-tiles/r.bin"), _put(store, "_events/000001.pb"),
            _put(store, "uploads/u1/chunks/000000"), _put(store, "runs/r1/_resource.json"),
            _put(store, "gateway/op9/octree.json")]
    assert ai.record_prefix(store, INSPECTION, f"{INSPECTION}/") == 1
    assert list(ai.entries(store, INSPECTION)) == [refs[-1].key]
    assert ai.record(store, "tenants/t1/bridges/b1/inspections/other", refs) == 0  # not below that inspection


def test_listing_carries_write_time_metadata(store: ArtifactStore) -> None:
    ref = _put(store, "bolt-tda/op3/bolts.json", b'{"a": 1}', role="bolt_report")
    [listed] = ai.listed_refs(store, f"{INSPECTION}/bolt-tda/op3/")
    assert (listed.key, listed.sha256, listed.size_bytes, listed.role, listed.media_type) == (
        ref.key, ref.sha256, ref.size_bytes, "bolt_report", "application/json")


def test_a_stale_manifest_write_is_refused(store: ArtifactStore) -> None:
    ai.create(store, INSPECTION)
    key = f"{INSPECTION}/{ai.MANIFEST}"
    _, etag = conditional.read_json(store, key)  # type: ignore[misc]
    assert conditional.replace_if(store, key, {"entries": {"k": ["s", 1, "m", "r"]}}, etag)
    assert not conditional.replace_if(store, key, {"entries": {}}, etag)  # another writer folded since
    assert ai.entries(store, INSPECTION) == {"k": ("s", 1, "m", "r")}


def test_concurrent_writers_and_folding_readers_lose_nothing(store: ArtifactStore) -> None:
    ai.create(store, INSPECTION)
    writers, per_writer = 6, 12
    refs = {w: [_put(store, f"svc/op{w}/f{i:02d}.json", f"{w}-{i}".encode()) for i in range(per_writer)]
            for w in range(writers)}
    seen: list[set[str]] = []
    stop = threading.Event()
    errors: list[BaseException] = []

    def write(w: int) -> None:
        try:
            for ref in refs[w]:
                ai.record(store, INSPECTION, [ref])
        except BaseException as exc:  # noqa: BLE001 - reported by the assertion below
            errors.append(exc)

    def read() -> None:
        try:
            while not stop.is_set():
                seen.append(set(ai.entries(store, INSPECTION)))
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    readers = [threading.Thread(target=read) for _ in range(3)]
    threads = [threading.Thread(target=write, args=(w,)) for w in range(writers)]
    for th in readers + threads:
        th.start()
    for th in threads:
        th.join(120)
    stop.set()
    for th in readers:
        th.join(120)
    assert not errors, errors
    everything = {r.key for rs in refs.values() for r in rs}
    assert set(ai.entries(store, INSPECTION)) == everything
    # Each writer's entries appear in order: a read that saw a writer's n-th entry saw its earlier ones too
    # (nothing folded away and lost between a reader's journal listing and its manifest read).
    for view in seen:
        for rs in refs.values():
            present = [r.key in view for r in rs]
            assert present == sorted(present, reverse=True), "a reader lost an entry a fold moved"
    assert len(list(store.list(f"{INSPECTION}/{ai.JOURNAL}"))) < ai.COMPACT_AT + writers


def test_an_inspection_from_before_the_index_is_rebuilt_from_the_store(store: ArtifactStore) -> None:
    refs = [_put(store, "images/IMG_1.JPG", b"jpeg", role="image"), _put(store, "quality-sim/op1/twin.json")]
    _put(store, "_resource.json")
    assert ai.entries(store, INSPECTION) == {r.key: (r.sha256, r.size_bytes, r.media_type, r.role) for r in refs}
    assert store.exists(f"{INSPECTION}/{ai.MANIFEST}")

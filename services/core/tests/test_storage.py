"""Artifact store against a real MinIO server."""

from __future__ import annotations

import hashlib
import io
import os
from pathlib import Path

import pytest

from bridgeinspect.core.storage import ArtifactNotFound, ArtifactStore, IntegrityError


def test_put_file_is_content_addressed_and_deduplicated(store: ArtifactStore, tmp_path: Path) -> None:
    path = tmp_path / "a.bin"
    data = os.urandom(300_000)
    path.write_bytes(data)
    ref = store.put_file(path)
    assert ref.sha256 == hashlib.sha256(data).hexdigest()
    assert ref.key == f"blobs/sha256/{ref.sha256[:2]}/{ref.sha256}"
    assert ref.size_bytes == len(data)
    again = store.put_file(path)
    assert again.key == ref.key
    assert store.stat(ref.key).sha256 == ref.sha256
    out = store.download(ref, tmp_path / "out.bin")
    assert out.read_bytes() == data


def test_stream_upload_larger_than_a_part_never_appears_partial(store: ArtifactStore) -> None:
    size = 17 * 1024 * 1024 + 123  # more than one 16 MiB part
    data = os.urandom(size)
    ref = store.put_stream(io.BytesIO(data), "big/object.bin", expected_sha256=hashlib.sha256(data).hexdigest())
    assert ref.size_bytes == size
    assert store.stat("big/object.bin").sha256 == hashlib.sha256(data).hexdigest()
    assert not list(store.list("_tmp/"))

    with pytest.raises(IntegrityError):
        store.put_stream(io.BytesIO(b"tampered"), "big/other.bin", expected_sha256="0" * 64)
    assert store.stat("big/other.bin") is None
    assert not list(store.list("_tmp/"))


def test_compose_parts_and_delete_prefix(store: ArtifactStore) -> None:
    part_a = os.urandom(5 * 1024 * 1024)
    part_b = b"tail"
    store.put_bytes(part_a, "parts/0")
    store.put_bytes(part_b, "parts/1")
    ref = store.compose(["parts/0", "parts/1"], "whole.bin", media_type="image/jpeg",
                        expected_sha256=hashlib.sha256(part_a + part_b).hexdigest())
    assert ref.size_bytes == len(part_a) + len(part_b)
    assert store.get_bytes("whole.bin") == part_a + part_b
    assert store.delete_prefix("parts/") == 2
    assert list(store.list("parts/")) == []
    with pytest.raises(ArtifactNotFound):
        store.get_bytes("parts/0")
    with pytest.raises(ValueError):
        store.delete_prefix("")


def test_presigned_get_serves_the_bytes(store: ArtifactStore) -> None:
    import urllib.request

    store.put_bytes(b"hello", "p/hello.txt", media_type="text/plain")
    with urllib.request.urlopen(store.presigned_get("p/hello.txt")) as resp:
        assert resp.read() == b"hello"

"""The registry over an in-memory store: tenants, built-ins, defaults, etags, paging, AIP-160 filters."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from google.protobuf import timestamp_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector.filtering import FilterError, parse_filter
from bridgeinspect.detector.registry import Registry, RegistryError
from bridgeinspect.detector.v1 import detector_pb2 as pb

BOLT, CRACK, SPALL = common_pb2.OBJECT_CLASS_BOLT, common_pb2.OBJECT_CLASS_CRACK, common_pb2.OBJECT_CLASS_SPALL


class MemoryStore:
    def __init__(self) -> None:
        self.objects: dict[str, bytes] = {}

    def get_bytes(self, key: str) -> bytes:
        return self.objects[key]

    def put_bytes(self, data: bytes, key: str, *, role: str = "", media_type: str = "") -> None:
        self.objects[key] = data

    def list(self, prefix: str, *, recursive: bool = True, start_after: str | None = None) -> Iterator[str]:
        return iter(sorted(k for k in self.objects if k.startswith(prefix)))

    def delete(self, key: str) -> None:
        self.objects.pop(key, None)

    def exists(self, key: str) -> bool:
        return key in self.objects


def _ts(s: int) -> timestamp_pb2.Timestamp:
    return timestamp_pb2.Timestamp(seconds=s)


def _model(*classes: int, default: bool = False, arch: int = pb.MODEL_ARCHITECTURE_YOLOV8) -> pb.Model:
    m = pb.Model(display_name="m", architecture=arch, format=pb.MODEL_FORMAT_ONNX, input_width_px=640,
                 input_height_px=640, is_default=default)
    m.weights.key = "tenants/acme/models/w.onnx"
    for i, c in enumerate(classes):
        m.classes.add(index=i, object_class=c, label=common_pb2.ObjectClass.Name(c).removeprefix("OBJECT_CLASS_").lower())
    return m


@pytest.fixture
def reg() -> Registry:
    builtin = _model(BOLT, CRACK, default=True)
    builtin.name = "models/builtin-six"
    builtin.state = pb.MODEL_STATE_ACTIVE
    return Registry(MemoryStore(), [builtin])


def test_tenant_models_are_invisible_to_other_tenants(reg: Registry) -> None:
    reg.create("acme", _model(BOLT), "acme-bolts", request_id="", now=_ts(1))
    assert reg.get("acme", "models/acme-bolts").name == "models/acme-bolts"
    with pytest.raises(RegistryError) as e:
        reg.get("other", "models/acme-bolts")
    assert e.value.kind == "not_found"
    assert [m.name for m in reg.list("other", page_size=0, page_token="", filter_text="", order_by="").models] == [
        "models/builtin-six"]
    assert reg.get("other", "models/builtin-six").name == "models/builtin-six"  # built-ins are global


def test_builtins_cannot_be_changed_and_ids_are_unique(reg: Registry) -> None:
    for call in (lambda: reg.delete("acme", "models/builtin-six", etag="", allow_missing=False),
                 lambda: reg.update("acme", pb.Model(name="models/builtin-six"), ["display_name"], now=_ts(2))):
        with pytest.raises(RegistryError) as e:
            call()
        assert e.value.kind == "permission"
    with pytest.raises(RegistryError) as e:
        reg.new_id("acme", "builtin-six")
    assert e.value.kind == "already_exists"
    with pytest.raises(RegistryError) as e:
        reg.new_id("acme", "Bad_Id")
    assert e.value.kind == "invalid" and e.value.field == "model_id"


def test_tenant_default_shadows_builtin_and_stays_unique(reg: Registry) -> None:
    assert reg.defaults("acme")[BOLT].name == "models/builtin-six"
    reg.create("acme", _model(BOLT, default=True), "bolts-a", request_id="", now=_ts(1))
    reg.create("acme", _model(BOLT, SPALL, default=True), "bolts-b", request_id="", now=_ts(2))
    d = reg.defaults("acme")
    assert d[BOLT].name == "models/bolts-b" and d[SPALL].name == "models/bolts-b"
    assert d[CRACK].name == "models/builtin-six"
    assert not reg.get("acme", "models/bolts-a").is_default  # the second default took the class over
    assert reg.defaults("other")[BOLT].name == "models/builtin-six"


def test_update_with_etag_and_delete(reg: Registry) -> None:
    m = reg.create("acme", _model(BOLT), "bolts-a", request_id="req-1", now=_ts(1))
    assert m.etag
    assert reg.prior_request("acme", "req-1").name == m.name
    change = pb.Model(name=m.name, display_name="renamed", etag="stale")
    with pytest.raises(RegistryError) as e:
        reg.update("acme", change, ["display_name"], now=_ts(2))
    assert e.value.kind == "aborted"
    change.etag = m.etag
    got = reg.update("acme", change, ["display_name"], now=_ts(2))
    assert got.display_name == "renamed" and got.etag != m.etag and got.update_time.seconds == 2
    assert got.input_width_px == 640  # fields outside the mask are kept
    with pytest.raises(RegistryError):
        reg.delete("acme", m.name, etag=m.etag, allow_missing=False)  # old etag
    reg.delete("acme", m.name, etag=got.etag, allow_missing=False)
    reg.delete("acme", m.name, etag="", allow_missing=True)
    with pytest.raises(RegistryError) as e:
        reg.delete("acme", m.name, etag="", allow_missing=False)
    assert e.value.kind == "not_found"


def test_paging_filter_and_order(reg: Registry) -> None:
    for i in range(5):
        m = _model(SPALL if i % 2 else BOLT)
        m.labels["team"] = "a" if i < 3 else "b"
        reg.create("acme", m, f"model-{i}", request_id="", now=_ts(10 + i))
    page = reg.list("acme", page_size=2, page_token="", filter_text="", order_by="")
    assert [m.name for m in page.models] == ["models/model-4", "models/model-3"] and page.total_size == 6
    names = [m.name for m in page.models]
    while page.next_page_token:
        page = reg.list("acme", page_size=2, page_token=page.next_page_token, filter_text="", order_by="")
        names += [m.name for m in page.models]
    assert len(names) == 6 and len(set(names)) == 6
    spall = reg.list("acme", page_size=0, page_token="", filter_text="classes:OBJECT_CLASS_SPALL", order_by="name")
    assert [m.name for m in spall.models] == ["models/model-1", "models/model-3"]
    f = "labels.team = \"a\" AND NOT classes:spall AND architecture = MODEL_ARCHITECTURE_YOLOV8"
    assert [m.name for m in reg.list("acme", page_size=0, page_token="", filter_text=f, order_by="name asc").models] \
        == ["models/model-0", "models/model-2"]
    assert reg.list("acme", page_size=0, page_token="", filter_text="builtin = true", order_by="").total_size == 1
    with pytest.raises(RegistryError) as e:
        reg.list("acme", page_size=2, page_token=page.next_page_token or "bm90IGEgdG9rZW4=", filter_text="",
                 order_by="")
    assert e.value.field == "page_token"
    with pytest.raises(RegistryError) as e:
        reg.list("acme", page_size=0, page_token="", filter_text="colour = red", order_by="")
    assert e.value.field == "filter" and "unknown field" in e.value.message


def test_filter_grammar() -> None:
    rec = {"state": "MODEL_STATE_ACTIVE", "is_default": True, "labels": {"env": "prod"}, "classes": ["bolt"], "n": 3}
    fields = {"state", "is_default", "labels", "classes", "n"}
    assert parse_filter("state = MODEL_STATE_ACTIVE AND is_default = true", fields)(rec)
    assert parse_filter("labels:env", fields)(rec) and not parse_filter("labels:team", fields)(rec)
    assert parse_filter("n > 2 AND (classes:crack OR classes:bolt)", fields)(rec)
    assert not parse_filter("-n >= 3", fields)(rec)
    assert parse_filter("", fields)(rec)
    for bad in ("state =", "(state = x", "state ~ x", "nope = 1"):
        with pytest.raises(FilterError):
            parse_filter(bad, fields)

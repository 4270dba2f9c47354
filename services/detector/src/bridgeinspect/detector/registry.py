"""The model registry: models per tenant in the object store, plus global built-in models every tenant sees
and none may change.

Layout under the store (one JSON document per model, protobuf JSON of `Model`):
    _registry/detector/tenants/{tenant}/models/{model}.json
    _registry/detector/tenants/{tenant}/requests/{request_id}.json     (AIP-155 idempotency: the model id)
    _registry/detector/builtin/weights/{model}.onnx                     (built-in weights, uploaded at start)
A model id is unique across built-ins and the tenant's own models. Defaults: at most one active default
model per class per tenant; a tenant's default for a class shadows the built-in default of that class.
"""

from __future__ import annotations

import base64
import hashlib
import json
import re
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

from google.protobuf import json_format, timestamp_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector.v1 import detector_pb2 as pb

from .filtering import FilterError, parse_filter

PREFIX = "_registry/detector"
MODEL_ID = re.compile(r"^[a-z][a-z0-9-]{3,62}$")
MUTABLE = ("display_name", "description", "default_score_threshold", "default_nms_iou_threshold",
           "default_max_detections", "is_default", "state", "version", "labels")
IMMUTABLE = ("architecture", "variant", "format", "weights", "classes", "input_width_px", "input_height_px")
FILTER_FIELDS = {"architecture", "state", "is_default", "labels", "classes", "display_name", "variant", "format",
                 "name", "builtin", "version"}
ORDER_FIELDS = {"create_time", "update_time", "display_name", "name"}
MAX_PAGE = 1000
DEFAULT_PAGE = 50


class KeyValueStore(Protocol):
    def get_bytes(self, key: str) -> bytes: ...
    def put_bytes(self, data: bytes, key: str, *, role: str = "", media_type: str = ...) -> object: ...
    def list(self, prefix: str, *, recursive: bool = True, start_after: str | None = None) -> Iterable[str]: ...
    def delete(self, key: str) -> None: ...
    def exists(self, key: str) -> bool: ...


class RegistryError(Exception):
    """A registry refusal: kind is one of not_found, already_exists, permission, aborted, invalid."""

    def __init__(self, kind: str, message: str, field: str = "") -> None:
        super().__init__(message)
        self.kind, self.message, self.field = kind, message, field


def model_id_of(name: str) -> str:
    if not name.startswith("models/") or not MODEL_ID.match(name[len("models/"):]):
        raise RegistryError("invalid", f"{name!r} is not a model name \"models/{{model}}\" ({MODEL_ID.pattern})",
                            "name")
    return name[len("models/"):]


def etag_of(model: pb.Model) -> str:
    m = pb.Model()
    m.CopyFrom(model)
    m.etag = ""
    return hashlib.sha256(m.SerializeToString(deterministic=True)).hexdigest()[:16]


def record(model: pb.Model, *, builtin: bool) -> dict[str, object]:
    """The flat view filters and ordering read."""
    return {"name": model.name, "display_name": model.display_name, "variant": model.variant,
            "version": model.version, "builtin": builtin, "is_default": model.is_default,
            "architecture": pb.ModelArchitecture.Name(model.architecture), "format": pb.ModelFormat.Name(model.format),
            "state": pb.ModelState.Name(model.state), "labels": dict(model.labels),
            "classes": [common_pb2.ObjectClass.Name(c.object_class) for c in model.classes] + [c.label for c in model.classes],
            "create_time": model.create_time.ToNanoseconds(), "update_time": model.update_time.ToNanoseconds()}


@dataclass
class Page:
    models: list[pb.Model]
    next_page_token: str
    total_size: int


class Registry:
    """Tenant models in a store, built-ins in memory. `tenant` "" means a caller with no tenant: it sees the
    built-ins only and may change nothing."""

    def __init__(self, store: KeyValueStore, builtins: Iterable[pb.Model] = ()) -> None:
        self.store = store
        self.builtins = {model_id_of(m.name): m for m in builtins}

    # -- keys ---------------------------------------------------------------------------------------------
    @staticmethod
    def _key(tenant: str, model_id: str) -> str:
        return f"{PREFIX}/tenants/{tenant}/models/{model_id}.json"

    def _load(self, tenant: str, model_id: str) -> pb.Model | None:
        if not tenant:
            return None
        key = self._key(tenant, model_id)
        if not self.store.exists(key):
            return None
        return json_format.Parse(self.store.get_bytes(key), pb.Model())

    def _save(self, tenant: str, model: pb.Model) -> None:
        model.etag = etag_of(model)
        doc = json_format.MessageToJson(model, preserving_proto_field_name=True)
        self.store.put_bytes(doc.encode(), self._key(tenant, model_id_of(model.name)), role="detector_model",
                             media_type="application/json")

    def _tenant_models(self, tenant: str) -> list[pb.Model]:
        if not tenant:
            return []
        prefix = f"{PREFIX}/tenants/{tenant}/models/"
        return [json_format.Parse(self.store.get_bytes(k), pb.Model()) for k in self.store.list(prefix)
                if k.endswith(".json")]

    # -- reads ----------------------------------------------------------------------------------------------
    def get(self, tenant: str, name: str) -> pb.Model:
        mid = model_id_of(name)
        m = self.builtins.get(mid) or self._load(tenant, mid)
        if m is None:
            raise RegistryError("not_found", f"model {name!r} not found", "name")
        out = pb.Model()
        out.CopyFrom(m)
        return out

    def is_builtin(self, name: str) -> bool:
        return name.startswith("models/") and name[len("models/"):] in self.builtins

    def all_models(self, tenant: str) -> list[tuple[pb.Model, bool]]:
        return [(m, True) for m in self.builtins.values()] + [(m, False) for m in self._tenant_models(tenant)]

    def list(self, tenant: str, *, page_size: int, page_token: str, filter_text: str, order_by: str) -> Page:
        try:
            pred = parse_filter(filter_text, FILTER_FIELDS)
        except FilterError as exc:
            raise RegistryError("invalid", f"filter: {exc}", "filter") from None
        field, desc = _order(order_by)
        rows = [(m, record(m, builtin=b)) for m, b in self.all_models(tenant)]
        rows = [(m, r) for m, r in rows if pred(r)]
        rows.sort(key=lambda mr: (mr[1][field], mr[1]["name"]), reverse=desc)
        size = DEFAULT_PAGE if page_size <= 0 else min(page_size, MAX_PAGE)
        query = hashlib.sha256(f"{tenant}\n{filter_text}\n{order_by}".encode()).hexdigest()[:12]
        offset = _offset(page_token, query)
        page = [m for m, _ in rows[offset:offset + size]]
        nxt = _token(offset + size, query) if offset + size < len(rows) else ""
        return Page(page, nxt, len(rows))

    def defaults(self, tenant: str) -> dict[int, pb.Model]:
        """The default model of each class (ObjectClass value): the tenant's own, else the built-in one."""
        out: dict[int, pb.Model] = {}
        for m in self.builtins.values():
            if m.is_default and m.state == pb.MODEL_STATE_ACTIVE:
                for c in m.classes:
                    out.setdefault(c.object_class, m)
        for m in self._tenant_models(tenant):
            if m.is_default and m.state == pb.MODEL_STATE_ACTIVE:
                for c in m.classes:
                    out[c.object_class] = m
        return out

    # -- writes ---------------------------------------------------------------------------------------------
    def _writable(self, tenant: str, name: str) -> None:
        if not tenant:
            raise RegistryError("permission", "changing the registry needs a tenant (the x-bridgeinspect-tenant "
                                "header the gateway sets)")
        if self.is_builtin(name):
            raise RegistryError("permission", f"{name!r} is a built-in model: visible to every tenant, "
                                "changeable by none", "name")

    def prior_request(self, tenant: str, request_id: str) -> pb.Model | None:
        """The model an earlier RegisterModel with this request_id created, if any (AIP-155)."""
        if not tenant or not request_id:
            return None
        key = f"{PREFIX}/tenants/{tenant}/requests/{request_id}.json"
        if not self.store.exists(key):
            return None
        mid = json.loads(self.store.get_bytes(key))["model_id"]
        return self._load(tenant, mid)

    def new_id(self, tenant: str, model_id: str) -> str:
        """Checks or generates the id of a model to register."""
        if model_id:
            if not MODEL_ID.match(model_id):
                raise RegistryError("invalid", "must be 4-63 characters of [a-z0-9-] starting with a letter",
                                    "model_id")
        else:
            model_id = f"model-{uuid.uuid4().hex[:12]}"
        if model_id in self.builtins or self._load(tenant, model_id) is not None:
            raise RegistryError("already_exists", f"model 'models/{model_id}' already exists", "model_id")
        return model_id

    def create(self, tenant: str, model: pb.Model, model_id: str, *, request_id: str, now: timestamp_pb2.Timestamp
               ) -> pb.Model:
        self._writable(tenant, f"models/{model_id}")
        m = pb.Model()
        m.CopyFrom(model)
        m.name = f"models/{model_id}"
        m.state = m.state or pb.MODEL_STATE_ACTIVE
        m.create_time.CopyFrom(now)
        m.update_time.CopyFrom(now)
        if m.is_default:
            self._clear_defaults(tenant, m)
        self._save(tenant, m)
        if request_id:
            self.store.put_bytes(json.dumps({"model_id": model_id}).encode(),
                                 f"{PREFIX}/tenants/{tenant}/requests/{request_id}.json", media_type="application/json")
        return m

    def update(self, tenant: str, model: pb.Model, paths: Sequence[str], *, now: timestamp_pb2.Timestamp) -> pb.Model:
        self._writable(tenant, model.name)
        current = self._load(tenant, model_id_of(model.name))
        if current is None:
            raise RegistryError("not_found", f"model {model.name!r} not found", "model.name")
        if model.etag and model.etag != current.etag:
            raise RegistryError("aborted", f"etag {model.etag!r} does not match the model's current etag "
                                f"{current.etag!r}: it changed since it was read")
        for p in paths:
            if p == "labels":
                current.labels.clear()
                current.labels.update(model.labels)
            else:
                setattr(current, p, getattr(model, p))
        if current.is_default and current.state == pb.MODEL_STATE_DEPRECATED:
            raise RegistryError("invalid", "a deprecated model cannot be a default model", "model.is_default")
        current.update_time.CopyFrom(now)
        if current.is_default:
            self._clear_defaults(tenant, current)
        self._save(tenant, current)
        return current

    def delete(self, tenant: str, name: str, *, etag: str, allow_missing: bool) -> None:
        self._writable(tenant, name)
        current = self._load(tenant, model_id_of(name))
        if current is None:
            if allow_missing:
                return
            raise RegistryError("not_found", f"model {name!r} not found", "name")
        if etag and etag != current.etag:
            raise RegistryError("aborted", f"etag {etag!r} does not match the model's current etag {current.etag!r}")
        self.store.delete(self._key(tenant, model_id_of(name)))

    def _clear_defaults(self, tenant: str, model: pb.Model) -> None:
        """One default per class: the tenant's other defaults sharing a class with `model` stop being defaults."""
        classes = {c.object_class for c in model.classes}
        for other in self._tenant_models(tenant):
            if other.name != model.name and other.is_default and classes & {c.object_class for c in other.classes}:
                other.is_default = False
                self._save(tenant, other)


def _order(order_by: str) -> tuple[str, bool]:
    text = order_by.strip() or "create_time desc"
    parts = text.split()
    if len(parts) > 2 or parts[0] not in ORDER_FIELDS or len(parts) == 2 and parts[1] not in ("asc", "desc"):
        raise RegistryError("invalid", f"order_by {order_by!r}: one of {', '.join(sorted(ORDER_FIELDS))}, "
                            "optionally followed by asc or desc", "order_by")
    return parts[0], len(parts) == 2 and parts[1] == "desc" or text == "create_time desc"


def _token(offset: int, query: str) -> str:
    return base64.urlsafe_b64encode(json.dumps({"o": offset, "q": query}).encode()).decode()


def _offset(token: str, query: str) -> int:
    if not token:
        return 0
    try:
        doc = json.loads(base64.urlsafe_b64decode(token.encode()))
        offset, q = int(doc["o"]), str(doc["q"])
    except (ValueError, KeyError, TypeError):
        raise RegistryError("invalid", "not a page token this service issued", "page_token") from None
    if q != query or offset < 0:
        raise RegistryError("invalid", "the page token belongs to another filter or ordering", "page_token")
    return offset

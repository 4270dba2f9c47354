"""The registry over the service's store, the built-in models shipped in the package, and a per-process cache
of checked graphs (keyed by the weights' sha256, so a re-registered file loads once)."""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from importlib import resources

import grpc
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, bad_field, not_found
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.detector.v1 import detector_pb2 as pb

from . import requests
from .engine import DetectorGraph, GraphError, check_graph, open_session
from .images import DEFAULT_MAX_PIXELS
from .registry import PREFIX, Registry, RegistryError

BUILTIN_MANIFEST = "builtin.json"
CACHE_SIZE = 4
MAX_WEIGHTS_BYTES = 1 << 30


def builtin_models() -> list[tuple[pb.Model, bytes]]:
    """The models shipped in `bridgeinspect.detector.models` with their ONNX bytes (the manifest's weights.key is
    the file name inside the package; it is replaced by the store key when uploaded)."""
    pkg = resources.files("bridgeinspect.detector") / "models"
    manifest = pkg / BUILTIN_MANIFEST
    if not manifest.is_file():
        return []
    out = []
    for doc in json.loads(manifest.read_text())["models"]:
        m = json_format.ParseDict(doc, pb.Model())
        out.append((m, (pkg / m.weights.key).read_bytes()))
    return out


class Catalog:
    def __init__(self, store: ArtifactStore, *, service: str, max_pixels: int = DEFAULT_MAX_PIXELS,
                 threads: int = 0) -> None:
        self.store, self.service, self.max_pixels, self.threads = store, service, max_pixels, threads
        self._registry: Registry | None = None
        self._lock = threading.Lock()
        self._graphs: OrderedDict[tuple, DetectorGraph] = OrderedDict()

    def registry(self) -> Registry:
        """The registry, uploading the built-in weights on first use (the store may start after the service)."""
        with self._lock:
            if self._registry is None:
                models = []
                for m, data in builtin_models():
                    key = f"{PREFIX}/builtin/weights/{m.name.split('/', 1)[1]}.onnx"
                    ref = self.store.stat(key)
                    if ref is None or ref.size_bytes != len(data):
                        ref = self.store.put_bytes(data, key, media_type="application/octet-stream",
                                                   role="model_weights")
                    m.weights.CopyFrom(ref)
                    m.etag = ""
                    models.append(m)
                self._registry = Registry(self.store, models)
            return self._registry

    # -- models for a request ---------------------------------------------------------------------------------
    def models_for(self, tenant: str, req: pb.DetectRequest) -> list[requests.ResolvedModel]:
        reg = self.registry()
        models = []
        if req.models:
            for i, name in enumerate(req.models):
                try:
                    models.append(reg.get(tenant, name))
                except RegistryError:
                    raise not_found("model", name, service=self.service) from None
                if models[-1].state == pb.MODEL_STATE_UNSPECIFIED:
                    raise bad_field(f"models[{i}]", "the model has no state", service=self.service)
        else:
            defaults = reg.defaults(tenant)
            wanted = list(req.options.classes) or sorted(defaults)
            missing = [common_pb2.ObjectClass.Name(c) for c in wanted if c not in defaults]
            if missing and req.options.classes:
                raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "NO_DEFAULT_MODEL",
                                   f"no default model for {', '.join(missing)}; name models or register one with "
                                   "is_default", self.service)
            seen: set[str] = set()
            for c in wanted:
                m = defaults.get(c)
                if m is not None and m.name not in seen:
                    seen.add(m.name)
                    models.append(m)
            if not models:
                raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "NO_DEFAULT_MODEL",
                                   "no default model is registered; name models in the request", self.service)
        return [requests.resolve(req, m) for m in models]

    # -- graphs -------------------------------------------------------------------------------------------------
    def _load(self, model: pb.Model, device: str) -> DetectorGraph:
        ref = self.store.stat(model.weights.key)
        if ref is None:
            raise GraphError(f"weights {model.weights.key!r} not found in the store")
        if model.weights.sha256 and ref.sha256 and model.weights.sha256 != ref.sha256:
            raise GraphError(f"weights {model.weights.key!r} have sha256 {ref.sha256}, not the declared "
                             f"{model.weights.sha256}")
        if ref.size_bytes > MAX_WEIGHTS_BYTES:
            raise GraphError(f"weights of {ref.size_bytes:,} bytes exceed {MAX_WEIGHTS_BYTES:,}")
        session = open_session(self.store.get_bytes(model.weights.key), device=device, threads=self.threads)
        used = "cuda" if "CUDAExecutionProvider" in session.get_providers() else "cpu"
        return check_graph(session, layout=requests.layout_of(model.architecture), nc=len(model.classes),
                           input_width=model.input_width_px, input_height=model.input_height_px, device=used)

    def graph(self, model: pb.Model, device: str) -> DetectorGraph:
        key = (model.weights.key, model.weights.sha256, device, model.architecture, len(model.classes),
               model.input_width_px, model.input_height_px)
        with self._lock:
            if key in self._graphs:
                self._graphs.move_to_end(key)
                return self._graphs[key]
        try:
            g = self._load(model, device)
        except GraphError as exc:
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MODEL_UNUSABLE",
                               f"{model.name}: {exc}", self.service) from None
        with self._lock:
            self._graphs[key] = g
            while len(self._graphs) > CACHE_SIZE:
                self._graphs.popitem(last=False)
        return g

    def check_weights(self, tenant: str, model: pb.Model) -> None:
        """RegisterModel's check: the weights exist (in the tenant's space), load, and match the declaration."""
        key = model.weights.key
        if key.startswith("tenants/") and not key.startswith(f"tenants/{tenant}/"):
            raise bad_field("model.weights.key", "belongs to another tenant", service=self.service)
        try:
            self._load(model, "cpu")
        except GraphError as exc:
            raise bad_field("model.weights", str(exc), service=self.service) from None

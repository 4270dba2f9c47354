"""RenderOrthoview requests to library inputs: the request's rules, every OrthoviewSpec default in one place,
and the defects and objects to draw as annotations."""

from __future__ import annotations

import json

import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.validation import Violations
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from .orthoannotations import Annotation3D
from .orthoframes import ViewRequest
from .requests import _check_camera_set, _check_ref

DEFAULT_GSD_MM = 5.0  # seed 002's satisfactory resolution
DEFAULT_MAX_SIZE_PX = 16_384
MAX_PIXELS = 400_000_000  # per view: beyond this the depth model alone passes 10 GB
KINDS = {pb.ORTHOVIEW_KIND_UNDER_DECK: "under_deck", pb.ORTHOVIEW_KIND_ELEVATION_LEFT: "elevation_left",
         pb.ORTHOVIEW_KIND_ELEVATION_RIGHT: "elevation_right", pb.ORTHOVIEW_KIND_PLAN_TOP: "plan_top",
         pb.ORTHOVIEW_KIND_CUSTOM: "custom"}
SOURCES = {pb.TEXTURE_SOURCE_UNSPECIFIED: "images", pb.TEXTURE_SOURCE_IMAGES: "images",
           pb.TEXTURE_SOURCE_VERTEX_COLORS: "vertex_colors", pb.TEXTURE_SOURCE_DEPTH_SHADED: "depth_shaded"}
CLASS_NAMES = {v: k.removeprefix("OBJECT_CLASS_").lower() for k, v in common_pb2.ObjectClass.items()}


def _xyz(v: common_pb2.Vector3) -> np.ndarray:
    return np.array([v.x, v.y, v.z], float)


def check_render_orthoview(req: pb.RenderOrthoviewRequest, v: Violations) -> None:
    """RenderOrthoview's own rules (REQUIRED fields and finite numbers are core's)."""
    if req.HasField("surface"):
        _check_ref(v, req.surface, "surface")
    src = req.texture_source
    if src not in SOURCES:
        v.add("texture_source", f"unknown TextureSource {src}")
    elif SOURCES[src] == "images":
        if not req.HasField("cameras"):
            v.add("cameras", "is required for TEXTURE_SOURCE_IMAGES (the images and their poses)")
        else:
            _check_camera_set(v, req.cameras, "cameras")
    seen: set[str] = set()
    for i, s in enumerate(req.views):
        f = f"views[{i}]"
        if not s.view_id:
            v.add(f"{f}.view_id", "is required (unique in the request)")
        elif s.view_id in seen:
            v.add(f"{f}.view_id", f"{s.view_id!r} is given twice")
        elif not all(c.isalnum() or c in "-_." for c in s.view_id):
            v.add(f"{f}.view_id", "may hold only letters, digits, '-', '_' and '.' (it names files)")
        seen.add(s.view_id)
        if s.kind == pb.ORTHOVIEW_KIND_UNFOLDED:
            v.add(f"{f}.kind", "ORTHOVIEW_KIND_UNFOLDED is not rendered yet (issue #19): ask for the under-deck "
                  "view and both elevations, which it would join into one strip")
        elif s.kind not in KINDS:
            v.add(f"{f}.kind", f"must be one of UNDER_DECK, ELEVATION_LEFT, ELEVATION_RIGHT, PLAN_TOP, CUSTOM "
                  f"(got {s.kind})")
        if s.kind == pb.ORTHOVIEW_KIND_CUSTOM and not np.linalg.norm(_xyz(s.direction)) > 1e-9:
            v.add(f"{f}.direction", "is required for a CUSTOM view and must be non-zero")
        v.check(s.width_m >= 0, f"{f}.width_m", "must be >= 0 (0: the structure's extent plus 5 %)")
        v.check(s.height_m >= 0, f"{f}.height_m", "must be >= 0 (0: the structure's extent plus 5 %)")
        v.check(s.gsd_mm_per_px >= 0, f"{f}.gsd_mm_per_px", "must be >= 0 (0: 5 mm/px)")
        v.check(s.max_size_px >= 0, f"{f}.max_size_px", "must be >= 0 (0: 16384 px)")
        v.check(s.span_number >= 0, f"{f}.span_number", "must be >= 0 (0: the whole bridge)")
        if s.near_m or s.far_m:
            v.check(s.far_m > s.near_m, f"{f}.far_m", f"must exceed near_m ({s.near_m:g} m)")
        if s.width_m and s.height_m:
            g = max(view_gsd_m(s), max(s.width_m, s.height_m) / view_max_size_px(s))
            v.check(s.width_m * s.height_m / g ** 2 <= MAX_PIXELS, f"{f}.gsd_mm_per_px",
                    f"gives {s.width_m * s.height_m / g ** 2 / 1e6:.0f} Mpx; at most {MAX_PIXELS / 1e6:.0f} Mpx")
    for i, ref in enumerate(req.annotation_files):
        _check_ref(v, ref, f"annotation_files[{i}]")


def view_gsd_m(s: pb.OrthoviewSpec) -> float:
    """The view's ground sampling distance, metres per pixel (0: DEFAULT_GSD_MM)."""
    return (s.gsd_mm_per_px or DEFAULT_GSD_MM) / 1000


def view_max_size_px(s: pb.OrthoviewSpec) -> int:
    """The view's longest side, pixels (0: DEFAULT_MAX_SIZE_PX)."""
    return s.max_size_px or DEFAULT_MAX_SIZE_PX


def view_request(s: pb.OrthoviewSpec) -> ViewRequest:
    """The library's view with the contract's defaults applied (0 or absent: the structure decides)."""
    return ViewRequest(
        kind=KINDS[s.kind], gsd_m=view_gsd_m(s), max_size_px=view_max_size_px(s), centre=_xyz(s.centre) if s.HasField("centre") else None,
        width_m=s.width_m, height_m=s.height_m, near_m=s.near_m, far_m=s.far_m, span=s.span_number,
        direction=_xyz(s.direction) if s.HasField("direction") else None,
        up=_xyz(s.up) if s.HasField("up") else None)


def _box_corners(b: common_pb2.BoundingBox3D) -> np.ndarray:
    from .cameras import rotation_from_quaternion

    q = b.rotation
    r = rotation_from_quaternion(q.w, q.x, q.y, q.z) if any((q.w, q.x, q.y, q.z)) else np.eye(3)
    half = _xyz(b.half_extents_m)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return _xyz(b.centre) + (signs * half) @ r.T


def defect_annotation(d: domain_pb2.Defect3D, k: int) -> Annotation3D | None:
    pts = np.array([[p.x, p.y, p.z] for p in d.outline.vertices], float).reshape(-1, 3)
    if not len(pts):
        pts = _xyz(d.centroid_enu)[None] if d.HasField("centroid_enu") else pts
    if not len(pts):
        return None
    cls = CLASS_NAMES.get(d.object_class, "defect")
    return Annotation3D(d.defect_id or f"defect-{k + 1:04d}", cls, pts, d.outline.closed and len(pts) >= 3,
                        d.object_class)


def object_annotation(o: domain_pb2.LocatedObject, k: int) -> Annotation3D:
    cls = CLASS_NAMES.get(o.object_class, "object")
    pts = _box_corners(o.box) if o.HasField("box") and o.box.half_extents_m.x > 0 else _xyz(o.centre_enu)[None]
    return Annotation3D(o.object_id or f"object-{k + 1:04d}", cls, pts, False, o.object_class)


def annotations_from_file(data: bytes, field: str) -> list[Annotation3D]:
    """Defects ("defects" list of Defect3D JSON) and objects ("objects" of LocatedObject, "missing_bolts" with
    a centre) of a mapper or bolt-tda JSON. Raises ValueError naming what is wrong."""
    doc = json.loads(data)
    if not isinstance(doc, dict):
        raise ValueError("expected a JSON object with 'defects', 'objects' or 'missing_bolts'")
    out: list[Annotation3D] = []
    for k, x in enumerate(doc.get("defects", [])):
        a = defect_annotation(json_format.ParseDict(x, domain_pb2.Defect3D(), ignore_unknown_fields=True), k)
        if a is not None:
            out.append(a)
    for k, x in enumerate(doc.get("objects", [])):
        out.append(object_annotation(json_format.ParseDict(x, domain_pb2.LocatedObject(),
                                                           ignore_unknown_fields=True), k))
    for k, x in enumerate(doc.get("missing_bolts", [])):
        c = x.get("centre_enu") or x.get("position_enu") or x.get("centre")
        if isinstance(c, dict):
            c = [c.get("x", 0.0), c.get("y", 0.0), c.get("z", 0.0)]
        if c is None or len(c) != 3:
            raise ValueError(f"missing_bolts[{k}] has no centre_enu")
        out.append(Annotation3D(str(x.get("missing_bolt_id") or x.get("id") or f"missing-bolt-{k + 1:04d}"),
                                "missing_bolt", np.asarray(c, float)[None], False,
                                common_pb2.OBJECT_CLASS_MISSING_BOLT))
    if not out and not any(k in doc for k in ("defects", "objects", "missing_bolts")):
        raise ValueError("holds none of 'defects', 'objects', 'missing_bolts'")
    return out

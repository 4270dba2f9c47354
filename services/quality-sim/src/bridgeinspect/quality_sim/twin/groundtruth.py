"""Ground-truth JSON document of a built twin (schema in the service README, 'Digital twin ground truth')."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .bridges import Bridge
from .meshing import write_gltf, write_ply

SCHEMA_VERSION = 1


def _r(a: np.ndarray, nd: int = 5) -> list:
    return np.round(np.asarray(a, float), nd).tolist()


def ground_truth_document(bridge: Bridge, spec: dict | None = None) -> dict:
    """Every element, connection, bolt and defect of the twin, in local ENU metres.

    spec: the twin's spec as protobuf JSON (TwinSpec); recorded so the document alone rebuilds the twin."""
    m = bridge.mesh
    elements = []
    for e in bridge.elements:
        sel = m.element_ids == e.id
        v = m.vertices[m.faces[sel]].reshape(-1, 3) if sel.any() else np.zeros((1, 3))
        elements.append({"id": e.id, "type": e.type, "name": e.name, "aashto_element": e.aashto, "material": e.material.name.lower(),
                         "span": e.span, "bbox_min": _r(v.min(0), 4), "bbox_max": _r(v.max(0), 4), "face_count": int(sel.sum())})  # fmt: skip
    bolts = [{"id": b.id, "connection_id": b.connection_id, "centre": _r(b.centre), "axis": _r(b.axis), "diameter": b.diameter,
              "size": b.size, "present": b.present, "grip": round(b.grip, 5)} for b in bridge.bolts]  # fmt: skip
    conns = [{"id": c.id, "kind": c.kind, "element_id": c.element_id, "host_element_id": c.host_element_id, "centre": _r(c.centre),
              "normal": _r(c.normal), "bolt_ids": c.bolt_ids} for c in bridge.connections]  # fmt: skip
    defects = []
    for d in bridge.defects:
        s = bridge.surfaces[d.surface]
        pts = s.to_3d(d.outline_uv)
        defects.append({
            "id": d.id, "class": d.cls, "element_id": d.element_id, "geometry": "polyline" if d.cls == "crack" else "polygon",
            "points": _r(pts, 4), "surface_normal": _r(s.normal), "area_m2": round(d.area, 6), "length_m": round(d.length, 5),
            "width_m": round(d.width, 6), "depth_m": round(d.depth, 5), "host_defect_id": d.host_defect if d.host_defect >= 0 else None,
        })  # fmt: skip
    g = bridge.params.georef
    return {
        "schema_version": SCHEMA_VERSION,
        "frame": "local ENU metres (x east, y north, z up)",
        "georeference": asdict(g),
        "seed": bridge.seed,
        "twin_spec": spec,
        "fingerprint": fingerprint(bridge),
        "structure": bridge.params.structure,
        "span_lengths_m": list(bridge.params.span_lengths),
        "deck_width_m": bridge.params.deck_width,
        "elements": elements,
        "connections": conns,
        "bolts": bolts,
        "defects": defects,
    }


def fingerprint(bridge: Bridge) -> str:
    """SHA-256 over the mesh and the bolt table: equal for two builds of the same twin, so a ground-truth
    document can be checked against the twin its spec rebuilds (a code change that alters the twin shows)."""
    h = hashlib.sha256()
    m = bridge.mesh
    h.update(np.round(m.vertices, 5).astype(np.float64).tobytes())
    h.update(m.faces.astype(np.int64).tobytes())
    h.update(m.element_ids.astype(np.int64).tobytes())
    for b in bridge.bolts:
        h.update(f"{b.id}:{b.connection_id}:{b.present}:{np.round(b.centre, 5).tolist()}".encode())
    h.update(str(len(bridge.defects)).encode())
    return h.hexdigest()


def write_twin(bridge: Bridge, folder: Path, spec: dict | None = None) -> dict[str, Path]:
    """Write ground_truth.json, twin.ply and twin.gltf into folder; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {"ground_truth": folder / "ground_truth.json", "ply": folder / "twin.ply", "gltf": folder / "twin.gltf"}
    paths["ground_truth"].write_text(json.dumps(ground_truth_document(bridge, spec), indent=1))
    write_ply(bridge.mesh, paths["ply"])
    write_gltf(bridge.mesh, paths["gltf"], [e.name for e in bridge.elements])
    return paths

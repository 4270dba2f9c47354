"""Exports: representative cycles as PLY polylines and GeoJSON, results as JSON-ready dicts.

WGS84 comes from a caller-supplied ``enu_to_wgs84`` ((N, 3) ENU metres -> (N, 3) lon deg, lat deg, h metres),
so this library knows no site origin or projection.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .connections import ConnectionResult, EnuToWgs84, Hole


def cycles_to_ply(holes: Iterable[Hole]) -> bytes:
    """ASCII PLY of each hole's closed cycle: vertices (ENU metres) and edges, missing bolts red, anomalies orange."""
    verts: list[tuple[float, float, float, int, int, int]] = []
    edges: list[tuple[int, int]] = []
    for h in holes:
        colour = (255, 0, 0) if h.kind == "missing_bolt" else (255, 160, 0)
        base = len(verts)
        k = len(h.polygon_enu)
        verts += [(float(p[0]), float(p[1]), float(p[2]), *colour) for p in h.polygon_enu]
        edges += [(base + i, base + (i + 1) % k) for i in range(k)]
    head = (
        "ply\nformat ascii 1.0\ncomment bolt-tda representative cycles (ENU metres)\n"
        f"element vertex {len(verts)}\nproperty double x\nproperty double y\nproperty double z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        f"element edge {len(edges)}\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    )
    body = "".join(f"{x:.6f} {y:.6f} {z:.6f} {r} {g} {b}\n" for x, y, z, r, g, b in verts)
    body += "".join(f"{a} {b}\n" for a, b in edges)
    return (head + body).encode()


def hole_to_dict(h: Hole) -> dict:
    """JSON-ready description of one hole (metres, nats)."""
    return {
        "connection_id": h.connection_id,
        "kind": h.kind,
        "position_enu_m": [float(x) for x in h.position_enu],
        "position_wgs84": None if h.position_wgs84 is None else [float(x) for x in h.position_wgs84],
        "hole_diameter_m": h.hole_diameter_m,
        "birth_m": h.birth_m,
        "death_m": h.death_m,
        "persistence_m": h.persistence_m,
        "entropy_contribution": h.entropy_contribution,
        "confidence": h.confidence,
        "grid_site": None if h.grid_site is None else list(h.grid_site),
    }


def result_to_dict(r: ConnectionResult) -> dict:
    """JSON-ready summary of one connection's result."""
    th = r.threshold
    return {
        "connection_id": r.connection_id,
        "error": r.error,
        "complex": r.complex,
        "missing_bolts": [hole_to_dict(h) for h in r.missing_bolts],
        "anomalies": [hole_to_dict(h) for h in r.anomalies],
        "present_bolts": len(r.present_bolts_enu),
        "grid_shape": list(r.grid_shape),
        "bolted_connection": bool(r.evidence.bolted) if r.evidence is not None else False,
        "evidence": r.evidence.reason if r.evidence is not None else "",
        "persistent_entropy": r.persistent_entropy,
        "threshold": None if th is None else {
            "entropy": th.entropy, "lifetime_m": th.lifetime_m, "noise_floor_m": th.noise_floor_m,
            "expected_hole_lifetime_m": th.expected_hole_lifetime_m, "resolvable": th.resolvable,
        },
        "n_points_input": r.n_points_input,
        "seconds": r.seconds,
    }


def cycles_to_geojson(holes: Iterable[Hole], enu_to_wgs84: EnuToWgs84) -> dict:
    """GeoJSON FeatureCollection: per hole a Polygon (its cycle) and a Point (its centre), lon/lat/h."""
    feats = []
    for h in holes:
        ring = np.asarray(enu_to_wgs84(np.asarray(h.polygon_enu)))
        ring = np.vstack([ring, ring[:1]])
        centre = np.asarray(enu_to_wgs84(h.position_enu[None, :]))[0]
        props = hole_to_dict(h)
        feats.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring.tolist()]}, "properties": props})
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": centre.tolist()}, "properties": props})
    return {"type": "FeatureCollection", "features": feats}

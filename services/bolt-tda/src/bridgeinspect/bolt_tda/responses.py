"""Library results to FindMissingBolts messages (metres -> millimetres, nats -> bits), and per-connection errors
as google.rpc.Status with an ErrorInfo naming the connection."""

from __future__ import annotations

import math

import grpc
import numpy as np
from google.protobuf import duration_pb2
from google.rpc import status_pb2

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import ServiceError

from .connections import ConnectionResult, Hole
from .requests import COMPLEX_MODES

LN2 = math.log(2)
_STATUS = {
    "too_few_points": (pb.CONNECTION_STATUS_TOO_FEW_POINTS, grpc.StatusCode.INVALID_ARGUMENT, "TOO_FEW_POINTS"),
    "invalid": (pb.CONNECTION_STATUS_FAILED, grpc.StatusCode.INVALID_ARGUMENT, "INVALID_CONNECTION_CLOUD"),
    "no_plane": (pb.CONNECTION_STATUS_FAILED, grpc.StatusCode.FAILED_PRECONDITION, "NO_PLATE_PLANE"),
    "memory": (pb.CONNECTION_STATUS_FAILED, grpc.StatusCode.RESOURCE_EXHAUSTED, "CONNECTION_MEMORY_LIMIT"),
    "failed": (pb.CONNECTION_STATUS_FAILED, grpc.StatusCode.INTERNAL, "CONNECTION_FAILED"),
}


def bits(nats: float) -> float:
    return float(nats) / LN2


def vec3(v: np.ndarray | None) -> common_pb2.Vector3:
    if v is None:
        return common_pb2.Vector3()
    x, y, z = (float(a) for a in np.asarray(v, float)[:3])
    return common_pb2.Vector3(x=x, y=y, z=z)


def duration(seconds: float) -> duration_pb2.Duration:
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(round(max(seconds, 0.0) * 1e9)))
    return d


def connection_error(result: ConnectionResult, service: str) -> tuple[pb.ConnectionStatus, status_pb2.Status]:
    """The ConnectionStatus and the rich status of a failed connection (ErrorInfo metadata names it)."""
    status, code, reason = _STATUS.get(result.error_kind or "failed", _STATUS["failed"])
    err = ServiceError(code, reason, result.error or f"connection {result.connection_id!r} failed", service,
                       {"connection_id": result.connection_id})
    return status, err.to_status()


def hole_message(h: Hole, hole_id: str, element_id: str) -> pb.MissingBolt:
    msg = pb.MissingBolt(
        missing_bolt_id=hole_id,
        connection_id=h.connection_id,
        position_enu=vec3(h.position_enu),
        normal_enu=vec3(h.normal_enu),
        hole_diameter_mm=h.hole_diameter_m * 1e3,
        birth_mm=h.birth_m * 1e3,
        death_mm=h.death_m * 1e3,
        lifetime_mm=h.persistence_m * 1e3,
        entropy_contribution=bits(h.entropy_contribution),
        confidence=h.confidence,
        grid_site=f"{h.grid_site[0]},{h.grid_site[1]}" if h.kind == "missing_bolt" and h.grid_site else "",
        grid_offset_mm=h.grid_offset_m * 1e3 if h.kind == "missing_bolt" else 0.0,
        cycle=common_pb2.Polyline3D(vertices=[vec3(p) for p in h.polygon_enu], closed=True),
        element_id=element_id,
    )
    if h.position_wgs84 is not None:
        lon, lat, alt = (float(a) for a in h.position_wgs84)
        msg.position_wgs84.CopyFrom(common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt))
    return msg


def connection_message(r: ConnectionResult, *, service: str, n_input: int, calibrated: bool) -> pb.ConnectionResult:
    """Per-connection summary (artifact refs are added by the caller)."""
    msg = pb.ConnectionResult(connection_id=r.connection_id, input_points=n_input,
                              duration=duration(r.seconds.get("total", 0.0)))
    if r.error:
        msg.status, err = connection_error(r, service)
        msg.error.CopyFrom(err)
        return msg
    msg.status = pb.CONNECTION_STATUS_OK
    msg.filtered_points = r.n_points_filtered
    msg.plate_points = r.n_plate
    msg.proud_points = r.n_proud
    msg.plane_normal.CopyFrom(vec3(r.plane_normal_enu))
    msg.plane_rmse_mm = r.plane_rmse_m * 1e3
    msg.present_bolt_count = len(r.present_bolts_enu)
    msg.missing_bolt_count = len(r.missing_bolts)
    if r.evidence is not None:
        msg.bolted_connection = r.evidence.bolted
        msg.evidence = r.evidence.reason
        msg.grid_occupancy = r.evidence.occupancy
    if r.grid is not None:
        g = r.grid
        msg.grid.CopyFrom(domain_pb2.BoltGrid(
            rows=g.rows, columns=g.columns, pitch_mm=g.pitch_m * 1e3, gauge_mm=g.gauge_m * 1e3,
            origin_enu=vec3(g.origin_enu), column_axis=vec3(g.column_axis_enu), row_axis=vec3(g.row_axis_enu),
            rms_residual_mm=g.rms_residual_m * 1e3,
        ))
    for c in r.complexes:
        msg.complexes.add(
            complex=COMPLEX_MODES.get(c.complex, pb.COMPLEX_MODE_UNSPECIFIED), h1_feature_count=c.n_features,
            sum_lifetimes_mm=c.sum_lifetimes_m * 1e3, persistent_entropy=bits(c.persistent_entropy),
            significant_count=c.significant_count, duration=duration(c.seconds),
            peak_memory_bytes=c.peak_rss_bytes, simplex_count=c.n_simplices,
        )
    if r.threshold is not None:
        th = r.threshold
        msg.calibration.CopyFrom(pb.Calibration(
            noise_floor_mm=th.noise_floor_m * 1e3, min_lifetime_mm=th.lifetime_m * 1e3,
            entropy_threshold=bits(th.entropy), calibrated=calibrated,
        ))
    return msg


def diagram_json(r: ConnectionResult) -> dict:
    """The H1 intervals of a connection (millimetres of Alpha radius) with the threshold."""
    th = r.threshold
    return {
        "connection_id": r.connection_id,
        "complex": r.complex,
        "units": "mm of alpha radius; entropy in bits",
        "intervals": [[float(b) * 1e3, float(d) * 1e3] for b, d in zip(r.births_m, r.deaths_m, strict=True)],
        "threshold": None if th is None else {
            "lifetime_mm": th.lifetime_m * 1e3, "entropy_threshold": bits(th.entropy),
            "noise_floor_mm": th.noise_floor_m * 1e3, "expected_hole_lifetime_mm": th.expected_hole_lifetime_m * 1e3,
            "sum_lifetimes_mm": th.total_lifetime_m * 1e3, "persistent_entropy": bits(th.persistent_entropy),
            "resolvable": th.resolvable,
        },
    }


def match_counts(found: np.ndarray, reference: np.ndarray, tol_m: float) -> tuple[int, int, int]:
    """(true positives, false positives, false negatives): greedy one-to-one matching within ``tol_m``."""
    found, reference = np.reshape(found, (-1, 3)), np.reshape(reference, (-1, 3))
    used = np.zeros(len(found), bool)
    tp = 0
    for q in reference:
        if len(found) == 0:
            break
        d = np.linalg.norm(found - q, axis=1)
        d[used] = np.inf
        k = int(np.argmin(d))
        if d[k] <= tol_m:
            used[k] = True
            tp += 1
    return tp, len(found) - tp, len(reference) - tp


def robustness_level(fraction: float, sigma_m: float, runs: int, tp: int, fp: int, fn: int) -> pb.RobustnessLevel:
    return pb.RobustnessLevel(
        subsample_fraction=fraction, noise_sigma_mm=sigma_m * 1e3, runs=runs, true_positives=tp,
        false_positives=fp, false_negatives=fn,
        recall=tp / (tp + fn) if tp + fn else 1.0, precision=tp / (tp + fp) if tp + fp else 1.0,
    )

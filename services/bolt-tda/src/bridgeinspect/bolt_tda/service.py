"""bolt-tda service, gRPC layer: FindMissingBolts, missing bolts by persistent homology (seed 000).

The servicer checks the request and starts an operation; the handler downloads the cloud, builds the
connection regions, analyses them in worker processes (bounded memory per connection), writes the artifacts
and fills the response. Conversions live in ``requests`` and ``responses``; algorithms know no gRPC.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import time
from collections.abc import Iterator

import grpc
import numpy as np
from google.protobuf import json_format

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2_grpc
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import OperationServicer, long_running
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError

from . import requests, responses
from .connections import AnalysisOptions, ConnectionResult
from .exports import cycles_to_geojson, cycles_to_ply
from .parallel import analyse_many
from .plots import barcode_png, persistence_diagram_png
from .pointcloud_io import read_point_cloud
from .preprocessing import PointCloudError
from .robustness import robustness_study

SERVICE = "bolt-tda"
DEFAULT_MAX_MEMORY_BYTES = 2**30
START_METHOD = "forkserver"  # never fork the multi-threaded gRPC process itself
DEFAULT_ROBUSTNESS_FRACTIONS = (1.0, 0.5, 0.26)
DEFAULT_ROBUSTNESS_REPEATS = 3


class BoltTdaServicer(OperationServicer, bolt_tda_pb2_grpc.BoltTdaServiceServicer):
    """Validates each request and hands it to the operation manager."""

    service = SERVICE
    FindMissingBolts = long_running(requests.check_find_missing_bolts)


# -- the operation --------------------------------------------------------------------------------------------
def _load_cloud(ctx: OperationContext, ref: common_pb2.ArtifactRef, field: str) -> np.ndarray:
    path = ctx.work_dir() / f"{field}{requests.cloud_suffix(ref)}"
    try:
        ctx.store.download(ref, path)
    except ArtifactNotFound:
        raise bad_field(field, f"artifact {ref.key!r} not found in the store", service=SERVICE) from None
    except IntegrityError as exc:
        raise bad_field(field, f"artifact {ref.key!r} does not match its sha256: {exc}", service=SERVICE) from None
    try:
        pts = read_point_cloud(path, connection_id=ref.key)
    except PointCloudError as exc:
        raise bad_field(field, f"artifact {ref.key!r} is not a point cloud: {exc.reason}", service=SERVICE) from None
    finally:
        path.unlink(missing_ok=True)
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        raise bad_field(field, f"artifact {ref.key!r}: {int(bad.sum())} of {len(pts)} points are not finite",
                        service=SERVICE)
    return pts


def _located_objects(ctx: OperationContext, req: pb.FindMissingBoltsRequest) -> tuple[list, list]:
    connections, bolts = list(req.connections), list(req.bolts)
    if not req.HasField("located_objects"):
        return connections, bolts
    try:
        regions, objects = requests.located_objects_from_json(ctx.store.get_bytes(req.located_objects.key))
    except ArtifactNotFound:
        raise bad_field("located_objects", f"artifact {req.located_objects.key!r} not found in the store",
                        service=SERVICE) from None
    except ValueError as exc:  # json.JSONDecodeError and json_format.ParseError are ValueErrors
        raise bad_field("located_objects", f"not a located-objects JSON: {exc}", service=SERVICE) from None
    known = {c.connection_id for c in connections}
    connections += [c for c in regions if c.connection_id not in known]
    bolts += [o for o in objects if o.object_class == common_pb2.OBJECT_CLASS_BOLT]
    return connections, bolts


def _put_connection_artifacts(ctx: OperationContext, r: ConnectionResult, msg: pb.ConnectionResult,
                              index: int, skip_plots: bool) -> None:
    base = f"connections/{index:03d}-{requests.safe_name(r.connection_id)}"
    msg.diagram_json.CopyFrom(ctx.put_json(responses.diagram_json(r), f"{base}/persistence_diagram.json",
                                           role="persistence_diagram_json"))
    if skip_plots:
        return
    msg.diagram_png.CopyFrom(ctx.put_bytes(persistence_diagram_png(r), f"{base}/persistence_diagram.png",
                                           role="persistence_diagram", media_type="image/png"))
    msg.barcode_png.CopyFrom(ctx.put_bytes(barcode_png(r), f"{base}/persistence_barcode.png",
                                           role="persistence_barcode", media_type="image/png"))


def _robustness(ctx: OperationContext, req: pb.FindMissingBoltsRequest, regions: list[requests.Region],
                results: dict[str, ConnectionResult], options: dict[str, AnalysisOptions]) -> list[pb.RobustnessLevel]:
    study = req.options.robustness
    fractions = tuple(study.subsample_fractions) or DEFAULT_ROBUSTNESS_FRACTIONS
    sigmas = tuple(s * 1e-3 for s in study.noise_sigmas_mm) or (0.0,)
    repeats = study.repeats or DEFAULT_ROBUSTNESS_REPEATS
    totals = {(f, s): [0, 0, 0, 0] for f in fractions for s in sigmas}  # runs, tp, fp, fn
    ok = [reg for reg in regions if not results[reg.connection_id].error]
    steps = max(len(ok) * repeats, 1)
    for k, reg in enumerate(ok):
        ref = results[reg.connection_id]
        ref_enu = np.array([h.position_enu for h in ref.missing_bolts]).reshape(-1, 3)
        opts = options[reg.connection_id]
        for rep in range(repeats):
            ctx.progress("robustness", 80 + 12 * (k * repeats + rep) / steps,
                         f"{reg.connection_id}: run {rep + 1} of {repeats}")
            levels = robustness_study(reg.points, fractions=fractions, noise_levels_m=sigmas, options=opts,
                                      reference_enu=ref_enu, match_m=opts.grid_tol_m, connection_id=reg.connection_id,
                                      seed=int(study.seed) + 1000 * k + rep)
            for lv in levels:
                t = totals[(lv.fraction, lv.noise_sigma_m)]
                tp, fp, fn = responses.match_counts(lv.missing_positions_enu, ref_enu, opts.grid_tol_m)
                t[0] += 1
                t[1] += tp
                t[2] += fp
                t[3] += fn
    return [responses.robustness_level(f, s, *totals[(f, s)]) for f in fractions for s in sigmas]


def find_missing_bolts(ctx: OperationContext, req: pb.FindMissingBoltsRequest) -> pb.FindMissingBoltsResponse:
    """The FindMissingBolts operation; its scratch folder is removed whatever the outcome."""
    try:
        return _find_missing_bolts(ctx, req)
    finally:
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)


def _find_missing_bolts(ctx: OperationContext, req: pb.FindMissingBoltsRequest) -> pb.FindMissingBoltsResponse:
    t0 = time.perf_counter()
    meta: pb.FindMissingBoltsMetadata = ctx.metadata
    ctx.progress("loading", 1, f"reading {req.point_cloud.key}")
    points = _load_cloud(ctx, req.point_cloud, "point_cloud")
    connections, bolts = _located_objects(ctx, req)
    ctx.progress("regions", 5, f"{len(points)} points; building connection regions")
    regions, auto = requests.build_regions(points, connections, bolts,
                                           crop_margin_mm=req.options.preprocess.crop_margin_mm)
    if auto and not regions:
        raise bad_field("point_cloud", f"artifact {req.point_cloud.key!r}: no plate region of at least "
                        f"{requests.AUTO_SPLIT_MIN_POINTS} points found by the automatic split", service=SERVICE)
    if not auto:
        del points  # the regions hold what is analysed
    frame = None
    if req.HasField("georeference"):
        frame = LocalFrame.from_geo_point(req.georeference.origin)
    base = requests.analysis_options(req)
    options = {reg.connection_id: requests.connection_options(base, req, reg.source) for reg in regions}
    calibrated = req.options.identification.entropy_threshold == 0
    meta.connections_total = len(regions)
    workers = req.options.workers or os.cpu_count() or 1
    workers = max(1, min(workers, len(regions)))
    max_memory = req.options.max_memory_per_connection_bytes or DEFAULT_MAX_MEMORY_BYTES
    ctx.progress("connections", 10, f"{len(regions)} connections on {workers} worker processes",
                 done=0, total=len(regions))

    def items() -> Iterator[tuple[str, np.ndarray, AnalysisOptions]]:
        for reg in regions:
            yield reg.connection_id, reg.points, options[reg.connection_id]

    span = 70.0 if req.options.HasField("robustness") else 82.0
    results: dict[str, ConnectionResult] = {}
    for r in analyse_many(items(), workers=workers, max_memory_bytes=max_memory, start_method=START_METHOD):
        results[r.connection_id] = r
        meta.connections_done = len(results)
        meta.connections_failed += bool(r.error)
        meta.missing_bolts_found += len(r.missing_bolts)
        ctx.progress("connections", 10 + span * len(results) / len(regions),
                     r.error or f"{r.connection_id}: {len(r.missing_bolts)} missing bolts",
                     done=len(results), total=len(regions))

    response = pb.FindMissingBoltsResponse(auto_split=auto)
    all_holes = []
    ctx.progress("artifacts", 10 + span, "writing diagrams and cycles")
    for index, reg in enumerate(regions):
        r = results[reg.connection_id]
        msg = responses.connection_message(r, service=SERVICE, n_input=len(reg.points), calibrated=calibrated)
        if r.error:
            response.connections_failed += 1
        else:
            response.connections_ok += 1
            _put_connection_artifacts(ctx, r, msg, index, req.options.skip_plots)
        response.connections.append(msg)
        holes = sorted(r.missing_bolts + r.anomalies, key=lambda h: -h.persistence_m)
        for n, h in enumerate(holes, start=1):
            if frame is not None:
                h.position_wgs84 = frame.enu_to_lon_lat_h(h.position_enu[None, :])[0]
            target = response.missing_bolts if h.kind == "missing_bolt" else response.anomalies
            target.append(responses.hole_message(h, f"{reg.connection_id}/hole-{n}", reg.element_id))
            all_holes.append(h)
    if req.options.HasField("robustness"):
        response.robustness.extend(_robustness(ctx, req, regions, results, options))
    ctx.progress("artifacts", 94, "writing cycles and results")
    response.cycles_ply.CopyFrom(ctx.put_bytes(cycles_to_ply(all_holes), "missing_bolt_cycles.ply",
                                               role="missing_bolt_cycles_ply", media_type="application/vnd.ply"))
    if frame is not None:
        geo = json.dumps(cycles_to_geojson(all_holes, frame.enu_to_lon_lat_h)).encode()
        response.cycles_geojson.CopyFrom(ctx.put_bytes(geo, "missing_bolt_cycles.geojson",
                                                       role="missing_bolt_cycles_geojson",
                                                       media_type="application/geo+json"))
    response.duration.CopyFrom(responses.duration(time.perf_counter() - t0))
    doc = json_format.MessageToDict(response, preserving_proto_field_name=True)
    response.result_json.CopyFrom(ctx.put_json(doc, "missing_bolts.json", role="missing_bolts"))
    return response


def register(server: grpc.Server, runtime: Runtime) -> None:
    if START_METHOD in multiprocessing.get_all_start_methods():
        multiprocessing.get_context(START_METHOD).set_forkserver_preload(["bridgeinspect.bolt_tda.connections"])
    runtime.operations.register(OperationSpec(
        pb.FindMissingBoltsRequest, pb.FindMissingBoltsResponse, pb.FindMissingBoltsMetadata, find_missing_bolts,
    ))
    bolt_tda_pb2_grpc.add_BoltTdaServiceServicer_to_server(BoltTdaServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["BoltTdaService"].full_name,),
    register=register,
)

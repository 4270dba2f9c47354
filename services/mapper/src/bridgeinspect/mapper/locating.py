"""LocateObjects' operation (seed 000 §3.3.2): cameras and detections read, objects located and adjusted, bolts
grouped into connections, JSON, GeoJSON and PLY written."""

from __future__ import annotations

import json

import numpy as np

from bridgeinspect.core.operations import OperationContext
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import requests, responses
from .connections import build_connections
from .inputs import _cameras, _detections, _issues, _progress, _scratch, _surface
from .locate import locate_objects as locate


def _locate_objects(ctx: OperationContext, req: pb.LocateObjectsRequest) -> pb.LocateObjectsResponse:
    meta: pb.LocateObjectsMetadata = ctx.metadata
    ctx.progress("loading", 1, "reading cameras and detections")
    cams = _cameras(ctx, req.cameras, "cameras")
    dets = _detections(ctx, req.detections, "detections", cams)
    surface = _surface(ctx, req.options.surface, "options.surface") if req.options.HasField("surface") else None
    opts = requests.locate_options(req)
    ctx.progress("association", 5, f"{len(dets.detections)} detections in {len(cams.views)} views")
    res = locate(cams.views, dets.detections, opts, surface=surface, progress=_progress(ctx, 5, 80))
    meta.tracks_built, meta.objects_located = res.tracks, len(res.objects)
    ctx.progress("connections", 82, f"{len(res.objects)} objects located; grouping bolts")
    ids = responses.class_ids([o.cls for o in res.objects])
    bolts = [k for k, o in enumerate(res.objects) if o.cls in requests.BOLT_CLASSES]
    conns = []
    if not req.options.skip_connections and len(bolts) >= 2:
        copts = requests.connection_options(req)
        conns = build_connections(np.array([res.objects[k].centre for k in bolts]),
                                  np.array([res.objects[k].facing for k in bolts]), link_m=copts.link_m,
                                  margin_m=copts.margin_m, elements=np.array([res.objects[k].element for k in bolts]))
    det = dets.detections
    resp = pb.LocateObjectsResponse(unassociated_detections=res.unassociated, rms_reprojection_error_px=res.rms_px)
    objs = [responses.located_message(o, i, det, cams.frame, {}) for o, i in zip(res.objects, ids, strict=True)]
    extras = []
    for n, c in enumerate(conns, start=1):
        cid = f"located-connection-{n:03d}"
        for m in c.members:
            objs[bolts[m]].connection_id = cid
        resp.connections.append(responses.connection_message(c, cid, [ids[b] for b in bolts], {}))
        extras.append(responses.grid_extras(c, cid))
    resp.objects.extend(objs)
    resp.counts.extend(responses.class_counts([o.cls for o in res.objects]))
    resp.image_errors.extend(_issues(cams, dets))
    ctx.progress("artifacts", 90, "writing JSON, GeoJSON and PLY")
    doc = responses.message_dict(resp)
    doc["connection_grids"] = extras
    doc["frame"] = "local ENU metres; centres of what the boxes bound (a bolt's head with washer, or its nut end)"
    resp.objects_json.CopyFrom(ctx.put_json(doc, "located_objects.json", role="located_objects"))
    resp.objects_ply.CopyFrom(ctx.put_bytes(responses.locate_ply(res.objects), "located_objects.ply",
                                            role="located_objects_ply", media_type="application/vnd.ply"))
    if cams.frame is not None:
        geo = json.dumps(responses.locate_geojson(resp, cams.frame)).encode()
        resp.objects_geojson.CopyFrom(ctx.put_bytes(geo, "located_objects.geojson", role="located_objects_geojson",
                                                    media_type="application/geo+json"))
    return resp


locate_objects = _scratch(_locate_objects)

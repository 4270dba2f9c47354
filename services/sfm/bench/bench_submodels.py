"""Split-merge across replicas (issue #21): one capture split into 4 sub-models, reconstructed by an sfm replica
alone and by two replicas behind one balanced target, in one run, and the ratio.

Each configuration is real processes on a real MinIO and Zenoh: every replica with one operation worker (as
deploy/k8s runs sfm) and BRIDGEINSPECT_SFM_SUBMODEL_TARGET at all the replicas; the Reconstruct goes to the
first. With one replica the coordinator takes back every sub-model it dispatched to itself (its worker runs
the Reconstruct) and maps them one after another; with two, the second replica maps about half of them
meanwhile. Figures: the Reconstruct's wall time and its mapping step (the only step that is spread), where
each sub-model ran, and the merged model against the twin's true cameras.

    nice -n 10 .venv/bin/python services/sfm/bench/bench_submodels.py [--dataset girder-span] [--count 40]
        [--max-images 10] [--overlap 5] [--order 2,1]

A 2-replica speed-up needs a free core per replica: mapping runs on one thread (sfm.mapping.MAPPER_THREADS).
The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import uuid
from collections import Counter
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2, operations_pb2, operations_pb2_grpc
from bridgeinspect.core.localstack import MinioServer, ServiceProcess, ZenohRouter, free_port, infra_env
from bridgeinspect.core.storage import ArtifactStore, StoreConfig
from bridgeinspect.sfm.georegistration import alignment_rmse
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from synthetic_captures import capture  # noqa: E402

ORIGIN = common_pb2.GeoPoint(latitude_deg=-33.8166, longitude_deg=150.8710, altitude_m=30.0)
INSPECTION = "tenants/bench/bridges/b/inspections/submodels"


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def _run(replicas: int, args: argparse.Namespace, minio: MinioServer, router: ZenohRouter, work: Path) -> dict:
    """One Reconstruct on `replicas` fresh sfm processes and a fresh bucket (so that the operations counted are
    this run's); its figures."""
    bucket = f"bench-{replicas}-{uuid.uuid4().hex[:8]}"
    store = ArtifactStore(StoreConfig(minio.endpoint, minio.access_key, minio.secret_key, bucket))
    store.ensure_bucket()
    env = {**infra_env(minio, router, bucket), "PYTHONUNBUFFERED": "1", "PATH": os.environ.get("PATH", "")}
    cap = capture(args.dataset, count=args.count)
    ports = [free_port() for _ in range(replicas)]
    target = "ipv4:" + ",".join(f"127.0.0.1:{p}" for p in ports)
    procs = [ServiceProcess(f"sfm-{k}", "sfm", work / f"logs-{replicas}", {
        **env, "BRIDGEINSPECT_INSTANCE_ID": f"sfm-{k}", "BRIDGEINSPECT_OPERATION_WORKERS": "1",
        "BRIDGEINSPECT_SFM_SUBMODEL_TARGET": target, "BRIDGEINSPECT_WORK_DIR": str(work / f"work-{replicas}-{k}")},
        grpc_port=port).start(timeout_s=120) for k, port in enumerate(ports)]
    try:
        views = [common_pb2.ImageView(image_id=n, image=store.put_file(cap.images / n, f"inputs/{n}",
                                                                       media_type="image/jpeg", role="image"))
                 for n in cap.names]
        request = pb.ReconstructRequest(
            inspection=INSPECTION, request_id=str(uuid.uuid4()), images=views,
            georeference=common_pb2.GeoReference(origin=ORIGIN, heading_deg=90.0),
            options=pb.ReconstructOptions(dense=pb.DENSE_MODE_OFF, threads=1, max_images_per_submodel=args.max_images,
                                          submodel_overlap_images=args.overlap))
        channel = grpc.insecure_channel(procs[0].address)
        time.sleep(2.0)  # the coordinator's peer channel connects to every replica (it starts at once)
        load_before = _load()
        t0 = time.perf_counter()
        op = sfm_pb2_grpc.SfmServiceStub(channel).Reconstruct(request, timeout=30)
        watch = operations_pb2_grpc.OperationWatchServiceStub(channel)
        for update in watch.WatchOperation(operations_pb2.WatchOperationRequest(name=op.name), timeout=3600):
            if update.operation.done:
                op = update.operation
                break
        wall = time.perf_counter() - t0
        if op.HasField("error"):
            raise RuntimeError(f"Reconstruct on {replicas} replica(s) failed: {op.error.message}")
        resp = pb.ReconstructResponse()
        op.response.Unpack(resp)
        q = resp.quality
        steps = {t.step: t.duration.seconds + t.duration.nanos * 1e-9 for t in q.timings}
        time.sleep(5.0)  # sub-models taken back from a busy replica settle (cancelled) once its worker is free
        listed = operations_grpc_pb2.OperationsStub(channel).ListOperations(
            lro.ListOperationsRequest(page_size=500), timeout=10).operations
        ran: Counter[str] = Counter()
        for o in listed:
            if o.metadata.Is(pb.MapSubmodelMetadata.DESCRIPTOR):
                meta = pb.MapSubmodelMetadata()
                o.metadata.Unpack(meta)
                ran[f"{meta.info.instance_id}:{common_pb2.OperationState.Name(meta.info.state).split('_')[-1]}"] += 1
        where = next((w for w in q.warnings if "mapped across replicas" in w), "")
        est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
        gt = cap.centres[[cap.names.index(v.image_id) for v in resp.registered_images]]
        return {"replicas": replicas, "wall_s": round(wall, 1), "mapping_s": round(steps.get("mapping", 0.0), 1),
                "merge_s": round(steps.get("merge", 0.0), 1),
                "extraction_matching_s": round(steps.get("feature_extraction", 0) + steps.get("matching", 0), 1),
                "registered": q.registered_image_count, "images": len(cap.names), "models": q.model_count,
                "camera_rmse_after_similarity_m": round(float(alignment_rmse(est, gt)[0]), 4),
                "map_submodel_operations": dict(ran), "placement": where, "load_before": load_before,
                "load_after": _load()}
    finally:
        for p in procs:
            p.stop()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", default="girder-span")
    ap.add_argument("--count", type=int, default=40)
    ap.add_argument("--max-images", type=int, default=10, help="max_images_per_submodel (40 / 10: 4 sub-models)")
    ap.add_argument("--overlap", type=int, default=5, help="submodel_overlap_images")
    ap.add_argument("--order", default="2,1", help="replica counts in the order run")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-submodels-") as tmp:
        work = Path(tmp)
        minio = MinioServer(work / "minio").start()
        router = ZenohRouter(work / "logs").start()
        try:
            runs = {}
            for n in (int(x) for x in args.order.split(",")):
                runs[n] = _run(n, args, minio, router, work)
                print(json.dumps(runs[n]), file=sys.stderr)
        finally:
            router.stop()
            minio.stop()
    one, two = runs.get(1), runs.get(2)
    out: dict = {"bench": "sfm_submodels", "dataset": f"{args.dataset}-{args.count}",
                 "max_images_per_submodel": args.max_images, "cpu_count": os.cpu_count(), "runs": list(runs.values())}
    if one and two:
        out["wall_ratio_one_over_two"] = round(one["wall_s"] / two["wall_s"], 3)
        out["mapping_ratio_one_over_two"] = round(one["mapping_s"] / max(two["mapping_s"], 1e-9), 3)
    print("| replicas | wall s | mapping s | registered | camera RMSE m | sub-model operations | load |", file=sys.stderr)
    for r in runs.values():
        print(f"| {r['replicas']} | {r['wall_s']} | {r['mapping_s']} | {r['registered']}/{r['images']} | "
              f"{r['camera_rmse_after_similarity_m']} | {r['map_submodel_operations']} | {r['load_before']} |",
              file=sys.stderr)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

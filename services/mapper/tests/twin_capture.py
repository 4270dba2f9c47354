"""The twin's girder-span capture for the mapper's tests and benchmarks: SimulateCapture of the default twin
(seed 7, the gateway's capture, rendered and cached by sfm's bench helper `e2e_capture.simulated_capture`),
the twin's ground truth (bolts, defects, per-face element ids) and, for the pipeline's path, sfm's
Reconstruct of that capture with dense cloud and mesh (cached under BRIDGEINSPECT_MAPPER_CACHE, default
/tmp/bridgeinspect-mapper-cache). Reads the quality-sim and sfm libraries; writes nothing of theirs.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from bridgeinspect.common.v1 import domain_pb2

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge

ROOT = Path(__file__).resolve().parents[3]
CACHE = Path(os.environ.get("BRIDGEINSPECT_MAPPER_CACHE", "/tmp/bridgeinspect-mapper-cache"))
SEED = 7


def _e2e() -> ModuleType:
    """sfm's bench helper module (SimulateCapture and Reconstruct as the gateway runs them, in-process)."""
    path = str(ROOT / "services" / "sfm" / "bench")
    if path not in sys.path:
        sys.path.insert(0, path)
    import e2e_capture

    return e2e_capture


@dataclass
class Capture:
    """A simulated capture: its local store, the SimulateCapture response and the twin."""

    store: object
    response: object  # quality_sim_pb2.SimulateCaptureResponse
    bridge: object  # quality_sim.twin.bridges.Bridge
    width: int
    height: int

    @property
    def images(self) -> list:
        return list(self.response.images)  # type: ignore[attr-defined]

    def ground_truth(self) -> dict:
        from bridgeinspect.quality_sim.twin.groundtruth import ground_truth_document

        return ground_truth_document(self.bridge)  # type: ignore[arg-type]

    def mesh_ply(self) -> bytes:
        """The twin's mesh as PLY with per-face element ids (twin.ply), cached."""
        path = CACHE / f"twin-default-s{SEED}" / "twin.ply"
        if not path.exists():
            from bridgeinspect.quality_sim.twin.groundtruth import write_twin

            write_twin(self.bridge, path.parent)  # type: ignore[arg-type]
        return path.read_bytes()

    def true_cameras_document(self) -> dict:
        """SimulateCapture's cameras_ground_truth JSON."""
        return json.loads(self.store.get_bytes(self.response.cameras_ground_truth.key))  # type: ignore[attr-defined]


@lru_cache(maxsize=2)
def capture(width: int = 640, height: int = 480) -> Capture:
    from bridgeinspect.quality_sim.requests import twin_from
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    store, resp = _e2e().simulated_capture(width, height, SEED)
    bridge = twin_from(qs.TwinSource(spec=qs.TwinSpec(seed=SEED)))
    return Capture(store, resp, bridge, width, height)


@dataclass
class Reconstruction:
    """sfm's Reconstruct of a capture (dense cloud and mesh), with its local store."""

    store: object
    response: object  # sfm_pb2.ReconstructResponse


def reconstruction(width: int = 640, height: int = 480) -> Reconstruction:
    """sfm's Reconstruct on exactly the gateway's request, with dense on and a mesh; cached (~10 min once)."""
    from bridgeinspect.sfm import operations as service
    from bridgeinspect.sfm.v1 import sfm_pb2 as pb

    e2e = _e2e()
    cap = capture(width, height)
    root = CACHE / f"reconstruct-default-s{SEED}-{width}x{height}"
    done = root / "response.pb"
    store = e2e.LocalStore(root / "store", read_also=cap.store.root)  # type: ignore[attr-defined]
    if done.exists():
        return Reconstruction(store, pb.ReconstructResponse.FromString(done.read_bytes()))
    req = e2e.gateway_request(cap.store, cap.response, SEED, dense=True)
    req.options.mesh = True
    ctx = e2e.Context(store, root / "work", pb.ReconstructMetadata(), "sfm/op/")
    t0 = time.perf_counter()
    resp = service.reconstruct(ctx, req)
    print(f"reconstructed {len(req.images)} images in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    done.write_bytes(resp.SerializeToString())
    return Reconstruction(store, resp)


def label_detections(images: list, *, classes: set[int] | None = None) -> list[domain_pb2.ImageDetections]:
    """The capture's ground-truth labels as ImageDetections (source GROUND_TRUTH, score 1)."""
    out = []
    for si in images:
        det = domain_pb2.ImageDetections(image_id=si.view.image_id, image=si.view.image)
        for k, lab in enumerate(si.labels):
            if classes is not None and lab.object_class not in classes:
                continue
            det.detections.add(detection_id=f"{si.view.image_id}/gt-{k}", object_class=lab.object_class,
                               box=lab.box, score=1.0, source=domain_pb2.DETECTION_SOURCE_GROUND_TRUTH)
        out.append(det)
    return out


def bolt_reference_points(bridge: Bridge) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per present bolt, the centres of its two visible ends (head with washer, nut with washer and thread),
    the twin's nominal centre (on the head-side plate face) and ids: (n, 2, 3), (n, 3), (n,)."""
    from bridgeinspect.quality_sim.twin.connections import BOLT_SIZES

    ends, nominal, ids = [], [], []
    for b in bridge.bolts:
        if not b.present:
            continue
        s = BOLT_SIZES[b.size]
        a = b.axis / np.linalg.norm(b.axis)
        head = b.centre + a * (s.washer_thickness + s.head_height) / 2
        nut = b.centre - a * (b.grip + (s.washer_thickness + s.nut_height + s.thread_protrusion) / 2)
        ends.append([head, nut])
        nominal.append(b.centre)
        ids.append(b.id)
    return np.array(ends), np.array(nominal), np.array(ids)

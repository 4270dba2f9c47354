"""Instance counts of the detector datasets (issue 3: detector-train needs >= 5,000 bolts and >= 1,000 of each defect class).

Two modes:

  count a written dataset (labels_yolo/*.txt, cross-checked against coco.json and labels/*.json):
    .venv/bin/python services/quality-sim/bench/count_detector_train.py count /tmp/detector-train

  estimate before rendering: id buffers only (primary rays and defect overlays, no shading; the
  labels equal those of a full render), for every `--stride`-th view of the first `--bridges` bridges:
    .venv/bin/python services/quality-sim/bench/count_detector_train.py estimate --bridges 8 --stride 6

Both print instances per class, how many views were aimed at each class and how often the aimed
object itself was labelled (why a class falls short: few views, or views that miss it).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from bridgeinspect.quality_sim.datasets import CLASSES, detector_shots
from bridgeinspect.quality_sim.render.cameras import Camera, Pose
from bridgeinspect.quality_sim.render.labels import frame_labels
from bridgeinspect.quality_sim.render.raycaster import Frame, Renderer, RenderSettings
from bridgeinspect.quality_sim.twin.bridges import build_bridge

TARGETS = {"bolt": 5000, **{c: 1000 for c in CLASSES[1:]}}


def id_frame(r: Renderer, cam: Camera, pose: Pose) -> Frame:
    """The id buffers and depth of a frame without shading (renderer internals; falls back to a cheap render)."""
    try:
        w, h = cam.width, cam.height
        dirs_cam = r._rays(cam)[0]
        dirs = dirs_cam @ pose.R.astype(np.float32)
        centre = pose.centre.astype(np.float32)
        px, py = r._pixels(cam)
        t, prim = r._cast_prim(centre, dirs)
        geo = r._geometry(centre, dirs, t, prim, px, py, 1.0 / cam.fx)
        r._rects = r._defect_rects(cam, pose)
        dt = r._dface[geo.prim].copy()
        if r._rects and geo.idx.size:
            r._overlay_defects(np.zeros((geo.idx.size, 3), np.float32), dt, geo, slice(0, geo.idx.size))
        defect = np.full(w * h, -1, np.int32)
        defect[geo.idx] = dt
        z = np.where(prim >= 0, t * dirs_cam[:, 2], np.inf).astype(np.float32)
        return Frame(np.zeros((0, 0, 3), np.uint8), z.reshape(h, w), np.take(r._elem_x, prim).reshape(h, w),
                     np.take(r._bolt_x, prim).reshape(h, w), defect.reshape(h, w))  # fmt: skip
    except (AttributeError, TypeError):
        st = RenderSettings(shadows=False, sky_visibility=False, antialias=False, noise=0.0, exposure_ev=0.0)
        return r.render(cam, pose, st)


def report(n_images: int, counts: Counter, aimed: Counter, hit: Counter, res: set, scale: float = 1.0) -> None:
    print(f"images {n_images}  resolution {sorted(res)}")
    print(f"{'class':15s} {'instances':>9s} {'target':>7s} {'views aimed':>11s} {'aimed obj labelled':>18s}")
    for c in CLASSES:
        n = counts.get(c, 0)
        est = f" (x{scale:.1f} = {round(n * scale)})" if scale != 1.0 else ""
        ok = "ok" if n * scale >= TARGETS[c] else "SHORT"
        rate = f"{hit[c] / aimed[c]:.0%}" if aimed[c] else "-"
        print(f"{c:15s} {n:9d} {TARGETS[c]:7d} {aimed[c]:11d} {rate:>18s}  {ok}{est}")


def count(folder: Path) -> None:
    yolo: Counter = Counter()
    files = sorted((folder / "labels_yolo").glob("*.txt"))
    for f in files:
        for line in f.read_text().splitlines():
            if line.strip():
                yolo[CLASSES[int(line.split()[0])]] += 1
    coco = json.loads((folder / "coco.json").read_text())
    names = {c["id"]: c["name"] for c in coco["categories"]}
    cc = Counter(names[a["category_id"]] for a in coco["annotations"])
    assert cc == yolo, f"coco.json {dict(cc)} != labels_yolo {dict(yolo)}"
    poses = json.loads((folder / "poses.json").read_text())["images"]
    aimed: Counter = Counter()
    hit: Counter = Counter()
    res = set()
    for r in poses:
        res.add(f"{r['camera']['width']}x{r['camera']['height']}")
        a = r.get("aimed_at")
        if a:
            aimed[a["class"]] += 1
            hit[a["class"]] += any(lab["class"] == a["class"] and lab["object_id"] == a["object_id"] for lab in r["labels"])
    assert len(poses) == len(files) == len(coco["images"]), (len(poses), len(files), len(coco["images"]))
    unique = {c: len({(r["bridge_seed"], lab["object_id"]) for r in poses for lab in r["labels"] if lab["class"] == c}) for c in CLASSES}
    report(len(files), yolo, aimed, hit, res)
    print("distinct objects per class:", unique)
    vf, px = defaultdict(list), defaultdict(list)
    for r in poses:
        for lab in r["labels"]:
            vf[lab["class"]].append(lab["visible_fraction"])
            px[lab["class"]].append(lab["pixel_count"])
    print("median visible fraction:", {c: round(float(np.median(v)), 2) for c, v in vf.items()})
    print("median pixels:", {c: int(np.median(v)) for c, v in px.items()})
    clear = {c: int(sum(f >= 0.5 and p >= 100 for f, p in zip(vf[c], px[c], strict=True))) for c in CLASSES}
    print("instances with visible fraction >= 0.5 and >= 100 pixels:", clear)


def estimate(family: str, seed: int, bridges: int, stride: int, width: int, height: int) -> None:
    t0 = time.time()
    counts: Counter = Counter()
    aimed: Counter = Counter()
    hit: Counter = Counter()
    objects: Counter = Counter()
    n = 0
    for bi in range(bridges):
        shots = detector_shots(family, seed=seed, bridges=[bi], width=width, height=height)
        r = Renderer(build_bridge(shots[0].params, shots[0].bridge_seed), lighting=shots[0].lighting)
        objects.update({"bolt": sum(b.present for b in r.bridge.bolts)})
        objects.update(d.cls for d in r.bridge.defects)
        for sh in shots[bi % stride :: stride]:
            labs = frame_labels(r.bridge, sh.camera, sh.pose, id_frame(r, sh.camera, sh.pose))
            counts.update(i.kind for i in labs)
            n += 1
            if sh.aim:
                aimed[sh.aim[0]] += 1
                hit[sh.aim[0]] += any(i.kind == sh.aim[0] and i.object_id == sh.aim[1] for i in labs)
        print(f"bridge {bi} ({shots[0].params.structure}) {dict(counts)} {time.time() - t0:.0f}s", flush=True)
    report(n, counts, aimed, hit, {f"{width}x{height}"}, scale=40 * 60 / n)
    print(f"objects in the {bridges} twins:", dict(objects))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    c = sub.add_parser("count")
    c.add_argument("folder", type=Path)
    e = sub.add_parser("estimate")
    e.add_argument("--family", default="train", choices=["train", "val"])
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--bridges", type=int, default=8)
    e.add_argument("--stride", type=int, default=6)
    e.add_argument("--width", type=int, default=1024)
    e.add_argument("--height", type=int, default=768)
    a = ap.parse_args()
    if a.mode == "count":
        count(a.folder)
    else:
        estimate(a.family, a.seed, a.bridges, a.stride, a.width, a.height)


if __name__ == "__main__":
    main()

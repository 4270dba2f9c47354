"""Outputs of a model: cameras and poses JSON (ENU and WGS84, the mapper's input), PLY clouds, binary tar."""

from __future__ import annotations

import tarfile
from pathlib import Path

import numpy as np
import pycolmap

from bridgeinspect.core.geodesy import LocalFrame

from .georegistration import GeoFit


def rotation_to_quaternion(r: np.ndarray) -> dict[str, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(r).as_quat()
    return {"w": float(w), "x": float(x), "y": float(y), "z": float(z)}


def cameras_document(rec: pycolmap.Reconstruction, *, image_ids: dict[str, str], camera_ids: dict[int, str],
                     frame: LocalFrame | None, georegistration: GeoFit | None) -> dict:
    """Per camera intrinsics and distortion; per image rotation, translation (x_cam = R x_enu + t) and centre in
    ENU and WGS84. image_ids maps COLMAP image names to the caller's ids; camera_ids COLMAP camera ids to
    the caller's camera ids."""
    cams = []
    for cid, cam in sorted(rec.cameras.items()):
        cams.append({"camera_id": camera_ids.get(cid, str(cid)), "model": cam.model_name, "width": cam.width,
                     "height": cam.height, "params": [float(v) for v in cam.params], "params_info": cam.params_info,
                     "focal_length_px": float(cam.mean_focal_length()), "principal_point_px":
                     [float(cam.principal_point_x), float(cam.principal_point_y)]})
    imgs = []
    for im in sorted(rec.images.values(), key=lambda i: i.name):
        if not im.has_pose:
            continue
        pose = im.cam_from_world()
        r = np.asarray(pose.rotation.matrix(), float)
        t = np.asarray(pose.translation, float)
        c = -r.T @ t
        entry = {"image_id": image_ids.get(im.name, im.name), "file": im.name,
                 "camera_id": camera_ids.get(im.camera_id, str(im.camera_id)),
                 "rotation_matrix": r.tolist(), "rotation": rotation_to_quaternion(r), "translation": t.tolist(),
                 "centre_enu": c.tolist(), "observed_points": int(im.num_points3D)}
        if frame is not None and georegistration is not None:
            lat, lon, h = frame.enu_to_geodetic(c[None])[0]
            entry["centre_wgs84"] = {"latitude_deg": float(lat), "longitude_deg": float(lon), "altitude_m": float(h)}
        imgs.append(entry)
    doc: dict[str, object] = {"frame": "local ENU metres; x_cam = R x_enu + t (COLMAP/OpenCV camera: x right, y down, z forward)"
           if georegistration is not None else "arbitrary SfM frame (not georegistered)",
           "cameras": cams, "images": imgs}
    if frame is not None:
        doc["origin_wgs84"] = {"latitude_deg": frame.latitude_deg, "longitude_deg": frame.longitude_deg,
                               "altitude_m": frame.height_m}
    if georegistration is not None:
        g = georegistration
        doc["georegistration"] = {"scale": g.transform.scale, "rotation_matrix": g.transform.rotation.tolist(),
                                  "translation": g.transform.translation.tolist(), "inliers": g.inlier_count,
                                  "rmse_m": g.rmse_m, "horizontal_rmse_m": g.horizontal_rmse_m,
                                  "vertical_rmse_m": g.vertical_rmse_m}
    return doc


def write_ply(path: Path, points: np.ndarray, colors: np.ndarray | None = None, normals: np.ndarray | None = None) -> Path:
    """Binary little-endian PLY with float xyz, optional float normals and uchar colours."""
    points = np.asarray(points, np.float32).reshape(-1, 3)
    fields = [("x", "f4"), ("y", "f4"), ("z", "f4")]
    if normals is not None:
        fields += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    arr = np.empty(len(points), dtype=[(n, "<" + t) for n, t in fields])
    arr["x"], arr["y"], arr["z"] = points.T
    if normals is not None:
        n = np.asarray(normals, np.float32).reshape(-1, 3)
        arr["nx"], arr["ny"], arr["nz"] = n.T
    if colors is not None:
        c = np.asarray(colors).reshape(-1, 3)
        c = (c * 255 if c.dtype.kind == "f" and c.max() <= 1.0 else c).clip(0, 255).astype(np.uint8)
        arr["red"], arr["green"], arr["blue"] = c.T
    types = {"f4": "float", "u1": "uchar"}
    header = "ply\nformat binary_little_endian 1.0\n" + f"element vertex {len(points)}\n"
    header += "".join(f"property {types[t]} {n}\n" for n, t in fields) + "end_header\n"
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(arr.tobytes())
    return path


def sparse_points(rec: pycolmap.Reconstruction) -> tuple[np.ndarray, np.ndarray]:
    pts = rec.points3D
    if len(pts) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), np.uint8)
    xyz = np.array([p.xyz for p in pts.values()], float)
    rgb = np.array([p.color for p in pts.values()], np.uint8)
    return xyz, rgb


def sparse_model_tar(rec: pycolmap.Reconstruction, folder: Path, tar_path: Path) -> Path:
    """The model as COLMAP binary files (cameras.bin, images.bin, points3D.bin, ...) in a tar."""
    folder.mkdir(parents=True, exist_ok=True)
    rec.write_binary(str(folder))
    with tarfile.open(tar_path, "w") as tar:
        for f in sorted(folder.iterdir()):
            tar.add(f, arcname=f.name)
    return tar_path


def read_sparse_model_tar(tar_path: Path, folder: Path) -> pycolmap.Reconstruction:
    """A model written by sparse_model_tar, unpacked into `folder` (only plain files, no paths: the tar may come
    from another replica)."""
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(tar_path, "r") as tar:
        members = [m for m in tar.getmembers() if m.isfile() and "/" not in m.name and m.name not in ("", ".", "..")]
        tar.extractall(folder, members=members, filter="data")
    return pycolmap.Reconstruction(str(folder))

"""Dense-cloud cleanup (statistical and radius outlier removal, voxel downsampling) and meshing (open3d)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d

from .dense import Cloud


def _to_o3d(c: Cloud) -> o3d.geometry.PointCloud:
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(c.points, float)))
    pc.colors = o3d.utility.Vector3dVector(np.asarray(c.colors, float) / 255.0)
    pc.normals = o3d.utility.Vector3dVector(np.asarray(c.normals, float))
    return pc


def _from_o3d(pc: o3d.geometry.PointCloud) -> Cloud:
    return Cloud(np.asarray(pc.points), (np.asarray(pc.colors) * 255).round().astype(np.uint8), np.asarray(pc.normals))


def median_spacing(points: np.ndarray) -> float:
    from scipy.spatial import cKDTree

    sample = points[:: max(1, len(points) // 20000)]
    d, _ = cKDTree(points).query(sample, k=2)
    return float(np.median(d[:, 1]))


def clean(c: Cloud, *, neighbors: int = 20, std_ratio: float = 2.0, radius_m: float = 0.0, min_neighbors: int = 8,
          voxel_m: float = 0.0) -> Cloud:
    """Statistical then radius outlier removal (radius 0: four times the median spacing), then optional voxel
    downsampling (metres)."""
    if len(c.points) < neighbors + 1:
        return c
    pc = _to_o3d(c)
    pc, _ = pc.remove_statistical_outlier(nb_neighbors=neighbors, std_ratio=std_ratio)
    r = radius_m or 4.0 * median_spacing(np.asarray(pc.points))
    pc, _ = pc.remove_radius_outlier(nb_points=min_neighbors, radius=r)
    if voxel_m > 0:
        pc = pc.voxel_down_sample(voxel_m)
    return _from_o3d(pc)


def mesh(c: Cloud, path: Path, *, ball_pivoting: bool = False, depth: int = 11, trim_quantile: float = 0.02) -> tuple[Path, int]:
    """Screened Poisson (low-density vertices trimmed) or ball-pivoting mesh as PLY; returns path and triangles."""
    pc = _to_o3d(c)
    if ball_pivoting:
        s = median_spacing(np.asarray(pc.points))
        m = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pc, o3d.utility.DoubleVector([2 * s, 4 * s, 8 * s]))
    else:
        m, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=depth)
        dens = np.asarray(dens)
        if trim_quantile > 0 and len(dens):
            m.remove_vertices_by_mask(dens < np.quantile(dens, trim_quantile))
    o3d.io.write_triangle_mesh(str(path), m, write_ascii=False)
    return path, len(m.triangles)

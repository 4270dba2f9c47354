"""Mesh files of EvaluatePlan: an uploaded PLY/OBJ/glTF as the a-priori ElementModel, and the colour-coded model
written as binary glTF (open3d reads and writes both)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import evaluation as ev

MESH_SUFFIXES = (".ply", ".obj", ".gltf", ".glb")


def mesh_model(path: Path, *, own_elements: bool) -> ev.ElementModel:
    """An uploaded PLY/OBJ/glTF (local ENU metres) as an ElementModel: one element ("mesh"), or with
    `own_elements` one element per connected component (the mesh's own parts)."""
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(path)
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.triangles, np.int64)
    if len(f) == 0:
        raise ValueError("the mesh has no triangles (or its format could not be read)")
    if own_elements:
        labels, _, _ = mesh.cluster_connected_triangles()
        lab = np.asarray(labels, np.int64)
        used, fe = np.unique(lab, return_inverse=True)
        ids = [f"part-{k + 1}" for k in range(len(used))]
        return ev.ElementModel(v, f, fe.astype(np.int64), ids)
    return ev.ElementModel(v, f, np.zeros(len(f), np.int64), ["mesh"])


def write_gltf(model: ev.ElementModel, colours: np.ndarray, path: Path) -> bool:
    """Binary glTF of the coloured model (unshared vertices, vertex colours); False when open3d cannot write it."""
    import open3d as o3d

    v = model.vertices[model.faces].reshape(-1, 3)
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v),
                                     o3d.utility.Vector3iVector(np.arange(len(v)).reshape(-1, 3).astype(np.int32)))
    mesh.vertex_colors = o3d.utility.Vector3dVector(np.repeat(colours, 3, axis=0).astype(float) / 255)
    mesh.compute_vertex_normals()
    ok = o3d.io.write_triangle_mesh(path, mesh, write_ascii=False, print_progress=False)
    return bool(ok) and path.exists() and path.stat().st_size > 0

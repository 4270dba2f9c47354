"""Line of sight from cameras to a finding through the bridge's surface mesh (open3d ray casting), so a photo
whose view of the finding is blocked by another member (a stiffener before a gusset, a flange before a web) is
not chosen. Local ENU metres.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .elements import FloatArray

TOLERANCE_M = 0.05  # a hit this close before the target is the target's own surface
MAX_TARGETS = 9  # the centre and up to 8 outline points


class LineOfSight:
    """Ray casting against a triangle mesh."""

    def __init__(self, vertices: FloatArray, triangles: np.ndarray) -> None:
        import open3d as o3d  # imported here: only reports given a surface pay for it

        self._o3d = o3d
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                                 o3d.core.Tensor(np.asarray(triangles, np.uint32)))

    @classmethod
    def from_ply(cls, path: Path) -> LineOfSight:
        """A mesh PLY (sfm's mesh, the twin's twin.ply); raises ValueError when it holds no triangles."""
        import open3d as o3d

        mesh = o3d.io.read_triangle_mesh(str(path))
        if len(mesh.triangles) == 0:
            raise ValueError("no triangles in the surface (a mesh PLY is needed, not a point cloud)")
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.triangles))

    def visible_fraction(self, origins: FloatArray, points: FloatArray) -> FloatArray:
        """Per origin (K,3) the share of the finding's points (P,3) that no surface hides from it."""
        pts = np.atleast_2d(np.asarray(points, float))
        if len(pts) > MAX_TARGETS - 1:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_TARGETS - 1).round().astype(int)]
        targets = np.vstack([pts.mean(axis=0), pts])
        o = np.repeat(np.asarray(origins, float), len(targets), axis=0)
        t = np.tile(targets, (len(origins), 1))
        d = t - o
        dist = np.linalg.norm(d, axis=1)
        rays = np.hstack([o, d / np.maximum(dist, 1e-9)[:, None]]).astype(np.float32)
        hit = self.scene.cast_rays(self._o3d.core.Tensor(rays))["t_hit"].numpy()
        seen = hit >= dist - TOLERANCE_M  # inf where nothing is hit
        return seen.reshape(len(origins), len(targets)).mean(axis=1)

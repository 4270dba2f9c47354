"""Dense reconstruction on the GPU: pycolmap's PatchMatch stereo and fusion (CUDA builds only)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pycolmap

from .dense import Cloud, DenseOptions


def patch_match(rec: pycolmap.Reconstruction, image_dir: Path, work: Path, options: DenseOptions,
                 progress: Callable[[int, int, str], None]) -> Cloud | None:
    """pycolmap PatchMatch stereo and fusion (CUDA builds only)."""
    import open3d as o3d

    mvs = work / "mvs"
    model = work / "model"
    model.mkdir(parents=True, exist_ok=True)
    rec.write(str(model))
    uo = pycolmap.UndistortCameraOptions()
    uo.max_image_size = options.image_size_px
    pycolmap.undistort_images(mvs, model, image_dir, undistort_options=uo)
    progress(0, 1, "PatchMatch stereo (CUDA)")
    pycolmap.patch_match_stereo(mvs)
    fo = pycolmap.StereoFusionOptions()
    fo.min_num_pixels = options.min_views
    fo.max_reproj_error = options.max_reprojection_error_px
    out = work / "fused.ply"
    pycolmap.stereo_fusion(out, mvs, options=fo)
    progress(1, 1, "fused")
    pc = o3d.io.read_point_cloud(str(out))
    if len(pc.points) == 0:
        return None
    return Cloud(np.asarray(pc.points), (np.asarray(pc.colors) * 255).astype(np.uint8), np.asarray(pc.normals))

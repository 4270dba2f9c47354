"""The reporter reads both cameras documents the pipeline hands it: sfm's and a simulated capture's true poses."""

from __future__ import annotations

import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.reporter import service
from bridgeinspect.reporter.v1 import reporter_pb2 as pb


def test_a_simulated_captures_true_poses_give_posed_views_named_like_its_images() -> None:
    r = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    doc = {"camera": {"cameraId": "sim-camera", "intrinsics": {"widthPx": 640, "heightPx": 480, "fxPx": 500,
                                                                 "cxPx": 320, "cyPx": 240}},
           "images": [{"image": "images/img_00000.jpg", "R": r.tolist(), "t": [0.5, 1.0, 2.0]},
                      {"image": "images/img_00001.jpg", "R": r.tolist(), "t": [0.0, 0.0, 3.0]}]}
    req = pb.BuildReportRequest()
    req.cameras.images.add(image_id="img_00000", image=common_pb2.ArtifactRef(key="cap/img_00000.jpg"))
    views, refs = service._views(req, doc)
    assert [v.image_id for v in views] == ["img_00000", "img_00001"]
    assert views[0].camera.fx == 500 and views[0].camera.fy == 500 and views[0].camera.width == 640
    np.testing.assert_allclose(views[0].rotation, r)
    np.testing.assert_allclose(views[1].translation, [0.0, 0.0, 3.0])
    assert set(refs) == {"img_00000"}

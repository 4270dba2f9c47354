"""The reporter reads both cameras documents the pipeline hands it: sfm's and a simulated capture's true poses."""

from __future__ import annotations

import grpc
import numpy as np
import pytest

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError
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


def test_sfm_cameras_json_gives_views_of_its_usable_cameras_and_a_bad_pose_is_invalid_argument() -> None:
    r = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    doc = {"cameras": [{"camera_id": 1, "model": "SIMPLE_RADIAL", "width": 800, "height": 600,
                        "params": [700.0, 400.0, 300.0, 0.01]},
                       {"camera_id": 2, "model": "NO_SUCH_MODEL", "width": 8, "height": 6, "params": []}],
           "images": [{"image_id": "a", "camera_id": 1, "rotation_matrix": r.tolist(), "translation": [1, 2, 3]},
                      {"image_id": "b", "camera_id": 2, "rotation_matrix": r.tolist(), "translation": [0, 0, 0]}]}
    views, _ = service._views(pb.BuildReportRequest(), doc)
    assert [v.image_id for v in views] == ["a"]  # b's camera is not one the reporter can project with
    assert views[0].camera.fx == 700 and views[0].camera.k1 == 0.01 and views[0].camera.cx == 400
    np.testing.assert_allclose(views[0].rotation, r)
    doc["images"][0]["translation"] = [1, 2]
    with pytest.raises(ServiceError) as err:
        service._views(pb.BuildReportRequest(), doc)
    assert err.value.code == grpc.StatusCode.INVALID_ARGUMENT and "3-vector translation" in str(err.value)

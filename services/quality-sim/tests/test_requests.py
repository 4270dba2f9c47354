"""quality-sim's option resolvers: set values pass through, disable_* flags win, and SimulateCapture applies
jpeg_quality. That each default is the one its proto comment states: tests/contract/test_option_defaults.py."""

from __future__ import annotations

import numpy as np
import pytest
from fake_context import Ctx
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.quality_sim import operations, requests
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb


def test_dataset_defaults_and_set_values_pass_through() -> None:
    d = requests.dataset_options(pb.GenerateDatasetOptions())
    assert (d.width, d.height, d.limit, d.workers, d.prefix) == (1024, 768, None, 1, "")
    d = requests.dataset_options(pb.GenerateDatasetOptions(width_px=320, height_px=200, image_count=7, prefix="/a/b/",
                                                           capture=pb.SimulateCaptureOptions(workers=3)))  # fmt: skip
    assert (d.width, d.height, d.limit, d.workers, d.prefix) == (320, 200, 7, 3, "a/b/")
    c = requests.capture_options(pb.SimulateCaptureOptions(noise_sigma=0.05, gps_horizontal_sigma_m=0.3, jpeg_quality=40, disable_shadows=True))
    assert (c.noise, c.gps_horizontal_sigma_m, c.jpeg_quality, c.shadows) == (0.05, 0.3, 40, False)
    assert requests.capture_options(pb.SimulateCaptureOptions(noise_sigma=0.05, disable_noise=True)).noise == 0.0
    cloud = requests.cloud_options(pb.SamplePointCloudOptions(point_spacing_mm=5, outlier_fraction=0.1, disable_outliers=True,
                                                              element_ids=["4", "2"]))  # fmt: skip
    assert cloud.spacing_m == pytest.approx(0.005) and cloud.outlier_fraction == 0.0 and cloud.element_ids == {2, 4}


def test_simulate_capture_applies_jpeg_quality() -> None:
    """One 96 x 72 image of the project-1 twin at the default quality (92) and at 30: same pixels, smaller file."""
    # From 4 m before the first abutment, 3 m up, looking along the bridge (+x east): camera right -y, down -z.
    x, y, z, w = Rotation.from_matrix([[0, -1, 0], [0, 0, -1], [1, 0, 0]]).as_quat()
    pose = domain_pb2.Viewpoint(viewpoint_id="along-the-bridge")
    pose.pose.rotation.CopyFrom(common_pb2.Quaternion(w=w, x=x, y=y, z=z))
    pose.pose.centre_enu.CopyFrom(common_pb2.Vector3(x=-4.0, y=0.0, z=3.0))
    sizes = []
    for quality in (0, 30):
        req = pb.SimulateCaptureRequest(twin=pb.TwinSource(spec=pb.TwinSpec(preset=pb.TWIN_PRESET_SEED002_PROJECT_1)),
                                        viewpoint_list=domain_pb2.ViewpointList(viewpoints=[pose]))  # fmt: skip
        req.options.width_px, req.options.height_px, req.options.jpeg_quality = 96, 72, quality
        ctx = Ctx(pb.SimulateCaptureMetadata())
        resp = operations.simulate_capture(ctx, req)  # type: ignore[arg-type]
        assert len(resp.images) == 1 and resp.camera.intrinsics.width_px == 96
        sizes.append(len(ctx.files["images/img_00000.jpg"][1]))
    from io import BytesIO

    from PIL import Image

    img = np.asarray(Image.open(BytesIO(ctx.files["images/img_00000.jpg"][1])))
    assert img.shape == (72, 96, 3) and img.std() > 5  # the structure is in view, not a flat sky
    assert sizes[1] < 0.8 * sizes[0], sizes

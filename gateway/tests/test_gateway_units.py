"""Pure parts of the gateway: file-name rules, artifact ids, pagination tokens, stage wiring."""

from __future__ import annotations

import pytest

from bridgeinspect.gateway import records
from bridgeinspect.gateway.artifacts import artifact_id, relative_key
from bridgeinspect.gateway.imaging import sniff_image
from bridgeinspect.gateway.pipeline import STAGES, Skip, StageInputs, default_stages
from bridgeinspect.gateway.uploads import file_name_problem
from bridgeinspect.gateway.v1 import gateway_pb2 as gw


@pytest.mark.parametrize("name", ["../x.jpg", "a/b.jpg", "a\\b.jpg", ".x.jpg", "..", "x\x00.jpg", "a\nb.jpg", ""])
def test_file_names_that_could_escape_or_hide_are_refused(name: str) -> None:
    assert file_name_problem(name) is not None


@pytest.mark.parametrize("name", ["DJI_0001.JPG", "img-01.png", "flight 3 (2).tiff", "über.jpg"])
def test_plain_file_names_are_accepted(name: str) -> None:
    assert file_name_problem(name) is None


def test_artifact_ids_round_trip_and_are_resource_ids() -> None:
    for key in ("images/DJI_0001.JPG", "sfm/op-1/dense.ply", "a/b/c d.json"):
        aid = artifact_id(key)
        assert aid[0].isalpha() and aid == aid.lower() and "/" not in aid
        assert relative_key(aid) == key


def test_page_tokens_are_opaque_and_complete() -> None:
    names = [f"tenants/t/bridges/b-{i}" for i in range(7)]
    seen, token = [], ""
    while True:
        chunk, token = records.page(names, 3, token)
        seen += chunk
        if not token:
            break
    assert seen == names
    with pytest.raises(ValueError):
        records.page(names, 3, "%%%not-a-token")


def test_image_sniffing() -> None:
    assert sniff_image(b"\xff\xd8\xff\xe0rest") == "jpeg"
    assert sniff_image(b"\x89PNG\r\n\x1a\nrest") == "png"
    assert sniff_image(b"II*\x00rest") == "tiff"
    assert sniff_image(b"GIF89a") is None


def test_stages_skip_with_a_reason_when_inputs_are_missing() -> None:
    inputs = StageInputs(inspection=gw.Inspection(name="tenants/t/bridges/b/inspections/i"),
                         bridge=gw.Bridge(name="tenants/t/bridges/b"), spec=gw.RunSpec(), images=[])
    for stage in STAGES:
        built = stage.build(inputs)
        if stage.method == "BuildReport":
            assert not isinstance(built, Skip)  # a report can always be asked for
        else:
            assert isinstance(built, Skip) and built.reason, stage.method
    synthetic = gw.Bridge(name="tenants/t/bridges/b")
    synthetic.synthetic_twin.seed = 3
    assert gw.PIPELINE_STAGE_SIMULATE_CAPTURE in default_stages(synthetic, has_images=False)
    assert gw.PIPELINE_STAGE_SIMULATE_CAPTURE not in default_stages(gw.Bridge(), has_images=True)

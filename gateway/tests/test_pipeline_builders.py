"""The pipeline's request builders on plain messages: which earlier output feeds which field (no stack)."""

from __future__ import annotations

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.gateway.pipeline import BY_STAGE, STAGES, Fail, Skip, StageInputs, builders, default_stages
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2

Stage = gw.PipelineStage
INSPECTION = "tenants/t/bridges/b/inspections/i"


def twin_inputs() -> StageInputs:
    bridge = gw.Bridge(name="tenants/t/bridges/b", display_name="B",
                       synthetic_twin=qs.TwinSpec(preset=qs.TWIN_PRESET_STEEL_PLATE_GIRDER))
    return StageInputs(inspection=gw.Inspection(name=INSPECTION), bridge=bridge, spec=gw.RunSpec(), images=[])


def test_every_stage_has_a_builder_and_a_registered_service() -> None:
    # pipeline order is enum order, but for the components, segmented before the defects are mapped onto them
    order = [s.stage for s in STAGES]
    assert order.index(Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS) == order.index(Stage.PIPELINE_STAGE_MAP_DETECTIONS) - 1
    order.remove(Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS)
    assert order == sorted(order)
    assert {s.stage for s in STAGES} == set(gw.PipelineStage.values()) - {Stage.PIPELINE_STAGE_UNSPECIFIED}
    for stage in STAGES:
        assert stage.grpc_method.startswith("/bridgeinspect.") and stage.grpc_method.endswith(f"/{stage.method}")


def test_reconstruct_takes_the_simulated_images_camera_and_georeference() -> None:
    inputs = twin_inputs()
    geo = common_pb2.GeoReference(origin=common_pb2.GeoPoint(latitude_deg=45.0, longitude_deg=7.0))
    inputs.outputs[Stage.PIPELINE_STAGE_GENERATE_TWIN] = qs.GenerateTwinResponse(
        summary=qs.TwinSummary(geometry=domain_pb2.BridgeGeometry(georeference=geo)))
    capture = qs.SimulateCaptureResponse(camera=common_pb2.Camera(camera_id="sim"))
    capture.images.add(view=common_pb2.ImageView(image_id="img-0001"))
    capture.images.add()
    inputs.outputs[Stage.PIPELINE_STAGE_SIMULATE_CAPTURE] = capture
    req = builders.reconstruct(inputs)
    assert isinstance(req, sfm_pb2.ReconstructRequest)
    assert [v.image_id for v in req.images] == ["img-0001", "sim-00001"]
    assert [c.camera_id for c in req.cameras] == ["sim"]
    assert req.georeference.origin.latitude_deg == 45.0


def test_missing_bolts_take_the_twins_connections_then_located_ones_in_the_clouds_frame() -> None:
    inputs = twin_inputs()
    _twin_capture(inputs)
    cloud = common_pb2.ArtifactRef(key="sampled.ply")
    sampled = qs.SamplePointCloudResponse(point_cloud=cloud)
    sampled.connections.add(connection_id="c-sampled")
    inputs.outputs[Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD] = sampled
    req = builders.find_missing_bolts(inputs)
    assert isinstance(req, bolt_tda_pb2.FindMissingBoltsRequest)
    assert req.point_cloud.key == "sampled.ply" and [c.connection_id for c in req.connections] == ["c-sampled"]
    located = mapper_pb2.LocateObjectsResponse()
    located.connections.add(connection_id="c-located")
    located.objects.add(object_class=common_pb2.OBJECT_CLASS_BOLT)
    located.objects.add(object_class=common_pb2.OBJECT_CLASS_UNSPECIFIED)
    inputs.outputs[Stage.PIPELINE_STAGE_LOCATE_OBJECTS] = located
    req = builders.find_missing_bolts(inputs)  # located in the twin's frame, the sampled cloud's
    assert isinstance(req, bolt_tda_pb2.FindMissingBoltsRequest)
    assert [c.connection_id for c in req.connections] == ["c-sampled"] and len(req.bolts) == 1
    sampled.ClearField("connections")  # no a-priori boxes: the located connections
    req = builders.find_missing_bolts(inputs)
    assert isinstance(req, bolt_tda_pb2.FindMissingBoltsRequest)
    assert [c.connection_id for c in req.connections] == ["c-located"]


def test_located_connections_in_another_frame_than_the_cloud_are_not_used() -> None:
    inputs = twin_inputs()
    recon = _reconstruction()  # uploaded photos: located in sfm model 0's frame
    recon.models[0].dense_ply.key = "sfm/m0/dense.ply"
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    located = mapper_pb2.LocateObjectsResponse()
    located.connections.add(connection_id="c-located")
    inputs.outputs[Stage.PIPELINE_STAGE_LOCATE_OBJECTS] = located
    req = builders.find_missing_bolts(inputs)
    assert isinstance(req, bolt_tda_pb2.FindMissingBoltsRequest)
    assert req.point_cloud.key == "sfm/m0/dense.ply" and [c.connection_id for c in req.connections] == ["c-located"]
    inputs.outputs[Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD] = qs.SamplePointCloudResponse(
        point_cloud=common_pb2.ArtifactRef(key="sampled.ply"))  # the twin's cloud, another frame than sfm's
    skipped = builders.find_missing_bolts(inputs)
    assert isinstance(skipped, Skip), skipped


def test_detect_tiles_at_native_resolution_unless_the_spec_says_otherwise() -> None:
    inputs = twin_inputs()
    _twin_capture(inputs)
    req = builders.detect(inputs)
    assert isinstance(req, detector_pb2.DetectRequest) and req.options.tile_size_px == builders.DETECT_TILE_PX
    inputs.spec.detect.tile_size_px = 320
    req = builders.detect(inputs)
    assert isinstance(req, detector_pb2.DetectRequest) and req.options.tile_size_px == 320


def test_a_stage_without_inputs_skips_with_a_reason_and_defaults_drop_twin_stages() -> None:
    inputs = StageInputs(inspection=gw.Inspection(name=INSPECTION), bridge=gw.Bridge(name="tenants/t/bridges/b"),
                         spec=gw.RunSpec(), images=[])
    built = BY_STAGE[Stage.PIPELINE_STAGE_LOCATE_OBJECTS].build(inputs)
    assert isinstance(built, Skip) and "reconstruct" in built.reason
    plain = default_stages(gw.Bridge(), has_images=True)
    assert Stage.PIPELINE_STAGE_GENERATE_TWIN not in plain and Stage.PIPELINE_STAGE_PLAN_FLIGHT not in plain
    assert default_stages(twin_inputs().bridge, has_images=False)[0] == Stage.PIPELINE_STAGE_GENERATE_TWIN


def test_mesh_is_asked_for_when_a_later_stage_needs_it_and_its_absence_fails_that_stage() -> None:
    inputs = twin_inputs()
    inputs.outputs[Stage.PIPELINE_STAGE_SIMULATE_CAPTURE] = qs.SimulateCaptureResponse(
        images=[qs.SimulatedImage(view=common_pb2.ImageView(image_id="a"))])
    inputs.stages = (Stage.PIPELINE_STAGE_RECONSTRUCT,)
    req = builders.reconstruct(inputs)
    assert isinstance(req, sfm_pb2.ReconstructRequest) and not req.options.mesh
    inputs.stages = (Stage.PIPELINE_STAGE_RECONSTRUCT, Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW)
    req = builders.reconstruct(inputs)
    assert isinstance(req, sfm_pb2.ReconstructRequest) and req.options.mesh
    inputs.spec.orthoviews.add()
    assert isinstance(builders.render_orthoview(inputs), Skip)  # reconstruct did not run
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = sfm_pb2.ReconstructResponse()
    failed = builders.render_orthoview(inputs)
    assert isinstance(failed, Fail) and "no mesh" in failed.reason
    # A capture of the twin maps in the twin's frame on the twin's mesh: sfm is not asked to mesh for nothing.
    _twin_capture(inputs)
    req = builders.reconstruct(inputs)
    assert isinstance(req, sfm_pb2.ReconstructRequest) and not req.options.mesh


def test_missing_bolts_are_not_searched_on_an_automatic_split_unless_asked() -> None:
    inputs = twin_inputs()
    recon = sfm_pb2.ReconstructResponse()
    recon.models.add(dense_ply=common_pb2.ArtifactRef(key="dense.ply"))
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    skipped = builders.find_missing_bolts(inputs)
    assert isinstance(skipped, Skip) and "find_missing_bolts_on_automatic_split" in skipped.reason
    inputs.spec.find_missing_bolts_on_automatic_split = True
    req = builders.find_missing_bolts(inputs)
    assert isinstance(req, bolt_tda_pb2.FindMissingBoltsRequest) and req.point_cloud.key == "dense.ply"
    assert not len(req.connections)


def _twin_capture(inputs: StageInputs) -> None:
    inputs.outputs[Stage.PIPELINE_STAGE_GENERATE_TWIN] = qs.GenerateTwinResponse(
        mesh_ply=common_pb2.ArtifactRef(key="twin/mesh.ply"))
    capture = qs.SimulateCaptureResponse(cameras_ground_truth=common_pb2.ArtifactRef(key="cap/cameras.json"))
    for i in range(3):
        image = capture.images.add(view=common_pb2.ImageView(image_id=f"img-{i}"))
        image.labels.add(object_id=f"bolt-{i}", object_class=common_pb2.OBJECT_CLASS_BOLT,
                         box=common_pb2.BoundingBox2D(x_min_px=1, y_min_px=1, x_max_px=9, y_max_px=9))
    inputs.outputs[Stage.PIPELINE_STAGE_SIMULATE_CAPTURE] = capture


def _reconstruction() -> sfm_pb2.ReconstructResponse:
    recon = sfm_pb2.ReconstructResponse()
    recon.models.add(registered_image_count=2, cameras_json=common_pb2.ArtifactRef(key="sfm/m0/cameras.json"),
                     mesh_ply=common_pb2.ArtifactRef(key="sfm/m0/mesh.ply"))
    recon.models.add(registered_image_count=1, cameras_json=common_pb2.ArtifactRef(key="sfm/m1/cameras.json"),
                     mesh_ply=common_pb2.ArtifactRef(key="sfm/m1/mesh.ply"))
    for name in ("img-0", "img-1", "img-2"):
        recon.registered_images.add(image_id=name)
    return recon


def test_a_simulated_capture_of_a_twin_is_mapped_in_the_twins_frame_with_its_truth() -> None:
    inputs = twin_inputs()
    _twin_capture(inputs)
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = _reconstruction()  # sfm's frame is GPS-offset: not used
    inputs.outputs[Stage.PIPELINE_STAGE_DETECT] = detector_pb2.DetectResponse(
        detections_json=common_pb2.ArtifactRef(key="det/detections.json"))
    located = builders.locate_objects(inputs)
    assert isinstance(located, mapper_pb2.LocateObjectsRequest)
    assert located.cameras.cameras_json.key == "cap/cameras.json"
    assert located.options.surface.key == "twin/mesh.ply" and located.detections.detections_json.key
    mapped = builders.map_detections(inputs)
    assert isinstance(mapped, mapper_pb2.MapDetectionsRequest)
    assert mapped.surface.key == mapped.element_mesh.key == "twin/mesh.ply"
    assert [d.image_id for d in mapped.ground_truth.images] == ["img-0", "img-1", "img-2"]
    assert {d.source for im in mapped.ground_truth.images for d in im.detections} == {
        domain_pb2.DETECTION_SOURCE_GROUND_TRUTH}
    report = builders.build_report(inputs)
    assert isinstance(report, reporter_pb2.BuildReportRequest) and report.surface.key == "twin/mesh.ply"


def test_uploaded_photos_are_mapped_in_sfms_largest_model_with_its_own_images_and_mesh() -> None:
    inputs = twin_inputs()
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = _reconstruction()
    assert isinstance(builders.locate_objects(inputs), Skip)  # no detections yet
    inputs.outputs[Stage.PIPELINE_STAGE_DETECT] = detector_pb2.DetectResponse(
        detections_json=common_pb2.ArtifactRef(key="det/detections.json"))
    mapped = builders.map_detections(inputs)
    assert isinstance(mapped, mapper_pb2.MapDetectionsRequest)
    assert mapped.cameras.cameras_json.key == "sfm/m0/cameras.json" and mapped.surface.key == "sfm/m0/mesh.ply"
    assert [v.image_id for v in mapped.cameras.images] == ["img-0", "img-1"]  # model 0's images only
    assert not mapped.HasField("ground_truth") and not mapped.HasField("element_mesh")
    assert not mapped.HasField("components_cloud")  # nothing segmented yet


def test_defects_get_components_only_from_a_cloud_in_the_mapping_frame() -> None:
    segmented = mapper_pb2.SegmentComponentsResponse(labelled_cloud=common_pb2.ArtifactRef(key="seg/cloud.ply"),
                                                     instances_json=common_pb2.ArtifactRef(key="seg/components.json"))
    detections = detector_pb2.DetectResponse(detections_json=common_pb2.ArtifactRef(key="det/detections.json"))
    photos = twin_inputs()  # uploaded photos: sfm's model 0 is the frame, its dense cloud was segmented
    recon = _reconstruction()
    recon.models[0].dense_ply.key = "sfm/m0/dense.ply"
    photos.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    photos.outputs[Stage.PIPELINE_STAGE_DETECT] = detections
    photos.outputs[Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS] = segmented
    mapped = builders.map_detections(photos)
    assert isinstance(mapped, mapper_pb2.MapDetectionsRequest)
    assert (mapped.components_cloud.key, mapped.components.key) == ("seg/cloud.ply", "seg/components.json")
    twin = twin_inputs()  # the twin's frame, but the segmented cloud is sfm's (GPS-offset): no components
    _twin_capture(twin)
    twin.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    twin.outputs[Stage.PIPELINE_STAGE_DETECT] = detections
    twin.outputs[Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS] = segmented
    mapped = builders.map_detections(twin)
    assert isinstance(mapped, mapper_pb2.MapDetectionsRequest) and not mapped.HasField("components_cloud")
    del twin.outputs.by_stage[Stage.PIPELINE_STAGE_RECONSTRUCT]  # the twin's own sampled cloud was segmented: passed
    mapped = builders.map_detections(twin)
    assert isinstance(mapped, mapper_pb2.MapDetectionsRequest) and mapped.components.key == "seg/components.json"


def test_detect_sees_every_captured_image_registered_or_not() -> None:
    inputs = twin_inputs()
    _twin_capture(inputs)
    recon = _reconstruction()
    del recon.registered_images[2]
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    req = builders.detect(inputs)
    assert isinstance(req, detector_pb2.DetectRequest)
    assert [v.image_id for v in req.images] == ["img-0", "img-1", "img-2"]


def test_the_report_takes_the_inspections_pins_and_the_bridges_units() -> None:
    inputs = twin_inputs()
    inputs.bridge.units = reporter_pb2.UNIT_SYSTEM_US_CUSTOMARY
    inputs.pins = [reporter_pb2.Pin(pin_id="p-1", finding_ref="connection-21/hole-1")]
    req = builders.build_report(inputs)
    assert isinstance(req, reporter_pb2.BuildReportRequest)
    assert not req.inspection_info.HasField("inspection_time")  # the report says "date not given", not 1970
    assert [p.pin_id for p in req.pins] == ["p-1"] and req.options.units == reporter_pb2.UNIT_SYSTEM_US_CUSTOMARY
    inputs.spec.build_report.units = reporter_pb2.UNIT_SYSTEM_METRIC  # the run's choice wins
    req = builders.build_report(inputs)
    assert isinstance(req, reporter_pb2.BuildReportRequest) and req.options.units == reporter_pb2.UNIT_SYSTEM_METRIC


def test_orthoviews_default_to_under_deck_and_both_elevations_with_the_findings_drawn() -> None:
    inputs = twin_inputs()
    _twin_capture(inputs)
    sampled = common_pb2.ArtifactRef(key="sampled.ply")
    inputs.outputs[Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD] = qs.SamplePointCloudResponse(point_cloud=sampled)
    mapped = mapper_pb2.MapDetectionsResponse()
    mapped.defects.add(defect_id="crack-0001")
    inputs.outputs[Stage.PIPELINE_STAGE_MAP_DETECTIONS] = mapped
    inputs.outputs[Stage.PIPELINE_STAGE_FIND_MISSING_BOLTS] = bolt_tda_pb2.FindMissingBoltsResponse(
        result_json=common_pb2.ArtifactRef(key="bolt-tda/missing_bolts.json"))
    req = builders.render_orthoview(inputs)
    assert isinstance(req, mapper_pb2.RenderOrthoviewRequest)
    assert [v.kind for v in req.views] == [mapper_pb2.ORTHOVIEW_KIND_UNDER_DECK, mapper_pb2.ORTHOVIEW_KIND_ELEVATION_LEFT,
                                           mapper_pb2.ORTHOVIEW_KIND_ELEVATION_RIGHT]
    assert req.surface.key == "twin/mesh.ply" and req.cameras.cameras_json.key == "cap/cameras.json"
    assert [d.defect_id for d in req.defects] == ["crack-0001"]
    assert [f.key for f in req.annotation_files] == ["bolt-tda/missing_bolts.json"]  # the twin's cloud, its frame
    inputs.spec.orthoviews.add(view_id="under-deck-span-1", kind=mapper_pb2.ORTHOVIEW_KIND_UNDER_DECK, span_number=1)
    req = builders.render_orthoview(inputs)
    assert isinstance(req, mapper_pb2.RenderOrthoviewRequest) and [v.view_id for v in req.views] == ["under-deck-span-1"]


def test_components_are_segmented_by_the_bundled_model_scored_on_the_twin_and_are_the_elements_without_one() -> None:
    inputs = twin_inputs()
    sampled = qs.SamplePointCloudResponse(point_cloud=common_pb2.ArtifactRef(key="sampled.ply"),
                                          labels=common_pb2.ArtifactRef(key="sampled_labels.json"))
    inputs.outputs[Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD] = sampled
    req = builders.segment_components(inputs)
    assert isinstance(req, mapper_pb2.SegmentComponentsRequest)
    assert req.options.method == mapper_pb2.SEGMENTATION_METHOD_UNSPECIFIED  # seed 001's, the bundled model
    assert not req.HasField("model_weights")
    assert req.options.downsample_voxel_m == req.options.supervoxels.voxel_size_m == builders.SEGMENT_VOXEL_M
    assert req.ground_truth.key == "sampled.ply" and req.ground_truth_labels.key == "sampled_labels.json"
    inputs.spec.segment_components.method = mapper_pb2.SEGMENTATION_METHOD_REGION_GROWING
    inputs.spec.segment_components.downsample_voxel_m = 0.01
    req = builders.segment_components(inputs)
    assert isinstance(req, mapper_pb2.SegmentComponentsRequest)
    assert req.options.method == mapper_pb2.SEGMENTATION_METHOD_REGION_GROWING
    assert req.options.downsample_voxel_m == 0.01  # what the run asks for wins

    segmented = mapper_pb2.SegmentComponentsResponse()
    segmented.instances.add(instance_id="3", type=domain_pb2.COMPONENT_TYPE_GIRDER)
    segmented.instances.add(instance_id="4", type=domain_pb2.COMPONENT_TYPE_GROUND)
    inputs.outputs[Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS] = segmented
    report = builders.build_report(inputs)  # no twin: the recognised members are the inventory
    assert isinstance(report, reporter_pb2.BuildReportRequest)
    assert [(e.element_id, e.type) for e in report.elements] == [("3", domain_pb2.COMPONENT_TYPE_GIRDER)]
    inputs.outputs[Stage.PIPELINE_STAGE_GENERATE_TWIN] = qs.GenerateTwinResponse(
        ground_truth=common_pb2.ArtifactRef(key="twin/truth.json"))
    report = builders.build_report(inputs)  # the twin's inventory is read by the reporter instead
    assert isinstance(report, reporter_pb2.BuildReportRequest) and not len(report.elements)


def test_components_are_segmented_in_the_whole_structures_cloud_never_in_the_plates_only_sample() -> None:
    inputs = twin_inputs()
    twin = qs.GenerateTwinResponse(mesh_ply=common_pb2.ArtifactRef(key="twin/mesh.ply"))
    twin.summary.connections.add(connection_id="c-0", element_id="7")
    inputs.outputs[Stage.PIPELINE_STAGE_GENERATE_TWIN] = twin
    inputs.outputs[Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD] = qs.SamplePointCloudResponse(
        point_cloud=common_pb2.ArtifactRef(key="plates.ply"), labels=common_pb2.ArtifactRef(key="labels.json"))
    skipped = builders.segment_components(inputs)  # the default sample holds the bolted plates only
    assert isinstance(skipped, Skip) and "bolted plates" in skipped.reason
    recon = sfm_pb2.ReconstructResponse()
    recon.models.add(dense_ply=common_pb2.ArtifactRef(key="sfm/dense.ply"))
    inputs.outputs[Stage.PIPELINE_STAGE_RECONSTRUCT] = recon
    skipped = builders.segment_components(inputs)  # no GPS, no control points: a cloud in arbitrary units
    assert isinstance(skipped, Skip) and "not georeferenced" in skipped.reason
    recon.quality.georeferenced = True
    req = builders.segment_components(inputs)  # the photos' dense cloud: no twin truth in sfm's frame
    assert isinstance(req, mapper_pb2.SegmentComponentsRequest)
    assert req.point_cloud.key == "sfm/dense.ply" and not req.HasField("ground_truth")


def test_a_run_with_a_plan_flies_its_default_share_unless_it_asks_for_the_built_in_path() -> None:
    inputs = twin_inputs()
    built = builders.simulate_capture(inputs)  # no plan in this run: the twin's built-in path
    assert isinstance(built, qs.SimulateCaptureRequest) and not built.HasField("flight_plan")
    assert not built.options.HasField("plan_share")
    plan = planner_pb2.PlanFlightResponse(plan=domain_pb2.FlightPlan(missions=[domain_pb2.Mission(mission_id="m")]))
    inputs.outputs[Stage.PIPELINE_STAGE_PLAN_FLIGHT] = plan
    built = builders.simulate_capture(inputs)
    assert isinstance(built, qs.SimulateCaptureRequest) and built.flight_plan.missions[0].mission_id == "m"
    assert list(built.options.plan_share.span_numbers) == [1]
    assert set(built.options.plan_share.surfaces) == {domain_pb2.CAPTURE_SURFACE_RIGHT_SIDE,
                                                      domain_pb2.CAPTURE_SURFACE_BOTTOM}
    # A share the run names is flown as named; the deprecated flag and FLIGHT_PLAN fly the whole plan.
    inputs.spec.simulate_capture.plan_share.span_numbers.append(2)
    built = builders.simulate_capture(inputs)
    assert isinstance(built, qs.SimulateCaptureRequest) and list(built.options.plan_share.span_numbers) == [2]
    inputs.spec.ClearField("simulate_capture")
    for spec in (gw.RunSpec(capture_path=gw.CAPTURE_PATH_FLIGHT_PLAN), gw.RunSpec(capture_along_flight_plan=True)):
        inputs.spec = spec
        built = builders.simulate_capture(inputs)
        assert isinstance(built, qs.SimulateCaptureRequest) and built.flight_plan.missions[0].mission_id == "m"
        assert not built.options.HasField("plan_share")
    inputs.spec = gw.RunSpec(capture_path=gw.CAPTURE_PATH_BUILT_IN)
    built = builders.simulate_capture(inputs)
    assert isinstance(built, qs.SimulateCaptureRequest) and not built.HasField("flight_plan")

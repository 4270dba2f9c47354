"""Request builders, one per stage: pure functions from StageInputs to the service's request, or a Skip.

No gRPC, storage or bus here: the builders are unit-tested on plain messages (gateway/tests). Each reads
earlier stages through the typed accessors of `inputs.Outputs`, and what several read through `readers`.
"""

from __future__ import annotations

from typing import TypeAlias

from google.protobuf import message as pb_message

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.gateway.pipeline.inputs import Fail, Skip, Stage, StageInputs
from bridgeinspect.gateway.pipeline.readers import (
    capture_labels,
    captured_views,
    cloud_in_mapping_frame,
    components_in_mapping_frame,
    dense_cloud,
    detection_set,
    flight_plan,
    georeference,
    mapping_frame,
    maps_in_twin_frame,
    photos_cloud,
    reads_twin_cloud,
    samples_plates_only,
    twin_source,
    views,
)
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2

Built: TypeAlias = "pb_message.Message | Skip | Fail"
# RENDER_ORTHOVIEW when the run spec names no views (gateway.proto RunSpec.orthoviews), at the mapper's GSD.
DEFAULT_ORTHOVIEWS = (
    mapper_pb2.OrthoviewSpec(view_id="under-deck", kind=mapper_pb2.ORTHOVIEW_KIND_UNDER_DECK),
    mapper_pb2.OrthoviewSpec(view_id="elevation-left", kind=mapper_pb2.ORTHOVIEW_KIND_ELEVATION_LEFT),
    mapper_pb2.OrthoviewSpec(view_id="elevation-right", kind=mapper_pb2.ORTHOVIEW_KIND_ELEVATION_RIGHT),
)
# Tile side for DETECT when the run spec sets none (the detector's own default is no tiling).
DETECT_TILE_PX = 640
# Voxel for SEGMENT_COMPONENTS when the run spec sets none, metres: the mapper's segmentation study's setting.
SEGMENT_VOXEL_M = 0.03
# Stages that read sfm's mesh: reconstruct builds one whenever the run holds one of them.
NEEDS_MESH = (Stage.PIPELINE_STAGE_MAP_DETECTIONS, Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW)


# -- one builder per stage (in pipeline order) ------------------------------------------------------------------
def generate_twin(inputs: StageInputs) -> Built:
    if not inputs.bridge.HasField("synthetic_twin"):
        return Skip("the bridge is not a synthetic digital twin")
    return qs.GenerateTwinRequest(spec=inputs.bridge.synthetic_twin)


def plan_flight(inputs: StageInputs) -> Built:
    """The bridge's geometry, or for a synthetic twin without one the outline GENERATE_TWIN derived from it."""
    geometry = inputs.bridge.geometry
    if not len(geometry.region.vertices):
        twin = inputs.outputs.twin()
        if twin is not None and len(twin.summary.geometry.region.vertices):
            geometry = twin.summary.geometry
        else:
            return Skip("the bridge has no geometry (region polygon) to plan over, and no twin outline")
    return planner_pb2.PlanFlightRequest(geometry=geometry, options=inputs.spec.plan_flight)


def evaluate_plan(inputs: StageInputs) -> Built:
    """The planned flight against the twin (by its spec) for synthetic bridges, else the plan's block model."""
    plan = flight_plan(inputs)
    if plan is None:
        return Skip("no flight plan from the plan_flight stage")
    req = qs.EvaluatePlanRequest(flight_plan=plan, options=inputs.spec.evaluate_plan)
    if inputs.bridge.HasField("synthetic_twin"):
        req.prior_model.twin.CopyFrom(qs.TwinSource(spec=inputs.bridge.synthetic_twin))
    return req


# RunSpec.capture_path's default share of a planned flight: span 1's right side and soffit (248 photos of the
# default twin, about a quarter of its plan), so that a run flies the plan in minutes.
DEFAULT_PLAN_SHARE = qs.PlanShare(span_numbers=[1], surfaces=[domain_pb2.CAPTURE_SURFACE_RIGHT_SIDE,
                                                              domain_pb2.CAPTURE_SURFACE_BOTTOM])


def capture_path(spec: gw.RunSpec) -> int:
    """The run's CapturePath, the deprecated capture_along_flight_plan folded in."""
    if spec.capture_along_flight_plan and spec.capture_path == gw.CAPTURE_PATH_UNSPECIFIED:
        return gw.CAPTURE_PATH_FLIGHT_PLAN
    return spec.capture_path


def simulate_capture(inputs: StageInputs) -> Built:
    """Along the planned flight (its default share unless the run names one) when the run has a plan and does
    not ask for the built-in path; else the twin's built-in one-span path."""
    source = twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SimulateCaptureRequest(twin=source, options=inputs.spec.simulate_capture)
    plan = flight_plan(inputs)
    path = capture_path(inputs.spec)
    if plan is not None and path != gw.CAPTURE_PATH_BUILT_IN:
        req.flight_plan.CopyFrom(plan)
        if path == gw.CAPTURE_PATH_UNSPECIFIED and not req.options.HasField("plan_share"):
            req.options.plan_share.CopyFrom(DEFAULT_PLAN_SHARE)
    return req




def sample_point_cloud(inputs: StageInputs) -> Built:
    source = twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SamplePointCloudRequest(twin=source, options=inputs.spec.sample_point_cloud)
    twin = inputs.outputs.twin()
    if samples_plates_only(inputs) and twin is not None:
        req.options.element_ids.extend(sorted({c.element_id for c in twin.summary.connections}))
    sim = inputs.outputs.capture()
    plan = flight_plan(inputs)
    if sim is not None and sim.HasField("cameras_ground_truth"):
        req.cameras.CopyFrom(sim.cameras_ground_truth)
    elif plan is not None:
        req.flight_plan.CopyFrom(plan)
    return req


def reconstruct(inputs: StageInputs) -> Built:
    images = views(inputs)
    if not images:
        return Skip("the inspection has no images (upload them, or simulate a capture of a twin)")
    req = sfm_pb2.ReconstructRequest(images=images, options=inputs.spec.reconstruct)
    if any(s in inputs.stages for s in NEEDS_MESH) and not maps_in_twin_frame(inputs):
        req.options.mesh = True  # the twin's frame brings the twin's mesh: sfm's would go unused
    if inputs.inspection.HasField("camera"):
        req.cameras.append(inputs.inspection.camera)
    sim = inputs.outputs.capture()
    if sim is not None and sim.HasField("camera"):
        req.cameras.append(sim.camera)
    geo = georeference(inputs)
    if geo is not None:
        req.georeference.CopyFrom(geo)
    plan = flight_plan(inputs)
    if plan is not None:
        req.flight_plan.CopyFrom(plan)
    return req


def detect(inputs: StageInputs) -> Built:
    images = captured_views(inputs)
    if not images:
        return Skip("the inspection has no images")
    req = detector_pb2.DetectRequest(images=images, models=inputs.spec.detector_models, options=inputs.spec.detect)
    if not req.options.tile_size_px:
        # The built-in models were trained at native resolution: a whole frame shrunk to 640 px loses the bolts.
        req.options.tile_size_px = DETECT_TILE_PX
    return req


def locate_objects(inputs: StageInputs) -> Built:
    frame, detections = mapping_frame(inputs), detection_set(inputs)
    if frame is None or detections is None:
        return Skip("needs camera poses (reconstruct, or a simulated capture of a twin) and detections from detect")
    req = mapper_pb2.LocateObjectsRequest(cameras=frame.cameras, detections=detections,
                                          options=inputs.spec.locate_objects)
    if frame.surface is not None and not req.options.HasField("surface"):
        req.options.surface.CopyFrom(frame.surface)  # rejects ghosts of regular bolt rows (mapper README)
    return req


def map_detections(inputs: StageInputs) -> Built:
    frame, detections = mapping_frame(inputs), detection_set(inputs)
    if frame is None or detections is None or frame.surface is None:
        return Skip("needs camera poses and a surface (reconstruct's mesh or dense cloud, or a twin's mesh) "
                    "and detections from detect")
    req = mapper_pb2.MapDetectionsRequest(cameras=frame.cameras, detections=detections, surface=frame.surface,
                                          options=inputs.spec.map_detections)
    truth = capture_labels(inputs) if frame.element_mesh is not None else None
    if truth is not None:
        req.ground_truth.CopyFrom(truth)
    if frame.element_mesh is not None:
        req.element_mesh.CopyFrom(frame.element_mesh)
    seg = components_in_mapping_frame(inputs)
    if seg is not None:  # each defect then names the recognised component it lies on
        req.components_cloud.CopyFrom(seg.labelled_cloud)
        req.components.CopyFrom(seg.instances_json)
    return req


def segment_components(inputs: StageInputs) -> Built:
    """Components recognised in the whole structure's cloud: sfm's dense cloud of the photos (what a customer
    has), else the twin's sampled cloud when it was sampled whole (then scored on its element ids)."""
    cloud = photos_cloud(inputs)
    recon = inputs.outputs.reconstruction()
    if cloud is not None and recon is not None and not recon.quality.georeferenced:
        # Without GPS or control points sfm's model is in arbitrary units; the rules and voxels are in metres.
        return Skip("sfm's model is not georeferenced (no GPS, no ground control points): its cloud is in "
                    "arbitrary units, and component recognition works in metres")
    sampled = inputs.outputs.sampled_cloud()
    if cloud is None and sampled is not None and sampled.HasField("point_cloud"):
        if samples_plates_only(inputs):
            return Skip("the twin's sampled cloud holds only its bolted plates; segmenting components needs the "
                        "whole structure: reconstruct the photos, or name spec.sample_point_cloud.element_ids")
        cloud = sampled.point_cloud
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    req = mapper_pb2.SegmentComponentsRequest(point_cloud=cloud, options=inputs.spec.segment_components)
    opts = req.options  # method unset: the contract's default, seed 001's graph Transformer (its bundled model)
    if not opts.downsample_voxel_m:
        opts.downsample_voxel_m = SEGMENT_VOXEL_M  # a whole bridge's cloud, not a splice plate
    if not opts.supervoxels.voxel_size_m:
        opts.supervoxels.voxel_size_m = SEGMENT_VOXEL_M
    if sampled is not None and cloud == sampled.point_cloud and sampled.HasField("labels"):
        req.ground_truth.CopyFrom(sampled.point_cloud)  # the twin's cloud carries its element ids: scored
        req.ground_truth_labels.CopyFrom(sampled.labels)
    return req


def find_missing_bolts(inputs: StageInputs) -> Built:
    """bolt-tda on the cloud, in the connections known in the cloud's frame.

    A twin's connection boxes (its a-priori model, exact, in the sampled cloud's frame) come first; the
    connections LOCATE_OBJECTS formed from detections are used when they are in the cloud's frame (the mapping
    frame: the twin's with the sampled cloud, sfm model 0's with its dense cloud), and their bolts always then.
    """
    cloud = dense_cloud(inputs)
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    located, sampled = inputs.outputs.located(), inputs.outputs.sampled_cloud()
    same_frame = located is not None and cloud_in_mapping_frame(inputs)
    a_priori = list(sampled.connections) if sampled is not None and reads_twin_cloud(inputs) else []
    from_detections = list(located.connections) if located is not None and same_frame else []
    if not (a_priori or from_detections) and not inputs.spec.find_missing_bolts_on_automatic_split:
        return Skip("no bolted connections are known (no located bolts, no twin connection boxes); set "
                    "spec.find_missing_bolts_on_automatic_split to analyse the whole cloud")
    req = bolt_tda_pb2.FindMissingBoltsRequest(point_cloud=cloud, options=inputs.spec.find_missing_bolts,
                                               connections=a_priori or from_detections)
    geo = georeference(inputs)
    if geo is not None:
        req.georeference.CopyFrom(geo)
    if located is not None and same_frame:
        req.bolts.extend(o for o in located.objects if o.object_class == common_pb2.OBJECT_CLASS_BOLT)
    return req


def render_orthoview(inputs: StageInputs) -> Built:
    """The run's views (by default the under-deck view and both elevations) textured from the photos, with the
    mapped defects, located objects and missing bolts drawn on them."""
    frame = mapping_frame(inputs)
    if frame is None or frame.surface is None:
        if inputs.outputs.reconstruction() is not None:
            return Fail("reconstruct produced no mesh (no dense cloud to mesh); an orthoview needs one")
        return Skip("needs a mesh from reconstruct (or a twin's), which did not run")
    req = mapper_pb2.RenderOrthoviewRequest(surface=frame.surface, views=inputs.spec.orthoviews or DEFAULT_ORTHOVIEWS,
                                            cameras=frame.cameras)
    mapped, located, bolts = inputs.outputs.mapped(), inputs.outputs.located(), inputs.outputs.missing_bolts()
    if mapped is not None:
        req.defects.extend(mapped.defects)
    if located is not None:
        req.objects.extend(located.objects)
    if bolts is not None and bolts.HasField("result_json") and cloud_in_mapping_frame(inputs):
        req.annotation_files.append(bolts.result_json)
    return req


# Recognised components that are no bridge element of their own (the reporter would not inspect them).
NOT_ELEMENTS = (domain_pb2.COMPONENT_TYPE_UNSPECIFIED, domain_pb2.COMPONENT_TYPE_GROUND,
                domain_pb2.COMPONENT_TYPE_OTHER, domain_pb2.COMPONENT_TYPE_BOLT)


def recognised_elements(segmented: mapper_pb2.SegmentComponentsResponse) -> list[domain_pb2.BridgeElement]:
    """SEGMENT_COMPONENTS' instances as the report's elements (AASHTO numbers from their types, by the reporter),
    so findings on a bridge without a twin are placed on the members recognised in its cloud."""
    out = []
    for k, inst in enumerate(segmented.instances):
        if inst.type in NOT_ELEMENTS:
            continue
        kind = domain_pb2.ComponentType.Name(inst.type).removeprefix("COMPONENT_TYPE_").replace("_", " ").lower()
        out.append(domain_pb2.BridgeElement(element_id=inst.instance_id or f"component-{k}", type=inst.type,
                                            display_name=f"{kind.capitalize()} {k + 1} (recognised)",
                                            bounds=inst.box))
    return out


def build_report(inputs: StageInputs) -> Built:
    """Everything the run found, with the photos, the surface they are checked against and the appendix files."""
    b = inputs.bridge
    req = reporter_pb2.BuildReportRequest(
        bridge=reporter_pb2.BridgeInfo(bridge_id=b.structure_number or b.name.rsplit("/", 1)[-1],
                                       name=b.display_name, road_name=b.road_name, jurisdiction=b.jurisdiction,
                                       bridge_code=b.bridge_code, span_count=b.span_count,
                                       year_built=b.year_built, state_code=b.state_code),
        inspection_info=reporter_pb2.InspectionInfo(type=inputs.inspection.type,
                                                    inspectors=inputs.inspection.inspectors,
                                                    conditions=inputs.inspection.conditions),
        options=inputs.spec.build_report,
    )
    if inputs.inspection.HasField("inspection_time"):  # unset is "date not given", not 1970-01-01
        req.inspection_info.inspection_time.CopyFrom(inputs.inspection.inspection_time)
    bolts = inputs.outputs.missing_bolts()
    if bolts is not None:
        req.missing_bolts.extend(bolts.missing_bolts)  # missing bolts only: anomalies are not findings
    mapped = inputs.outputs.mapped()
    if mapped is not None:
        req.defects.extend(mapped.defects)
    views = inputs.outputs.orthoviews()
    if views is not None:
        req.orthoviews.extend(views.views)
    frame, twin = mapping_frame(inputs), inputs.outputs.twin()
    if frame is not None:
        req.cameras.CopyFrom(frame.cameras)  # the frame the defects were placed in, and its surface
    surface = frame.surface if frame is not None and frame.surface is not None else (
        twin.mesh_ply if twin is not None and twin.HasField("mesh_ply") else None)
    if surface is not None:
        req.surface.CopyFrom(surface)
    evaluation, recon = inputs.outputs.evaluation(), inputs.outputs.reconstruction()
    for ref in (evaluation.evaluation_json if evaluation is not None else None,
                recon.quality_report_json if recon is not None else None,
                twin.ground_truth if twin is not None else None):  # of the twin only its element inventory is read
        if ref is not None and ref.key:
            req.result_files.append(ref)
    segmented = inputs.outputs.components()
    if (twin is None or not twin.HasField("ground_truth")) and segmented is not None:
        req.elements.extend(recognised_elements(segmented))  # no a-priori inventory: the recognised components
    if inputs.inspection.previous_inspection:
        req.previous_inspection = inputs.inspection.previous_inspection
    req.pins.extend(inputs.pins)
    if not req.options.units:
        req.options.units = b.units  # the bridge's unit system unless the run asks for another
    return req

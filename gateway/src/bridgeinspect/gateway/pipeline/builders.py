"""Request builders, one per stage: pure functions from StageInputs to the service's request, or a Skip.

No gRPC, storage or bus here: the builders are unit-tested on plain messages (gateway/tests). Each reads
earlier stages through the typed accessors of `inputs.Outputs`.
"""

from __future__ import annotations

from typing import TypeAlias

from google.protobuf import message as pb_message

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.gateway.pipeline.inputs import Fail, Skip, Stage, StageInputs
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2

Built: TypeAlias = "pb_message.Message | Skip | Fail"
# Stages that read sfm's mesh: reconstruct builds one whenever the run holds one of them.
NEEDS_MESH = (Stage.PIPELINE_STAGE_MAP_DETECTIONS, Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW)


# -- what several stages read ----------------------------------------------------------------------------------
def georeference(inputs: StageInputs) -> common_pb2.GeoReference | None:
    """The bridge's georeference, else its twin spec's, else the one GENERATE_TWIN derived."""
    if inputs.bridge.geometry.HasField("georeference"):
        return inputs.bridge.geometry.georeference
    if inputs.bridge.synthetic_twin.HasField("georeference"):
        return inputs.bridge.synthetic_twin.georeference
    twin = inputs.outputs.twin()
    if twin is not None and twin.summary.geometry.HasField("georeference"):
        return twin.summary.geometry.georeference
    return None


def twin_source(inputs: StageInputs) -> qs.TwinSource | Skip:
    """The bridge's twin by its spec: quality-sim rebuilds it deterministically (and caches it)."""
    if not inputs.bridge.HasField("synthetic_twin"):
        return Skip("the bridge is not a synthetic digital twin")
    return qs.TwinSource(spec=inputs.bridge.synthetic_twin)


def flight_plan(inputs: StageInputs) -> common_pb2.FlightPlan | None:
    plan = inputs.outputs.plan()
    return plan.plan if plan is not None and plan.HasField("plan") else None


def views(inputs: StageInputs) -> list[common_pb2.ImageView]:
    """Registered images when sfm ran, else uploaded and simulated images."""
    recon = inputs.outputs.reconstruction()
    if recon is not None and len(recon.registered_images):
        return list(recon.registered_images)
    out = list(inputs.images)
    sim = inputs.outputs.capture()
    if sim is not None:
        for i, image in enumerate(sim.images):
            view = common_pb2.ImageView()
            if image.HasField("view"):
                view.CopyFrom(image.view)
            else:
                view.image_id = f"sim-{i:05d}"
            out.append(view)
    return out


def camera_set(inputs: StageInputs) -> mapper_pb2.CameraSet | None:
    recon = inputs.outputs.reconstruction()
    if recon is None or not len(recon.models):
        return None
    cameras = mapper_pb2.CameraSet(cameras_json=recon.models[0].cameras_json, images=recon.registered_images,
                                   cameras=recon.cameras)
    geo = georeference(inputs)
    if geo is not None:
        cameras.georeference.CopyFrom(geo)
    return cameras


def dense_cloud(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    """sfm's dense cloud; for a twin, the cloud sampled from it (in the twin's exact frame) comes first.

    A cloud georegistered from EXIF GPS is off by the GPS error (metres), so the twin's connection regions
    would not line up with it; until sfm's clouds are registered to the twin, the sampled one is used.
    """
    sampled = inputs.outputs.sampled_cloud()
    if sampled is not None and sampled.HasField("point_cloud"):
        return sampled.point_cloud
    recon = inputs.outputs.reconstruction()
    if recon is not None:
        for model in recon.models:
            if model.HasField("dense_ply"):
                return model.dense_ply
    return None


def mesh(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    recon = inputs.outputs.reconstruction()
    if recon is not None:
        for model in recon.models:
            if model.HasField("mesh_ply"):
                return model.mesh_ply
    return None


def detection_set(inputs: StageInputs) -> mapper_pb2.DetectionSet | None:
    det = inputs.outputs.detections()
    if det is None:
        return None
    return mapper_pb2.DetectionSet(detections_json=det.detections_json, images=det.images)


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


def simulate_capture(inputs: StageInputs) -> Built:
    """Along the planned flight when the run asks for it; else the twin's built-in one-span path."""
    source = twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SimulateCaptureRequest(twin=source, options=inputs.spec.simulate_capture)
    plan = flight_plan(inputs)
    if plan is not None and inputs.spec.capture_along_flight_plan:
        req.flight_plan.CopyFrom(plan)
    return req


def sample_point_cloud(inputs: StageInputs) -> Built:
    source = twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SamplePointCloudRequest(twin=source, options=inputs.spec.sample_point_cloud)
    twin = inputs.outputs.twin()
    if not len(req.options.element_ids) and not req.options.HasField("crop") and twin is not None:
        # Photogrammetry-density clouds of a whole bridge are huge: by default sample the bolted plates,
        # which is what bolt-tda and the mapper's connection work need.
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
    if any(s in inputs.stages for s in NEEDS_MESH):
        req.options.mesh = True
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
    images = views(inputs)
    if not images:
        return Skip("the inspection has no images")
    return detector_pb2.DetectRequest(images=images, models=inputs.spec.detector_models,
                                      options=inputs.spec.detect)


def locate_objects(inputs: StageInputs) -> Built:
    cameras, detections = camera_set(inputs), detection_set(inputs)
    if cameras is None or detections is None:
        return Skip("needs camera poses from reconstruct and detections from detect")
    return mapper_pb2.LocateObjectsRequest(cameras=cameras, detections=detections,
                                           options=inputs.spec.locate_objects)


def map_detections(inputs: StageInputs) -> Built:
    cameras, detections, surface = camera_set(inputs), detection_set(inputs), mesh(inputs) or dense_cloud(inputs)
    if cameras is None or detections is None or surface is None:
        return Skip("needs camera poses and a surface from reconstruct and detections from detect")
    return mapper_pb2.MapDetectionsRequest(cameras=cameras, detections=detections, surface=surface,
                                           options=inputs.spec.map_detections)


def segment_components(inputs: StageInputs) -> Built:
    cloud = dense_cloud(inputs)
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    return mapper_pb2.SegmentComponentsRequest(point_cloud=cloud, options=inputs.spec.segment_components)


def find_missing_bolts(inputs: StageInputs) -> Built:
    cloud = dense_cloud(inputs)
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    located, sampled = inputs.outputs.located(), inputs.outputs.sampled_cloud()
    known = (located is not None and len(located.connections)) or (
        sampled is not None and cloud == sampled.point_cloud and len(sampled.connections))
    if not known and not inputs.spec.find_missing_bolts_on_automatic_split:
        return Skip("no bolted connections are known (no located bolts, no twin connection boxes); set "
                    "spec.find_missing_bolts_on_automatic_split to analyse the whole cloud")
    req = bolt_tda_pb2.FindMissingBoltsRequest(point_cloud=cloud, options=inputs.spec.find_missing_bolts)
    geo = georeference(inputs)
    if geo is not None:
        req.georeference.CopyFrom(geo)
    if located is not None:
        req.connections.extend(located.connections)
        req.bolts.extend(o for o in located.objects if o.object_class == common_pb2.OBJECT_CLASS_BOLT)
    if located is None and sampled is not None and cloud == sampled.point_cloud:
        req.connections.extend(sampled.connections)
    return req


def render_orthoview(inputs: StageInputs) -> Built:
    surface = mesh(inputs)
    if surface is None:
        if inputs.outputs.reconstruction() is not None:
            return Fail("reconstruct produced no mesh (no dense cloud to mesh); an orthoview needs one")
        return Skip("needs a mesh from reconstruct, which did not run")
    if not len(inputs.spec.orthoviews):
        return Skip("the run spec names no orthoviews")
    req = mapper_pb2.RenderOrthoviewRequest(surface=surface, views=inputs.spec.orthoviews)
    cameras = camera_set(inputs)
    if cameras is not None:
        req.cameras.CopyFrom(cameras)
    return req


def build_report(inputs: StageInputs) -> Built:
    """Everything the run found, with the photos, the surface they are checked against and the appendix files."""
    b = inputs.bridge
    req = reporter_pb2.BuildReportRequest(
        bridge=reporter_pb2.BridgeInfo(bridge_id=b.structure_number or b.name.rsplit("/", 1)[-1],
                                       name=b.display_name, road_name=b.road_name, jurisdiction=b.jurisdiction,
                                       bridge_code=b.bridge_code, span_count=b.span_count,
                                       year_built=b.year_built, state_code=b.state_code),
        inspection_info=reporter_pb2.InspectionInfo(type=inputs.inspection.type,
                                                    inspection_time=inputs.inspection.inspection_time,
                                                    inspectors=inputs.inspection.inspectors,
                                                    conditions=inputs.inspection.conditions),
        options=inputs.spec.build_report,
    )
    bolts = inputs.outputs.missing_bolts()
    if bolts is not None:
        req.missing_bolts.extend(bolts.missing_bolts)  # missing bolts only: anomalies are not findings
    mapped = inputs.outputs.mapped()
    if mapped is not None:
        req.defects.extend(mapped.defects)
    views = inputs.outputs.orthoviews()
    if views is not None:
        req.orthoviews.extend(views.views)
    cameras = camera_set(inputs)
    if cameras is not None:
        req.cameras.CopyFrom(cameras)
    twin = inputs.outputs.twin()
    surface = mesh(inputs) or (twin.mesh_ply if twin is not None and twin.HasField("mesh_ply") else None)
    if surface is not None:
        req.surface.CopyFrom(surface)
    evaluation, recon = inputs.outputs.evaluation(), inputs.outputs.reconstruction()
    for ref in (evaluation.evaluation_json if evaluation is not None else None,
                recon.quality_report_json if recon is not None else None,
                twin.ground_truth if twin is not None else None):  # of the twin only its element inventory is read
        if ref is not None and ref.key:
            req.result_files.append(ref)
    if inputs.inspection.previous_inspection:
        req.previous_inspection = inputs.inspection.previous_inspection
    return req

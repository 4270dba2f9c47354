"""What several stages read from the run's earlier outputs: the georeference, the views, the mapping frame
(the twin's or sfm's), the clouds and the detections. Pure functions of StageInputs, like the builders."""

from __future__ import annotations

from dataclasses import dataclass

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.gateway.pipeline.inputs import Skip, StageInputs
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs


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


def flight_plan(inputs: StageInputs) -> domain_pb2.FlightPlan | None:
    plan = inputs.outputs.plan()
    return plan.plan if plan is not None and plan.HasField("plan") else None


def captured_views(inputs: StageInputs) -> list[common_pb2.ImageView]:
    """Uploaded and simulated images, registered or not (what a detector looks at)."""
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


def views(inputs: StageInputs) -> list[common_pb2.ImageView]:
    """Registered images when sfm ran, else uploaded and simulated images."""
    recon = inputs.outputs.reconstruction()
    if recon is not None and len(recon.registered_images):
        return list(recon.registered_images)
    return captured_views(inputs)


@dataclass(frozen=True)
class MappingFrame:
    """The one frame detections are placed in: cameras, the surface they are tested against, and its name."""

    cameras: mapper_pb2.CameraSet
    surface: common_pb2.ArtifactRef | None
    # The twin's mesh with per-face element ids; only meaningful in the twin's frame.
    element_mesh: common_pb2.ArtifactRef | None
    name: str


def maps_in_twin_frame(inputs: StageInputs) -> bool:
    """Whether the mapping frame is the twin's: a simulated capture with its true poses and the twin's mesh."""
    sim, twin = inputs.outputs.capture(), inputs.outputs.twin()
    return (sim is not None and sim.HasField("cameras_ground_truth")
            and twin is not None and twin.HasField("mesh_ply"))


def mapping_frame(inputs: StageInputs) -> MappingFrame | None:
    """The twin's frame for a simulated capture of a twin, else sfm's largest model.

    A simulated capture knows its true poses, and the twin's mesh, sampled cloud, connection boxes and ground
    truth are all in that frame. sfm georegisters each model to the photos' GPS on its own, metres off the twin
    (issue #15), so its frame would not line up with them: there sfm is measured, not used for placing. Uploaded
    photos have only sfm's frame: its largest model, its own mesh (else its dense cloud), its own images.
    """
    geo = georeference(inputs)
    sim, twin = inputs.outputs.capture(), inputs.outputs.twin()
    if sim is not None and twin is not None and maps_in_twin_frame(inputs):
        cams = mapper_pb2.CameraSet(cameras_json=sim.cameras_ground_truth, images=captured_views(inputs))
        if geo is not None:
            cams.georeference.CopyFrom(geo)
        return MappingFrame(cams, twin.mesh_ply, twin.mesh_ply, "twin (the capture's true poses)")
    recon = inputs.outputs.reconstruction()
    if recon is None or not len(recon.models):
        return None
    model = recon.models[0]  # largest first; registered_images lists model 0's images first
    cams = mapper_pb2.CameraSet(cameras_json=model.cameras_json,
                                images=recon.registered_images[:model.registered_image_count],
                                cameras=recon.cameras)
    if geo is not None:
        cams.georeference.CopyFrom(geo)
    surface = model.mesh_ply if model.HasField("mesh_ply") else (
        model.dense_ply if model.HasField("dense_ply") else None)
    return MappingFrame(cams, surface, None, "sfm model 0")


def reads_twin_cloud(inputs: StageInputs) -> bool:
    """Whether the cloud the cloud stages read is the twin's sampled cloud (not sfm's dense cloud)."""
    sampled, cloud = inputs.outputs.sampled_cloud(), dense_cloud(inputs)
    return sampled is not None and cloud is not None and cloud == sampled.point_cloud


def cloud_in_mapping_frame(inputs: StageInputs) -> bool:
    """Whether the cloud bolt-tda reads is in the mapping frame (the twin's sampled cloud with the twin's frame,
    sfm's dense cloud with sfm's), so located objects and missing bolts can be drawn and used together."""
    frame = mapping_frame(inputs)
    return (frame is not None and dense_cloud(inputs) is not None
            and (frame.element_mesh is not None) == reads_twin_cloud(inputs))


def components_in_mapping_frame(inputs: StageInputs) -> mapper_pb2.SegmentComponentsResponse | None:
    """SEGMENT_COMPONENTS' labelled cloud and instances when that cloud is in the mapping frame: the twin's
    sampled cloud with the twin's frame, sfm's model-0 dense cloud with sfm's. sfm's cloud against the twin's
    frame is metres off (GPS), so defects would take a neighbour's component: then none is passed."""
    seg, frame = inputs.outputs.components(), mapping_frame(inputs)
    if seg is None or frame is None or not (seg.HasField("labelled_cloud") and seg.HasField("instances_json")):
        return None
    cloud = photos_cloud(inputs)  # what segment_components reads first
    if frame.element_mesh is not None:
        return seg if cloud is None else None
    recon = inputs.outputs.reconstruction()
    return seg if recon is not None and len(recon.models) and cloud == recon.models[0].dense_ply else None


def capture_labels(inputs: StageInputs) -> mapper_pb2.DetectionSet | None:
    """A simulated capture's ground-truth labels as detections (source GROUND_TRUTH, score 1)."""
    sim = inputs.outputs.capture()
    if sim is None or not any(len(image.labels) for image in sim.images):
        return None
    out = mapper_pb2.DetectionSet()
    for view, image in zip(captured_views(inputs)[len(inputs.images):], sim.images, strict=True):
        det = out.images.add(image_id=view.image_id, image=view.image)
        for k, label in enumerate(image.labels):
            det.detections.add(detection_id=f"{view.image_id}/gt-{k}", object_class=label.object_class,
                               box=label.box, score=1.0, source=domain_pb2.DETECTION_SOURCE_GROUND_TRUTH)
    return out


def dense_cloud(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    """sfm's dense cloud; for a twin, the cloud sampled from it (in the twin's exact frame) comes first.

    A cloud georegistered from EXIF GPS is off by the GPS error (metres), so the twin's connection regions
    would not line up with it; until sfm's clouds are registered to the twin, the sampled one is used.
    """
    sampled = inputs.outputs.sampled_cloud()
    if sampled is not None and sampled.HasField("point_cloud"):
        return sampled.point_cloud
    return photos_cloud(inputs)


def photos_cloud(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    """sfm's dense cloud of the photos: its largest model's that has one."""
    recon = inputs.outputs.reconstruction()
    if recon is None:
        return None
    return next((m.dense_ply for m in recon.models if m.HasField("dense_ply")), None)


def detection_set(inputs: StageInputs) -> mapper_pb2.DetectionSet | None:
    det = inputs.outputs.detections()
    if det is None:
        return None
    return mapper_pb2.DetectionSet(detections_json=det.detections_json, images=det.images)


def samples_plates_only(inputs: StageInputs) -> bool:
    """Whether SAMPLE_POINT_CLOUD samples only the twin's bolted plates: its default when the run spec names no
    elements and no crop. Photogrammetry-density clouds of a whole bridge are huge, and the plates are what
    bolt-tda and the mapper's connection work need."""
    opts, twin = inputs.spec.sample_point_cloud, inputs.outputs.twin()
    return (not len(opts.element_ids) and not opts.HasField("crop") and twin is not None
            and len(twin.summary.connections) > 0)

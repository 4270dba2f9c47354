"""Pure parts of the fault fixes (issue #22): the run spec's stage deadlines, run event ids and their log."""

from __future__ import annotations

import pytest
from google.protobuf import duration_pb2, timestamp_pb2

from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.core.validation import Violations
from bridgeinspect.events.v1 import events_pb2
from bridgeinspect.gateway.events import check_last_event_id, event_id, store_run_event, stored_run_events
from bridgeinspect.gateway.pipeline.runner import PipelineRunner
from bridgeinspect.gateway.runs import _check_deadlines
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

Stage = gw.PipelineStage


def _violations(spec: gw.RunSpec) -> list[str]:
    v = Violations("gateway")
    _check_deadlines(v, spec)
    return [item.field for item in v.items]


def test_stage_deadlines_are_validated_field_by_field() -> None:
    ok = gw.RunSpec(stage_deadline=duration_pb2.Duration(seconds=30), stage_deadline_retries=2, stage_deadlines=[
        gw.StageDeadline(stage=Stage.PIPELINE_STAGE_RECONSTRUCT, deadline=duration_pb2.Duration(seconds=3600))])
    assert _violations(ok) == []
    bad = gw.RunSpec(stage_deadline=duration_pb2.Duration(nanos=5), stage_deadline_retries=11, stage_deadlines=[
        gw.StageDeadline(stage=Stage.PIPELINE_STAGE_DETECT, deadline=duration_pb2.Duration(seconds=10)),
        gw.StageDeadline(stage=Stage.PIPELINE_STAGE_DETECT, deadline=duration_pb2.Duration(seconds=10**6)),
        gw.StageDeadline(stage=999, deadline=duration_pb2.Duration(seconds=10))])
    assert _violations(bad) == ["run.spec.stage_deadline", "run.spec.stage_deadline_retries",
                                "run.spec.stage_deadlines[1].stage", "run.spec.stage_deadlines[1].deadline",
                                "run.spec.stage_deadlines[2].stage"]


def test_a_stages_own_deadline_overrides_the_runs() -> None:
    spec = gw.RunSpec(stage_deadline=duration_pb2.Duration(seconds=30), stage_deadlines=[
        gw.StageDeadline(stage=Stage.PIPELINE_STAGE_DETECT, deadline=duration_pb2.Duration(seconds=90))])
    assert PipelineRunner._deadline_s(spec, Stage.PIPELINE_STAGE_DETECT) == 90
    assert PipelineRunner._deadline_s(spec, Stage.PIPELINE_STAGE_PLAN_FLIGHT) == 30
    assert PipelineRunner._deadline_s(gw.RunSpec(), Stage.PIPELINE_STAGE_PLAN_FLIGHT) is None


def _event(seconds: int, stage: str) -> events_pb2.RunEvent:
    return events_pb2.RunEvent(run="r", stage=stage, event_time=timestamp_pb2.Timestamp(seconds=seconds))


def test_event_ids_sort_by_time_and_only_sent_ids_are_accepted() -> None:
    a, b = event_id(_event(100, "x")), event_id(_event(101, "x"))
    assert a < b and check_last_event_id(a) == a and check_last_event_id("") == ""
    for bad in ("1", "../../etc", a + "0", a.upper() + "Z"):
        with pytest.raises(ServiceError) as err:
            check_last_event_id(bad)
        assert err.value.code.name == "INVALID_ARGUMENT"


def test_the_run_event_log_replays_after_an_id(store: ArtifactStore) -> None:
    inspection = "tenants/t/bridges/b/inspections/i"
    ids = [store_run_event(store, inspection, _event(1000 + i, f"s{i}")) for i in range(5)]
    assert [eid for eid, _ in stored_run_events(store, inspection)] == ids
    after = stored_run_events(store, inspection, ids[1])
    assert [eid for eid, _ in after] == ids[2:] and [e.stage for _, e in after] == ["s2", "s3", "s4"]
    assert stored_run_events(store, inspection, ids[-1]) == []

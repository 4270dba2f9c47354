"""Plan repair's evaluator over gRPC: a plan sent to quality-sim's EvaluatePlan, the operation followed to its
end, and its per-element classes returned in the terms `repair` reads."""

from __future__ import annotations

import time
from dataclasses import dataclass

import grpc
import numpy as np
from google.longrunning import operations_grpc_pb2 as lro_grpc
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, from_rpc_error
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.planner.v1 import planner_pb2 as pb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qpb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2_grpc

from . import responses
from .plan import Plan
from .requests import SERVICE
from .tielines import Link

EVALUATE_TIMEOUT_S = 600.0
WAIT_S = 5  # one WaitOperation on quality-sim, seconds


@dataclass
class RemoteElement:
    """One evaluated element: ENU centroid and unit normal (metres), observations and Table 4 classes."""

    element_id: str
    centroid: np.ndarray
    normal: np.ndarray
    in_roi: bool
    observations: int
    visibility_class: int
    resolution_class: int
    orientation_class: int


LINK_KINDS = {qpb.LINK_KIND_CONSECUTIVE_MISSIONS: "consecutive_missions", qpb.LINK_KIND_OTHER_MISSIONS: "other_missions",
              qpb.LINK_KIND_NEIGHBOURING_LINES: "neighbouring_lines"}


def links_of(resp: qpb.EvaluatePlanResponse) -> list[Link]:
    """An evaluation's connectivity links in the terms tie repair reads."""
    return [Link(LINK_KINDS.get(x.kind, "unspecified"), x.group_a, x.group_b, x.shared_percent / 100)
            for x in resp.connectivity]


def _array(v: common_pb2.Vector3) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


class GrpcEvaluator:
    """evaluate(plan) through quality-sim's EvaluatePlan over gRPC (an operation followed to its end)."""

    def __init__(self, channel: grpc.Channel, req: pb.PlanFlightRequest, ctx: OperationContext) -> None:
        self.channel = channel
        self.req, self.ctx = req, ctx
        self.last_response: qpb.EvaluatePlanResponse | None = None
        self.stage, self.percent = "optimize", 30.0  # where the caller's progress stands while evaluating

    def _request(self, plan: Plan) -> qpb.EvaluatePlanRequest:
        opt = self.req.options.optimize_options
        q = qpb.EvaluatePlanRequest(inspection=self.req.inspection, flight_plan=responses.flight_plan(plan, self.req.geometry))
        if opt.HasField("prior_model"):
            q.prior_model.CopyFrom(opt.prior_model)
        else:
            q.prior_model.block_model_geometry.CopyFrom(self.req.geometry)
        q.options.CopyFrom(opt.evaluation)
        q.options.skip_renders = True
        return q

    @staticmethod
    def _wait(ops: lro_grpc.OperationsStub, name: str) -> lro.Operation:
        """WaitOperation for a few seconds, else the operation as it stands: core's wait returns only when the
        operation changes, so a long stretch without progress outlives the call's deadline."""
        wait = lro.WaitOperationRequest(name=name)
        wait.timeout.FromSeconds(WAIT_S)
        try:
            return ops.WaitOperation(wait, timeout=3 * WAIT_S)
        except grpc.RpcError as err:
            if err.code() != grpc.StatusCode.DEADLINE_EXCEEDED:
                raise
            return ops.GetOperation(lro.GetOperationRequest(name=name), timeout=3 * WAIT_S)

    def _mirror(self, op: lro.Operation) -> None:
        """The evaluation's frames as this operation's progress, so that its own watchers see it move."""
        m = qpb.EvaluatePlanMetadata()
        if op.metadata.Unpack(m) and m.frames_total:
            self.ctx.progress(self.stage, self.percent, f"EvaluatePlan: frame {m.frames_done} of {m.frames_total}",
                              done=m.frames_done, total=m.frames_total)

    def __call__(self, plan: Plan) -> list[RemoteElement]:
        meta = self.ctx.metadata
        assert isinstance(meta, pb.PlanFlightMetadata)
        try:
            op = quality_sim_pb2_grpc.QualitySimServiceStub(self.channel).EvaluatePlan(self._request(plan), timeout=30)
            ops = lro_grpc.OperationsStub(self.channel)
            deadline = time.monotonic() + EVALUATE_TIMEOUT_S
            meta.evaluation_operation = op.name
            while not op.done and time.monotonic() < deadline:
                self.ctx.check_cancelled()
                op = self._wait(ops, op.name)
                self._mirror(op)
        except grpc.RpcError as err:
            e = from_rpc_error(err)
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_UNAVAILABLE",
                               f"quality-sim EvaluatePlan failed: {e.message}", SERVICE, {"upstream_reason": e.reason}) from None
        if not op.done:
            raise ServiceError(grpc.StatusCode.DEADLINE_EXCEEDED, "EVALUATION_TIMEOUT", "EvaluatePlan did not finish",
                               SERVICE)
        if op.HasField("error"):
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "QUALITY_SIM_FAILED",
                               f"EvaluatePlan failed: {op.error.message}", SERVICE)
        resp = qpb.EvaluatePlanResponse()
        op.response.Unpack(resp)
        self.last_response = resp
        return [RemoteElement(e.element_id, _array(e.centroid_enu), _array(e.normal_enu), e.in_region_of_interest,
                              e.observations, e.visibility_class, e.resolution_class, e.orientation_class)
                for e in resp.elements]  # fmt: skip

"""Per-tenant limits: a request rate (token bucket) and the errors every quota answers with.

A refused request is RESOURCE_EXHAUSTED (HTTP 429) with reason naming the limit and ErrorInfo metadata
`limit` (the setting's name), `limit_value` and, where waiting helps, `retry_after_s`; the HTTP front turns
the last into a Retry-After header. The rate is kept per gateway process: behind N replicas a tenant may
reach N times the rate, which bounds what one replica serves (what the limit protects) while costing no
shared state on the hot path.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import grpc
from google.protobuf import any_pb2
from google.rpc import error_details_pb2, status_pb2

from bridgeinspect.core.errors import ServiceError

SERVICE = "gateway"


class QuotaExceeded(ServiceError):
    """RESOURCE_EXHAUSTED that also carries a google.rpc.QuotaFailure naming the quota (AIP-193): its subject
    is the tenant's quota setting, its description the message; the problem body lists the same."""

    def to_status(self) -> status_pb2.Status:
        status = super().to_status()
        failure = error_details_pb2.QuotaFailure(violations=[error_details_pb2.QuotaFailure.Violation(
            subject=f"tenant:{self.metadata.get('limit', '')}", description=self.message)])
        packed = any_pb2.Any()
        packed.Pack(failure)
        status.details.append(packed)
        return status

    def with_service(self, service: str) -> ServiceError:
        return QuotaExceeded(self.code, self.reason, self.message, service, self.metadata, self.violations)

    def to_problem(self) -> dict[str, object]:
        return {**super().to_problem(), "quota_violations": [
            {"subject": f"tenant:{self.metadata.get('limit', '')}", "description": self.message}]}


def exhausted(reason: str, limit: str, value: float | int, message: str, *, retry_after_s: float | None = None,
              **metadata: str) -> ServiceError:
    """RESOURCE_EXHAUSTED naming the setting (`limit`) that refused the request and its value."""
    meta = {"limit": limit, "limit_value": str(value), **metadata}
    if retry_after_s is not None:
        meta["retry_after_s"] = str(max(1, math.ceil(retry_after_s)))
    return QuotaExceeded(grpc.StatusCode.RESOURCE_EXHAUSTED, reason, f"{limit}={value}: {message}", SERVICE, meta)


class RateLimiter:
    """Token buckets by tenant: `rate_per_s` refill, `burst` capacity; rate 0 turns the limit off."""

    MAX_TENANTS = 100_000

    def __init__(self, rate_per_s: float, burst: int, clock: Callable[[], float] = time.monotonic) -> None:
        self.rate_per_s = rate_per_s
        self.burst = max(1, burst)
        self.clock = clock
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def __call__(self, tenant: str) -> None:
        """Take one token of `tenant`'s bucket, or raise RATE_LIMITED with the wait until the next one."""
        if self.rate_per_s <= 0:
            return
        now = self.clock()
        with self._lock:
            tokens, last = self._buckets.get(tenant, (float(self.burst), now))
            tokens = min(float(self.burst), tokens + (now - last) * self.rate_per_s)
            if tokens < 1.0:
                self._buckets[tenant] = (tokens, now)
                wait = (1.0 - tokens) / self.rate_per_s
                raise exhausted("RATE_LIMITED", "tenant_rate_limit_per_s", self.rate_per_s,
                                f"the tenant sent more than {self.burst} requests in a burst; retry in "
                                f"{wait:.2f} s", retry_after_s=wait, burst=str(self.burst))
            if len(self._buckets) >= self.MAX_TENANTS and tenant not in self._buckets:
                self._buckets.clear()  # only full buckets are lost: every tenant starts full again
            self._buckets[tenant] = (tokens - 1.0, now)

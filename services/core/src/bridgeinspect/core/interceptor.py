"""What every gRPC call of a service passes through before and after its handler (core.server installs it).

The tenant check of a guarded method, Prometheus counts and latencies, the log context of the caller's tenant
and inspection, the mapping of ServiceError to a rich google.rpc.Status, and an id for an unexpected error.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable, Iterator, Mapping
from typing import NoReturn

import grpc

from bridgeinspect.core.errors import FieldViolation, ServiceError
from bridgeinspect.core.logs import log_context
from bridgeinspect.core.metrics import Metrics

log = logging.getLogger(__name__)

TENANT_HEADER = "x-bridgeinspect-tenant"
INSPECTION_HEADER = "x-bridgeinspect-inspection"


# Resolves a call's metadata to the caller's tenant id; raises ServiceError(UNAUTHENTICATED) when it cannot.
Authenticator = Callable[[Mapping[str, str]], str]
# Methods every caller may use without credentials: health checks (probes) and reflection (schemas only).
PUBLIC_SERVICES = ("/grpc.health.v1.Health/", "/grpc.reflection.")


def metadata_of(context: grpc.ServicerContext) -> dict[str, str]:
    """A call's invocation metadata as a dict with lower-case keys (text entries only)."""
    return {k.lower(): v for k, v in (context.invocation_metadata() or ()) if isinstance(v, str)}


class ServerInterceptor(grpc.ServerInterceptor):
    """Metrics, log context and ServiceError mapping around every handler."""

    def __init__(self, service: str, metrics: Metrics, authenticator: Authenticator | None = None) -> None:
        self.service = service
        self.metrics = metrics
        self.authenticator = authenticator

    def intercept_service(self, continuation: Callable[[grpc.HandlerCallDetails], grpc.RpcMethodHandler | None],
                          details: grpc.HandlerCallDetails) -> grpc.RpcMethodHandler | None:
        handler = continuation(details)
        if handler is None:
            return None
        method = details.method
        headers = {k.lower(): v for k, v in (details.invocation_metadata or ()) if isinstance(v, str)}
        tenant, inspection = headers.get(TENANT_HEADER, ""), headers.get(INSPECTION_HEADER, "")
        guarded = self.authenticator is not None and not method.startswith(PUBLIC_SERVICES)
        authenticator = self.authenticator

        def authenticate() -> None:
            # Every guarded method passes here first, so a method added later cannot forget the check.
            if guarded and authenticator is not None:
                authenticator(headers)

        def observe(code: grpc.StatusCode, started: float) -> None:
            elapsed = time.perf_counter() - started
            self.metrics.rpc_total.labels(self.service, method, code.name).inc()
            self.metrics.rpc_seconds.labels(self.service, method, code.name).observe(elapsed)

        def code_of(context: grpc.ServicerContext, exc: BaseException | None) -> grpc.StatusCode:
            if isinstance(exc, ServiceError):
                return exc.code
            code = context.code()
            if isinstance(code, grpc.StatusCode):
                return code
            return grpc.StatusCode.UNKNOWN if exc is not None else grpc.StatusCode.OK

        def abort(context: grpc.ServicerContext, exc: Exception) -> NoReturn:
            if isinstance(exc, ServiceError):
                context.abort_with_status(exc.with_service(self.service).to_grpc_status())
            raise exc

        def last_resort(context: grpc.ServicerContext, exc: Exception) -> NoReturn:
            """An unexpected error: logged with its stack trace under an id, answered INTERNAL with that id."""
            if context.code() is not None:
                raise exc  # the handler aborted the call itself
            error_id = uuid.uuid4().hex
            log.error("unhandled error in %s", method, exc_info=exc, extra={"fields": {"error_id": error_id}})
            err = ServiceError(grpc.StatusCode.INTERNAL, "INTERNAL",
                               f"internal error (error id {error_id}); the request may be retried", self.service,
                               {"error_id": error_id})
            context.abort_with_status(err.to_grpc_status())
            raise AssertionError("abort_with_status raises")

        # A unary request is decoded inside the wrapper, not by grpc before it: grpc answers bytes that are no
        # message with a bare INTERNAL, where the caller's mistake is INVALID_ARGUMENT naming the request.
        deserialize = handler.request_deserializer
        lazy = deserialize is not None and not handler.request_streaming

        def decoded(request: object) -> object:
            if not lazy:
                return request
            try:
                return deserialize(request)
            except Exception:
                raise ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "REQUEST_UNDECODABLE",
                                   f"{method}: the request bytes are not a message of this method", self.service,
                                   violations=(FieldViolation("request", "is not a valid protobuf message"),)
                                   ) from None

        # `request` is a message, or an iterator of them for a client stream: the wrappers only pass it on.
        def wrap_unary(fn: Callable[..., object]) -> Callable[..., object]:
            def inner(request: object, context: grpc.ServicerContext) -> object:
                started = time.perf_counter()
                gauge = self.metrics.rpc_in_flight.labels(self.service, method)
                gauge.inc()
                exc: BaseException | None = None
                try:
                    with log_context(tenant=tenant, inspection=inspection):
                        authenticate()
                        return fn(decoded(request), context)
                except ServiceError as err:
                    exc = err
                    abort(context, err)
                except Exception as err:
                    exc = err
                    last_resort(context, err)
                finally:
                    gauge.dec()
                    observe(code_of(context, exc), started)

            return inner

        def wrap_stream(fn: Callable[..., Iterator[object]]) -> Callable[..., Iterator[object]]:
            def inner(request: object, context: grpc.ServicerContext) -> Iterator[object]:
                started = time.perf_counter()
                exc: BaseException | None = None
                try:
                    with log_context(tenant=tenant, inspection=inspection):
                        authenticate()
                        yield from fn(decoded(request), context)
                except ServiceError as err:
                    exc = err
                    abort(context, err)
                except Exception as err:
                    exc = err
                    last_resort(context, err)
                finally:
                    observe(code_of(context, exc), started)

            return inner

        raw = {"request_deserializer": None} if lazy else {}
        if handler.unary_unary:
            return handler._replace(unary_unary=wrap_unary(handler.unary_unary), **raw)
        if handler.unary_stream:
            return handler._replace(unary_stream=wrap_stream(handler.unary_stream), **raw)
        if handler.stream_unary:
            return handler._replace(stream_unary=wrap_unary(handler.stream_unary))
        if handler.stream_stream:
            return handler._replace(stream_stream=wrap_stream(handler.stream_stream))
        return handler

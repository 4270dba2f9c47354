"""Channels to other services: plaintext on a trusted loopback, mutual TLS in the stack's secure mode.

A process that calls other services (the gateway; the planner calling quality-sim) sets the outbound_tls_*
settings: the CA that signed the services' server certificates and this process's own client certificate.
The services then accept only client certificates signed by their tls_client_ca_file, which in the local
stack's secure mode signs the callers' certificates alone (not the services' own), so no other party, not
even a service, can call them.

Replicas: a target written with a name-resolver scheme (`dns:///bolt-tda:50066` for a Kubernetes headless
Service, `ipv4:127.0.0.1:50066,127.0.0.1:50166` for two local replicas) means "every address this resolves to
is a replica". Its channel balances calls round robin over them and watches each one's grpc.health.v1 status,
so a replica that reports NOT_SERVING (draining on SIGTERM) gets no new calls. Balancing is per call, which is
why the manifests use headless Services: kube-proxy behind a ClusterIP would pin the one long-lived HTTP/2
connection, and with it every call, to a single pod. A plain `host:port` keeps gRPC's default (pick_first on
the first address), so the local stack behaves as before.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import grpc

from bridgeinspect.core.config import ServiceSettings

# Name-resolver schemes whose targets may resolve to several replicas (gRPC naming doc).
BALANCED_SCHEMES = ("dns:", "ipv4:", "ipv6:")
# Health status "" is the whole server's: core.server sets it SERVING after start and NOT_SERVING on drain.
BALANCED_SERVICE_CONFIG = json.dumps({
    "loadBalancingConfig": [{"round_robin": {}}],
    "healthCheckConfig": {"serviceName": ""},
})


def is_balanced(target: str) -> bool:
    """True when `target` names its replicas through a resolver scheme (see the module docstring)."""
    return target.startswith(BALANCED_SCHEMES)


def channel_options(target: str, options: Sequence[tuple[str, Any]] = ()) -> list[tuple[str, Any]]:
    """`options` plus round robin with health checks for a balanced target (a caller's own service config wins)."""
    merged = list(options)
    if is_balanced(target) and not any(key == "grpc.service_config" for key, _ in merged):
        merged.append(("grpc.service_config", BALANCED_SERVICE_CONFIG))
    return merged


def outbound_credentials(settings: ServiceSettings) -> grpc.ChannelCredentials | None:
    """Client credentials for calls this process makes, or None for plaintext."""
    if settings.outbound_tls_ca_file is None:
        return None
    key = settings.outbound_tls_key_file.read_bytes() if settings.outbound_tls_key_file else None
    cert = settings.outbound_tls_cert_file.read_bytes() if settings.outbound_tls_cert_file else None
    return grpc.ssl_channel_credentials(root_certificates=settings.outbound_tls_ca_file.read_bytes(),
                                        private_key=key, certificate_chain=cert)


def open_channel(target: str, settings: ServiceSettings, options: Sequence[tuple[str, Any]] = ()) -> grpc.Channel:
    """A channel to `target` ("host:port", or a resolver URI balanced over replicas) with outbound TLS, if any."""
    creds = outbound_credentials(settings)
    opts = channel_options(target, options)
    if creds is None:
        return grpc.insecure_channel(target, options=opts)
    return grpc.secure_channel(target, creds, options=opts)

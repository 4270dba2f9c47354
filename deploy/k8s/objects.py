"""The Kubernetes objects of each service, built from the registry and deploy/catalog.py (rendered by deploy.render).

Base: per service a ServiceAccount, Deployment, Service (headless: the callers' channels resolve every ready
pod and balance calls round robin, see core.channels), PodDisruptionBudget and NetworkPolicy (its gRPC port
only from its callers, its metrics port only from the monitoring namespace). Production: a
HorizontalPodAutoscaler per service and a patch per Deployment that mounts the TLS secrets and probes
through grpc-health-probe (kubelet's own gRPC probe cannot speak TLS).
"""

from __future__ import annotations

from typing import Any

from bridgeinspect.core import registry
from deploy.catalog import IMAGE_TAG, UID, Deployable

Obj = dict[str, Any]
PART_OF = {"app.kubernetes.io/part-of": "bridgeinspect"}
MONITORING_NAMESPACE = "monitoring"  # where Prometheus runs (scrapes the metrics ports)
CONFIG_NAME = "bridgeinspect-config"  # the ConfigMap every pod reads (base kustomization's generator)
S3_SECRET = "bridgeinspect-s3"  # keys access-key, secret-key
GATEWAY_SECRET = "bridgeinspect-gateway"  # key admin-key
TLS_DIR = "/etc/bridgeinspect/tls"
IN_FLIGHT_METRIC = "bridgeinspect_operations_in_flight"  # core.metrics; tests/deploy checks the name
CPU_TARGET_PERCENT = 70


def labels(d: Deployable) -> dict[str, str]:
    component = "gateway" if d.entry is registry.GATEWAY else "service"
    return {"app.kubernetes.io/name": d.name, "app.kubernetes.io/component": component, **PART_OF}


def selector(d: Deployable) -> dict[str, str]:
    return {"app.kubernetes.io/name": d.name}


def _meta(d: Deployable, **extra: Any) -> Obj:
    return {"name": d.name, "labels": labels(d), **extra}


def target(service: str) -> str:
    """A caller's target for `service`: its headless Service by DNS, balanced over every ready pod."""
    e = registry.entry(service)
    return f"dns:///{e.name}.$(POD_NAMESPACE).svc.cluster.local:{e.grpc_port}"


def _env(d: Deployable) -> list[Obj]:
    e = d.entry
    env: list[Obj] = [
        # First: later values expand $(POD_NAMESPACE).
        {"name": "POD_NAMESPACE", "valueFrom": {"fieldRef": {"fieldPath": "metadata.namespace"}}},
        # One instance id per pod, so restart recovery tells this replica's operations from a peer's.
        {"name": "BRIDGEINSPECT_INSTANCE_ID", "valueFrom": {"fieldRef": {"fieldPath": "metadata.name"}}},
        {"name": "BRIDGEINSPECT_GRPC_PORT", "value": str(e.grpc_port)},
        {"name": "BRIDGEINSPECT_METRICS_PORT", "value": str(e.metrics_port)},
        {"name": "BRIDGEINSPECT_S3_ACCESS_KEY", "valueFrom": {"secretKeyRef": {"name": S3_SECRET, "key": "access-key"}}},
        {"name": "BRIDGEINSPECT_S3_SECRET_KEY", "valueFrom": {"secretKeyRef": {"name": S3_SECRET, "key": "secret-key"}}},
    ]
    if d.name != "gateway":  # the gateway's run workers are a per-deployment setting: the ConfigMap's RUN_WORKERS
        env.insert(4, {"name": "BRIDGEINSPECT_OPERATION_WORKERS", "value": str(d.facts.operation_workers)})
    if e.http_port:
        env += [{"name": "BRIDGEINSPECT_HTTP_HOST", "value": "0.0.0.0"},
                {"name": "BRIDGEINSPECT_HTTP_PORT", "value": str(e.http_port)},
                {"name": "BRIDGEINSPECT_ADMIN_KEY", "valueFrom": {"secretKeyRef": {
                    "name": GATEWAY_SECRET, "key": "admin-key", "optional": True}}},
                # The HMAC secret of stored API keys; absent, the gateway keeps a random one in the bucket.
                {"name": "BRIDGEINSPECT_API_KEY_SECRET", "valueFrom": {"secretKeyRef": {
                    "name": GATEWAY_SECRET, "key": "api-key-secret", "optional": True}}}]
    env += [{"name": registry.entry(c).target_env, "value": target(c)} for c in d.calls if c != d.name]
    if d.facts.peer_target_env:  # its own replicas, balanced per call like any other target
        env.append({"name": d.facts.peer_target_env, "value": target(d.name)})
    return env


def _grpc_probe(d: Deployable, period_s: int, failures: int, timeout_s: int) -> Obj:
    return {"grpc": {"port": d.entry.grpc_port}, "periodSeconds": period_s, "timeoutSeconds": timeout_s,
            "failureThreshold": failures}


PROBES = {  # name: (period s, failures, timeout s)
    # open3d and pycolmap take tens of seconds to import on a cold node: 3 minutes before liveness counts.
    "startupProbe": (5, 36, 3),
    "readinessProbe": (5, 2, 3),
    "livenessProbe": (20, 3, 5),
}


def deployment(d: Deployable) -> Obj:
    e, f = d.entry, d.facts
    ports = [{"name": "grpc", "containerPort": e.grpc_port}, {"name": "metrics", "containerPort": e.metrics_port}]
    if e.http_port:
        ports.append({"name": "http", "containerPort": e.http_port})
    container: Obj = {
        "name": d.name,
        "image": f"{d.image}:{IMAGE_TAG}",
        "imagePullPolicy": "IfNotPresent",
        "command": d.command,
        "ports": ports,
        "envFrom": [{"configMapRef": {"name": CONFIG_NAME}}],
        "env": _env(d),
        "resources": {"requests": {"cpu": f.cpu, "memory": f.memory}, "limits": {"memory": f.memory_limit}},
        **{name: _grpc_probe(d, *params) for name, params in PROBES.items()},
        "securityContext": {"allowPrivilegeEscalation": False, "readOnlyRootFilesystem": True,
                            "capabilities": {"drop": ["ALL"]}},
        "volumeMounts": [{"name": "tmp", "mountPath": "/tmp"}, {"name": "work", "mountPath": "/work"}],
    }
    spread = [{"maxSkew": 1, "topologyKey": key, "whenUnsatisfiable": "ScheduleAnyway",
               "labelSelector": {"matchLabels": selector(d)}, "matchLabelKeys": ["pod-template-hash"]}
              for key in ("topology.kubernetes.io/zone", "kubernetes.io/hostname")]
    pod: Obj = {
        "serviceAccountName": d.name,
        "automountServiceAccountToken": False,  # no service talks to the Kubernetes API
        "enableServiceLinks": False,  # no {SERVICE}_PORT variables beside the BRIDGEINSPECT_ ones
        # The service's own grace (SHUTDOWN_GRACE_S in the ConfigMap) plus time to close its sessions.
        "terminationGracePeriodSeconds": 30,
        "securityContext": {"runAsNonRoot": True, "runAsUser": UID, "runAsGroup": UID, "fsGroup": UID,
                            "seccompProfile": {"type": "RuntimeDefault"}},
        "topologySpreadConstraints": spread,
        "containers": [container],
        "volumes": [{"name": "tmp", "emptyDir": {"sizeLimit": "1Gi"}},
                    {"name": "work", "emptyDir": {"sizeLimit": f.work_size}}],
    }
    annotations = {"prometheus.io/scrape": "true", "prometheus.io/port": str(e.metrics_port),
                   "prometheus.io/path": "/metrics"}
    return {
        "apiVersion": "apps/v1", "kind": "Deployment", "metadata": _meta(d),
        "spec": {
            "replicas": 1,
            "selector": {"matchLabels": selector(d)},
            "strategy": {"type": "RollingUpdate", "rollingUpdate": {"maxUnavailable": 0, "maxSurge": 1}},
            "template": {"metadata": {"labels": labels(d), "annotations": annotations}, "spec": pod},
        },
    }


def service(d: Deployable) -> Obj:
    e = d.entry
    ports = [{"name": "grpc", "port": e.grpc_port, "targetPort": "grpc", "appProtocol": "grpc"},
             {"name": "metrics", "port": e.metrics_port, "targetPort": "metrics"}]
    spec: Obj = {"selector": selector(d), "ports": ports}
    if e.http_port:  # the gateway: reached from outside through an Ingress or load balancer, not per pod
        ports.insert(0, {"name": "http", "port": e.http_port, "targetPort": "http"})
        spec["type"] = "ClusterIP"
    else:
        spec["clusterIP"] = "None"  # headless: DNS answers every ready pod's address
    return {"apiVersion": "v1", "kind": "Service", "metadata": _meta(d), "spec": spec}


def network_policy(d: Deployable) -> Obj:
    e = d.entry
    metrics = {"from": [{"namespaceSelector": {"matchLabels": {
        "kubernetes.io/metadata.name": MONITORING_NAMESPACE}}}], "ports": [{"port": "metrics"}]}
    if e.http_port:  # the gateway is the one door: its HTTP and gRPC fronts are open to any source
        front: Obj = {"ports": [{"port": "http"}, {"port": "grpc"}]}
    else:
        front = {"from": [{"podSelector": {"matchLabels": {"app.kubernetes.io/name": c}}}
                          for c in d.facts.callers], "ports": [{"port": "grpc"}]}
    return {"apiVersion": "networking.k8s.io/v1", "kind": "NetworkPolicy", "metadata": _meta(d),
            "spec": {"podSelector": {"matchLabels": selector(d)}, "policyTypes": ["Ingress"],
                     "ingress": [front, metrics]}}


def base_objects(d: Deployable) -> list[Obj]:
    return [
        {"apiVersion": "v1", "kind": "ServiceAccount", "metadata": _meta(d), "automountServiceAccountToken": False},
        deployment(d),
        service(d),
        {"apiVersion": "policy/v1", "kind": "PodDisruptionBudget", "metadata": _meta(d),
         "spec": {"maxUnavailable": 1, "selector": {"matchLabels": selector(d)}}},
        network_policy(d),
    ]


def autoscaler(d: Deployable) -> Obj:
    """Scales on CPU and on operations accepted but unfinished per pod (above OPERATION_WORKERS: queued)."""
    metrics = [
        {"type": "Resource", "resource": {"name": "cpu", "target": {
            "type": "Utilization", "averageUtilization": CPU_TARGET_PERCENT}}},
        {"type": "Pods", "pods": {"metric": {"name": IN_FLIGHT_METRIC}, "target": {
            "type": "AverageValue", "averageValue": str(d.facts.operation_workers)}}},
    ]
    # Scale down slowly: a removed pod's running operations fail (retryable) and must be redone elsewhere.
    behavior = {"scaleUp": {"stabilizationWindowSeconds": 60},
                "scaleDown": {"stabilizationWindowSeconds": 900,
                              "policies": [{"type": "Pods", "value": 1, "periodSeconds": 300}]}}
    return {"apiVersion": "autoscaling/v2", "kind": "HorizontalPodAutoscaler", "metadata": _meta(d),
            "spec": {"scaleTargetRef": {"apiVersion": "apps/v1", "kind": "Deployment", "name": d.name},
                     "minReplicas": 2, "maxReplicas": d.facts.max_replicas, "metrics": metrics,
                     "behavior": behavior}}


def _secret_volume(name: str, secret: str, keys: tuple[str, ...]) -> Obj:
    return {"name": name, "secret": {"secretName": secret, "defaultMode": 0o440,
                                     "items": [{"key": k, "path": k} for k in keys]}}


def tls_patch(d: Deployable) -> Obj:
    """Mutual TLS: a service serves its certificate and accepts only callers-ca clients; callers present theirs.

    Secrets (cert-manager Certificates or `kubectl create secret tls`, see deploy/README.md): services-ca and
    callers-ca (key ca.crt), tls-<service> (server certificate, SANs <service> and its cluster names),
    tls-caller-<caller> for each caller and tls-caller-probe (client certificates of callers-ca).
    """
    is_gateway = d.entry.http_port > 0
    mounts = [("services-ca", "services-ca", ("ca.crt",)), ("tls-server", f"tls-{d.name}", ("tls.crt", "tls.key"))]
    env = [{"name": "BRIDGEINSPECT_TLS_CERT_FILE", "value": f"{TLS_DIR}/tls-server/tls.crt"},
           {"name": "BRIDGEINSPECT_TLS_KEY_FILE", "value": f"{TLS_DIR}/tls-server/tls.key"}]
    probe = ["grpc-health-probe", f"-addr=127.0.0.1:{d.entry.grpc_port}", "-tls",
             f"-tls-ca-cert={TLS_DIR}/services-ca/ca.crt", f"-tls-server-name={d.name}",
             "-connect-timeout=2s", "-rpc-timeout=2s"]
    if not is_gateway:  # the gateway's front takes API keys, not client certificates
        mounts += [("callers-ca", "callers-ca", ("ca.crt",)), ("tls-probe", "tls-caller-probe", ("tls.crt", "tls.key"))]
        env.append({"name": "BRIDGEINSPECT_TLS_CLIENT_CA_FILE", "value": f"{TLS_DIR}/callers-ca/ca.crt"})
        probe += [f"-tls-client-cert={TLS_DIR}/tls-probe/tls.crt", f"-tls-client-key={TLS_DIR}/tls-probe/tls.key"]
    if d.calls:
        mounts.append(("tls-caller", f"tls-caller-{d.name}", ("tls.crt", "tls.key")))
        env += [{"name": "BRIDGEINSPECT_OUTBOUND_TLS_CA_FILE", "value": f"{TLS_DIR}/services-ca/ca.crt"},
                {"name": "BRIDGEINSPECT_OUTBOUND_TLS_CERT_FILE", "value": f"{TLS_DIR}/tls-caller/tls.crt"},
                {"name": "BRIDGEINSPECT_OUTBOUND_TLS_KEY_FILE", "value": f"{TLS_DIR}/tls-caller/tls.key"}]
    probes = {name: {"grpc": None, "exec": {"command": probe}} for name in PROBES}
    container = {"name": d.name, "env": env, **probes,
                 "volumeMounts": [{"name": v, "mountPath": f"{TLS_DIR}/{v}", "readOnly": True} for v, _, _ in mounts]}
    return {"apiVersion": "apps/v1", "kind": "Deployment", "metadata": {"name": d.name},
            "spec": {"template": {"spec": {"volumes": [_secret_volume(*m) for m in mounts],
                                           "containers": [container]}}}}

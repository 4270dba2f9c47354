"""The Kubernetes manifests offline: rendered by kustomize, strictly valid, in step with the service registry and
the Containerfiles, and every Deployment started locally as its manifest says until each of its probes passes.
"""

from __future__ import annotations

import copy
import functools
import shlex
import subprocess
import time
from pathlib import Path
from typing import Any

import grpc
import kubernetes_validate as kv
import pytest
import yaml

from bridgeinspect.core import registry
from bridgeinspect.core.localstack import LocalPki, grpc_serving
from bridgeinspect.core.metrics import Metrics
from deploy import render
from deploy.catalog import deployables
from deploy.containers.containerfiles import ROOT, instructions, minio_version, pinned
from deploy.k8s import objects
from tests.deploy.pods import LocalPod

Obj = dict[str, Any]
K8S = ROOT / "deploy" / "k8s"
KUSTOMIZE = ROOT / ".tools" / "bin" / "kustomize"
OVERLAYS = ("dev", "production")
# The oldest Kubernetes the manifests target and the newest the validator bundles.
KUBERNETES_VERSIONS = ("1.33.0", "1.37.0")
# Deployments of images this repository does not build (the official zenohd is not on this machine).
NOT_STARTED = {"dev": set(), "production": {"zenoh-router-a", "zenoh-router-b"}}


@functools.cache
def rendered(overlay: str) -> tuple[Obj, ...]:
    out = subprocess.run([str(KUSTOMIZE), "build", str(K8S / overlay)], check=True, capture_output=True, text=True)
    return tuple(doc for doc in yaml.safe_load_all(out.stdout) if doc)


def of_kind(overlay: str, kind: str) -> dict[str, Obj]:
    return {o["metadata"]["name"]: o for o in rendered(overlay) if o["kind"] == kind}


def container(deployment: Obj) -> Obj:
    return dict(deployment["spec"]["template"]["spec"]["containers"][0])


def test_generated_files_are_current() -> None:
    stale = [str(p.relative_to(ROOT)) for p, text in render.rendered().items()
             if not p.exists() or p.read_text() != text]
    assert not stale, f"run `python -m deploy.render`: {stale}"


@pytest.mark.parametrize("version", KUBERNETES_VERSIONS)
@pytest.mark.parametrize("overlay", OVERLAYS)
def test_overlay_is_strictly_valid(overlay: str, version: str) -> None:
    errors = []
    for obj in rendered(overlay):
        try:
            kv.validate(obj, version, strict=True)
        except (kv.ValidationError, kv.SchemaNotFoundError) as exc:
            errors.append(f"{obj['kind']}/{obj['metadata']['name']}: {exc}")
    assert not errors, "\n".join(errors)
    assert {o["metadata"].get("namespace") for o in rendered(overlay) if o["kind"] != "Namespace"} == {
        "bridgeinspect-dev" if overlay == "dev" else "bridgeinspect"}


def test_strict_validation_refuses_what_the_api_server_would() -> None:
    deployment = next(iter(of_kind("dev", "Deployment").values()))
    misspelt = copy.deepcopy(deployment)
    misspelt["spec"]["template"]["spec"]["containers"][0]["imagePullPolcy"] = "Always"
    wrong_type = copy.deepcopy(deployment)
    wrong_type["spec"]["replicas"] = "two"
    for bad in (misspelt, wrong_type):
        with pytest.raises(kv.ValidationError):
            kv.validate(bad, KUBERNETES_VERSIONS[0], strict=True)


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_each_service_is_deployed_as_the_registry_says(overlay: str) -> None:
    deployments, services = of_kind(overlay, "Deployment"), of_kind(overlay, "Service")
    policies, budgets = of_kind(overlay, "NetworkPolicy"), of_kind(overlay, "PodDisruptionBudget")
    accounts = of_kind(overlay, "ServiceAccount")
    for d in deployables():
        e = d.entry
        assert {d.name} <= set(accounts) & set(budgets) & set(policies), d.name
        c = container(deployments[d.name])
        assert c["command"] == d.command == ["/opt/venv/bin/python", "-m", f"bridgeinspect.{e.module}"]
        assert c["image"].split(":")[0] == d.image
        ports = {p["name"]: p["containerPort"] for p in c["ports"]}
        assert ports == {"grpc": e.grpc_port, "metrics": e.metrics_port, **({"http": e.http_port} if e.http_port else {})}
        env = {v["name"]: v.get("value") for v in c["env"]}
        assert env["BRIDGEINSPECT_GRPC_PORT"] == str(e.grpc_port)
        assert env["BRIDGEINSPECT_METRICS_PORT"] == str(e.metrics_port)
        assert env.get("BRIDGEINSPECT_HTTP_PORT") == (str(e.http_port) if e.http_port else None)
        for callee in d.calls:
            if callee != d.name:
                assert env[registry.entry(callee).target_env].startswith(f"dns:///{callee}.$(POD_NAMESPACE).svc.")
        if d.facts.peer_target_env:  # sfm's coordinator reaches its peers through its own headless Service
            assert d.name in d.facts.callers
            assert env[d.facts.peer_target_env] == f"dns:///{d.name}.$(POD_NAMESPACE).svc.cluster.local:{e.grpc_port}"
        for kind in objects.PROBES:
            probe = c[kind]
            port = probe["grpc"]["port"] if "grpc" in probe else int(
                next(a for a in probe["exec"]["command"] if a.startswith("-addr=")).rsplit(":", 1)[1])
            assert port == e.grpc_port, (d.name, kind)
        svc = services[d.name]["spec"]
        assert svc.get("clusterIP") == (None if e.http_port else "None"), "services are headless, the gateway is not"
        assert {p["name"]: p["port"] for p in svc["ports"]} == ports
        front = policies[d.name]["spec"]["ingress"][0]
        callers = {f["podSelector"]["matchLabels"]["app.kubernetes.io/name"] for f in front.get("from", [])}
        assert callers == set(d.facts.callers), d.name
        # The image runs what the manifest runs and exposes what it declares.
        image = dict(instructions(ROOT / d.source_dir / "Containerfile"))
        assert yaml.safe_load(image["ENTRYPOINT"]) == c["command"]
        assert sorted(map(int, image["EXPOSE"].split())) == sorted(ports.values())


def test_production_scales_each_service_on_cpu_and_queued_operations() -> None:
    gauge = Metrics("deploy-test").operations_in_flight
    assert gauge._name == objects.IN_FLIGHT_METRIC and tuple(gauge._labelnames) == ("service",)
    hpas = of_kind("production", "HorizontalPodAutoscaler")
    assert set(hpas) == {d.name for d in deployables()}
    for d in deployables():
        spec = hpas[d.name]["spec"]
        assert spec["scaleTargetRef"] == {"apiVersion": "apps/v1", "kind": "Deployment", "name": d.name}
        pods = [m["pods"] for m in spec["metrics"] if m["type"] == "Pods"]
        assert [p["metric"]["name"] for p in pods] == [objects.IN_FLIGHT_METRIC]
        assert pods[0]["target"]["averageValue"] == str(d.facts.operation_workers)
        assert "replicas" not in of_kind("production", "Deployment")[d.name]["spec"], "the autoscaler owns replicas"
    adapter = yaml.safe_load((K8S / "production" / "prometheus-adapter-values.yaml").read_text())
    rule = adapter["rules"]["custom"][0]
    assert rule["seriesQuery"].startswith(objects.IN_FLIGHT_METRIC + "{")
    assert rule["name"]["as"] == objects.IN_FLIGHT_METRIC


def test_images_cover_the_registry_and_the_pinned_tools() -> None:
    out = subprocess.run(["bash", str(ROOT / "deploy/containers/build.sh"), "list"], check=True, capture_output=True,
                         text=True, cwd=ROOT).stdout.split("\n")
    table = {line.split()[0]: line.split()[1:] for line in out if line.strip()}
    assert set(table) == {s.name for s in (*registry.SERVICES, registry.GATEWAY)} | {"zenoh-router", "minio"}
    for name, (path, _ref) in table.items():
        assert (ROOT / path).is_file(), name
    minio = (ROOT / "deploy/containers/minio.Containerfile").read_text()
    assert f"ARG MINIO_VERSION={minio_version()}\n" in minio
    assert f"ARG HEALTH_PROBE_VERSION={pinned('HEALTH_PROBE_VERSION')}\n" in (ROOT / "gateway/Containerfile").read_text()
    images = {container(dep)["image"] for overlay in OVERLAYS for dep in of_kind(overlay, "Deployment").values()}
    images |= {container(s)["image"] for s in of_kind("production", "StatefulSet").values()}
    ours = {ref for _p, ref in table.values()}
    assert images - ours == {"eclipse/zenoh:1.10.2"}, "every other image is one build.sh builds"
    assert "eclipse-zenoh==1.10.2" in (ROOT / "services/core/pyproject.toml").read_text(), "zenohd = the services' zenoh"


def _secrets(pki: LocalPki) -> dict[str, dict[str, bytes]]:
    """The production Secrets, made from a local PKI (deploy/README.md lists them for a cluster)."""
    def read(name: str) -> bytes:
        return (pki.dir / name).read_bytes()

    files = {"services-ca": {"ca.crt": read("services-ca.pem")}, "callers-ca": {"ca.crt": read("callers-ca.pem")},
             "bridgeinspect-s3": {"access-key": b"unused-here", "secret-key": b"unused-here"},
             "bridgeinspect-gateway": {"admin-key": b"deploy-test-admin-key"}}
    for d in deployables():
        files[f"tls-{d.name}"] = {"tls.crt": read(f"server-{d.name}.pem"), "tls.key": read(f"server-{d.name}.key")}
    for caller in {*(d.name for d in deployables() if d.calls), "probe"}:
        files[f"tls-caller-{caller}"] = {"tls.crt": read(f"caller-{caller}.pem"), "tls.key": read(f"caller-{caller}.key")}
    return files


def _answers(address: str, credentials: grpc.ChannelCredentials) -> bool:
    """True when a health check over TLS with `credentials` gets SERVING; False when the call is refused."""
    try:
        return grpc_serving(address, timeout_s=3, credentials=credentials)
    except grpc.RpcError:
        return False


@pytest.mark.slow
@pytest.mark.parametrize("overlay", OVERLAYS)
def test_every_deployment_starts_as_its_manifest_says(overlay: str, service_env: dict[str, str],
                                                      tmp_path: Path) -> None:
    infra = {k: service_env[k] for k in ("BRIDGEINSPECT_S3_ENDPOINT", "BRIDGEINSPECT_S3_ACCESS_KEY",
                                         "BRIDGEINSPECT_S3_SECRET_KEY", "BRIDGEINSPECT_S3_BUCKET",
                                         "BRIDGEINSPECT_ZENOH_CONNECT")}
    pki = None
    if overlay == "production":
        pki = LocalPki(tmp_path / "pki").make(servers=[d.name for d in deployables()],
                                             callers=[*(d.name for d in deployables() if d.calls), "probe"])
    containerfiles = {ref: path for _name, path, ref in render.images()}
    pods, skipped = [], set()
    for dep in of_kind(overlay, "Deployment").values():
        image = container(dep)["image"]
        if image not in containerfiles:
            skipped.add(dep["metadata"]["name"])
            continue
        ours = dep["metadata"]["labels"].get("app.kubernetes.io/component") in ("service", "gateway")
        pods.append(LocalPod(dep, list(rendered(overlay)), tmp_path / dep["metadata"]["name"],
                             overrides=infra if ours else {}, secret_files=_secrets(pki) if pki else {},
                             containerfile=containerfiles[image]))
    assert skipped == NOT_STARTED[overlay]
    assert {p.name for p in pods} >= {d.name for d in deployables()}
    started = time.monotonic()
    try:
        for pod in pods:
            pod.start()
        ready = {}
        for pod in pods:
            first = "startupProbe" if "startupProbe" in pod.container else "readinessProbe"
            pod.wait_until(functools.partial(pod.probe, first), started + pod.startup_budget_s(), first)
            ready[pod.name] = time.monotonic() - started
            for kind in ("readinessProbe", "livenessProbe"):
                assert pod.probe(kind), f"{pod.name}: {kind} failed after startup\n{pod.tail()}"
        if pki is not None:  # mutual TLS is in force: without a caller certificate a service refuses the call
            for pod in pods:
                if pod.name in {d.name for d in deployables()}:
                    address = f"127.0.0.1:{pod.ports[registry.entry(pod.name).grpc_port]}"
                    assert _answers(address, pki.credentials("probe"))
                    assert _answers(address, pki.credentials()) == (pod.name == "gateway"), pod.name
        print(f"{overlay}: {first} passed by (s from the first start) " + " ".join(f"{n}={s:.0f}" for n, s in ready.items()))
        print(f"{overlay}: commands " + "; ".join(f"{p.name}: {shlex.join(p.container['command'])}" for p in pods))
    finally:
        codes = {pod.name: pod.stop() for pod in pods}
    assert all(code == 0 for code in codes.values()), f"SIGTERM should stop each cleanly: {codes}"


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_the_gateways_run_workers_are_a_setting_of_the_deployments_configmap(overlay: str) -> None:
    from bridgeinspect.gateway.settings import RUN_WORKERS, GatewaySettings

    gateway = container(of_kind(overlay, "Deployment")["gateway"])
    assert "BRIDGEINSPECT_OPERATION_WORKERS" not in {v["name"] for v in gateway["env"]}, "it would shadow nothing"
    assert {"configMapRef": {"name": next(n for n in of_kind(overlay, "ConfigMap") if n.startswith(
        objects.CONFIG_NAME))}} in gateway["envFrom"]
    config = next(c for n, c in of_kind(overlay, "ConfigMap").items() if n.startswith(objects.CONFIG_NAME))
    workers = int(config["data"]["BRIDGEINSPECT_RUN_WORKERS"])
    assert GatewaySettings(run_workers=workers).operation_workers == workers
    base = dict(ln.split("=", 1) for ln in (K8S / "base" / "config.env").read_text().splitlines()
                if ln and not ln.startswith("#"))
    # The default is the measured one, and the autoscaler counts a gateway pod full at that many runs.
    assert int(base["BRIDGEINSPECT_RUN_WORKERS"]) == RUN_WORKERS
    assert next(d for d in deployables() if d.name == "gateway").facts.operation_workers == RUN_WORKERS
    for d in deployables():
        if d.name != "gateway":
            env = {v["name"]: v.get("value") for v in container(of_kind(overlay, "Deployment")[d.name])["env"]}
            assert env["BRIDGEINSPECT_OPERATION_WORKERS"] == str(d.facts.operation_workers)

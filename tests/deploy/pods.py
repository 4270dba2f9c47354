"""A rendered Deployment run as a local process, the way the kubelet would run its one container.

What is taken from the manifest as it is: the command and args, the environment (envFrom ConfigMaps and
Secrets, env values with $(VAR) expansion, fieldRef and secretKeyRef), the image's own ENV (from its
Containerfile), and the probes. What is translated, and only that: container paths to local folders (the
image's /opt/venv is the locked .venv; /usr/local/bin/{minio,grpc-health-probe} are .tools/bin's; each volume
mount a folder of its own, a secret volume holding the files of its items), and each containerPort to a free
local port (like a runtime's port mapping: the same substitution in env values, args and probes), so the
test never collides with a stack someone runs on the fixed ports.
"""

from __future__ import annotations

import base64
import os
import re
import shlex
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import grpc

from bridgeinspect.core.localstack import free_port, grpc_serving
from deploy.containers.containerfiles import ROOT, instructions

Obj = dict[str, Any]
IMAGE_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
VENV = Path(sys.executable).parent.parent
TOOLS = ROOT / ".tools" / "bin"
BIND_CONFLICT = re.compile(rb"address already in use", re.I)
_GIVEN: set[int] = set()  # ports handed out in this test process: bind(0) may return the same one twice


def unique_port() -> int:
    """A free local port not handed to another pod of this session."""
    while (port := free_port()) in _GIVEN:
        pass
    _GIVEN.add(port)
    return port


def image_env(containerfile: Path | None) -> dict[str, str]:
    """The ENV lines of an image's final stage ($PATH expanded against a fresh root's PATH)."""
    env: dict[str, str] = {"PATH": IMAGE_PATH}
    if containerfile is None:
        return env
    for op, value in instructions(containerfile):
        if op == "ENV":
            for pair in shlex.split(value):
                key, _, val = pair.partition("=")
                env[key] = val.replace("$PATH", env.get("PATH", ""))
    return env


@dataclass
class LocalPod:
    """One pod of a rendered Deployment, started as a local process (see the module docstring)."""

    deployment: Obj
    objects: list[Obj]  # the whole rendered overlay (ConfigMaps and Secrets the pod refers to)
    workdir: Path
    overrides: Mapping[str, str]  # environment variables that point at the test session's infrastructure
    secret_files: Mapping[str, Mapping[str, bytes]] = field(default_factory=dict)  # secrets not in the overlay
    containerfile: Path | None = None
    pod_name: str = ""
    ports: dict[int, int] = field(default_factory=dict)  # containerPort -> local port
    mounts: dict[str, Path] = field(default_factory=dict)  # mountPath -> local folder
    proc: subprocess.Popen[bytes] | None = None
    log_start: int = 0
    restarts: int = 0

    @property
    def name(self) -> str:
        return str(self.deployment["metadata"]["name"])

    @property
    def namespace(self) -> str:
        return str(self.deployment["metadata"].get("namespace", "default"))

    @property
    def pod(self) -> Obj:
        return dict(self.deployment["spec"]["template"]["spec"])

    @property
    def container(self) -> Obj:
        containers = self.pod["containers"]
        assert len(containers) == 1, f"{self.name}: one container per pod"
        return dict(containers[0])

    @property
    def log_path(self) -> Path:
        return self.workdir / f"{self.name}.log"

    # -- what the kubelet reads ----------------------------------------------------------------------------

    def _object(self, kind: str, name: str) -> Obj | None:
        for obj in self.objects:
            if obj.get("kind") == kind and obj["metadata"]["name"] == name:
                return obj
        return None

    def _secret_value(self, name: str, key: str) -> bytes | None:
        secret = self._object("Secret", name)
        if secret is not None:
            data = secret.get("data", {})
            return base64.b64decode(data[key]) if key in data else None
        return self.secret_files.get(name, {}).get(key)

    def _field(self, path: str) -> str:
        return {"metadata.name": self.pod_name, "metadata.namespace": self.namespace}[path]

    def environment(self) -> dict[str, str]:
        """envFrom, then env in order with $(VAR) expanded from what is defined before it (kubelet rules)."""
        env: dict[str, str] = {}
        for source in self.container.get("envFrom", []):
            ref = source.get("configMapRef") or source.get("secretRef")
            kind = "ConfigMap" if "configMapRef" in source else "Secret"
            obj = self._object(kind, ref["name"])
            assert obj is not None, f"{self.name}: envFrom {kind} {ref['name']} is not in the overlay"
            data = obj.get("data", {})
            env.update(data if kind == "ConfigMap" else {k: base64.b64decode(v).decode() for k, v in data.items()})
        for item in self.container.get("env", []):
            if "value" in item:
                env[item["name"]] = re.sub(r"\$\(([A-Za-z_][A-Za-z0-9_]*)\)",
                                           lambda m: env.get(m.group(1), m.group(0)), str(item["value"]))
                continue
            source = item["valueFrom"]
            if "fieldRef" in source:
                env[item["name"]] = self._field(source["fieldRef"]["fieldPath"])
            elif "secretKeyRef" in source:
                ref = source["secretKeyRef"]
                value = self._secret_value(ref["name"], ref["key"])
                assert value is not None or ref.get("optional"), f"{self.name}: secret {ref['name']}/{ref['key']}"
                if value is not None:
                    env[item["name"]] = value.decode()
            else:
                raise AssertionError(f"{self.name}: unsupported valueFrom {source}")
        return env

    # -- translation to this machine -----------------------------------------------------------------------

    def _prepare(self) -> None:
        self.pod_name = self.pod_name or f"{self.name}-{os.urandom(3).hex()}"
        for port in self.container.get("ports", []):
            self.ports[int(port["containerPort"])] = unique_port()
        volumes = {v["name"]: v for v in self.pod.get("volumes", [])}
        for mount in self.container.get("volumeMounts", []):
            local = self.workdir / "volumes" / mount["name"]
            local.mkdir(parents=True, exist_ok=True)
            secret = volumes[mount["name"]].get("secret")
            if secret is not None:
                for item in secret.get("items", []):
                    value = self._secret_value(secret["secretName"], item["key"])
                    assert value is not None, f"{self.name}: secret {secret['secretName']}/{item['key']}"
                    (local / item["path"]).write_bytes(value)
            self.mounts[mount["mountPath"]] = local

    def local(self, text: str) -> str:
        """`text` (an env value, an arg) with container paths and ports replaced by this machine's."""
        table = {"/opt/venv": str(VENV), "/usr/local/bin/minio": str(TOOLS / "minio"),
                 "/usr/local/bin/grpc-health-probe": str(TOOLS / "grpc-health-probe"),
                 **{path: str(local) for path, local in self.mounts.items()}}
        if text.isdigit() and int(text) in self.ports:
            return str(self.ports[int(text)])
        # One pass each, longest path first: a replacement is never matched again (/work's folder is under /tmp).
        paths = "|".join(re.escape(p) for p in sorted(table, key=len, reverse=True))
        text = re.sub(rf"(?<![\w/.])({paths})(?=/|$|:)", lambda m: table[m.group(1)], text)
        return re.sub(r":(\d+)\b", lambda m: f":{self.ports.get(int(m.group(1)), int(m.group(1)))}", text)

    def command(self) -> list[str]:
        c = self.container
        argv = [*c.get("command", []), *c.get("args", [])]
        assert argv, f"{self.name}: the manifest names its command (the test does not guess the entrypoint)"
        return [self.local(a) for a in argv]

    def start(self) -> LocalPod:
        self._prepare()
        self._spawn()
        return self

    def _spawn(self) -> None:
        image = image_env(self.containerfile)
        env = {k: self.local(v) for k, v in {**image, **self.environment()}.items()}
        env["PATH"] = f"{VENV / 'bin'}:{TOOLS}:{env.get('PATH', IMAGE_PATH)}"  # the image's bin folders
        env.update(self.overrides)
        self.workdir.mkdir(parents=True, exist_ok=True)
        with self.log_path.open("ab") as log:
            self.log_start = log.tell()
            self.proc = subprocess.Popen(self.command(), stdout=log, stderr=subprocess.STDOUT, env=env,  # noqa: S603
                                         cwd=self.workdir, start_new_session=True)

    def restart_if_port_taken(self) -> bool:
        """After an exit because another program took a mapped port in the tens of seconds between choosing
        it and the bind: new ports, same container, started again (the kubelet restarts a failed container
        too; the port is the one thing here that is ours, not the manifest's). True if it restarted."""
        if self.proc is None or self.proc.poll() is None or self.restarts >= 3:
            return False
        with self.log_path.open("rb") as log:
            log.seek(self.log_start)
            if not BIND_CONFLICT.search(log.read()):
                return False
        self.restarts += 1
        self.ports = {inside: unique_port() for inside in self.ports}
        self._spawn()
        return True

    # -- probes ---------------------------------------------------------------------------------------------

    def _port(self, value: int | str) -> int:
        if isinstance(value, str):  # a named container port
            value = next(p["containerPort"] for p in self.container["ports"] if p["name"] == value)
        return self.ports[int(value)]

    def probe(self, kind: str, credentials: grpc.ChannelCredentials | None = None) -> bool:
        """Run the container's `kind` probe (readinessProbe, ...) once, as the kubelet would; True if it passes."""
        probe = self.container[kind]
        timeout = float(probe.get("timeoutSeconds", 1))
        try:
            if "grpc" in probe:
                g = probe["grpc"]
                return grpc_serving(f"127.0.0.1:{self._port(g['port'])}", g.get("service", ""), timeout, credentials)
            if "exec" in probe:
                argv = [self.local(a) for a in probe["exec"]["command"]]
                argv[0] = str(TOOLS / argv[0]) if (TOOLS / argv[0]).exists() else argv[0]
                return subprocess.run(argv, capture_output=True, timeout=timeout + 5).returncode == 0  # noqa: S603
            if "tcpSocket" in probe:
                with socket.create_connection(("127.0.0.1", self._port(probe["tcpSocket"]["port"])), timeout=timeout):
                    return True
            if "httpGet" in probe:
                h = probe["httpGet"]
                url = f"http://127.0.0.1:{self._port(h['port'])}{h.get('path', '/')}"
                with urllib.request.urlopen(url, timeout=timeout) as resp:  # noqa: S310 - loopback
                    return 200 <= int(resp.status) < 400
        except Exception:
            return False
        raise AssertionError(f"{self.name}: {kind} has no handler the test knows")

    def startup_budget_s(self) -> float:
        """How long the kubelet would wait for the startup probe (period x failures), else 60 s."""
        p = self.container.get("startupProbe")
        return float(p.get("periodSeconds", 10) * p.get("failureThreshold", 3)) if p else 60.0

    def wait_until(self, passes: Callable[[], bool], deadline: float, what: str) -> float:
        """Seconds until `passes()`; fails with the log tail if the process exits or the deadline passes."""
        started = time.monotonic()
        while not passes():
            if self.restart_if_port_taken():
                continue
            assert self.proc is not None and self.proc.poll() is None, f"{self.name} exited\n{self.tail()}"
            assert time.monotonic() < deadline, f"{self.name}: {what} not passed in time\n{self.tail()}"
            time.sleep(0.5)
        return time.monotonic() - started

    def tail(self, lines: int = 30) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except FileNotFoundError:
            return ""

    def stop(self) -> int | None:
        """SIGTERM, then SIGKILL after the pod's terminationGracePeriodSeconds; the exit status."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(float(self.pod.get("terminationGracePeriodSeconds", 30)))
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return self.proc.returncode

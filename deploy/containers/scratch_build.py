"""Build one image with buildah from scratch, for a machine that reaches Debian and PyPI but no OCI registry.

    uv run --frozen --no-sync python -m deploy.containers.scratch_build bolt-tda [--tag TAG] [--smoke]

The Containerfiles start from registry base images; this makes the same image without one: a Debian bookworm
root by debootstrap (Debian's python3.11, the Debian libraries the Containerfile installs), the service's
locked environment by `uv sync --package` inside that root, grpc-health-probe from .tools/bin, and the
Containerfile's own ENV, USER, EXPOSE and ENTRYPOINT lines applied with `buildah config`, then committed.
Needs root (debootstrap, chroot, mounts), buildah and debootstrap (`apt-get install buildah debootstrap`).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from deploy.catalog import deployables, facts_of
from deploy.containers.containerfiles import ROOT, instructions, workspace_members
from deploy.render import images

MIRROR = "http://deb.debian.org/debian"
DEFAULT_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"  # what $PATH is in a fresh root


def run(*args: str, capture: bool = False) -> str:
    print("+", shlex.join(args), file=sys.stderr, flush=True)
    done = subprocess.run(args, check=True, text=True, stdout=subprocess.PIPE if capture else None)
    return (done.stdout or "").strip()


def config_args(containerfile: Path) -> list[str]:
    """`buildah config` arguments equal to the Containerfile's runtime settings."""
    args: list[str] = []
    for op, value in instructions(containerfile):
        if op == "ENV":
            args += [a for pair in shlex.split(value) for a in ("--env", pair.replace("$PATH", DEFAULT_PATH))]
        elif op == "USER":
            args += ["--user", value]
        elif op == "EXPOSE":
            args += [a for port in value.split() for a in ("--port", port)]
        elif op == "ENTRYPOINT":
            args += ["--entrypoint", json.dumps(json.loads(value))]
    return args


def context_files(source_dir: str) -> list[str]:
    """What the Containerfile's build stage copies: the workspace manifests and the three distributions."""
    tracked = run("git", "-C", str(ROOT), "ls-files", capture=True).splitlines()
    keep = {"pyproject.toml", "uv.lock", *(f"{m}/pyproject.toml" for m in workspace_members())}
    prefixes = tuple(f"{d}/" for d in ("proto/python", "services/core", source_dir))
    return [f for f in tracked if f in keep or f.startswith(prefixes)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", help="a service of the registry, or the gateway")
    parser.add_argument("--tag", help="image reference (default: the one build.sh gives it)")
    parser.add_argument("--smoke", action="store_true",
                        help="then run the image against a local MinIO and Zenoh router until it serves")
    ns = parser.parse_args(argv)
    table = {name: (path, ref) for name, path, ref in images()}
    known = [d.name for d in deployables()]
    if ns.name not in known:
        parser.error(f"{ns.name!r} is not a service; known: {', '.join(known)}")
    containerfile, ref = table[ns.name]
    source_dir = str(containerfile.parent.relative_to(ROOT))
    ctr = run("buildah", "from", "scratch", capture=True)
    mnt = Path(run("buildah", "mount", ctr, capture=True))
    mounted: list[Path] = []
    try:
        packages = ",".join(("python3.11", "ca-certificates", *facts_of(ns.name).apt))
        run("debootstrap", "--variant=minbase", f"--include={packages}", "bookworm", str(mnt), MIRROR)
        src = mnt / "src"
        for rel in context_files(source_dir):
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)
        uv = shutil.which("uv")
        assert uv is not None, "uv is not on PATH"
        shutil.copy2(uv, mnt / "usr/local/bin/uv")
        cache = Path(os.environ.get("UV_CACHE_DIR", Path.home() / ".cache/uv"))
        # This machine's CA bundle for the build step only (a TLS-inspecting proxy's CA lives there), not the image's.
        cas = Path(os.environ.get("SSL_CERT_FILE", "/etc/ssl/certs/ca-certificates.crt"))
        (mnt / "build-ca.pem").touch()
        for host, inside in ((Path("/proc"), mnt / "proc"), (Path("/dev"), mnt / "dev"), (cache, mnt / "uvcache"),
                             (cas, mnt / "build-ca.pem")):
            if host.is_dir():
                inside.mkdir(parents=True, exist_ok=True)
            run("mount", "--bind", str(host), str(inside))
            mounted.append(inside)
        run("chroot", str(mnt), "env", "-i", "PATH=/usr/local/bin:/usr/bin:/bin", "SSL_CERT_FILE=/build-ca.pem",
            "UV_CACHE_DIR=/uvcache", "UV_PROJECT_ENVIRONMENT=/opt/venv", "UV_FROZEN=1",
            "UV_COMPILE_BYTECODE=1", "UV_LINK_MODE=copy", "UV_PYTHON_DOWNLOADS=never", "UV_PYTHON=/usr/bin/python3.11",
            "uv", "sync", "--directory", "/src", "--no-dev", "--no-editable", "--package", f"bridgeinspect-{ns.name}")
    except BaseException:
        for inside in reversed(mounted):
            run("umount", str(inside))
        run("buildah", "rm", ctr)
        raise
    for inside in reversed(mounted):
        run("umount", str(inside))
    shutil.rmtree(mnt / "src")
    (mnt / "uvcache").rmdir()
    (mnt / "build-ca.pem").unlink()
    (mnt / "usr/local/bin/uv").unlink()
    shutil.rmtree(mnt / "var/cache/apt/archives", ignore_errors=True)
    shutil.rmtree(mnt / "var/lib/apt/lists", ignore_errors=True)
    shutil.copy2(ROOT / ".tools/bin/grpc-health-probe", mnt / "usr/local/bin/grpc-health-probe")
    run("buildah", "umount", ctr)
    run("buildah", "config", *config_args(containerfile), ctr)
    image_id = run("buildah", "commit", "--rm", ctr, ns.tag or ref, capture=True)
    result: dict[str, object] = {"image": ns.tag or ref, "id": image_id}
    if ns.smoke:
        result |= smoke(ns.tag or ref, containerfile)
    print(json.dumps(result))
    return 0 if result.get("serving", True) else 1


def smoke(image: str, containerfile: Path) -> dict[str, object]:
    """Run `image`'s entrypoint (as its user, chroot isolation, host network) against a local MinIO and router.

    Returns when its health check answers SERVING (or after 180 s): the seconds it took and whether the
    grpc-health-probe inside the image agrees.
    """
    from bridgeinspect.core.localstack import MinioServer, ZenohRouter, free_port, grpc_serving

    entrypoint = json.loads(dict(instructions(containerfile))["ENTRYPOINT"])
    work = Path(tempfile.mkdtemp(prefix="bridgeinspect-smoke-"))
    minio, router = MinioServer(work / "minio").start(), ZenohRouter(work / "logs").start()
    port, metrics = free_port(), free_port()
    env = {"BRIDGEINSPECT_S3_ENDPOINT": minio.endpoint, "BRIDGEINSPECT_ZENOH_CONNECT": router.endpoint,
           "BRIDGEINSPECT_GRPC_PORT": port, "BRIDGEINSPECT_METRICS_PORT": metrics}
    ctr = run("buildah", "from", image, capture=True)
    # `buildah run` does not start the entrypoint itself: the same argv with the container's extra variables.
    script = f"export {' '.join(f'{k}={v}' for k, v in env.items())}; exec {shlex.join(entrypoint)}"
    proc = subprocess.Popen(["buildah", "run", "--isolation", "chroot", ctr, "--", "sh", "-c", script],
                            stdout=(work / "service.log").open("wb"), stderr=subprocess.STDOUT)
    started, serving = time.monotonic(), False
    try:
        while not serving and proc.poll() is None and time.monotonic() - started < 180:
            try:
                serving = grpc_serving(f"127.0.0.1:{port}")
            except Exception:
                time.sleep(1)
        took = time.monotonic() - started
        inside = subprocess.run(["buildah", "run", "--isolation", "chroot", ctr, "--", "grpc-health-probe",
                                 f"-addr=127.0.0.1:{port}"], capture_output=True, text=True)
    finally:
        proc.terminate()
        proc.wait(30)
        run("buildah", "rm", ctr)
        router.stop()
        minio.stop()
    if not serving:
        print((work / "service.log").read_text(errors="replace")[-3000:], file=sys.stderr)
    return {"serving": serving, "serving_after_s": round(took, 1), "probe_in_image": inside.stdout.strip(),
            "log": str(work / "service.log")}


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env bash
# Installs everything bridgeinspect needs on a fresh Debian machine with Python 3.11 and Go:
# Debian packages, uv, the Python workspace (from the committed uv.lock) and the pinned Go tools
# (MinIO server, buf, grpc-health-probe, kustomize). Safe to run again: each step is skipped when done.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
TOOLS="$ROOT/.tools/bin"
CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/bridgeinspect/tools"
mkdir -p "$TOOLS" "$CACHE"

UV_VERSION="0.13.8"
MINIO_VERSION="v0.0.0-20260212201848-7aac2a2c5b7c"   # MinIO server, Feb 2026
BUF_VERSION="v1.75.0"
HEALTH_PROBE_VERSION="v0.4.63"
THREE_VERSION="0.187.0"                               # three.js for the web viewer (MIT), from npm
THREE_SHA512="Qiu7R+Cmh8CstZsY1uJOSWnVlfo7ZtNLV7mF8Jltk3LB3AtDu9cRZlcnRKkAk8Y4z6KKw35z7Y7Urd7jWY8etA=="
KUSTOMIZE_VERSION="v5.8.2"   # renders deploy/k8s overlays in tests/deploy
APT_PACKAGES=(libusb-1.0-0 libgl1 libegl1 libgomp1 openssl chromium poppler-utils)

log() { printf '\033[1m[setup]\033[0m %s\n' "$*" >&2; }

# 1. Debian packages (open3d needs libusb, libgomp, libGL and libEGL; openssl makes test certificates; poppler-utils turns report
#    PDFs into page images; chromium drives the web viewer in the end-to-end test).
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  log "apt-get install ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# 2. uv, pinned.
if ! command -v uv >/dev/null 2>&1 || [ "$(uv --version | awk '{print $2}')" != "$UV_VERSION" ]; then
  log "installing uv $UV_VERSION"
  # Debian's own Python marks itself externally managed (PEP 668); uv is a standalone binary, so installing
  # it there is safe.
  python3.11 -m pip install -q "uv==$UV_VERSION" 2>/dev/null \
    || python3.11 -m pip install -q --break-system-packages "uv==$UV_VERSION"
fi

# 3. The Python workspace, exactly as locked.
export UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11
log "uv sync (all workspace packages, frozen lock)"
uv sync --all-packages --frozen -q

# 4. Go tools at pinned versions, built once per machine and cached outside the checkout.
go_tool() { # name module version
  local name=$1 module=$2 version=$3 cached="$CACHE/$1-$3"
  if [ ! -x "$cached" ]; then
    log "go install $module@$version (cached afterwards in $CACHE)"
    local tmp; tmp="$(mktemp -d)"
    GOBIN="$tmp" GOFLAGS=-buildvcs=false go install "$module@$version"
    mv "$tmp/$name" "$cached"
    rm -rf "$tmp"
  fi
  ln -sf "$cached" "$TOOLS/$name"
}
go_tool minio github.com/minio/minio "$MINIO_VERSION" &
pid_minio=$!
go_tool buf github.com/bufbuild/buf/cmd/buf "$BUF_VERSION"
go_tool grpc-health-probe github.com/grpc-ecosystem/grpc-health-probe "$HEALTH_PROBE_VERSION"
go_tool kustomize sigs.k8s.io/kustomize/kustomize/v5 "$KUSTOMIZE_VERSION"
wait "$pid_minio"

# 5. The web viewer's libraries, vendored from npm at pinned versions into an ignored folder the gateway
#    serves (/static/vendor/): the page needs nothing from a CDN at run time.
VENDOR="$ROOT/gateway/src/bridgeinspect/gateway/static/vendor/three"
if [ ! -f "$VENDOR/.version" ] || [ "$(cat "$VENDOR/.version")" != "$THREE_VERSION" ]; then
  tarball="$CACHE/three-$THREE_VERSION.tgz"
  if [ ! -f "$tarball" ]; then
    if ! command -v npm >/dev/null 2>&1; then  # Debian packages npm apart from nodejs
      log "apt-get install npm"
      SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
      $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm >/dev/null
    fi
    log "npm pack three@$THREE_VERSION"
    (cd "$CACHE" && npm pack --silent "three@$THREE_VERSION" >/dev/null)
  fi
  got="$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
  [ "$got" = "$THREE_SHA512" ] || { log "three-$THREE_VERSION.tgz sha512 mismatch"; rm -f "$tarball"; exit 1; }
  rm -rf "$VENDOR" && mkdir -p "$VENDOR"
  tar -xzf "$tarball" -C "$VENDOR" --strip-components=1 package/LICENSE package/build/three.module.js \
    package/build/three.core.js package/examples/jsm/controls/OrbitControls.js
  echo "$THREE_VERSION" > "$VENDOR/.version"
fi
log "ready: $(ls "$TOOLS" | tr '\n' ' ')"

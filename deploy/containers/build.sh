#!/usr/bin/env bash
# Builds bridgeinspect's images with docker, podman or buildah, from the repository root as build context.
#
#   deploy/containers/build.sh [--engine docker|podman|buildah] [--push REGISTRY] [NAME...]
#   deploy/containers/build.sh pin      # pin base-images.env and the production zenohd image by digest
#   deploy/containers/build.sh list     # NAME CONTAINERFILE IMAGE of every image
#
# NAME: a service of the registry (planner ... reporter, gateway), zenoh-router or minio; none means all.
# The engine is the first of podman, docker, buildah on PATH unless --engine says. Base images come from
# base-images.env (by digest once pinned); MinIO's version from deploy/local/setup.sh. With --push, each image
# is also tagged REGISTRY/<image> and pushed, and the `kustomize edit set image` lines that pin the overlays
# to the pushed digests are printed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
HERE="$ROOT/deploy/containers"
export UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11 PATH="$ROOT/.tools/bin:$PATH"
PY=(uv run --frozen --no-sync python)

log() { printf '\033[1m[build]\033[0m %s\n' "$*" >&2; }
die() { log "$*"; exit 2; }

engine="" registry=""
names=()
while (($#)); do
  case "$1" in
    --engine) engine="$2"; shift 2 ;;
    --push) registry="${2%/}"; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) names+=("$1"); shift ;;
  esac
done

table() { "${PY[@]}" -m deploy.render --images; }

if [ "${names[0]:-}" = list ]; then
  table
  exit 0
fi

if [ "${names[0]:-}" = pin ]; then
  # The digest of a tag, from whichever registry client is here (none of them is needed to build).
  digest_of() {
    if command -v skopeo >/dev/null; then skopeo inspect --format '{{.Digest}}' "docker://$1"
    elif command -v crane >/dev/null; then crane digest "$1"
    elif command -v docker >/dev/null; then docker buildx imagetools inspect --format '{{json .Manifest.Digest}}' "$1" | tr -d '"'
    else die "pin needs skopeo, crane or docker to ask the registry for digests"; fi
  }
  tmp="$(mktemp)"
  while IFS= read -r line; do
    if [[ "$line" =~ ^([A-Z_]+)=([^@]+)(@sha256:[0-9a-f]+)?$ ]]; then
      ref="${BASH_REMATCH[2]}"
      digest="$(digest_of "$ref")" || die "no digest for $ref"
      log "$ref -> $digest"
      echo "${BASH_REMATCH[1]}=$ref@$digest" >>"$tmp"
    else
      echo "$line" >>"$tmp"
    fi
  done <"$HERE/base-images.env"
  mv "$tmp" "$HERE/base-images.env"
  zenoh_tag="$(sed -n 's/^  newTag: //p' deploy/k8s/production/kustomization.yaml)"
  digest="$(digest_of "docker.io/eclipse/zenoh:$zenoh_tag")" || die "no digest for eclipse/zenoh:$zenoh_tag"
  (cd deploy/k8s/production && kustomize edit set image "eclipse/zenoh=eclipse/zenoh:$zenoh_tag@$digest")
  log "eclipse/zenoh:$zenoh_tag -> $digest (deploy/k8s/production/kustomization.yaml)"
  exit 0
fi

if [ -z "$engine" ]; then
  for e in podman docker buildah; do
    if command -v "$e" >/dev/null; then engine="$e"; break; fi
  done
fi
[ -n "$engine" ] || die "no container engine: install podman, docker or buildah (or pass --engine)"
case "$engine" in
  docker) build=(docker build) ;;      # BuildKit (the default since Docker 23) for RUN --mount=type=cache
  podman) build=(podman build --layers) ;;
  buildah) build=(buildah bud --layers) ;;
  *) die "unknown engine $engine (docker, podman or buildah)" ;;
esac

args=()
while IFS= read -r line; do
  [[ "$line" =~ ^[A-Z_]+= ]] && args+=(--build-arg "$line")
done <"$HERE/base-images.env"
minio_version="$(sed -n 's/^MINIO_VERSION="\([^"]*\)".*/\1/p' deploy/local/setup.sh)"
args+=(--build-arg "MINIO_VERSION=$minio_version")

built=0
while read -r name file image; do
  if ((${#names[@]})) && [[ ! " ${names[*]} " =~ " $name " ]]; then continue; fi
  log "$engine: $image from $file"
  "${build[@]}" -f "$file" -t "$image" "${args[@]}" "$ROOT"
  built=$((built + 1))
  if [ -n "$registry" ]; then
    remote="$registry/$image"
    "$engine" tag "$image" "$remote"
    if [ "$engine" = docker ]; then
      docker push "$remote"
      digest="$(docker inspect --format '{{index .RepoDigests 0}}' "$remote" | sed 's/.*@//')"
    else
      digest_file="$(mktemp)"
      "$engine" push --digestfile "$digest_file" "$remote"
      digest="$(cat "$digest_file")"
      rm -f "$digest_file"
    fi
    echo "kustomize edit set image ${image%%:*}=${remote%%:*}@$digest"
  fi
done < <(table)
((built)) || die "no image named ${names[*]}; known: $(table | awk '{print $1}' | tr '\n' ' ')"
log "built $built image(s) with $engine"

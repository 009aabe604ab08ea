#!/usr/bin/env bash
# Builds the crowdrl container image from deploy/docker/Dockerfile with
# buildah (no Docker engine needed; docs/deploy.md, "Building the image").
# The first run makes a local Debian 12 base image with debootstrap from the
# mirror apt uses (localhost/debian:12 and :12-slim, what the Dockerfile's
# FROM lines resolve to); later runs reuse it.
# Usage: scripts/image.sh [TAG]      (build the image)
#        scripts/image.sh --base_only (make the Debian 12 base only)
#   TAG defaults to localhost/crowdrl:<git describe>; the image is also
#   tagged localhost/crowdrl:latest, the name compose and the manifests use.
# Env: CROWDRL_IMAGE_CACHE  host folder for the builder's ccache (default
#        ~/.cache/crowdrl-image-ccache): a rebuild after a small change
#        recompiles only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
for tool in buildah debootstrap podman; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "image: ${missing[*]} not found; install with" >&2
  echo "  sudo apt-get install -y --no-install-recommends buildah debootstrap podman" >&2
  echo "(buildah builds the image, debootstrap makes the Debian 12 base once," >&2
  echo " podman imports that base; no Docker engine is needed)" >&2
  exit 2
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "image: run as root (debootstrap and buildah's chroot isolation need it)" >&2
  exit 2
fi

base_only=false
if [ "${1:-}" = "--base_only" ]; then base_only=true; shift; fi
describe=$(git describe --always --dirty 2>/dev/null || echo unknown)
tag=${1:-localhost/crowdrl:$describe}
cache=${CROWDRL_IMAGE_CACHE:-$HOME/.cache/crowdrl-image-ccache}
mkdir -p "$cache"

# The Debian 12 base, from the mirror of this machine's apt sources.
if ! buildah inspect --type image localhost/debian:12 >/dev/null 2>&1; then
  mirror=$(grep -h -m1 -E '^URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '{print $2}' || true)
  if [ -z "$mirror" ]; then
    mirror=$(grep -h -m1 -E '^deb ' /etc/apt/sources.list 2>/dev/null | awk '{print $2}' || true)
  fi
  mirror=${mirror:-http://deb.debian.org/debian}
  rootfs=$(mktemp -d /tmp/crowdrl-debian12-XXXXXX)
  trap 'rm -rf "$rootfs"' EXIT
  echo "image: making the Debian 12 base from $mirror (debootstrap, once)"
  start=$SECONDS
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$rootfs.log" 2>&1 || {
    echo "image: debootstrap failed; its log: $rootfs.log" >&2; exit 1; }
  tar -C "$rootfs" -c . | podman import --quiet - localhost/debian:12 >/dev/null
  podman tag localhost/debian:12 localhost/debian:12-slim
  rm -f "$rootfs.log"
  echo "image: base localhost/debian:12 made in $((SECONDS - start)) s"
fi
if $base_only; then exit 0; fi

echo "image: building $tag from deploy/docker/Dockerfile (a Release build of crowdrl)"
start=$SECONDS
buildah bud --isolation chroot --network host --layers \
  --volume "$cache:/ccache" \
  --build-arg "CROWDRL_GIT_DESCRIBE=$describe" \
  -f deploy/docker/Dockerfile -t "$tag" .
buildah tag "$tag" localhost/crowdrl:latest
size=$(buildah images --format '{{.Size}}' "$tag" | sed -n 1p)
echo "image: $tag (also localhost/crowdrl:latest), $size, built in $((SECONDS - start)) s"

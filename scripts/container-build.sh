#!/usr/bin/env bash
# Builds the calibd image from docker/Dockerfile. Idempotent.
#
#   scripts/container-build.sh [--clean] [extra builder args, e.g. --no-cache]
#
# --clean builds from the committed tree (`git archive HEAD`), like a fresh clone, instead of
# the working tree (which may hold uncommitted, half-done files).
#
# With a Docker engine that answers (`docker info`), uses `docker build`. Otherwise (the
# daemon-less Debian 12 machines of this project) it installs buildah/podman/runc/debootstrap
# if missing, creates a local debian:bookworm-slim base image with debootstrap if absent (no
# registry is reachable), and builds with `buildah bud --layers` into private overlay storage
# under $CALIB_CONTAINER_CACHE. Env: CALIB_IMAGE (default localhost/calibd:latest),
# CALIB_CONTAINER_ENGINE (auto|docker|podman), CALIB_CONTAINER_CACHE.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/container-env.sh
source scripts/container-env.sh
calib_pick_engine

BASE_IMAGE=docker.io/library/debian:bookworm-slim

make_base_image() {
  local mirror root
  mirror=$(calib_debian_mirror)
  root="$CALIB_CONTAINER_CACHE/rootfs-bookworm"
  calib_log "creating base image $BASE_IMAGE with debootstrap from $mirror"
  rm -rf "$root"
  mkdir -p "$root"
  debootstrap --variant=minbase bookworm "$root" "$mirror" >"$CALIB_CONTAINER_CACHE/debootstrap.log" 2>&1 \
    || { tail -n 20 "$CALIB_CONTAINER_CACHE/debootstrap.log" >&2; return 1; }
  # Same apt sources as the official debian:bookworm-slim image, on this machine's mirror.
  rm -f "$root/etc/apt/sources.list"
  local security=${mirror%/}
  security="${security%/debian}/debian-security"
  cat > "$root/etc/apt/sources.list.d/debian.sources" <<SRC
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  # Trimmed like the official slim image: no docs/man/locales, no apt caches in layers.
  cat > "$root/etc/dpkg/dpkg.cfg.d/docker-slim" <<'CFG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
CFG
  cat > "$root/etc/apt/apt.conf.d/docker-clean" <<'CFG'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
CFG
  echo 'Acquire::Languages "none";' > "$root/etc/apt/apt.conf.d/docker-no-languages"
  find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  find "$root/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/usr/share/groff/* \
         "$root"/usr/share/lintian/* "$root"/var/log/*.log
  find "$root/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} +
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/cache/apt/*.bin "$root"/var/lib/apt/lists/*
  tar -C "$root" -c . | podman import --change 'CMD ["/bin/bash"]' \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    - "$BASE_IMAGE" >/dev/null
  rm -rf "$root"
  calib_log "base image ready"
}

CONTEXT=.
if [ "${1:-}" = "--clean" ]; then
  shift
  CONTEXT=$(mktemp -d)
  trap 'rm -rf "$CONTEXT"' EXIT
  # umask 022: the same file modes as a checkout, so buildah's layer cache (which keys COPY on
  # file modes) is shared between --clean and working-tree builds.
  git -c tar.umask=0022 archive --format=tar HEAD | tar -x -C "$CONTEXT"
  calib_log "context: committed tree $(git rev-parse --short HEAD) (git archive)"
else
  calib_log "context: working tree"
fi

start=$(date +%s)
if [ "$ENGINE" = docker ]; then
  calib_log "building $CALIB_IMAGE with docker"
  docker build -f "$CONTEXT/docker/Dockerfile" -t "$CALIB_IMAGE" "$@" "$CONTEXT"
  size=$(docker image inspect --format '{{.Size}}' "$CALIB_IMAGE")
else
  calib_install_podman_tools
  calib_configure_podman
  if ! podman image exists "$BASE_IMAGE"; then
    make_base_image
  fi
  calib_log "building $CALIB_IMAGE with buildah (storage $CALIB_CONTAINER_CACHE)"
  buildah bud --format docker --isolation chroot --network host --pull=never --layers \
    -f "$CONTEXT/docker/Dockerfile" -t "$CALIB_IMAGE" "$@" "$CONTEXT"
  size=$(podman image inspect --format '{{.Size}}' "$CALIB_IMAGE")
fi
end=$(date +%s)
calib_log "built $CALIB_IMAGE in $((end - start)) s; image size $((size / 1000000)) MB"
